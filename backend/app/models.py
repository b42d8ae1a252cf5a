"""The declarative base and the columns every job kind shares (each kind's table is in backend/app/jobs/)."""

import enum
import re
import uuid
from datetime import datetime, timezone
from typing import Any

from sqlalchemy import JSON, Boolean, DateTime, Integer, MetaData, String, Text
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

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


JOB_ID = re.compile(r"[0-9a-f]{32}")  # what new_id makes


def is_job_id(value: str) -> bool:
    """Whether `value` has the form of a job id (anything else names no job)."""
    return JOB_ID.fullmatch(value) is not None


class Base(DeclarativeBase):
    """Declarative base with a constraint naming convention (stable migration names)."""

    metadata = MetaData(naming_convention=NAMING_CONVENTION)
    type_annotation_map = {dict[str, Any]: JSON, list[Any]: JSON, datetime: DateTime(timezone=True)}


class JobStatus(str, enum.Enum):
    """Life cycle of a job of any kind."""

    queued = "queued"
    running = "running"
    succeeded = "succeeded"
    failed = "failed"
    cancelled = "cancelled"


TERMINAL = frozenset({JobStatus.succeeded, JobStatus.failed, JobStatus.cancelled})
TERMINAL_VALUES = frozenset(s.value for s in TERMINAL)
ACTIVE = (JobStatus.queued.value, JobStatus.running.value)


class JobMixin:
    """The columns of the job protocol (backend/app/jobs/protocol.py), shared by every kind's table.

    `attempts` counts the starts; the running start's number is its claim (protocol.claim).
    The id is also the Celery task id.
    """

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    owner: Mapped[str] = mapped_column(String(64), default="", server_default="", index=True)
    status: Mapped[str] = mapped_column(String(16), default=JobStatus.queued.value, index=True)
    error: Mapped[str | None] = mapped_column(Text)
    cancel_requested: Mapped[bool] = mapped_column(Boolean, default=False)
    task_id: Mapped[str | None] = mapped_column(String(64))
    attempts: Mapped[int] = mapped_column(Integer, default=0)
    heartbeat_at: Mapped[datetime | None]
    enqueued_at: Mapped[datetime | None]
    created_at: Mapped[datetime] = mapped_column(default=utcnow, index=True)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow, onupdate=utcnow)
    started_at: Mapped[datetime | None]
    finished_at: Mapped[datetime | None]


class JobQuota(Base):
    """One row per (owner, kind): the lock that makes a key's limit check and insert one step.

    A submission first updates its row (on PostgreSQL that locks the row until commit; on SQLite
    it takes the database's write lock), then counts the key's unfinished jobs and inserts, so two
    submissions of one key and kind cannot both pass the last free place (see crud.lock_quota).
    """

    __tablename__ = "job_quotas"

    owner: Mapped[str] = mapped_column(String(64), primary_key=True)
    kind: Mapped[str] = mapped_column(String(32), primary_key=True)
    submissions: Mapped[int] = mapped_column(Integer, default=0, server_default="0")
