"""Sending a job's task, and the recovery sweep: a job whose worker vanished or whose message was lost is sent again.

A broker can lose a message (Redis restarted without persistence) and a worker can vanish with
an unacknowledged one (SIGKILL, a lost machine; Redis would hand it on only after
BROKER_VISIBILITY_TIMEOUT). The database is the truth, so the API sweeps it every
RECOVERY_INTERVAL s, for every registered job kind:

- a running job whose heartbeat is older than HEARTBEAT_TIMEOUT goes back to queued and is sent;
- a queued job whose message went out more than REQUEUE_AFTER s ago is sent again.

A duplicate message is harmless: the worker's claim (jobs.protocol.claim) lets only one run at a
time, the others return "skipped". A job resumes from what its kind stored (a study: its last checkpoint).
"""

import logging
from collections.abc import Iterable

import anyio
from celery import Celery
from sqlalchemy.orm import Session, sessionmaker

from backend.app.core.config import Settings
from backend.app.jobs import protocol
from backend.app.jobs.registry import KINDS, JobKind

logger = logging.getLogger(__name__)


def send(session: Session, celery: Celery, settings: Settings, kind: JobKind, job_id: str) -> bool:
    """Send the job's task by name to its kind's queue; on a broker error leave it to the next sweep (False)."""
    try:
        # a job's outcome is in the database: no result to wait for (nor a subscription to its result channel)
        celery.send_task(kind.task, args=[job_id], task_id=job_id, queue=kind.queue_name(settings), ignore_result=True)
    except Exception as exc:  # the broker is down: the job stays queued in the database
        logger.warning("could not send %s %s (%s: %s); the recovery sweep will retry",
                       kind.task, job_id, type(exc).__name__, exc)
        protocol.mark_unsent(session, kind.table, job_id)
        return False
    return True


def sweep(sessions: sessionmaker[Session], celery: Celery, settings: Settings,
          kinds: Iterable[JobKind] | None = None) -> dict[str, list[str]]:
    """One pass over `kinds` (default: all registered); the ids requeued (stale) and re-sent (sent too long ago)."""
    done: dict[str, list[str]] = {"requeued": [], "resent": []}
    with sessions() as session:
        for kind in list(KINDS.values()) if kinds is None else kinds:
            stale = protocol.requeue_stale(session, kind.table, stale_after=settings.HEARTBEAT_TIMEOUT)
            due = protocol.due_for_resend(session, kind.table, requeue_after=settings.REQUEUE_AFTER)
            for job_id in stale + due:
                if send(session, celery, settings, kind, job_id):
                    done["requeued" if job_id in stale else "resent"].append(job_id)
    if done["requeued"] or done["resent"]:
        logger.warning("recovery: requeued %s (worker lost), re-sent %s (message may be lost)",
                       done["requeued"], done["resent"])
    return done


async def run_sweeps(sessions: sessionmaker[Session], celery: Celery, settings: Settings,
                     kinds: Iterable[JobKind] | None = None) -> None:
    """Sweep every RECOVERY_INTERVAL s until cancelled (the API's lifespan runs this)."""
    kinds = list(KINDS.values()) if kinds is None else list(kinds)
    while True:
        try:
            await anyio.to_thread.run_sync(sweep, sessions, celery, settings, kinds)
        except Exception:  # a database hiccup must not end recovery
            logger.exception("recovery sweep failed; next try in %s s", settings.RECOVERY_INTERVAL)
        await anyio.sleep(settings.RECOVERY_INTERVAL)
