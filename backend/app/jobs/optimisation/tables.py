"""The optimisation kind's tables: the study, its per-generation progress and its final Pareto set."""

from datetime import datetime
from typing import Any

from sqlalchemy import Float, ForeignKey, Integer, LargeBinary, String, Text, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column, relationship

from backend.app.models import Base, JobMixin, utcnow


class Optimisation(JobMixin, Base):
    """One NSGA-II study: its spec, how far it got, its latest checkpoint and final result."""

    __tablename__ = "optimisations"

    name: Mapped[str | None] = mapped_column(String(200))
    notes: Mapped[str | None] = mapped_column(Text)  # the user's own notes (PATCH), migration 0006
    # why the run ended: n_gen, ftol or cancelled (wheelchair.optimise.OptimisationResult.termination_reason)
    stop_reason: Mapped[str | None] = mapped_column(String(20))
    spec: Mapped[dict[str, Any]]
    n_gen: Mapped[int] = mapped_column(Integer)
    generation: Mapped[int] = mapped_column(Integer, default=0)
    n_eval: Mapped[int] = mapped_column(Integer, default=0)
    elapsed: Mapped[float | None] = mapped_column(Float)
    eta: Mapped[float | None] = mapped_column(Float)
    hypervolume: Mapped[float | None] = mapped_column(Float)
    # large columns are loaded only when read (not for lists, status polls and event streams);
    # the checkpoint is the optimiser's state as wheelchair.optimise hands it over (opaque bytes)
    checkpoint: Mapped[bytes | None] = mapped_column(LargeBinary, deferred=True)
    checkpoint_generation: Mapped[int | None] = mapped_column(Integer)
    live_front: Mapped[dict[str, Any] | None] = mapped_column(deferred=True)
    result: Mapped[dict[str, Any] | None] = mapped_column(deferred=True)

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
    """One design of the final front: X (physical units), F, its constraint values G (<= 0 satisfied),
    feasibility, and every metric in every scenario ({scenario name: {metric: value}})."""

    __tablename__ = "pareto_solutions"
    __table_args__ = (UniqueConstraint("optimisation_id", "position"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    optimisation_id: Mapped[str] = mapped_column(
        ForeignKey("optimisations.id", ondelete="CASCADE"), index=True
    )
    position: Mapped[int] = mapped_column(Integer)
    x: Mapped[list[Any]]
    f: Mapped[list[Any]]
    g: Mapped[list[Any]]
    feasible: Mapped[bool]
    metrics: Mapped[dict[str, Any]]

    optimisation: Mapped[Optimisation] = relationship(back_populates="solutions")
