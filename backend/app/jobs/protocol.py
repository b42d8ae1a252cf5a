"""The job protocol, one for every kind: claim, lease, stop, cancel, finish, fail, requeue, resend.

A worker claims a job by incrementing `attempts` with a conditional UPDATE; that number is its
claim. Every later write of the worker (heartbeat, progress, result, failure) is conditional on
the claim, so a runner that lost it (its job was requeued after its heartbeat went stale) writes
nothing more. The API's recovery sweep (backend/app/recovery.py) requeues stale runs and
re-sends queued jobs whose message may be lost. The functions take the kind's table.
"""

from collections.abc import Callable
from datetime import timedelta
from typing import Any

from sqlalchemy import ColumnElement, func, or_, select, update
from sqlalchemy.orm import Session

from backend.app.crud import Job, as_utc, rows_changed
from backend.app.models import ACTIVE, TERMINAL_VALUES, JobMixin, JobStatus, utcnow

# writes a runner's outcome onto its claimed job; True if the run stopped early on request
Store = Callable[[Session, Any, Any], bool]


class ClaimLost(Exception):
    """Another worker now holds the job (or it was deleted): stop without writing."""


def held(table: type[JobMixin], job_id: str, attempt: int) -> tuple[ColumnElement[bool], ...]:
    """WHERE clause: claim `attempt` still holds the job."""
    return table.id == job_id, table.attempts == attempt, table.status == JobStatus.running.value


def claim(session: Session, table: type[Job], job_id: str, *, stale_after: float, max_attempts: int) -> Job | None:
    """Start (or restart) a job for this worker: its `attempts`, incremented here, is the claim.

    None, leaving the job alone, if it is gone, finished, or running with a fresh heartbeat (a
    duplicate message: another worker holds it). A cancelled job ends here. A job already started
    max_attempts times fails with that reason. The conditional UPDATE lets one claim win a race.
    """
    job = session.get(table, job_id)
    if job is None or job.status in TERMINAL_VALUES:
        session.rollback()
        return None
    now = utcnow()
    if job.cancel_requested:
        _end(job, JobStatus.cancelled)
        session.commit()
        return None
    heartbeat = as_utc(job.heartbeat_at)
    fresh = heartbeat is not None and heartbeat > now - timedelta(seconds=stale_after)
    if job.status == JobStatus.running.value and fresh:
        session.rollback()
        return None
    if job.attempts >= max_attempts:
        job.error = (
            f"given up after {job.attempts} starts (MAX_JOB_ATTEMPTS={max_attempts}): its worker was lost each time"
            + (f"; last error: {job.error}" if job.error else "")
        )
        _end(job, JobStatus.failed)
        session.commit()
        return None
    start = (
        update(table)
        .where(table.id == job_id, table.attempts == job.attempts, table.status.in_(ACTIVE))
        .values(
            status=JobStatus.running.value,
            attempts=job.attempts + 1,
            heartbeat_at=now,
            started_at=func.coalesce(table.started_at, now),
            updated_at=now,
        )
    )
    claimed = rows_changed(session, start)
    session.commit()
    if claimed != 1:
        return None
    session.expunge(job)
    return session.get(table, job_id)  # None if deleted since the claim (refresh would raise)


def heartbeat(session: Session, table: type[JobMixin], job_id: str, attempt: int) -> bool:
    """Refresh the lease of claim `attempt`; False once the claim is lost (requeued, reclaimed, deleted)."""
    beat = rows_changed(session, update(table).where(*held(table, job_id, attempt)).values(heartbeat_at=utcnow()))
    session.commit()
    return beat == 1


def should_stop(session: Session, table: type[JobMixin], job_id: str, attempt: int | None = None) -> bool:
    """True once a cancel was requested, the job was deleted or (with attempt) the claim was lost."""
    row = session.execute(
        select(table.cancel_requested, table.attempts, table.status).where(table.id == job_id)
    ).first()
    if row is None or row.cancel_requested:
        return True
    return attempt is not None and (row.attempts != attempt or row.status != JobStatus.running.value)


def request_cancel(session: Session, job: Job) -> Job:
    """Cancel: a queued job becomes cancelled at once, a running one stops at its runner's next check.

    A job deleted meanwhile makes the commit raise StaleDataError: the route answers 404 (core/errors.py).
    """
    if job.status in TERMINAL_VALUES:
        return job
    job.cancel_requested = True
    if job.status == JobStatus.queued.value:
        _end(job, JobStatus.cancelled)
    session.commit()
    return job


def _running_claim(session: Session, table: type[Job], job_id: str, attempt: int | None) -> Job | None:
    """The job if claim `attempt` still holds it (attempt None: if it exists)."""
    job = session.get(table, job_id)
    if job is None or (attempt is not None and (job.attempts != attempt or job.status != JobStatus.running.value)):
        return None
    return job


def finish(session: Session, table: type[JobMixin], job_id: str, outcome: Any, store: Store,
           attempt: int | None = None) -> bool:
    """Store the runner's outcome (the kind's `store`) and end the job; False if the claim was lost.

    The job ends cancelled if it stopped early because a cancel was requested, else succeeded.
    """
    job = _running_claim(session, table, job_id, attempt)
    if job is None:
        session.rollback()
        return False
    stopped = store(session, job, outcome)
    _end(job, JobStatus.cancelled if stopped and job.cancel_requested else JobStatus.succeeded)
    session.commit()
    return True


def fail(session: Session, table: type[JobMixin], job_id: str, error: str, attempt: int | None = None) -> bool:
    """Record a failure and its reason; False if the claim was lost."""
    job = _running_claim(session, table, job_id, attempt)
    if job is None:
        session.rollback()
        return False
    job.error = error
    _end(job, JobStatus.failed)
    session.commit()
    return True


def _end(job: JobMixin, status: JobStatus) -> None:
    job.status = status.value
    job.finished_at = utcnow()


def requeue_stale(session: Session, table: type[JobMixin], *, stale_after: float) -> list[str]:
    """Running jobs whose heartbeat is older than stale_after s go back to queued; returns their ids."""
    now = utcnow()
    stale = (
        table.status == JobStatus.running.value,
        or_(table.heartbeat_at.is_(None), table.heartbeat_at < now - timedelta(seconds=stale_after)),
    )
    requeued = []
    for job_id, attempts in session.execute(select(table.id, table.attempts).where(*stale)).all():
        requeue = update(table).where(table.id == job_id, table.attempts == attempts, *stale)
        if rows_changed(session, requeue.values(status=JobStatus.queued.value, enqueued_at=now)):
            requeued.append(job_id)
    session.commit()
    return requeued


def due_for_resend(session: Session, table: type[JobMixin], *, requeue_after: float) -> list[str]:
    """Queued jobs whose message was sent more than requeue_after s ago (or never); marks them sent now."""
    now = utcnow()
    due = (
        table.status == JobStatus.queued.value,
        or_(table.enqueued_at.is_(None), table.enqueued_at < now - timedelta(seconds=requeue_after)),
    )
    resend = []
    for job_id in session.scalars(select(table.id).where(*due)).all():
        if rows_changed(session, update(table).where(table.id == job_id, *due).values(enqueued_at=now)):
            resend.append(job_id)
    session.commit()
    return resend


def mark_unsent(session: Session, table: type[JobMixin], job_id: str) -> None:
    """The task could not be sent: the recovery sweep sends it at its next pass."""
    session.execute(update(table).where(table.id == job_id).values(enqueued_at=None))
    session.commit()
