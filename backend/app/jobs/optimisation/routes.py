"""The optimisation kind's response body and its own routes: progress history, front and its exports."""

import json
import re
from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Query, Response
from sqlalchemy.orm import Session

from backend.app import crud
from backend.app.api.deps import OwnerDep, SessionDep, SessionRoute
from backend.app.jobs.optimisation.store import list_progress, stored_front
from backend.app.jobs.optimisation.tables import Optimisation
from backend.app.jobs.routes import MAX_STEP, get_or_404
from backend.app.schemas import (
    FrontPublic, LiveFrontPublic, OptimisationProgressPublic, OptimisationPublic, OptimisationUpdate, ProgressPublic,
)
from wheelchair.front import Front, LiveFront, front_csv, unit_of
from wheelchair.study import StudySpec

router = APIRouter(route_class=SessionRoute)


def to_public(job: Optimisation) -> OptimisationPublic:
    """Response body of one study."""
    return OptimisationPublic.model_validate(
        {
            **{name: getattr(job, name) for name in OptimisationPublic.model_fields if hasattr(job, name)},
            "created_at": crud.as_utc(job.created_at),
            "updated_at": crud.as_utc(job.updated_at),
            "started_at": crud.as_utc(job.started_at),
            "finished_at": crud.as_utc(job.finished_at),
            "fraction": min(1.0, job.generation / job.n_gen) if job.n_gen else 0.0,
            # a study cancelled while queued never ran: no result wrote the reason
            "stop_reason": job.stop_reason or ("cancelled" if job.status == "cancelled" else None),
        }
    )


def progress_events(session: Session, job_id: str, after: int) -> list[tuple[int, dict[str, Any]]]:
    """The generations after `after` as (generation, row) for the event stream."""
    rows = list_progress(session, job_id, after)
    return [(row.generation, ProgressPublic.model_validate(row).model_dump()) for row in rows]


@router.get("/{job_id}/progress", response_model=OptimisationProgressPublic)
def read_optimisation_progress(
    job_id: str, session: SessionDep, owner: OwnerDep, after: Annotated[int, Query(ge=-1, le=MAX_STEP)] = -1
) -> OptimisationProgressPublic:
    """Per-generation history (hypervolume, evaluations, ETA), optionally only after a generation."""
    job = get_or_404(session, Optimisation, job_id, owner)
    rows = list_progress(session, job_id, after=after)
    return OptimisationProgressPublic(
        id=job.id,
        status=job.status,
        generation=job.generation,
        n_gen=job.n_gen,
        n_eval=job.n_eval,
        eta=job.eta,
        history=[ProgressPublic.model_validate(row) for row in rows],
    )


def build_front(session: Session, job: Optimisation) -> FrontPublic | LiveFrontPublic:
    """The stored front of a finished job, or the current one of a running job."""
    if job.result is not None:
        return stored_front(session, job, FrontPublic, id=job.id, status=job.status)
    live = job.live_front or {"X": [], "F": [], "feasible": []}
    return LiveFrontPublic.of_spec(StudySpec.model_validate(job.spec), id=job.id, status=job.status, **live)


@router.get("/{job_id}/front", response_model=FrontPublic | LiveFrontPublic)
def read_optimisation_front(job_id: str, session: SessionDep, owner: OwnerDep) -> FrontPublic | LiveFrontPublic:
    """The Pareto front with level-diagram norms, suggested compromise and best per objective (`final`: true);
    while the study runs, its current designs (`final`: false)."""
    return build_front(session, get_or_404(session, Optimisation, job_id, owner))


NormQuery = Annotated[str, Query(max_length=20, description="the norm whose minimum is the `compromise` "
                                  "(1, 2, inf or a pair such as f1f2; the dashboard's choice), default 2")]


def compromise_index(front: LiveFront, norm: str) -> int | None:
    """The design of least `norm` (Front.compromise_index); None for a running study's front.

    A norm the front does not have is a 422 at `norm`: the export must not silently use another one."""
    if not isinstance(front, Front) or not front.X:
        return None
    if norm not in front.norms:
        raise HTTPException(status_code=422, detail=[{
            "loc": ["query", "norm"], "type": "value_error",
            "msg": f"norm {norm!r} is not one of this front's: {', '.join(front.norms) or 'none'}"}])
    return front.compromise_index(norm)


def export_filename(job: Optimisation, extension: str) -> str:
    """front-<the study's name, sanitised>.<ext>: ASCII letters, digits, '.', '_' and '-' only (no quotes or
    slashes in a header), at most 80 of them; a study without a usable name is named by its id's first 8 digits."""
    slug = re.sub(r"[^A-Za-z0-9._-]+", "-", (job.name or "").strip()).strip("-.")[:80]
    return f"front-{slug or 'study-' + job.id[:8]}.{extension}"


def _attachment(filename: str) -> dict[str, str]:
    return {"Content-Disposition": f'attachment; filename="{filename}"'}


@router.get("/{job_id}/front.json")
def export_optimisation_front_json(job_id: str, session: SessionDep, owner: OwnerDep, norm: NormQuery = "2") -> Response:
    """Download the front as JSON, with the study's name, notes and settings (`spec`); `compromise` for `norm`."""
    job = get_or_404(session, Optimisation, job_id, owner)
    front = build_front(session, job)
    index = compromise_index(front, norm)
    body = json.loads(front.model_dump_json())  # inf and NaN as null, as the front route sends them
    if index is not None:
        body["norm"] = norm
        body["compromise"] = {"index": index, "x": dict(zip(front.variables, front.X[index])),
                              "f": dict(zip(front.objectives, front.F[index]))}
    units = {name: unit_of(name) for name in [*front.variables, *front.objectives]}
    body = {"name": job.name, "notes": job.notes, "spec": job.spec, "units": units} | body
    return Response(content=json.dumps(body, indent=1), media_type="application/json",
                    headers=_attachment(export_filename(job, "json")))


def about_lines(job: Optimisation, norm: str) -> list[str]:
    """The lines that open the CSV: what the study is and how it was run, so that the file describes itself."""
    lines = [f"study: {job.name or ''}", f"id: {job.id}", f"status: {job.status}",
             f"model: {job.spec.get('model', 'paper')}",
             f"stop_reason: {job.stop_reason or ''}", f"compromise: minimum of the {norm}-norm of the normalised objectives",
             f"spec: {json.dumps(job.spec, separators=(',', ':'))}"]
    return lines + [f"notes: {line}" for line in (job.notes or "").splitlines()]


@router.get("/{job_id}/front.csv")
def export_optimisation_front_csv(job_id: str, session: SessionDep, owner: OwnerDep, norm: NormQuery = "2") -> Response:
    """Download the front as CSV (wheelchair.front.front_csv): '#' lines with the study's name and settings,
    headers with units, `compromise` = 1 on the design of least `norm`, the nominal design's row last."""
    job = get_or_404(session, Optimisation, job_id, owner)
    front = build_front(session, job)
    compromise_index(front, norm)  # a norm the front does not have: 422
    return Response(content=front_csv(front, about_lines(job, norm), norm), media_type="text/csv",
                    headers=_attachment(export_filename(job, "csv")))


@router.patch("/{job_id}", response_model=OptimisationPublic)
def update_optimisation(job_id: str, body: OptimisationUpdate, session: SessionDep, owner: OwnerDep) -> OptimisationPublic:
    """Rename a study or write notes on it (the fields sent are changed, null clears one; any status)."""
    job = get_or_404(session, Optimisation, job_id, owner)
    for field in body.model_fields_set:
        setattr(job, field, getattr(body, field))
    session.commit()  # a study deleted meanwhile: StaleDataError here or ObjectDeletedError below, a 404 (core/errors.py)
    return to_public(job)  # the columns the commit expired (updated_at) are loaded again
