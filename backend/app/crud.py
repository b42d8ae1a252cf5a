"""Plain data access for jobs of any kind: create, get, list, count, delete; JSON-safe values.

The job protocol (claim, lease, cancel, finish, recovery) is backend/app/jobs/protocol.py;
a kind's own rows (a study's progress and front) are in its module under backend/app/jobs/.
"""

import json
import math
from collections.abc import Mapping, Sequence
from datetime import datetime, timezone
from typing import Any, TypeVar

import numpy as np
from sqlalchemy import CursorResult, Executable, Text, cast, func, select
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Session

from backend.app.models import ACTIVE, JobMixin, JobQuota, JobStatus, is_job_id, new_id, utcnow

Job = TypeVar("Job", bound=JobMixin)


def to_jsonable(value: Any) -> Any:
    """Plain JSON types: numpy arrays and scalars converted, NaN and inf replaced by None."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        # In one C call: a study's live front (250 x 11 floats, once a second) took 13 ms element by element.
        finite = np.isfinite(value)
        if not finite.all():
            value = value.astype(object)
            value[~finite] = None
        return value.tolist()
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return to_jsonable(value.tolist())
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, (str, int)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if hasattr(value, "item"):
        return to_jsonable(value.item())
    return value


def finite_or_none(value: Any) -> float | None:
    """A float, or None for None, NaN and inf."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def as_utc(value: datetime | None) -> datetime | None:
    """SQLite returns naive datetimes; they are stored in UTC."""
    if value is None or value.tzinfo is not None:
        return value
    return value.replace(tzinfo=timezone.utc)


def rows_changed(session: Session, statement: Executable) -> int:
    """Execute an UPDATE or DELETE; the number of rows it changed (a conditional write's outcome)."""
    result: CursorResult[Any] = session.execute(statement)  # type: ignore[assignment]
    return result.rowcount


def create_job(session: Session, table: type[Job], *, owner: str = "", **columns: Any) -> Job:
    """Insert a queued job with the kind's own `columns` (made JSON-safe); its id is also its task id."""
    job_id = new_id()
    values: dict[str, Any] = {name: to_jsonable(value) for name, value in columns.items()}
    values.update(id=job_id, task_id=job_id, owner=owner, status=JobStatus.queued.value, enqueued_at=utcnow())
    job = table(**values)
    session.add(job)
    session.commit()
    return job


def get_job(session: Session, table: type[Job], job_id: str, owner: str | None = None) -> Job | None:
    """One job by id (None if it belongs to another owner; owner None = any).

    A string that is not an id's form names no job and is not looked up (PostgreSQL refuses a NUL in text).
    """
    if not is_job_id(job_id):
        return None
    job = session.get(table, job_id)
    return job if job is not None and (owner is None or job.owner == owner) else None


def list_jobs(
    session: Session, table: type[Job], *, owner: str | None = None, status: str | None = None,
    skip: int = 0, limit: int = 100,
) -> tuple[Sequence[Job], int]:
    """A page of one owner's jobs, newest first, and the total count for the filter."""
    query = select(table)
    count = select(func.count()).select_from(table)
    for condition in (
        table.owner == owner if owner is not None else None,
        table.status == status if status is not None else None,
    ):
        if condition is not None:
            query, count = query.where(condition), count.where(condition)
    rows = session.scalars(query.order_by(table.created_at.desc()).offset(skip).limit(limit)).all()
    return rows, session.scalar(count) or 0


def count_active(session: Session, table: type[JobMixin], owner: str) -> int:
    """Queued and running jobs of one owner."""
    query = select(func.count()).select_from(table).where(table.owner == owner, table.status.in_(ACTIVE))
    return session.scalar(query) or 0


def lock_quota(session: Session, owner: str, kind: str) -> None:
    """Hold (owner, kind)'s quota row until this transaction ends: count and insert under it are one step.

    One upsert for both databases: on PostgreSQL it creates or row-locks the row (a concurrent
    submission of the same key and kind waits at its own upsert until this one commits, then
    counts what this one inserted); on SQLite, as the transaction's first statement, it takes the
    database's write lock (waiting up to the busy timeout), so nothing else writes in between.
    """
    insert = postgresql.insert if session.get_bind().dialect.name == "postgresql" else sqlite.insert
    upsert = insert(JobQuota).values(owner=owner, kind=kind, submissions=1).on_conflict_do_update(
        index_elements=[JobQuota.owner, JobQuota.kind], set_={"submissions": JobQuota.submissions + 1})
    session.execute(upsert)


def delete_job(session: Session, job: JobMixin) -> None:
    """Delete a job; its rows in other tables go by ON DELETE CASCADE (a running worker notices and stops)."""
    session.delete(job)
    session.commit()


REUSABLE = (JobStatus.succeeded.value, JobStatus.running.value, JobStatus.queued.value)  # in this order of preference


def identical_job(session: Session, table: type[Job], owner: str, request: dict[str, Any]) -> Job | None:
    """The owner's job of `table` with this very `request`, succeeded (else running, else queued) and not being
    cancelled; None without one. For deterministic kinds, whose requests need not run twice.

    Looked up by the stored JSON's text (the engine writes JSON with json.dumps, as here), then compared as data.
    """
    request = to_jsonable(request)
    column = table.request  # type: ignore[attr-defined]
    same = session.scalars(select(table).where(
        table.owner == owner, table.status.in_(REUSABLE), table.cancel_requested.is_(False),
        cast(column, Text) == json.dumps(request),
    ).order_by(table.created_at.desc()).limit(20)).all()
    found = [job for job in same if job.request == request]  # type: ignore[attr-defined]
    return min(found, key=lambda job: REUSABLE.index(job.status), default=None)
