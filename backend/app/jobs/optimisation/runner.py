"""The optimisation kind's runner: run_study with progress written in batches (in the worker)."""

import logging
import time
from typing import Any

from celery import current_app

from backend.app.core.config import Settings
from backend.app.core.retry import retrying
from backend.app.jobs.optimisation.evaluations import ChunkedEvaluation
from backend.app.jobs.optimisation.store import load_checkpoint, record_generations
from backend.app.jobs.optimisation.tables import Optimisation
from backend.app.jobs.protocol import ClaimLost
from backend.app.jobs.registry import JobRun
from wheelchair.front import Front
from wheelchair.optimise import Cancel, Checkpointer, Reporter
from wheelchair.study import StudySpec, run_study

logger = logging.getLogger(__name__)


class OptimisationRun:
    """What run_study's callbacks and stop call; they write to the database about once per CHECKPOINT_INTERVAL.

    Every generation's progress is kept and stored, but in batches: the rows since the last
    write go out in one transaction with the checkpoint (which run_study hands over at most
    every CHECKPOINT_INTERVAL s and after the last generation) and the current front. A cancel
    is looked up at most as often. On a fast study one write per generation cost more than the
    generation itself; a lost worker costs at most the generations since the last checkpoint,
    which the resumed run repeats exactly.
    """

    def __init__(self, job: JobRun):
        self.job = job
        self.state: bytes | None = None
        self.pending: list[dict[str, Any]] = []
        self.next_stop_check = 0.0

    def checkpoint(self, state: bytes) -> None:
        """Keep the optimiser state; progress() stores it with its generation."""
        self.state = state

    def progress(self, p) -> None:
        """Queue generation p.generation; with a checkpoint, store the queue (raises ClaimLost)."""
        self.pending.append(dict(generation=p.generation, n_gen=p.n_gen, n_eval=p.n_eval, elapsed=p.elapsed,
                                 eta=p.eta, hypervolume=p.hypervolume, n_front=len(p.F)))
        if self.state is not None:
            self.flush(X=p.X, F=p.F, feasible=p.feasible)

    def flush(self, **front) -> None:
        """Store the queued generations (and the checkpoint and front, if any) in one transaction."""
        if not self.pending:
            return

        def write() -> bool:
            with self.job.sessions() as session:
                return record_generations(session, self.job.job_id, self.pending, attempt=self.job.attempt,
                                          checkpoint=self.state, **front)
        stored = retrying(write, f"progress of optimisation {self.job.job_id}")  # through a dropped connection
        self.pending, self.state = [], None
        if not stored:
            raise ClaimLost

    def should_stop(self) -> bool:
        """A cancel was requested, the job was deleted or the claim was lost (looked up once per interval)."""
        now = time.monotonic()
        if now < self.next_stop_check:
            return False
        self.next_stop_check = now + self.job.settings.CHECKPOINT_INTERVAL
        return self.job.should_stop()


def evaluator(spec: StudySpec, settings: Settings) -> ChunkedEvaluation | None:
    """The evaluation workers' when EVALUATION_CHUNKS > 0, else None: run_study evaluates in this worker."""
    if settings.EVALUATION_CHUNKS <= 0:
        return None
    return ChunkedEvaluation(current_app, settings, spec.model_dump_json())  # the worker's app


def run(study: Optimisation, job: JobRun) -> Front:
    """Run (or, after a lost worker, resume from its checkpoint) the study to its end; its front."""
    def read() -> bytes | None:
        with job.sessions() as session:
            return load_checkpoint(session, job.job_id)
    resume = retrying(read, f"checkpoint of optimisation {job.job_id}")
    logger.info("optimisation %s attempt %d: %s", job.job_id, job.attempt, "resuming" if resume else "starting")
    batches = OptimisationRun(job)
    # the checkpoint first: progress() stores the generations queued with it
    callbacks = [Checkpointer(batches.checkpoint, job.settings.CHECKPOINT_INTERVAL), Reporter(batches.progress)]
    spec = StudySpec.model_validate(study.spec)
    result = run_study(spec, callbacks, resume=resume, stop=Cancel(batches.should_stop),
                       evaluate=evaluator(spec, job.settings))
    batches.flush()  # a stopped run's last generations, which have no checkpoint
    return Front.of_study(result)
