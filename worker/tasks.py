"""Thin Celery tasks: run the science, store progress, checkpoints and results through crud."""

import logging
import traceback

from celery import Task

from backend.app import crud
from backend.app.core.db import get_sessionmaker
from backend.app.core.queue import OPTIMISATION_TASK, SIMULATION_TASK
from wheelchair.scenarios import Scenario
from wheelchair.simulate import simulate_design
from wheelchair.study import StudySpec, run_study
from worker.celery_app import celery_app, settings

logger = logging.getLogger(__name__)


def _reason(exc: BaseException) -> str:
    """A failure reason a user can read: the exception and its last frames."""
    tail = "".join(traceback.format_exception(exc)[-3:])
    return f"{type(exc).__name__}: {exc}\n\n{tail}"[:4000]


class OptimisationRun:
    """The callbacks run_study gets: each writes one short transaction."""

    def __init__(self, job_id: str):
        self.job_id = job_id
        self.sessions = get_sessionmaker(settings.DATABASE_URL)
        self.checkpointed = False

    def progress(self, p) -> None:
        """Store generation p.generation."""
        with self.sessions() as session:
            crud.record_progress(
                session,
                self.job_id,
                generation=p.generation,
                n_gen=p.n_gen,
                n_eval=p.n_eval,
                elapsed=p.elapsed,
                eta=p.eta,
                hypervolume=p.hypervolume,
                X=p.X,
                F=p.F,
                checkpointed=self.checkpointed,
            )
        self.checkpointed = False

    def checkpoint(self, state: bytes) -> None:
        """Store the optimiser state."""
        with self.sessions() as session:
            crud.save_checkpoint(session, self.job_id, state)
        self.checkpointed = True

    def should_stop(self) -> bool:
        """A cancel was requested (or the job deleted)."""
        with self.sessions() as session:
            return crud.should_stop(session, self.job_id)


@celery_app.task(name=OPTIMISATION_TASK, bind=True, acks_late=True, reject_on_worker_lost=True)
def run_optimisation(self: Task, job_id: str) -> str:
    """Run (or, after a redelivery, resume) optimisation `job_id` to the end."""
    sessions = get_sessionmaker(settings.DATABASE_URL)
    with sessions() as session:
        job = crud.start_optimisation(session, job_id)
        if job is None:
            return "skipped"
        spec_dict, resume = job.spec, job.checkpoint
    run = OptimisationRun(job_id)
    logger.info("optimisation %s: %s", job_id, "resuming from checkpoint" if resume else "starting")
    try:
        spec = StudySpec.from_dict(spec_dict)
        result = run_study(
            spec, progress=run.progress, checkpoint=run.checkpoint, resume=resume, should_stop=run.should_stop
        )
        outcome = result.to_dict()
    except Exception as exc:  # any failure is the job's, recorded with its reason
        logger.exception("optimisation %s failed", job_id)
        with sessions() as session:
            crud.fail_optimisation(session, job_id, _reason(exc))
        return "failed"
    with sessions() as session:
        crud.finish_optimisation(session, job_id, outcome)
    return "done"


@celery_app.task(name=SIMULATION_TASK, bind=True, acks_late=True, reject_on_worker_lost=True)
def run_simulation(self: Task, sim_id: str) -> str:
    """Simulate one design and store its summary and histories."""
    sessions = get_sessionmaker(settings.DATABASE_URL)
    with sessions() as session:
        sim = crud.start_simulation(session, sim_id)
        if sim is None:
            return "skipped"
        request = dict(sim.request)
    try:
        result = simulate_design(
            Scenario(**request["scenario"]),
            overrides=request.get("overrides") or None,
            user_mass=bool(request.get("user_mass", False)),
            start=request.get("start", "equilibrium"),
            weighted=bool(request.get("weighted", True)),
        )
        summary = result.summary()
        histories = result.histories(max_points=settings.SIMULATION_STORE_MAX_POINTS)
    except Exception as exc:
        logger.exception("simulation %s failed", sim_id)
        with sessions() as session:
            crud.fail_simulation(session, sim_id, _reason(exc))
        return "failed"
    with sessions() as session:
        crud.finish_simulation(session, sim_id, summary, histories)
    return "done"
