"""The routes every job kind has, built from its JobKind: create, list, read, delete, cancel, events."""

import json
from collections.abc import AsyncIterator
from typing import Annotated, Any

import anyio
from fastapi import APIRouter, Depends, Header, HTTPException, Path, Query, Request, Response, status
from pydantic import BaseModel
from sqlalchemy.orm import Session, sessionmaker
from sse_starlette.sse import EventSourceResponse

from backend.app import crud
from backend.app.api.convert import check_active_limit
from backend.app.api.deps import CeleryDep, OwnerDep, SessionDep, SessionRoute, SettingsDep
from backend.app.core.streams import SlotStreamResponse, StreamSlots
from backend.app.jobs import protocol
from backend.app.jobs.registry import JobKind, kind_of, no_options
from backend.app.models import TERMINAL_VALUES, JobMixin
from backend.app.recovery import send
from backend.app.schemas import Status

MAX_STEP = 2**31 - 1  # bound of event ids (generation numbers) in queries: a database integer
MAX_OFFSET = 10**9


def get_or_404(session: Session, table: type[crud.Job], job_id: str, owner: str) -> crud.Job:
    """The caller's job, or a 404 naming it (also for another key's job)."""
    job = crud.get_job(session, table, job_id, owner)
    if job is None:
        raise HTTPException(status_code=404, detail=f"{kind_of(table).name} {job_id} not found")
    return job


def job_router(kind: JobKind) -> APIRouter:
    """The generic routes of `kind` under /{kind.path}, followed by the kind's own routes."""
    router = APIRouter(prefix=f"/{kind.path}", tags=[kind.path], route_class=SessionRoute)
    one = f"/{{{kind.id_param}}}"
    JobId = Annotated[str, Path(alias=kind.id_param)]
    Body, Public, Page = kind.create_model, kind.public_model, kind.page_model
    ReadOptions = Annotated[dict[str, Any], Depends(kind.read_options)]

    reused: dict[int | str, dict[str, Any]] = {
        200: {"model": Public, "description": f"an identical {kind.name} of the caller's, instead of a new one"}}

    @router.post("/", status_code=status.HTTP_202_ACCEPTED, response_model=Public, name=f"create_{kind.name}",
                 description=f"Queue a new {kind.name} (429 when the key has {kind.limit_setting} unfinished).",
                 responses=reused if kind.reuse is not None else None)
    def create_job(body: Body, session: SessionDep, settings: SettingsDep, celery: CeleryDep,  # type: ignore[valid-type]
                   owner: OwnerDep, response: Response) -> Any:
        columns = kind.columns(body, settings)
        same = kind.reuse(session, owner, body, columns) if kind.reuse is not None else None
        if same is not None:
            response.status_code = status.HTTP_200_OK
            response.headers["Location"] = f"{settings.API_V1_STR}/{kind.path}/{same.id}"
            return kind.to_public(same)
        crud.lock_quota(session, owner, kind.name)  # until the commit: no other submission of this key and kind
        try:
            active = crud.count_active(session, kind.table, owner)
            check_active_limit(active, kind.limit_setting, getattr(settings, kind.limit_setting), kind.path)
        except HTTPException:
            session.rollback()  # let the next one in now, not when the response is sent
            raise
        job = crud.create_job(session, kind.table, owner=owner, **columns)  # commits, releasing the quota row
        send(session, celery, settings, kind, job.id)  # if the broker is down, the recovery sweep sends it
        response.headers["Location"] = f"{settings.API_V1_STR}/{kind.path}/{job.id}"
        return kind.to_public(job)

    @router.get("/", response_model=Page, name=f"read_{kind.path}",
                description=f"List the caller's {kind.path}, newest first, optionally filtered by status.")
    def read_jobs(session: SessionDep, owner: OwnerDep, status: Status | None = None,
                  skip: Annotated[int, Query(ge=0, le=MAX_OFFSET)] = 0,
                  limit: Annotated[int, Query(ge=1, le=1000)] = 100) -> Any:
        rows, count = crud.list_jobs(session, kind.table, owner=owner, status=status, skip=skip, limit=limit)
        return Page(data=[kind.to_public(job) for job in rows], count=count)

    options_doc = "" if kind.read_options is no_options else f" {kind.read_options.__doc__}"

    @router.get(one, response_model=Public, name=f"read_{kind.name}",
                description=f"State of one {kind.name}.{options_doc}")
    def read_job(job_id: JobId, session: SessionDep, owner: OwnerDep, options: ReadOptions) -> Any:
        job = get_or_404(session, kind.table, job_id, owner)
        session.close()  # its connection back to the pool now: a streamed body may wait for its turn to load
        return kind.to_public(job, **options)

    progress_doc = "" if kind.progress is None else "`progress` per step (event id = step, `Last-Event-ID` resumes), "

    @router.get(f"{one}/events", response_class=EventSourceResponse, name=f"stream_{kind.name}_events",
                description=f"Server-Sent Events: {progress_doc}`status` on change, then `end` "
                "(429 beyond MAX_EVENT_STREAMS_PER_KEY open streams of a key or MAX_EVENT_STREAMS in all).")
    async def stream_events(job_id: JobId, request: Request, settings: SettingsDep, owner: OwnerDep,
                            last_event_id: Annotated[int | None, Header(ge=-1, le=MAX_STEP)] = None,
                            after: Annotated[int, Query(ge=-1, le=MAX_STEP)] = -1) -> EventSourceResponse:
        sessions = request.app.state.sessionmaker
        state, _ = await anyio.to_thread.run_sync(_poll, sessions, kind, job_id, owner, MAX_STEP)
        if state is None:
            raise HTTPException(status_code=404, detail=f"{kind.name} {job_id} not found")
        first = max(after, -1 if last_event_id is None else last_event_id)
        slots: StreamSlots = request.app.state.streams
        slots.take(owner)  # 429 beyond MAX_EVENT_STREAMS_PER_KEY or MAX_EVENT_STREAMS; given back when it ends
        return SlotStreamResponse(_events(request, kind, job_id, owner, first), ping=settings.SSE_PING_INTERVAL,
                                  slots=slots, owner=owner)

    if kind.cancels:
        @router.post(f"{one}/cancel", status_code=status.HTTP_202_ACCEPTED, response_model=Public,
                     name=f"cancel_{kind.name}", description=f"Cancel a queued {kind.name}, or stop a running one "
                     "at its next check (keeping what it has).")
        def cancel_job(job_id: JobId, session: SessionDep, owner: OwnerDep) -> Any:
            job = get_or_404(session, kind.table, job_id, owner)
            if job.status in TERMINAL_VALUES:  # nothing to stop: succeeded, failed or already cancelled
                raise HTTPException(status_code=409, detail=f"{kind.name} {job_id} already {job.status}")
            return kind.to_public(protocol.request_cancel(session, job))

    @router.delete(one, status_code=status.HTTP_204_NO_CONTENT, name=f"delete_{kind.name}",
                   description=f"Delete the {kind.name} and everything stored with it "
                   "(a running one stops at its next check).")
    def delete_job(job_id: JobId, session: SessionDep, owner: OwnerDep) -> Response:
        crud.delete_job(session, get_or_404(session, kind.table, job_id, owner))
        return Response(status_code=status.HTTP_204_NO_CONTENT)

    if kind.routes is not None:
        router.include_router(kind.routes)
    return router


def _poll(sessions: sessionmaker[Session], kind: JobKind, job_id: str, owner: str, after: int):
    """The job's state for a `status` event and its progress rows after `after` (None if gone)."""
    with sessions() as session:
        job: JobMixin | None = crud.get_job(session, kind.table, job_id, owner)
        if job is None:
            return None, []
        rows = kind.progress(session, job_id, after) if kind.progress is not None else []
        public = kind.to_public(job)
        assert isinstance(public, BaseModel)  # without read options a kind's public model, not a streamed body
        return public.model_dump(mode="json", exclude=set(kind.event_exclude)), rows


async def _events(request: Request, kind: JobKind, job_id: str, owner: str, last: int) -> AsyncIterator[dict[str, str]]:
    """`progress` rows after `last`, `status` when it changes, `end` when finished or deleted."""
    sessions = request.app.state.sessionmaker
    sent_status = None
    while True:
        state, rows = await anyio.to_thread.run_sync(_poll, sessions, kind, job_id, owner, last)
        if state is None:
            yield {"event": "end", "data": json.dumps({"id": job_id, "status": "deleted"})}
            return
        for step, row in rows:
            last = step
            yield {"event": "progress", "id": str(step), "data": json.dumps(row)}
        if state["status"] != sent_status:
            sent_status = state["status"]
            yield {"event": "status", "data": json.dumps(state)}
        if sent_status in TERMINAL_VALUES:
            yield {"event": "end", "data": json.dumps(state)}
            return
        if await request.is_disconnected():
            return
        await anyio.sleep(request.app.state.settings.SSE_POLL_INTERVAL)
