"""The simulation kind: one design simulated on one scenario; its summary and time histories.

Time histories are large (up to SIMULATION_STORE_MAX_POINTS samples of 20 series: 8 MB of
JSON), so they are never part of a response model: HistoriesResponse loads, downsamples,
encodes and sends them series by series, at most MAX_HISTORY_READS at a time per API process.
"""

import json
import logging
from collections.abc import AsyncIterator
from typing import Annotated, Any

import anyio
from fastapi import APIRouter, HTTPException, Query
from pydantic_core import from_json, to_json
from sqlalchemy import String, Text, cast, select
from sqlalchemy.orm import Mapped, Session, mapped_column
from starlette.responses import StreamingResponse
from starlette.types import Message, Receive, Scope, Send

from backend.app import crud
from backend.app.api.convert import check_max_points, check_simulation
from backend.app.api.deps import OwnerDep, SessionDep, SessionRoute, SettingsDep
from backend.app.core.config import Settings
from backend.app.jobs.registry import JobKind, JobRun, register, reuse_identical
from backend.app.jobs.routes import get_or_404
from backend.app.models import Base, JobMixin
from backend.app.schemas import SimulationCreate, SimulationPublic, SimulationsPublic
from wheelchair.simulate import SimulationRequest, SimulationStopped

logger = logging.getLogger(__name__)

MaxPoints = Annotated[int | None, Query(ge=2, le=1_000_000, description="at most this many samples per series "
                                        "(every k-th; at most SIMULATION_STORE_MAX_POINTS, the samples stored)")]


class Simulation(JobMixin, Base):
    """One simulated design: the request, and when done its summary and time histories."""

    __tablename__ = "simulations"

    request: Mapped[dict[str, Any]]
    label: Mapped[str | None] = mapped_column(String(200))  # where it came from (migration 0006)
    summary: Mapped[dict[str, Any] | None]
    # loaded only when read (not for lists, status polls and event streams)
    histories: Mapped[dict[str, Any] | None] = mapped_column(deferred=True)


def columns(body: SimulationCreate, settings: Settings) -> dict[str, Any]:
    """The new row's request, checked against the science and the limits (422 otherwise); its overrides in
    name order, so that one design is one request whatever the order it was sent in (see `reuse`)."""
    request = check_simulation(body, settings)
    request["overrides"] = dict(sorted(request["overrides"].items()))
    return {"request": request, "label": body.label}


def downsample(histories: dict[str, list[Any]], max_points: int | None) -> dict[str, list[Any]]:
    """Every k-th sample (first and last kept) so that each series has at most max_points."""
    n = max((len(v) for v in histories.values()), default=0)
    if max_points is None or n <= max_points:
        return histories
    step = (n - 1) / (max_points - 1)
    index = sorted({round(i * step) for i in range(max_points)})
    return {k: [v[i] for i in index] if len(v) == n else v for k, v in histories.items()}


class HistoriesResponse(StreamingResponse):
    """A simulation's JSON (`head`, if given) with its time histories, or the histories alone, streamed.

    A read holds one of the app's `history_reads` (MAX_HISTORY_READS per API process) from
    loading to its last byte sent, so the memory of all reads in progress is bounded whatever
    the number of clients; a request waiting for its turn holds no thread, so the other routes
    keep theirs. Loading, downsampling and encoding run in a worker thread; the body then goes
    out one series at a time, and a client that takes no chunk for HISTORY_SEND_TIMEOUT s is
    cut off, so a reader that stops reading cannot keep its place.
    """

    def __init__(self, sim_id: str, max_points: int | None, head: dict[str, Any] | None = None):
        self.sim_id, self.max_points, self.head = sim_id, max_points, head
        super().__init__(self._chunks(), media_type="application/json")

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        self.state = scope["app"].state  # the sessions, the limiter and the settings
        timeout = self.state.settings.HISTORY_SEND_TIMEOUT

        async def timed_send(message: Message) -> None:
            with anyio.fail_after(timeout):
                await send(message)

        async with self.state.history_reads:
            try:
                await super().__call__(scope, receive, timed_send)
            except TimeoutError:
                logger.info("simulation %s: client took no time-history chunk for %s s, cut off", self.sim_id, timeout)

    async def _chunks(self) -> AsyncIterator[bytes]:
        for chunk in await anyio.to_thread.run_sync(self._encode):
            yield chunk

    def _encode(self) -> list[bytes]:
        # the stored JSON as text, parsed and encoded by pydantic-core (4x and 8x faster than json here)
        with self.state.sessionmaker() as session:
            text = session.scalar(select(cast(Simulation.histories, Text)).where(Simulation.id == self.sim_id))
        stored = from_json(text) if text is not None else None
        histories = downsample(stored, self.max_points) if stored is not None else None
        series = [to_json(name) + b":" + to_json(values) for name, values in (histories or {}).items()]
        if self.head is None:
            return [b"{", *_joined(series), b"}"]
        start = json.dumps(self.head)[:-1].encode() + b',"histories":'
        return [start + b"null}"] if histories is None else [start + b"{", *_joined(series), b"}}"]


def _joined(chunks: list[bytes]) -> list[bytes]:
    """The chunks as comma-separated JSON members."""
    return [chunk if i == 0 else b"," + chunk for i, chunk in enumerate(chunks)]


def to_public(sim: Simulation, histories: bool = False,
              max_points: int | None = None) -> SimulationPublic | HistoriesResponse:
    """Response body of one simulation; with its histories (downsampled), a response that streams them."""
    public = SimulationPublic.model_validate({
        "id": sim.id,
        "status": sim.status,
        "error": sim.error,
        "label": sim.label,
        "request": sim.request,
        "summary": sim.summary,
        "histories": None,
        "created_at": crud.as_utc(sim.created_at),
        "started_at": crud.as_utc(sim.started_at),
        "finished_at": crud.as_utc(sim.finished_at),
    })
    if histories:
        return HistoriesResponse(sim.id, max_points, head=public.model_dump(mode="json", exclude={"histories"}))
    return public


def read_options(settings: SettingsDep, histories: bool = False, max_points: MaxPoints = None) -> dict[str, Any]:
    """`?histories=true&max_points=500` adds downsampled time histories to the read route (streamed)."""
    check_max_points(max_points, settings)
    return {"histories": histories or max_points is not None, "max_points": max_points}


def run(sim: Simulation, job: JobRun) -> dict[str, Any]:
    """Simulate the design; a cancel or a delete stops it within about a second (cancelled, no result)."""
    try:
        result = SimulationRequest.model_validate(sim.request).run(should_stop=job.throttled_stop_check(),
                                                                   time_limit=job.settings.SIMULATION_TIME_LIMIT)
    except SimulationStopped:
        return {"summary": None, "histories": None, "stopped": True}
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


router = APIRouter(route_class=SessionRoute)


@router.get("/{sim_id}/histories", response_model=dict[str, list[float | None]])
def read_simulation_histories(sim_id: str, session: SessionDep, owner: OwnerDep, settings: SettingsDep,
                              max_points: MaxPoints = None) -> Any:
    """Time histories only (t, z, gamma, ..., spring_deformation), optionally downsampled (streamed)."""
    _with_histories(session, sim_id, owner, settings, max_points)
    session.close()  # its connection back to the pool while the body waits for its turn to load
    return HistoriesResponse(sim_id, max_points)


def _with_histories(session, sim_id: str, owner: str, settings, max_points: int | None) -> Simulation:
    """The caller's simulation, once its histories are stored (404, 409 before) and `max_points` is allowed."""
    sim = get_or_404(session, Simulation, sim_id, owner)
    check_max_points(max_points, settings)
    if session.scalar(select(Simulation.histories.is_(None)).where(Simulation.id == sim_id)):
        raise HTTPException(status_code=409, detail=f"simulation {sim_id} is {sim.status}; no histories yet")
    return sim


# the unit of each time history (wheelchair.simulate.derived_histories), for the CSV's header
HISTORY_UNITS = {
    "t": "s", "z": "m", "gamma": "rad", "beta": "rad", "phi": "rad", "zd": "m/s", "gammad": "rad/s", "betad": "rad/s",
    "phid": "rad/s", "zdd": "m/s^2", "gammadd": "rad/s^2", "F_zf": "N", "F_zr": "N", "F_xf": "N", "F_xr": "N",
    "spring_length": "m", "spring_deformation": "m", "spring_force": "N", "U_f": "m", "U_r": "m",
}


class HistoriesCsvResponse(HistoriesResponse):
    """The time histories as CSV, one row per sample, "name [unit]" headers; streamed and limited as the JSON."""

    def __init__(self, sim_id: str, max_points: int | None, comments: list[str]):
        super().__init__(sim_id, max_points)
        self.comments = comments
        self.media_type = "text/csv"
        self.init_headers({"content-type": "text/csv; charset=utf-8", "content-disposition":
                           f'attachment; filename="simulation-{sim_id}.csv"'})

    def _encode(self) -> list[bytes]:
        with self.state.sessionmaker() as session:
            text = session.scalar(select(cast(Simulation.histories, Text)).where(Simulation.id == self.sim_id))
        histories = downsample(from_json(text), self.max_points) if text is not None else {}
        names = list(histories)
        head = "".join(f"# {line}\n" for line in self.comments)
        head += ",".join(f"{name} [{HISTORY_UNITS.get(name, '-')}]" for name in names) + "\n"
        columns = [histories[name] for name in names]
        rows = ("\n".join(",".join("" if v is None else repr(v) for v in row) for row in zip(*columns)) + "\n").encode()
        step = 1 << 16  # sent in slices, each under the send timeout
        return [head.encode(), *(rows[i:i + step] for i in range(0, len(rows), step))]


@router.get("/{sim_id}/histories.csv", response_class=StreamingResponse)
def export_simulation_histories_csv(sim_id: str, session: SessionDep, owner: OwnerDep, settings: SettingsDep,
                                    max_points: MaxPoints = None) -> Any:
    """Time histories as CSV: '#' lines with the request, then one row per sample, headers with units (streamed)."""
    sim = _with_histories(session, sim_id, owner, settings, max_points)
    comments = [f"simulation: {sim.id}", f"label: {sim.label or ''}",
                f"request: {json.dumps(sim.request, separators=(',', ':'))}"]
    session.close()
    return HistoriesCsvResponse(sim_id, max_points, comments)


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
    reuse=reuse_identical(Simulation),
))
