"""The Celery tasks: one per registered job kind, named as its kind says, all with the same body (worker.job)."""

from celery import Task

from backend.app.jobs import KINDS, JobKind
from backend.app.jobs.optimisation.evaluations import EVALUATE_TASK, evaluate_chunk
from worker.celery_app import celery_app, settings
from worker.job import run_job


def register_task(kind: JobKind) -> Task:
    """The task `kind.task`: runs run_job for the job id it is sent."""

    def run(job_id: str) -> str:
        return run_job(kind, job_id, settings)

    run.__doc__ = f"Run {kind.name} `job_id` (claim, lease, {kind.name} runner, finish or fail)."
    return celery_app.task(name=kind.task, acks_late=True, reject_on_worker_lost=True)(run)


TASKS: dict[str, Task] = {kind.name: register_task(kind) for kind in KINDS.values()}


@celery_app.task(name=EVALUATE_TASK, acks_late=True, reject_on_worker_lost=True, ignore_result=False)
def evaluate(spec: str, X: dict) -> dict:
    """F and G of one chunk of a study's designs (the evaluation workers': `-Q evaluations`)."""
    return evaluate_chunk(spec, X)
