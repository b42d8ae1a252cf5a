"""The recovery sweep: jobs whose worker vanished, or whose message the broker lost, are sent again.

A broker can lose a message (Redis restarted without persistence) and a worker can vanish with
an unacknowledged one (SIGKILL, a lost machine; Redis would hand it on only after
BROKER_VISIBILITY_TIMEOUT). The database is the truth, so the API sweeps it every
RECOVERY_INTERVAL s:

- a running job whose heartbeat is older than HEARTBEAT_TIMEOUT goes back to queued and is sent;
- a queued job whose message went out more than REQUEUE_AFTER s ago is sent again.

A duplicate message is harmless: the worker's claim (crud.claim_job) lets only one run at a
time, the others return "skipped". A job resumes from its last checkpoint.
"""

import logging

import anyio
from celery import Celery
from sqlalchemy.orm import Session, sessionmaker

from backend.app import crud
from backend.app.core.config import Settings
from backend.app.core.queue import OPTIMISATION_TASK, SIMULATION_TASK, queue_for
from backend.app.models import Optimisation, Simulation

logger = logging.getLogger(__name__)

TASKS: dict[type[crud.Job], str] = {Optimisation: OPTIMISATION_TASK, Simulation: SIMULATION_TASK}


def send(session: Session, celery: Celery, settings: Settings, model: type[crud.Job], job_id: str) -> bool:
    """Send the job's task; on a broker error leave it to the next sweep (False)."""
    task = TASKS[model]
    try:
        celery.send_task(task, args=[job_id], task_id=job_id, queue=queue_for(settings, task))
    except Exception as exc:  # the broker is down: the job stays queued in the database
        logger.warning("could not send %s %s (%s: %s); the recovery sweep will retry", task, job_id, type(exc).__name__, exc)
        crud.mark_unsent(session, model, job_id)
        return False
    return True


def sweep(sessions: sessionmaker[Session], celery: Celery, settings: Settings) -> dict[str, list[str]]:
    """One pass; returns the ids requeued (stale heartbeat) and re-sent (queued too long)."""
    done: dict[str, list[str]] = {"requeued": [], "resent": []}
    with sessions() as session:
        for model in TASKS:
            stale = crud.requeue_stale(session, model, stale_after=settings.HEARTBEAT_TIMEOUT)
            due = crud.due_for_resend(session, model, requeue_after=settings.REQUEUE_AFTER)
            for job_id in stale + due:
                if send(session, celery, settings, model, job_id):
                    done["requeued" if job_id in stale else "resent"].append(job_id)
    if done["requeued"] or done["resent"]:
        logger.warning("recovery: requeued %s (worker lost), re-sent %s (message may be lost)", done["requeued"], done["resent"])
    return done


async def run_sweeps(sessions: sessionmaker[Session], celery: Celery, settings: Settings) -> None:
    """Sweep every RECOVERY_INTERVAL s until cancelled (the API's lifespan runs this)."""
    while True:
        try:
            await anyio.to_thread.run_sync(sweep, sessions, celery, settings)
        except Exception:  # a database hiccup must not end recovery
            logger.exception("recovery sweep failed; next try in %s s", settings.RECOVERY_INTERVAL)
        await anyio.sleep(settings.RECOVERY_INTERVAL)
