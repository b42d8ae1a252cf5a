"""The Celery app the worker runs: `celery -A worker.celery_app worker -Q simulations,optimisations`.

Without -Q a worker consumes every job kind's queue. Each pool process warms the numerical
kernels (worker/warm.py) before it takes a task.
"""

from celery.signals import worker_process_init

from backend.app.core.config import get_settings
from backend.app.core.queue import create_celery

settings = get_settings()
celery_app = create_celery(settings, include=["worker.tasks"])
# A pool process that has not started within this many s is killed (Celery's default, 4 s, is
# shorter than the warm-up: 3-4 s with numba's cache, tens of seconds when it compiles).
celery_app.conf.worker_proc_alive_timeout = 300.0
app = celery_app


@worker_process_init.connect
def warm_kernels(**_) -> None:
    """Before the first task: a new study's first generation is then as fast as the others."""
    from worker.warm import warm_up  # the science only in worker processes

    warm_up()
