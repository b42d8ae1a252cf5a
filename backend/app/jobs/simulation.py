"""The simulation kind: one design simulated on one scenario; its summary and time histories."""

from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Query
from sqlalchemy.orm import Mapped, Session, mapped_column

from backend.app import crud
from backend.app.api.convert import check_simulation
from backend.app.api.deps import OwnerDep, SessionDep
from backend.app.core.config import Settings
from backend.app.jobs.registry import JobKind, JobRun, register
from backend.app.jobs.routes import get_or_404
from backend.app.models import Base, JobMixin
from backend.app.schemas import SimulationCreate, SimulationPublic, SimulationsPublic
from wheelchair.simulate import SimulationRequest

MaxPoints = Annotated[int | None, Query(ge=2, le=1_000_000)]


class Simulation(JobMixin, Base):
    """One simulated design: the request, and when done its summary and time histories."""

    __tablename__ = "simulations"

    request: Mapped[dict[str, Any]]
    summary: Mapped[dict[str, Any] | None]
    # loaded only when read (not for lists, status polls and event streams)
    histories: Mapped[dict[str, Any] | None] = mapped_column(deferred=True)


def columns(body: SimulationCreate, settings: Settings) -> dict[str, Any]:
    """The new row's request, checked against the science and the limits (422 otherwise)."""
    return {"request": check_simulation(body, settings)}


def downsample(histories: dict[str, list[Any]], max_points: int | None) -> dict[str, list[Any]]:
    """Every k-th sample (first and last kept) so that each series has at most max_points."""
    n = max((len(v) for v in histories.values()), default=0)
    if max_points is None or n <= max_points:
        return histories
    step = (n - 1) / (max_points - 1)
    index = sorted({round(i * step) for i in range(max_points)})
    return {k: [v[i] for i in index] if len(v) == n else v for k, v in histories.items()}


def to_public(sim: Simulation, histories: bool = False, max_points: int | None = None) -> SimulationPublic:
    """Response body of one simulation, with its histories (downsampled) on request."""
    return SimulationPublic.model_validate({
        "id": sim.id,
        "status": sim.status,
        "error": sim.error,
        "request": sim.request,
        "summary": sim.summary,
        "histories": downsample(sim.histories, max_points) if histories and sim.histories is not None else None,
        "created_at": crud.as_utc(sim.created_at),
        "started_at": crud.as_utc(sim.started_at),
        "finished_at": crud.as_utc(sim.finished_at),
    })


def read_options(histories: bool = False, max_points: MaxPoints = None) -> dict[str, Any]:
    """`?histories=true&max_points=500` adds downsampled time histories to the read route."""
    return {"histories": histories or max_points is not None, "max_points": max_points}


def run(sim: Simulation, job: JobRun) -> dict[str, Any]:
    """Simulate the design; a cancel requested meanwhile ends it cancelled (with its result)."""
    result = SimulationRequest.model_validate(sim.request).run()
    return {
        "summary": result.summary(),
        "histories": result.histories(max_points=job.settings.SIMULATION_STORE_MAX_POINTS),
        "stopped": job.should_stop(),
    }


def store(_session: Session, sim: Simulation, outcome: dict[str, Any]) -> bool:
    """Keep the summary and histories; True if a cancel came while it ran."""
    sim.summary = crud.to_jsonable(outcome["summary"])
    sim.histories = crud.to_jsonable(outcome["histories"])
    return bool(outcome.get("stopped"))


router = APIRouter()


@router.get("/{sim_id}/histories", response_model=dict[str, list[float | None]])
def read_simulation_histories(sim_id: str, session: SessionDep, owner: OwnerDep, max_points: MaxPoints = None) -> Any:
    """Time histories only (t, z, gamma, ..., spring_deformation), optionally downsampled."""
    sim = get_or_404(session, Simulation, sim_id, owner)
    if sim.histories is None:
        raise HTTPException(status_code=409, detail=f"simulation {sim_id} is {sim.status}; no histories yet")
    return downsample(sim.histories, max_points)


KIND = register(JobKind(
    name="simulation",
    path="simulations",
    table=Simulation,
    create_model=SimulationCreate,
    public_model=SimulationPublic,
    page_model=SimulationsPublic,
    columns=columns,
    to_public=to_public,
    limit_setting="MAX_ACTIVE_SIMULATIONS_PER_KEY",
    task="wheelchair.run_simulation",
    queue="simulations",
    runner=run,
    store=store,
    read_options=read_options,
    event_exclude=frozenset({"histories"}),
    id_param="sim_id",
    routes=router,
))
