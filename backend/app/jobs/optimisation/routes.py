"""The optimisation kind's response body and its own routes: progress history, front and its exports."""

import csv
import io
from typing import Annotated, Any

from fastapi import APIRouter, Query, Response
from sqlalchemy.orm import Session

from backend.app import crud
from backend.app.api.deps import OwnerDep, SessionDep
from backend.app.jobs.optimisation.store import front_columns, list_progress, list_solutions
from backend.app.jobs.optimisation.tables import Optimisation
from backend.app.jobs.routes import MAX_STEP, get_or_404
from backend.app.schemas import FrontPublic, OptimisationProgressPublic, OptimisationPublic, ProgressPublic

router = APIRouter()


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


@router.get("/{job_id}/front.json")
def export_optimisation_front_json(job_id: str, session: SessionDep, owner: OwnerDep) -> Response:
    """Download the front as JSON."""
    front = build_front(session, get_or_404(session, Optimisation, job_id, owner))
    return Response(
        content=front.model_dump_json(indent=1),
        media_type="application/json",
        headers={"Content-Disposition": f'attachment; filename="front-{job_id}.json"'},
    )


def _constraint_label(c: dict[str, Any]) -> str:
    return f"{c['metric']}:{c['aggregate']}{c['op']}{c['limit']:g}"


def front_csv(front: FrontPublic) -> str:
    """One row per solution: index, variables, objectives, constraints (G, feasible), every metric per
    scenario ("metric @ scenario"), norms, compromise flag, best-for."""
    norms: dict[str, list[Any]] = front.norms or {}
    compromise = (front.compromise or {}).get("index")
    best_for: dict[int, list[str]] = {}
    for name, entry in (front.best or {}).items():
        if isinstance(entry, dict) and "index" in entry:
            best_for.setdefault(entry["index"], []).append(name)
    constraints = [f"G {_constraint_label(c)}" for c in front.constraints or []] if front.G is not None else []
    metrics = [(scenario, name) for scenario, by_metric in (front.metrics or {}).items() for name in by_metric]
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["index", *front.variables, *front.objectives, *constraints, *(["feasible"] if constraints else []),
                     *(f"{name} @ {scenario}" for scenario, name in metrics), *(f"norm_{k}" for k in norms),
                     "compromise", "best_for"])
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
def export_optimisation_front_csv(job_id: str, session: SessionDep, owner: OwnerDep) -> Response:
    """Download the front as CSV."""
    front = build_front(session, get_or_404(session, Optimisation, job_id, owner))
    return Response(
        content=front_csv(front),
        media_type="text/csv",
        headers={"Content-Disposition": f'attachment; filename="front-{job_id}.csv"'},
    )
