"""Thin Celery tasks: claim the job, run the science, store progress, checkpoints and results through crud.

A task first claims its job (crud.claim_job: attempts + 1 is the claim) and keeps a lease on it
(worker.lease); every write is conditional on the claim, so a runner that lost it (its job was
requeued after its heartbeat went stale) writes nothing more and stops at its next generation.
"""

import logging
import time
import traceback

from celery import Task

from backend.app import crud
from backend.app.core.db import get_sessionmaker
from backend.app.core.queue import OPTIMISATION_TASK, SIMULATION_TASK
from backend.app.models import Optimisation, Simulation
from wheelchair.simulate import SimulationRequest
from wheelchair.study import StudySpec, run_study
from worker.celery_app import celery_app, settings
from worker.lease import Lease

logger = logging.getLogger(__name__)


class ClaimLost(Exception):
    """Another worker now holds the job (or it was deleted): stop without writing."""


def _reason(exc: BaseException) -> str:
    """A failure reason a user can read: the exception and its last frames."""
    tail = "".join(traceback.format_exception(exc)[-3:])
    return f"{type(exc).__name__}: {exc}\n\n{tail}"[:4000]


def _claim(session, model: type[crud.Job], job_id: str):
    return crud.claim_job(
        session, model, job_id, stale_after=settings.HEARTBEAT_TIMEOUT, max_attempts=settings.MAX_JOB_ATTEMPTS
    )


def _lease(model: type[crud.Job], job_id: str, attempt: int) -> Lease:
    sessions = get_sessionmaker(settings.DATABASE_URL)
    return Lease(sessions, model, job_id, attempt, interval=settings.HEARTBEAT_TIMEOUT / 3)


class OptimisationRun:
    """The callbacks run_study gets; they write to the database about once per CHECKPOINT_INTERVAL.

    Every generation's progress is kept and stored, but in batches: the rows since the last
    write go out in one transaction with the checkpoint (which run_study hands over at most
    every CHECKPOINT_INTERVAL s and after the last generation) and the current front. A cancel
    is looked up at most as often. On a fast study one write per generation cost more than the
    generation itself; a lost worker costs at most the generations since the last checkpoint,
    which the resumed run repeats exactly.
    """

    def __init__(self, job_id: str, attempt: int):
        self.job_id, self.attempt = job_id, attempt
        self.sessions = get_sessionmaker(settings.DATABASE_URL)
        self.state: bytes | None = None
        self.pending: list[dict] = []
        self.next_stop_check = 0.0

    def checkpoint(self, state: bytes) -> None:
        """Keep the optimiser state; progress() stores it with its generation."""
        self.state = state

    def progress(self, p) -> None:
        """Queue generation p.generation; with a checkpoint, store the queue (raises ClaimLost)."""
        self.pending.append(dict(generation=p.generation, n_gen=p.n_gen, n_eval=p.n_eval, elapsed=p.elapsed,
                                 eta=p.eta, hypervolume=p.hypervolume, n_front=len(p.F)))
        if self.state is not None:
            self.flush(X=p.X, F=p.F)

    def flush(self, **front) -> None:
        """Store the queued generations (and the checkpoint and front, if any) in one transaction."""
        if not self.pending:
            return
        with self.sessions() as session:
            held = crud.record_generations(session, self.job_id, self.pending, attempt=self.attempt,
                                           checkpoint=self.state, **front)
        self.pending, self.state = [], None
        if not held:
            raise ClaimLost

    def should_stop(self) -> bool:
        """A cancel was requested, the job was deleted or the claim was lost (looked up once per interval)."""
        now = time.monotonic()
        if now < self.next_stop_check:
            return False
        self.next_stop_check = now + settings.CHECKPOINT_INTERVAL
        with self.sessions() as session:
            return crud.should_stop(session, self.job_id, self.attempt)


@celery_app.task(name=OPTIMISATION_TASK, bind=True, acks_late=True, reject_on_worker_lost=True)
def run_optimisation(self: Task, job_id: str) -> str:
    """Run (or, after a lost worker, resume from its checkpoint) optimisation `job_id` to the end."""
    sessions = get_sessionmaker(settings.DATABASE_URL)
    with sessions() as session:
        job = _claim(session, Optimisation, job_id)
        if job is None:
            return "skipped"
        spec, resume, attempt = job.spec, job.checkpoint, job.attempts
    run = OptimisationRun(job_id, attempt)
    logger.info("optimisation %s attempt %d: %s", job_id, attempt, "resuming" if resume else "starting")
    try:
        with _lease(Optimisation, job_id, attempt):
            result = run_study(
                StudySpec.model_validate(spec), progress=run.progress, checkpoint=run.checkpoint,
                resume=resume, should_stop=run.should_stop, checkpoint_interval=settings.CHECKPOINT_INTERVAL,
            )
            run.flush()  # a stopped run's last generations, which have no checkpoint
        outcome = result.to_dict()
    except ClaimLost:
        logger.warning("optimisation %s attempt %d: claim lost, stopping", job_id, attempt)
        return "superseded"
    except Exception as exc:  # any failure is the job's, recorded with its reason
        logger.exception("optimisation %s failed", job_id)
        with sessions() as session:
            crud.fail_optimisation(session, job_id, _reason(exc), attempt)
        return "failed"
    with sessions() as session:
        return "done" if crud.finish_optimisation(session, job_id, outcome, attempt) else "superseded"


@celery_app.task(name=SIMULATION_TASK, bind=True, acks_late=True, reject_on_worker_lost=True)
def run_simulation(self: Task, sim_id: str) -> str:
    """Simulate one design and store its summary and histories."""
    sessions = get_sessionmaker(settings.DATABASE_URL)
    with sessions() as session:
        sim = _claim(session, Simulation, sim_id)
        if sim is None:
            return "skipped"
        request, attempt = dict(sim.request), sim.attempts
    try:
        with _lease(Simulation, sim_id, attempt):
            result = SimulationRequest.model_validate(request).run()
            summary = result.summary()
            histories = result.histories(max_points=settings.SIMULATION_STORE_MAX_POINTS)
    except Exception as exc:
        logger.exception("simulation %s failed", sim_id)
        with sessions() as session:
            crud.fail_simulation(session, sim_id, _reason(exc), attempt)
        return "failed"
    with sessions() as session:
        return "done" if crud.finish_simulation(session, sim_id, summary, histories, attempt) else "superseded"
