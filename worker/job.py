"""The one task body every job kind shares: claim the job, keep its lease, run the kind's runner, finish or fail.

A task first claims its job (jobs.protocol.claim: attempts + 1 is the claim) and keeps a lease on it
(worker.lease); every write is conditional on the claim, so a runner that lost it (its job was
requeued after its heartbeat went stale) writes nothing more and stops at its next check.
"""

import logging

from pydantic import ValidationError

from backend.app.core.config import Settings
from backend.app.core.db import get_sessionmaker
from backend.app.jobs import protocol
from backend.app.jobs.registry import JobKind, JobRun
from worker.lease import Lease

logger = logging.getLogger(__name__)


def _reason(exc: BaseException) -> str:
    """What a client is told of a failure: the field or parameter and the reason, no traceback.

    A stored request the science now refuses names each field (`overrides.K_s: ...`); any other
    exception is its type and message (a ParameterError's names its parameter). The traceback,
    with the server's paths, goes to the worker's log only.
    """
    if isinstance(exc, ValidationError):
        return "; ".join(f"{'.'.join(map(str, e['loc'])) or 'request'}: {e['msg']}" for e in exc.errors())[:2000]
    return f"{type(exc).__name__}: {exc}"[:2000]


def run_job(kind: JobKind, job_id: str, settings: Settings) -> str:
    """Run job `job_id` of `kind` to its end: "done", "failed", "skipped" (not ours to run) or "superseded"."""
    sessions = get_sessionmaker(settings.DATABASE_URL)
    with sessions() as session:
        job = protocol.claim(
            session, kind.table, job_id, stale_after=settings.HEARTBEAT_TIMEOUT, max_attempts=settings.MAX_JOB_ATTEMPTS
        )
        if job is None:
            return "skipped"
    run = JobRun(kind.table, job_id, job.attempts, sessions, settings)
    try:
        with Lease(sessions, kind.table, job_id, run.attempt, interval=settings.HEARTBEAT_TIMEOUT / 3):
            outcome = kind.runner(job, run)
    except protocol.ClaimLost:
        logger.warning("%s %s attempt %d: claim lost, stopping", kind.name, job_id, run.attempt)
        return "superseded"
    except Exception as exc:  # any failure is the job's, recorded with its reason
        logger.exception("%s %s failed", kind.name, job_id)
        with sessions() as session:
            protocol.fail(session, kind.table, job_id, _reason(exc), run.attempt)
        return "failed"
    with sessions() as session:
        finished = protocol.finish(session, kind.table, job_id, outcome, kind.store, run.attempt)
    return "done" if finished else "superseded"
