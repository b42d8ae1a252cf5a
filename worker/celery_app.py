"""The Celery app the worker runs: `celery -A worker.celery_app worker -Q simulations,optimisations`.

Without -Q a worker consumes every job kind's queue.
"""

from backend.app.core.config import get_settings
from backend.app.core.queue import create_celery

settings = get_settings()
celery_app = create_celery(settings, include=["worker.tasks"])
app = celery_app
