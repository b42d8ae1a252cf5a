"""Comparing 2 to 4 finished studies on the objectives they share: fronts, hypervolumes, compromises.

Two studies' objectives are common when they are the same metric with the same aggregate (f1 by
mean in one and by max in the other measure different things). Each study's hypervolume is
computed by pymoo on its feasible designs, on the common objectives only, against one reference
point shared by all the studies compared (a study that found no feasible design has none: null,
and its least infeasible designs do not move the reference point), so that the
figures can be set against each other; the study's own hypervolume (Studies list) has a
reference point of its own and cannot. This is a comparison, computed on read from the stored
fronts: it is cheap (a few hundred points) and deterministic.

The route is mounted before the kind's `/{job_id}` routes (api/main.py), which would take
"compare" for an id.
"""

from typing import Annotated, Any

import numpy as np
from fastapi import APIRouter, HTTPException, Query
from pydantic import BaseModel, Field
from pymoo.indicators.hv import HV
from sqlalchemy.orm import Session

from backend.app.api.deps import OwnerDep, SessionDep, SessionRoute
from backend.app.jobs.optimisation.store import stored_front
from backend.app.jobs.optimisation.tables import Optimisation
from backend.app.jobs.routes import get_or_404
from wheelchair.front import Front

MIN_STUDIES, MAX_STUDIES = 2, 4

router = APIRouter(prefix="/optimisations", tags=["optimisations"], route_class=SessionRoute)


class ComparedStudy(BaseModel):
    """One study of a comparison: its front on the common objectives, hypervolume and compromise."""

    id: str
    name: str | None
    status: str
    variables: list[str]
    X: list[list[float | None]]
    F: list[list[float | None]] = Field(description="the front on the common objectives, in their order")
    feasible: list[bool]
    feasible_found: bool
    hypervolume: float | None = Field(description="of its feasible designs on the common objectives, against "
                                      "ref_point; null when no design met its constraints (nothing to measure)")
    compromise: dict[str, Any] | None = Field(description="the study's own suggested compromise: index, x, f")
    nominal: dict[str, Any] | None = Field(None, description="the nominal design's F on the common objectives")
    scenarios: list[str] = Field(description="its scenarios' names")
    constraints: list[dict[str, Any]]


class ComparisonPublic(BaseModel):
    """Studies compared on their common objectives, with one reference point for their hypervolumes."""

    objectives: list[dict[str, str]] = Field(description="the common objectives, {metric, aggregate} each")
    ref_point: list[float] = Field(description="the worst value of each common objective over every study's "
                                   "feasible designs (all designs when no study has one), moved outwards by 10 % "
                                   "(as a study's own reference point is)")
    studies: list[ComparedStudy]


def _ids(ids: str) -> list[str]:
    """The distinct ids of the comma-separated list, 422 at `ids` unless there are 2 to 4."""
    found = list(dict.fromkeys(part.strip() for part in ids.split(",") if part.strip()))
    if not MIN_STUDIES <= len(found) <= MAX_STUDIES:
        raise HTTPException(status_code=422, detail=[{
            "loc": ["query", "ids"], "type": "value_error", "input": ids,
            "msg": f"give {MIN_STUDIES} to {MAX_STUDIES} different study ids separated by commas ({len(found)} given)"}])
    return found


def _objectives(front: Front) -> list[tuple[str, str]]:
    """(metric, aggregate) of each column of F."""
    return list(zip(front.objectives, front.aggregates))


def _finished_front(session: Session, job: Optimisation) -> Front:
    """The study's final front, 409 when it has none."""
    if job.result is None:
        raise HTTPException(status_code=409, detail=f"optimisation {job.id} has no final front yet ({job.status})")
    front: Front = stored_front(session, job)
    if not front.F:
        raise HTTPException(status_code=409, detail=f"optimisation {job.id} has an empty front")
    return front


def _common(fronts: list[Front]) -> list[tuple[str, str]]:
    """The objectives every study has, in the first study's order; 422 at `ids` when fewer than two."""
    first, *rest = (_objectives(front) for front in fronts)
    common = [o for o in first if all(o in others for others in rest)]
    if len(common) < 2:
        listed = "; ".join(", ".join(f"{m}:{a}" for m, a in _objectives(f)) for f in fronts)
        raise HTTPException(status_code=422, detail=[{
            "loc": ["query", "ids"], "type": "value_error", "input": None,
            "msg": f"these studies share {len(common)} objective(s) (same metric and aggregate); a comparison needs "
                   f"at least two. Their objectives: {listed}"}])
    return common


def _feasible(front: Front) -> np.ndarray:
    """The designs a study is judged by: its feasible ones (every design of a front without constraints)."""
    return np.array(front.feasible, dtype=bool)


def compare(session: Session, owner: str, ids: list[str]) -> ComparisonPublic:
    """The comparison of the caller's studies `ids` (404 for one that is not the caller's)."""
    jobs = [get_or_404(session, Optimisation, job_id, owner) for job_id in ids]
    fronts = [_finished_front(session, job) for job in jobs]
    common = _common(fronts)
    columns = [[_objectives(front).index(o) for o in common] for front in fronts]
    Fs = [np.array(front.F, dtype=float)[:, cols] for front, cols in zip(fronts, columns)]
    used = [F[_feasible(front)] for F, front in zip(Fs, fronts)]
    worst = np.max(np.vstack([points for points in used if len(points)] or Fs), axis=0)
    ref_point = worst + 0.1 * np.abs(worst) + 1e-9
    studies = []
    for job, front, F, cols, points in zip(jobs, fronts, Fs, columns, used):
        nominal = front.nominal
        studies.append(ComparedStudy(
            id=job.id, name=job.name, status=job.status, variables=front.variables,
            X=front.X, F=F.tolist(), feasible=front.feasible, feasible_found=front.feasible_found,
            hypervolume=float(HV(ref_point=ref_point)(points)) if len(points) else None,
            compromise=None if front.compromise is None else front.compromise.model_dump(),
            nominal=None if nominal is None else {"F": [nominal.F[j] for j in cols], "feasible": nominal.feasible},
            scenarios=[s.name for s in front.scenarios],
            constraints=[c.model_dump(mode="json") for c in front.constraints],
        ))
    return ComparisonPublic(objectives=[{"metric": m, "aggregate": a} for m, a in common],
                            ref_point=ref_point.tolist(), studies=studies)


@router.get("/compare", response_model=ComparisonPublic)
def compare_optimisations(
    session: SessionDep, owner: OwnerDep,
    ids: Annotated[str, Query(max_length=200, description="2 to 4 study ids, comma-separated")],
) -> ComparisonPublic:
    """Finished studies side by side on their common objectives, hypervolumes against one reference point."""
    return compare(session, owner, _ids(ids))
