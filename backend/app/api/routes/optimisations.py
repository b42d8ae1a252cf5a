"""Optimisations: create, list, read, progress, live events, front, export, cancel, delete."""

import csv
import io
import json
from typing import Annotated, Any

import anyio
from fastapi import APIRouter, Header, HTTPException, Query, Request, Response, status
from sqlalchemy.orm import Session, sessionmaker
from sse_starlette.sse import EventSourceResponse

from backend.app import crud
from backend.app.api.convert import build_spec, check_active_limit
from backend.app.api.deps import CeleryDep, OwnerDep, SessionDep, SettingsDep
from backend.app.models import TERMINAL, Optimisation
from backend.app.recovery import send
from backend.app.schemas import (
    FrontPublic,
    OptimisationCreate,
    OptimisationProgressPublic,
    OptimisationPublic,
    OptimisationsPublic,
    ProgressPublic,
    Status,
)

router = APIRouter(prefix="/optimisations", tags=["optimisations"])

TERMINAL_VALUES = {s.value for s in TERMINAL}
MAX_GENERATION = 2**31 - 1  # bounds of generation numbers in queries (a database integer)
MAX_OFFSET = 10**9


def to_public(job: Optimisation) -> OptimisationPublic:
    """Response body of one job."""
    return OptimisationPublic.model_validate(
        {
            **{name: getattr(job, name) for name in OptimisationPublic.model_fields if hasattr(job, name)},
            "created_at": crud.as_utc(job.created_at),
            "updated_at": crud.as_utc(job.updated_at),
            "started_at": crud.as_utc(job.started_at),
            "finished_at": crud.as_utc(job.finished_at),
            "fraction": min(1.0, job.generation / job.n_gen) if job.n_gen else 0.0,
        }
    )


def get_job_or_404(session: Session, job_id: str, owner: str) -> Optimisation:
    """The caller's job, or a 404 naming it (also for another key's job)."""
    job = crud.get_optimisation(session, job_id, owner)
    if job is None:
        raise HTTPException(status_code=404, detail=f"optimisation {job_id} not found")
    return job


@router.post("/", status_code=status.HTTP_202_ACCEPTED, response_model=OptimisationPublic)
def create_optimisation(
    body: OptimisationCreate,
    session: SessionDep,
    settings: SettingsDep,
    celery: CeleryDep,
    owner: OwnerDep,
    response: Response,
) -> OptimisationPublic:
    """Queue a new optimisation (429 when the key has MAX_ACTIVE_STUDIES_PER_KEY unfinished)."""
    spec = build_spec(body, settings)
    active = crud.count_active(session, Optimisation, owner)
    check_active_limit(active, "MAX_ACTIVE_STUDIES_PER_KEY", settings.MAX_ACTIVE_STUDIES_PER_KEY, "optimisations")
    job = crud.create_optimisation(session, spec=spec.to_dict(), n_gen=spec.n_gen, name=body.name, owner=owner)
    send(session, celery, settings, Optimisation, job.id)  # if the broker is down, the recovery sweep sends it
    response.headers["Location"] = f"{settings.API_V1_STR}/optimisations/{job.id}"
    return to_public(job)


@router.get("/", response_model=OptimisationsPublic)
def read_optimisations(
    session: SessionDep,
    owner: OwnerDep,
    status: Status | None = None,
    skip: Annotated[int, Query(ge=0, le=MAX_OFFSET)] = 0,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
) -> OptimisationsPublic:
    """List the caller's optimisations, newest first, optionally filtered by status."""
    rows, count = crud.list_optimisations(session, owner=owner, status=status, skip=skip, limit=limit)
    return OptimisationsPublic(data=[to_public(job) for job in rows], count=count)


@router.get("/{job_id}", response_model=OptimisationPublic)
def read_optimisation(job_id: str, session: SessionDep, owner: OwnerDep) -> OptimisationPublic:
    """Status and progress of one optimisation."""
    return to_public(get_job_or_404(session, job_id, owner))


@router.get("/{job_id}/progress", response_model=OptimisationProgressPublic)
def read_optimisation_progress(
    job_id: str, session: SessionDep, owner: OwnerDep, after: Annotated[int, Query(ge=-1, le=MAX_GENERATION)] = -1
) -> OptimisationProgressPublic:
    """Per-generation history (hypervolume, evaluations, ETA), optionally only after a generation."""
    job = get_job_or_404(session, job_id, owner)
    rows = crud.list_progress(session, job_id, after=after)
    return OptimisationProgressPublic(
        id=job.id,
        status=job.status,
        generation=job.generation,
        n_gen=job.n_gen,
        n_eval=job.n_eval,
        eta=job.eta,
        history=[ProgressPublic.model_validate(row) for row in rows],
    )


def _poll(sessions: sessionmaker[Session], job_id: str, owner: str, after: int):
    with sessions() as session:
        job = crud.get_optimisation(session, job_id, owner)
        if job is None:
            return None, []
        rows = [ProgressPublic.model_validate(r).model_dump() for r in crud.list_progress(session, job_id, after)]
        return to_public(job).model_dump(mode="json", exclude={"spec"}), rows


@router.get("/{job_id}/events", response_class=EventSourceResponse)
async def stream_optimisation_events(
    job_id: str,
    request: Request,
    settings: SettingsDep,
    owner: OwnerDep,
    last_event_id: Annotated[int | None, Header(ge=-1, le=MAX_GENERATION)] = None,
    after: Annotated[int, Query(ge=-1, le=MAX_GENERATION)] = -1,
) -> EventSourceResponse:
    """Server-Sent Events: `progress` per generation (id = generation), `status` on change, then `end`."""
    sessions = request.app.state.sessionmaker
    state, _ = await anyio.to_thread.run_sync(_poll, sessions, job_id, owner, MAX_GENERATION)
    if state is None:
        raise HTTPException(status_code=404, detail=f"optimisation {job_id} not found")

    async def events():
        last = max(after, -1 if last_event_id is None else last_event_id)
        sent_status = None
        while True:
            state, rows = await anyio.to_thread.run_sync(_poll, sessions, job_id, owner, last)
            if state is None:
                yield {"event": "end", "data": json.dumps({"id": job_id, "status": "deleted"})}
                return
            for row in rows:
                last = row["generation"]
                yield {"event": "progress", "id": str(last), "data": json.dumps(row)}
            if state["status"] != sent_status:
                sent_status = state["status"]
                yield {"event": "status", "data": json.dumps(state)}
            if sent_status in TERMINAL_VALUES:
                yield {"event": "end", "data": json.dumps(state)}
                return
            if await request.is_disconnected():
                return
            await anyio.sleep(settings.SSE_POLL_INTERVAL)

    return EventSourceResponse(events(), ping=settings.SSE_PING_INTERVAL)


def build_front(session: Session, job: Optimisation) -> FrontPublic:
    """The stored front of a finished job, or the current one of a running job."""
    variables = list(job.spec.get("variables", {}))
    # a stored objective is a name (older specs) or {metric, aggregate} (issue 10; spec helper's minimal fix)
    objectives = [o["metric"] if isinstance(o, dict) else o for o in job.spec.get("objectives", [])]
    if job.result is not None:
        solutions = crud.list_solutions(session, job.id)
        result = {k: v for k, v in job.result.items() if k not in {"variables", "objectives"}}
        return FrontPublic(
            id=job.id,
            status=job.status,
            final=True,
            variables=job.result.get("variables", variables),
            objectives=job.result.get("objectives", objectives),
            X=[s.x for s in solutions],
            F=[s.f for s in solutions],
            **{k: v for k, v in result.items() if k in FrontPublic.model_fields},
        )
    live = job.live_front or {"X": [], "F": []}
    return FrontPublic(
        id=job.id, status=job.status, final=False, variables=variables, objectives=objectives, X=live["X"], F=live["F"]
    )


@router.get("/{job_id}/front", response_model=FrontPublic)
def read_optimisation_front(job_id: str, session: SessionDep, owner: OwnerDep) -> FrontPublic:
    """The Pareto front with level-diagram norms, suggested compromise and best per objective."""
    return build_front(session, get_job_or_404(session, job_id, owner))


@router.get("/{job_id}/front.json")
def export_optimisation_front_json(job_id: str, session: SessionDep, owner: OwnerDep) -> Response:
    """Download the front as JSON."""
    front = build_front(session, get_job_or_404(session, job_id, owner))
    return Response(
        content=front.model_dump_json(indent=1),
        media_type="application/json",
        headers={"Content-Disposition": f'attachment; filename="front-{job_id}.json"'},
    )


def front_csv(front: FrontPublic) -> str:
    """One row per solution: index, variables, objectives, norms, compromise flag, best-for."""
    norms: dict[str, list[Any]] = front.norms or {}
    compromise = (front.compromise or {}).get("index")
    best_for: dict[int, list[str]] = {}
    for name, entry in (front.best or {}).items():
        if isinstance(entry, dict) and "index" in entry:
            best_for.setdefault(entry["index"], []).append(name)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(
        ["index", *front.variables, *front.objectives, *(f"norm_{k}" for k in norms), "compromise", "best_for"]
    )
    for i, (x, f) in enumerate(zip(front.X, front.F)):
        writer.writerow(
            [
                i,
                *(repr(v) for v in x),
                *(repr(v) for v in f),
                *(repr(norms[k][i]) for k in norms),
                int(i == compromise),
                " ".join(best_for.get(i, [])),
            ]
        )
    return out.getvalue()


@router.get("/{job_id}/front.csv")
def export_optimisation_front_csv(job_id: str, session: SessionDep, owner: OwnerDep) -> Response:
    """Download the front as CSV."""
    front = build_front(session, get_job_or_404(session, job_id, owner))
    return Response(
        content=front_csv(front),
        media_type="text/csv",
        headers={"Content-Disposition": f'attachment; filename="front-{job_id}.csv"'},
    )


@router.post("/{job_id}/cancel", status_code=status.HTTP_202_ACCEPTED, response_model=OptimisationPublic)
def cancel_optimisation(job_id: str, session: SessionDep, owner: OwnerDep) -> OptimisationPublic:
    """Cancel a queued job, or stop a running one at its next generation (keeping its front)."""
    job = get_job_or_404(session, job_id, owner)
    if job.status in {"succeeded", "failed"}:
        raise HTTPException(status_code=409, detail=f"optimisation {job_id} already {job.status}")
    return to_public(crud.request_cancel(session, job))


@router.delete("/{job_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_optimisation(job_id: str, session: SessionDep, owner: OwnerDep) -> Response:
    """Delete a job, its progress and front (a running one stops at its next generation)."""
    crud.delete_optimisation(session, get_job_or_404(session, job_id, owner))
    return Response(status_code=status.HTTP_204_NO_CONTENT)
