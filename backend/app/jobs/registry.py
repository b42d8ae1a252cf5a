"""A job kind is declared once, as a JobKind; the registry drives tables, routes, tasks, routing, recovery.

From one entry: the generic routes (backend/app/jobs/routes.py: create, list, read, delete,
cancel, events), the Celery task (worker/tasks.py, named `task`, routed to `queue`), the
recovery sweep and the job protocol (backend/app/jobs/protocol.py) on `table`.
"""

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from fastapi import APIRouter, Response
from pydantic import BaseModel
from sqlalchemy.orm import Session, sessionmaker

from backend.app import crud
from backend.app.core.config import Settings
from backend.app.core.errors import is_transient
from backend.app.jobs import protocol
from backend.app.models import JobMixin

STOP_CHECK_INTERVAL = 1.0  # s between a running simulation's looks for a cancel or a delete


@dataclass(frozen=True)
class JobRun:
    """What a runner gets besides its job: its claim, sessions and settings."""

    table: type[JobMixin]
    job_id: str
    attempt: int
    sessions: sessionmaker[Session]
    settings: Settings

    def should_stop(self) -> bool:
        """A cancel was requested, the job was deleted or the claim was lost (a database that does not answer
        now: not yet, and the runner asks again at its next check)."""
        try:
            with self.sessions() as session:
                return protocol.should_stop(session, self.table, self.job_id, self.attempt)
        except Exception as exc:
            if not is_transient(exc):
                raise
            return False

    def throttled_stop_check(self, interval: float = STOP_CHECK_INTERVAL) -> Callable[[], bool]:
        """should_stop for a runner that asks often: it looks in the database at most every `interval` s."""
        next_check = time.monotonic() + interval

        def check() -> bool:
            nonlocal next_check
            if time.monotonic() < next_check:
                return False
            next_check = time.monotonic() + interval
            return self.should_stop()
        return check


def no_options() -> dict[str, Any]:
    """Read route with no extra query parameters."""
    return {}


@dataclass(frozen=True)
class JobKind:
    """One kind of job: everything the generic machinery needs to know about it."""

    name: str  # singular, in messages: "simulation"
    path: str  # URL prefix, OpenAPI tag and plural in messages: "simulations"
    table: type[JobMixin]  # a table with JobMixin's columns plus the kind's own
    create_model: type[BaseModel]  # request body of POST /{path}/
    public_model: type[BaseModel]  # response body of one job
    page_model: type[BaseModel]  # response body of a list: {data, count}
    # the request checked against the science and the service limits (422s), as the new row's own columns
    columns: Callable[[Any, Settings], dict[str, Any]]
    # (job, **read options) -> public_model; with read options it may be a Response that streams a large body
    to_public: Callable[..., BaseModel | Response]
    limit_setting: str  # Settings field: most unfinished jobs of this kind per key (429 beyond)
    task: str  # Celery task name
    queue: str  # queue name, without QUEUE_PREFIX
    # (claimed job, JobRun) -> outcome; runs in the worker and calls the science; may raise ClaimLost
    runner: Callable[[Any, JobRun], Any]
    store: protocol.Store  # writes the outcome onto the job; True if it stopped early on request
    cancels: bool = True  # POST /{path}/{id}/cancel exists (a running job stops at the runner's next check)
    # rows after an event id as (event id, data), streamed as `progress` events; None = status events only
    progress: Callable[[Session, str, int], list[tuple[int, dict[str, Any]]]] | None = None
    read_options: Callable[..., dict[str, Any]] = no_options  # a dependency: query parameters of the read route
    event_exclude: frozenset[str] = frozenset()  # public fields left out of `status` events
    id_param: str = "job_id"  # name of the id in the paths
    routes: APIRouter | None = None  # the kind's own routes under /{path}
    # (session, owner, body, columns) -> a job of the owner to answer a create with instead of a new one, or None
    reuse: Callable[[Session, str, Any, dict[str, Any]], JobMixin | None] | None = None

    def queue_name(self, settings: Settings) -> str:
        """The queue its tasks go to (QUEUE_PREFIX lets deployments and test runs share one broker)."""
        return f"{settings.QUEUE_PREFIX}{self.queue}"


KINDS: dict[str, JobKind] = {}


def register(kind: JobKind) -> JobKind:
    """Add a kind to the registry (its module does this when imported)."""
    if kind.name in KINDS and KINDS[kind.name] is not kind:
        raise ValueError(f"job kind {kind.name!r} is already registered")
    KINDS[kind.name] = kind
    return kind


def kind_of(table: type[JobMixin]) -> JobKind:
    """The registered kind whose table this is."""
    return next(kind for kind in KINDS.values() if kind.table is table)


def reuse_identical(table: type[JobMixin]) -> Callable[[Session, str, Any, dict[str, Any]], JobMixin | None]:
    """A kind's `reuse`: when the body asks for it (`reuse`), the caller's job of this very request
    (crud.identical_job) answers instead of a new one."""
    def reuse(session: Session, owner: str, body: Any, columns: dict[str, Any]) -> JobMixin | None:
        return crud.identical_job(session, table, owner, columns["request"]) if body.reuse else None
    return reuse
