"""The one task body every job kind shares: claim the job, keep its lease, run the kind's runner, finish or fail.

A task first claims its job (jobs.protocol.claim: attempts + 1 is the claim) and keeps a lease on it
(worker.lease); every write is conditional on the claim, so a runner that lost it (its job was
requeued after its heartbeat went stale) writes nothing more and stops at its next check.
"""

import logging
import re

from pydantic import ValidationError
from sqlalchemy.exc import SQLAlchemyError

from backend.app.core.config import Settings
from backend.app.core.db import get_sessionmaker
from backend.app.core.retry import DatabaseUnavailable, retrying
from backend.app.jobs import protocol
from backend.app.jobs.registry import JobKind, JobRun
from worker.lease import Lease

logger = logging.getLogger(__name__)

PATH = re.compile(r"(?:[A-Za-z]:)?(?:[\\/][\w.~+-]+){2,}[\\/]?")  # /an/absolute/path (or C:\one)


def _reason(exc: BaseException) -> str:
    """What a client is told of a failure: the field or parameter and the reason, no traceback.

    A stored request the science now refuses names each field (`overrides.K_s: ...`); a database
    error only its kind (never the SQL or its parameters); any other exception is its type and message
    (a ParameterError's names its parameter) with paths taken out. The traceback goes to the worker's log only.
    """
    if isinstance(exc, ValidationError):
        return "; ".join(f"{'.'.join(map(str, e['loc'])) or 'request'}: {e['msg']}" for e in exc.errors())[:2000]
    if isinstance(exc, SQLAlchemyError):  # its text holds the SQL statement and its parameters: only the kind
        cause = getattr(exc, "orig", None) or exc
        return f"database error ({type(cause).__name__})"
    return PATH.sub("<path>", f"{type(exc).__name__}: {exc}")[:2000]


def run_job(kind: JobKind, job_id: str, settings: Settings) -> str:
    """Run job `job_id` of `kind` to its end: "done", "failed", "skipped" (not ours to run), "superseded" or
    "requeued" (the database stayed unavailable: the recovery sweep requeues the job once its heartbeat is stale,
    and it resumes from what its kind stored).

    Every database unit here and in the runners is retried through transient errors (core/retry.py).
    """
    sessions = get_sessionmaker(settings.DATABASE_URL)

    def claim():
        with sessions() as session:
            return protocol.claim(session, kind.table, job_id, stale_after=settings.HEARTBEAT_TIMEOUT,
                                  max_attempts=settings.MAX_JOB_ATTEMPTS)

    try:
        job = retrying(claim, f"claim of {kind.name} {job_id}")
        if job is None:
            return "skipped"
        return _run_claimed(kind, job, JobRun(kind.table, job_id, job.attempts, sessions, settings))
    except DatabaseUnavailable:
        logger.exception("%s %s: database unavailable, left for the recovery sweep", kind.name, job_id)
        return "requeued"


def _run_claimed(kind: JobKind, job, run: JobRun) -> str:
    """Run a claimed job's runner under its lease, then store its outcome or its failure."""
    def end(write) -> bool:
        def unit() -> bool:
            with run.sessions() as session:
                return write(session)
        return retrying(unit, f"end of {kind.name} {run.job_id}")

    try:
        with Lease(run.sessions, kind.table, run.job_id, run.attempt, interval=run.settings.HEARTBEAT_TIMEOUT / 3):
            outcome = kind.runner(job, run)
    except protocol.ClaimLost:
        logger.warning("%s %s attempt %d: claim lost, stopping", kind.name, run.job_id, run.attempt)
        return "superseded"
    except DatabaseUnavailable:  # not the job's failure: run_job leaves it to the recovery sweep
        raise
    except Exception as exc:  # any other failure is the job's, recorded with its reason
        logger.exception("%s %s failed", kind.name, run.job_id)
        reason = _reason(exc)
        end(lambda session: protocol.fail(session, kind.table, run.job_id, reason, run.attempt))
        return "failed"
    finished = end(lambda session: protocol.finish(session, kind.table, run.job_id, outcome, kind.store, run.attempt))
    return "done" if finished else "superseded"
