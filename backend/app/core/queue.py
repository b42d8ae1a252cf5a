"""Celery configuration shared by the API (which only sends tasks by name) and the worker."""

from typing import Any

from celery import Celery
from kombu import Queue

from backend.app.core import embedded_broker
from backend.app.core.config import Settings, ensure_sqlite_dirs
from backend.app.jobs import KINDS
from backend.app.jobs.optimisation.evaluations import EVALUATE_TASK, evaluation_queue


def celery_config(settings: Settings) -> dict[str, Any]:
    """Broker, routing (each job kind's task to its queue) and reliability: late acks, requeue on worker loss, prefetch 1."""
    queues = queue_names(settings)
    transport_options: dict[str, Any] = {}
    if settings.broker_url.startswith(("redis://", "rediss://")):
        transport_options["visibility_timeout"] = settings.BROKER_VISIBILITY_TIMEOUT
    broker: dict[str, Any] = {"broker_url": settings.broker_url}
    if embedded_broker.is_embedded(settings.broker_url):
        broker = {
            "broker_url": settings.broker_url.removeprefix(embedded_broker.SCHEME),
            "broker_transport": embedded_broker.TRANSPORT,
        }
    return broker | {
        "broker_transport_options": transport_options,
        "broker_connection_retry_on_startup": True,
        "task_ignore_result": True,
        "task_store_errors_even_if_ignored": False,
        "task_acks_late": True,
        "task_reject_on_worker_lost": True,
        "worker_prefetch_multiplier": 1,
        # a broker outage does not stop a running study (its claim and lease are in the database)
        "worker_cancel_long_running_tasks_on_connection_loss": False,
        "task_serializer": "json",
        "accept_content": ["json"],
        "task_default_queue": queues[0],
        # a worker started without -Q consumes every kind's queue
        "task_queues": tuple(Queue(name) for name in queues),
        "task_routes": {kind.task: {"queue": kind.queue_name(settings)} for kind in KINDS.values()}
        | {EVALUATE_TASK: {"queue": evaluation_queue(settings)}},
        # only EVALUATE_TASK keeps its result, read once by the study that sent it
        "result_backend": settings.result_url,
        "result_expires": 3600,
        "worker_hijack_root_logger": False,
        "worker_send_task_events": False,
        "enable_utc": True,
    }


def create_celery(settings: Settings, include: list[str] | None = None) -> Celery:
    """A Celery app for `settings`; the worker passes include=["worker.tasks"]."""
    ensure_sqlite_dirs(settings)
    app = Celery("wheelchair", include=include or [])
    app.conf.update(celery_config(settings))
    return app


def queue_names(settings: Settings) -> list[str]:
    """Every job kind's queue, once each (a worker's -Q)."""
    return list(dict.fromkeys(kind.queue_name(settings) for kind in KINDS.values()))


def prepare_broker(app: Celery, settings: Settings) -> None:
    """Embedded broker only: create its tables now (so API and worker do not race), drop delivered rows."""
    if embedded_broker.is_embedded(settings.broker_url):
        with app.connection_for_write() as connection:
            connection.default_channel  # noqa: B018 (opening the channel creates the tables)
        embedded_broker.purge_delivered(settings.broker_url)
