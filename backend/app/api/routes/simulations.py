"""Simulations: create, list, read (summary, histories downsampled on request), delete."""

from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Query, Response, status
from sqlalchemy.orm import Session

from backend.app import crud
from backend.app.api.convert import check_simulation
from backend.app.api.deps import CeleryDep, SessionDep, SettingsDep
from backend.app.core.queue import SIMULATION_TASK, queue_for
from backend.app.models import Simulation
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


def get_simulation_or_404(session: Session, sim_id: str) -> Simulation:
    """The simulation, or a 404 naming it."""
    sim = crud.get_simulation(session, sim_id)
    if sim is None:
        raise HTTPException(status_code=404, detail=f"simulation {sim_id} not found")
    return sim


@router.post("/", status_code=status.HTTP_202_ACCEPTED, response_model=SimulationPublic)
def create_simulation(
    body: SimulationCreate, session: SessionDep, settings: SettingsDep, celery: CeleryDep, response: Response
) -> SimulationPublic:
    """Queue a simulation of one design."""
    sim = crud.create_simulation(session, check_simulation(body))
    celery.send_task(SIMULATION_TASK, args=[sim.id], task_id=sim.task_id, queue=queue_for(settings, SIMULATION_TASK))
    response.headers["Location"] = f"{settings.API_V1_STR}/simulations/{sim.id}"
    return to_public(sim)


@router.get("/", response_model=SimulationsPublic)
def read_simulations(
    session: SessionDep,
    status: Status | None = None,
    skip: Annotated[int, Query(ge=0)] = 0,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
) -> SimulationsPublic:
    """List simulations, newest first (without histories)."""
    rows, count = crud.list_simulations(session, status=status, skip=skip, limit=limit)
    return SimulationsPublic(data=[to_public(sim) for sim in rows], count=count)


@router.get("/{sim_id}", response_model=SimulationPublic)
def read_simulation(
    sim_id: str,
    session: SessionDep,
    histories: bool = False,
    max_points: Annotated[int | None, Query(ge=2, le=1_000_000)] = None,
) -> SimulationPublic:
    """Status and summary; `?histories=true&max_points=500` adds downsampled time histories."""
    return to_public(get_simulation_or_404(session, sim_id), histories or max_points is not None, max_points)


@router.get("/{sim_id}/histories", response_model=dict[str, list[float | None]])
def read_simulation_histories(
    sim_id: str, session: SessionDep, max_points: Annotated[int | None, Query(ge=2, le=1_000_000)] = None
) -> dict[str, list[Any]]:
    """Time histories only (t, z, gamma, ..., spring_deformation), optionally downsampled."""
    sim = get_simulation_or_404(session, sim_id)
    if sim.histories is None:
        raise HTTPException(status_code=409, detail=f"simulation {sim_id} is {sim.status}; no histories yet")
    return downsample(sim.histories, max_points)


@router.delete("/{sim_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_simulation(sim_id: str, session: SessionDep) -> Response:
    """Delete a simulation."""
    crud.delete_simulation(session, get_simulation_or_404(session, sim_id))
    return Response(status_code=status.HTTP_204_NO_CONTENT)
