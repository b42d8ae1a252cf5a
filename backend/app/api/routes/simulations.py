"""Simulations: create, list, read (summary, histories downsampled on request), delete."""

from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Query, Response, status
from sqlalchemy.orm import Session

from backend.app import crud
from backend.app.api.convert import check_active_limit, check_simulation
from backend.app.api.deps import CeleryDep, OwnerDep, SessionDep, SettingsDep
from backend.app.models import Simulation
from backend.app.recovery import send
from backend.app.schemas import SimulationCreate, SimulationPublic, SimulationsPublic, Status

router = APIRouter(prefix="/simulations", tags=["simulations"])


def downsample(histories: dict[str, list[Any]], max_points: int | None) -> dict[str, list[Any]]:
    """Every k-th sample (first and last kept) so that each series has at most max_points."""
    n = max((len(v) for v in histories.values()), default=0)
    if max_points is None or n <= max_points:
        return histories
    step = (n - 1) / (max_points - 1)
    index = sorted({round(i * step) for i in range(max_points)})
    return {k: [v[i] for i in index] if len(v) == n else v for k, v in histories.items()}


def to_public(sim: Simulation, histories: bool = False, max_points: int | None = None) -> SimulationPublic:
    """Response body of one simulation."""
    return SimulationPublic(
        id=sim.id,
        status=sim.status,
        error=sim.error,
        request=sim.request,
        summary=sim.summary,
        histories=downsample(sim.histories, max_points) if histories and sim.histories is not None else None,
        created_at=crud.as_utc(sim.created_at),
        started_at=crud.as_utc(sim.started_at),
        finished_at=crud.as_utc(sim.finished_at),
    )


def get_simulation_or_404(session: Session, sim_id: str, owner: str) -> Simulation:
    """The caller's simulation, or a 404 naming it (also for another key's simulation)."""
    sim = crud.get_simulation(session, sim_id, owner)
    if sim is None:
        raise HTTPException(status_code=404, detail=f"simulation {sim_id} not found")
    return sim


@router.post("/", status_code=status.HTTP_202_ACCEPTED, response_model=SimulationPublic)
def create_simulation(
    body: SimulationCreate,
    session: SessionDep,
    settings: SettingsDep,
    celery: CeleryDep,
    owner: OwnerDep,
    response: Response,
) -> SimulationPublic:
    """Queue a simulation of one design (429 when the key has MAX_ACTIVE_SIMULATIONS_PER_KEY unfinished)."""
    request = check_simulation(body, settings)
    active = crud.count_active(session, Simulation, owner)
    check_active_limit(active, "MAX_ACTIVE_SIMULATIONS_PER_KEY", settings.MAX_ACTIVE_SIMULATIONS_PER_KEY, "simulations")
    sim = crud.create_simulation(session, request, owner=owner)
    send(session, celery, settings, Simulation, sim.id)  # if the broker is down, the recovery sweep sends it
    response.headers["Location"] = f"{settings.API_V1_STR}/simulations/{sim.id}"
    return to_public(sim)


@router.get("/", response_model=SimulationsPublic)
def read_simulations(
    session: SessionDep,
    owner: OwnerDep,
    status: Status | None = None,
    skip: Annotated[int, Query(ge=0, le=10**9)] = 0,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
) -> SimulationsPublic:
    """List the caller's simulations, newest first (without histories)."""
    rows, count = crud.list_simulations(session, owner=owner, status=status, skip=skip, limit=limit)
    return SimulationsPublic(data=[to_public(sim) for sim in rows], count=count)


@router.get("/{sim_id}", response_model=SimulationPublic)
def read_simulation(
    sim_id: str,
    session: SessionDep,
    owner: OwnerDep,
    histories: bool = False,
    max_points: Annotated[int | None, Query(ge=2, le=1_000_000)] = None,
) -> SimulationPublic:
    """Status and summary; `?histories=true&max_points=500` adds downsampled time histories."""
    return to_public(get_simulation_or_404(session, sim_id, owner), histories or max_points is not None, max_points)


@router.get("/{sim_id}/histories", response_model=dict[str, list[float | None]])
def read_simulation_histories(
    sim_id: str,
    session: SessionDep,
    owner: OwnerDep,
    max_points: Annotated[int | None, Query(ge=2, le=1_000_000)] = None,
) -> dict[str, list[Any]]:
    """Time histories only (t, z, gamma, ..., spring_deformation), optionally downsampled."""
    sim = get_simulation_or_404(session, sim_id, owner)
    if sim.histories is None:
        raise HTTPException(status_code=409, detail=f"simulation {sim_id} is {sim.status}; no histories yet")
    return downsample(sim.histories, max_points)


@router.delete("/{sim_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_simulation(sim_id: str, session: SessionDep, owner: OwnerDep) -> Response:
    """Delete a simulation."""
    crud.delete_simulation(session, get_simulation_or_404(session, sim_id, owner))
    return Response(status_code=status.HTTP_204_NO_CONTENT)
