"""The optimisation kind's response body and its own routes: progress history, front and its exports."""

import csv
import io
import json
import math
import re
from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Query, Response
from sqlalchemy.orm import Session

from backend.app import crud
from backend.app.api.deps import OwnerDep, SessionDep, SessionRoute
from backend.app.jobs.optimisation.store import front_columns, list_progress, list_solutions
from backend.app.jobs.optimisation.tables import Optimisation
from backend.app.jobs.routes import MAX_STEP, get_or_404
from backend.app.schemas import (
    FrontPublic, OptimisationProgressPublic, OptimisationPublic, OptimisationUpdate, ProgressPublic,
)
from wheelchair.metrics import METRICS
from wheelchair.model import PARAMETER_INFO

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


def build_front(session: Session, job: Optimisation) -> FrontPublic:
    """The stored front of a finished job, or the current one of a running job."""
    variables = list(job.spec.get("variables", {}))
    # a stored objective is a name (older specs) or {metric, aggregate} (scenario-set studies)
    objectives = [o["metric"] if isinstance(o, dict) else o for o in job.spec.get("objectives", [])]
    if job.result is not None:
        result = {k: v for k, v in job.result.items() if k not in {"variables", "objectives"}}
        return FrontPublic(
            id=job.id,
            status=job.status,
            final=True,
            variables=job.result.get("variables", variables),
            objectives=job.result.get("objectives", objectives),
            **front_columns(list_solutions(session, job.id)),
            **{k: v for k, v in result.items() if k in FrontPublic.model_fields},
        )
    live = job.live_front or {"X": [], "F": []}
    return FrontPublic(
        id=job.id, status=job.status, final=False, variables=variables, objectives=objectives, X=live["X"], F=live["F"],
        feasible=live.get("feasible"), constraints=job.spec.get("constraints") or None,
    )


@router.get("/{job_id}/front", response_model=FrontPublic)
def read_optimisation_front(job_id: str, session: SessionDep, owner: OwnerDep) -> FrontPublic:
    """The Pareto front with level-diagram norms, suggested compromise and best per objective."""
    return build_front(session, get_or_404(session, Optimisation, job_id, owner))


NormQuery = Annotated[str, Query(max_length=20, description="the norm whose minimum is the `compromise` "
                                  "(1, 2, inf or a pair such as f1f2; the dashboard's choice), default 2")]


def compromise_index(front: FrontPublic, norm: str) -> int | None:
    """The design of least `norm` among the feasible ones (all of them when none is), or None for an empty front.

    A norm the front does not have is a 422 at `norm`: the export must not silently use another one."""
    if not front.X:
        return None
    norms = front.norms or {}
    if norm not in norms:
        raise HTTPException(status_code=422, detail=[{
            "loc": ["query", "norm"], "type": "value_error",
            "msg": f"norm {norm!r} is not one of this front's: {', '.join(norms) or 'none (the study has not finished)'}"}])
    feasible = front.feasible if front.feasible and any(front.feasible) else [True] * len(front.X)
    values = [(v, i) for i, v in enumerate(norms[norm]) if feasible[i] and v is not None and math.isfinite(v)]
    return min(values)[1] if values else None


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
    index = compromise_index(front, norm) if front.norms else None  # a running study's front has no norms yet
    body = json.loads(front.model_dump_json())  # inf and NaN as null, as the front route sends them
    if index is not None:
        body["norm"] = norm
        body["compromise"] = {"index": index, "x": dict(zip(front.variables, front.X[index])),
                              "f": dict(zip(front.objectives, front.F[index]))}
    body = {"name": job.name, "notes": job.notes, "spec": job.spec, "units": units_of(front)} | body
    return Response(content=json.dumps(body, indent=1), media_type="application/json",
                    headers=_attachment(export_filename(job, "json")))


def unit_of(name: str) -> str:
    """A variable's or a metric's SI unit as plain text ("N/m", "m/s^2"; "-" for a ratio)."""
    if name in PARAMETER_INFO:
        return PARAMETER_INFO[name][0]
    return METRICS[name].unit if name in METRICS else "-"


def units_of(front: FrontPublic) -> dict[str, str]:
    return {name: unit_of(name) for name in [*front.variables, *front.objectives]}


def _constraint_label(c: dict[str, Any]) -> str:
    return f"{c['metric']}:{c['aggregate']}{c['op']}{c['limit']:g}"


def _comment_lines(job: Optimisation | None, norm: str) -> list[str]:
    """The '#' lines that open the CSV: what the study is and how it was run, so the file describes itself."""
    if job is None:
        return []
    lines = [f"study: {job.name or ''}", f"id: {job.id}", f"status: {job.status}",
             f"stop_reason: {job.stop_reason or ''}", f"compromise: minimum of the {norm}-norm of the normalised objectives",
             f"spec: {json.dumps(job.spec, separators=(',', ':'))}"]
    lines += [f"notes: {line}" for line in (job.notes or "").splitlines()]
    return ["# " + line.replace("\r", " ") for line in lines]


def front_csv(front: FrontPublic, job: Optimisation | None = None, norm: str = "2") -> str:
    """'#' lines with the study's settings, then one row per solution: index, variables, objectives, constraints
    (G, feasible), every metric per scenario ("metric @ scenario"), norms, compromise flag (of `norm`), best-for.
    Every header of a quantity ends with its unit in brackets: "K_s [N/m]"."""
    norms: dict[str, list[Any]] = front.norms or {}
    compromise = compromise_index(front, norm) if norms else None
    best_for: dict[int, list[str]] = {}
    for name, entry in (front.best or {}).items():
        if isinstance(entry, dict) and "index" in entry:
            best_for.setdefault(entry["index"], []).append(name)
    constraints = ([f"G {_constraint_label(c)} [{unit_of(c['metric'])}]" for c in front.constraints or []]
                   if front.G is not None else [])
    metrics = [(scenario, name) for scenario, by_metric in (front.metrics or {}).items() for name in by_metric]
    out = io.StringIO()
    for line in _comment_lines(job, norm):
        out.write(line + "\n")
    writer = csv.writer(out, lineterminator="\n")
    with_unit = lambda name: f"{name} [{unit_of(name)}]"  # noqa: E731
    writer.writerow(["index", *map(with_unit, front.variables), *map(with_unit, front.objectives), *constraints,
                     *(["feasible"] if constraints else []),
                     *(f"{name} @ {scenario} [{unit_of(name)}]" for scenario, name in metrics),
                     *(f"norm_{k} [-]" for k in norms), "compromise", "best_for"])
    for i, (x, f) in enumerate(zip(front.X, front.F)):
        feasibility = [*(repr(v) for v in front.G[i]), int(front.feasible[i])] if constraints else []  # type: ignore[index]
        writer.writerow(
            [
                i,
                *(repr(v) for v in x),
                *(repr(v) for v in f),
                *feasibility,
                *(repr(front.metrics[scenario][name][i]) for scenario, name in metrics),  # type: ignore[index]
                *(repr(norms[k][i]) for k in norms),
                int(i == compromise),
                " ".join(best_for.get(i, [])),
            ]
        )
    return out.getvalue()


@router.get("/{job_id}/front.csv")
def export_optimisation_front_csv(job_id: str, session: SessionDep, owner: OwnerDep, norm: NormQuery = "2") -> Response:
    """Download the front as CSV: '#' lines with the study's name and settings, headers with units,
    `compromise` = 1 on the design of least `norm`."""
    job = get_or_404(session, Optimisation, job_id, owner)
    front = build_front(session, job)
    return Response(content=front_csv(front, job, norm), media_type="text/csv",
                    headers=_attachment(export_filename(job, "csv")))


@router.patch("/{job_id}", response_model=OptimisationPublic)
def update_optimisation(job_id: str, body: OptimisationUpdate, session: SessionDep, owner: OwnerDep) -> OptimisationPublic:
    """Rename a study or write notes on it (the fields sent are changed, null clears one; any status)."""
    job = get_or_404(session, Optimisation, job_id, owner)
    for field in body.model_fields_set:
        setattr(job, field, getattr(body, field))
    session.commit()  # a study deleted meanwhile: StaleDataError here or ObjectDeletedError below, a 404 (core/errors.py)
    return to_public(job)  # the columns the commit expired (updated_at) are loaded again
