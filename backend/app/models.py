"""Database tables (SQLAlchemy 2.0 declarative, typed)."""

import enum
import uuid
from datetime import datetime, timezone
from typing import Any

from sqlalchemy import (
    JSON,
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Integer,
    LargeBinary,
    MetaData,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship

NAMING_CONVENTION = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


def utcnow() -> datetime:
    """Timezone-aware now in UTC."""
    return datetime.now(timezone.utc)


def new_id() -> str:
    """A random job id."""
    return uuid.uuid4().hex


class Base(DeclarativeBase):
    """Declarative base with a constraint naming convention (stable migration names)."""

    metadata = MetaData(naming_convention=NAMING_CONVENTION)
    type_annotation_map = {dict[str, Any]: JSON, list[Any]: JSON, datetime: DateTime(timezone=True)}


class JobStatus(str, enum.Enum):
    """Life cycle of an optimisation or a simulation."""

    queued = "queued"
    running = "running"
    succeeded = "succeeded"
    failed = "failed"
    cancelled = "cancelled"


TERMINAL = frozenset({JobStatus.succeeded, JobStatus.failed, JobStatus.cancelled})


class Optimisation(Base):
    """One NSGA-II study: its spec, state, latest checkpoint and final result.

    `attempts` counts the starts; the running start's number is its claim (see crud.claim_job).
    """

    __tablename__ = "optimisations"

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    owner: Mapped[str] = mapped_column(String(64), default="", server_default="", index=True)
    name: Mapped[str | None] = mapped_column(String(200))
    spec: Mapped[dict[str, Any]]
    status: Mapped[str] = mapped_column(String(16), default=JobStatus.queued.value, index=True)
    error: Mapped[str | None] = mapped_column(Text)
    cancel_requested: Mapped[bool] = mapped_column(Boolean, default=False)
    task_id: Mapped[str | None] = mapped_column(String(64))
    attempts: Mapped[int] = mapped_column(Integer, default=0)
    heartbeat_at: Mapped[datetime | None]
    enqueued_at: Mapped[datetime | None]
    n_gen: Mapped[int] = mapped_column(Integer)
    generation: Mapped[int] = mapped_column(Integer, default=0)
    n_eval: Mapped[int] = mapped_column(Integer, default=0)
    elapsed: Mapped[float | None] = mapped_column(Float)
    eta: Mapped[float | None] = mapped_column(Float)
    hypervolume: Mapped[float | None] = mapped_column(Float)
    # large columns are loaded only when read (not for lists, status polls and event streams)
    checkpoint: Mapped[bytes | None] = mapped_column(LargeBinary, deferred=True)
    checkpoint_generation: Mapped[int | None] = mapped_column(Integer)
    live_front: Mapped[dict[str, Any] | None] = mapped_column(deferred=True)
    result: Mapped[dict[str, Any] | None] = mapped_column(deferred=True)
    created_at: Mapped[datetime] = mapped_column(default=utcnow, index=True)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow, onupdate=utcnow)
    started_at: Mapped[datetime | None]
    finished_at: Mapped[datetime | None]

    progress: Mapped[list["OptimisationProgress"]] = relationship(
        back_populates="optimisation",
        cascade="all, delete-orphan",
        passive_deletes=True,
        order_by="OptimisationProgress.generation",
    )
    solutions: Mapped[list["ParetoSolution"]] = relationship(
        back_populates="optimisation",
        cascade="all, delete-orphan",
        passive_deletes=True,
        order_by="ParetoSolution.position",
    )


class OptimisationProgress(Base):
    """Progress of one generation; unique per (job, generation) so a redelivery cannot duplicate it."""

    __tablename__ = "optimisation_progress"
    __table_args__ = (UniqueConstraint("optimisation_id", "generation"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    optimisation_id: Mapped[str] = mapped_column(
        ForeignKey("optimisations.id", ondelete="CASCADE"), index=True
    )
    generation: Mapped[int] = mapped_column(Integer)
    n_gen: Mapped[int] = mapped_column(Integer)
    n_eval: Mapped[int] = mapped_column(Integer)
    elapsed: Mapped[float] = mapped_column(Float)
    eta: Mapped[float | None] = mapped_column(Float)
    hypervolume: Mapped[float | None] = mapped_column(Float)
    n_front: Mapped[int] = mapped_column(Integer, default=0)
    created_at: Mapped[datetime] = mapped_column(default=utcnow)

    optimisation: Mapped[Optimisation] = relationship(back_populates="progress")


class ParetoSolution(Base):
    """One row of the final Pareto set: design X (physical units) and objectives F."""

    __tablename__ = "pareto_solutions"
    __table_args__ = (UniqueConstraint("optimisation_id", "position"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    optimisation_id: Mapped[str] = mapped_column(
        ForeignKey("optimisations.id", ondelete="CASCADE"), index=True
    )
    position: Mapped[int] = mapped_column(Integer)
    x: Mapped[list[Any]]
    f: Mapped[list[Any]]

    optimisation: Mapped[Optimisation] = relationship(back_populates="solutions")


class Simulation(Base):
    """One simulated design: the request, status, summary and time histories."""

    __tablename__ = "simulations"

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    owner: Mapped[str] = mapped_column(String(64), default="", server_default="", index=True)
    request: Mapped[dict[str, Any]]
    status: Mapped[str] = mapped_column(String(16), default=JobStatus.queued.value, index=True)
    error: Mapped[str | None] = mapped_column(Text)
    task_id: Mapped[str | None] = mapped_column(String(64))
    attempts: Mapped[int] = mapped_column(Integer, default=0, server_default="0")
    heartbeat_at: Mapped[datetime | None]
    enqueued_at: Mapped[datetime | None]
    summary: Mapped[dict[str, Any] | None]
    histories: Mapped[dict[str, Any] | None] = mapped_column(deferred=True)
    created_at: Mapped[datetime] = mapped_column(default=utcnow, index=True)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow, onupdate=utcnow)
    started_at: Mapped[datetime | None]
    finished_at: Mapped[datetime | None]
