"""Request and response bodies. Requests reject unknown fields, NaN and inf, and check bounds."""

from datetime import datetime
from typing import Annotated, Any, Literal, TypeAlias

from pydantic import AfterValidator, BaseModel, ConfigDict, Field

from wheelchair.model import PARAMETER_INFO
from wheelchair.scenarios import ROAD_CLASSES, SCENARIOS
from wheelchair.simulate import START_OPTIONS
from wheelchair.study import DESIGN_VARIABLES, OBJECTIVES

ScenarioKind: TypeAlias = Literal[tuple(SCENARIOS)]  # type: ignore[valid-type]
RoadClass: TypeAlias = Literal[tuple(ROAD_CLASSES)]  # type: ignore[valid-type]
ParameterName: TypeAlias = Literal[tuple(PARAMETER_INFO)]  # type: ignore[valid-type]
VariableName: TypeAlias = Literal[tuple(DESIGN_VARIABLES)]  # type: ignore[valid-type]
ObjectiveName: TypeAlias = Literal[tuple(OBJECTIVES)]  # type: ignore[valid-type]
StartOption: TypeAlias = Literal[tuple(START_OPTIONS)]  # type: ignore[valid-type]
Status = Literal["queued", "running", "succeeded", "failed", "cancelled"]


def _lower_below_upper(bounds: tuple[float, float]) -> tuple[float, float]:
    lb, ub = bounds
    if not lb < ub:
        raise ValueError(f"lower bound {lb} must be below upper bound {ub}")
    return bounds


Bounds = Annotated[tuple[float, float], AfterValidator(_lower_below_upper)]


class RequestModel(BaseModel):
    """Base of request bodies: unknown fields and non-finite numbers are errors."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class ScenarioIn(RequestModel):
    """A load case (wheelchair.scenarios.Scenario); road_class or phi0, not both."""

    kind: ScenarioKind = "random"
    road_class: RoadClass | None = Field(None, description="ISO 8608 class A..H (random road)")
    phi0: float | None = Field(None, gt=0, le=1, description="road PSD Phi_0 at 1 rad/m, m^2/(rad/m)")
    speed_kmh: float = Field(8.0, gt=0, le=60)
    duration: float | None = Field(None, gt=0, le=600, description="s; None = the scenario's default")
    road_seed: int = Field(0, ge=0, le=2**32 - 1)
    n_sines: int = Field(200, ge=2, le=5000)
    bump_start: float = Field(1.0, ge=0, le=1000, description="road_bump: m along the road")
    bump_length: float = Field(0.5, gt=0, le=100, description="road_bump: m")
    bump_height: float = Field(0.02, ge=-0.5, le=0.5, description="road_bump: m")


class SimulationCreate(RequestModel):
    """One design simulated on one scenario."""

    scenario: ScenarioIn = Field(default_factory=ScenarioIn)
    overrides: dict[ParameterName, float] = Field(default_factory=dict, description="parameter name -> SI value")
    user_mass: bool = Field(False, description="add the 80 kg user to m_s")
    start: StartOption = Field("equilibrium", description="initial state; see /defaults/scenarios")
    weighted: bool = Field(True, description="also compute the ISO 2631 weighted f1")


class OptimisationCreate(RequestModel):
    """An NSGA-II study (wheelchair.study.StudySpec)."""

    name: str | None = Field(None, max_length=200, description="a label for lists")
    variables: dict[VariableName, Bounds] | None = Field(
        None, description="design variable -> [lb, ub] in physical units; None = all eight at their bounds"
    )
    objectives: list[ObjectiveName] = Field(default_factory=lambda: ["f1", "f2", "f3"], min_length=2, max_length=3)
    scenario: ScenarioIn = Field(default_factory=ScenarioIn)
    user_mass: bool = False
    pop_size: int = Field(250, ge=4, le=5000)
    n_gen: int = Field(400, ge=1, le=10_000)
    seed: int = Field(1, ge=0, le=2**32 - 1)
    crossover_prob: float | None = Field(None, ge=0, le=1)
    crossover_eta: float | None = Field(None, gt=0, le=1000)
    mutation_prob: float | None = Field(None, ge=0, le=1)
    mutation_eta: float | None = Field(None, gt=0, le=1000)
    termination: Literal["n_gen", "tolerance"] = "n_gen"
    ftol: float = Field(1e-4, gt=0, lt=1)


class PublicModel(BaseModel):
    """Base of response bodies."""

    model_config = ConfigDict(from_attributes=True)


class ProgressPublic(PublicModel):
    """One generation of a running study."""

    generation: int
    n_gen: int
    n_eval: int
    elapsed: float
    eta: float | None
    hypervolume: float | None
    n_front: int


class OptimisationPublic(PublicModel):
    """A study's state: where it is, how far, how long to go."""

    id: str
    name: str | None
    status: Status
    error: str | None
    cancel_requested: bool
    spec: dict[str, Any]
    generation: int = Field(description="generations done")
    n_gen: int = Field(description="generations asked for")
    n_eval: int
    elapsed: float | None = Field(description="s of optimiser time so far")
    eta: float | None = Field(description="s left, estimated")
    fraction: float = Field(description="generation / n_gen")
    hypervolume: float | None = Field(description="hypervolume after the latest generation")
    attempts: int = Field(description="deliveries to a worker (more than 1 after a worker was lost)")
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None
    updated_at: datetime


class OptimisationsPublic(BaseModel):
    """A page of studies."""

    data: list[OptimisationPublic]
    count: int


class OptimisationProgressPublic(BaseModel):
    """Status plus the per-generation history (hypervolume, evaluations, time)."""

    id: str
    status: Status
    generation: int
    n_gen: int
    n_eval: int
    eta: float | None
    history: list[ProgressPublic]


class FrontPublic(BaseModel):
    """The Pareto front: X physical, F, level-diagram norms, compromise, best per objective.

    While a study runs (final = false) only the current X and F are present.
    """

    id: str
    status: Status
    final: bool
    variables: list[str]
    objectives: list[str]
    X: list[list[float | None]]
    F: list[list[float | None]]
    norms: dict[str, list[float | None]] | None = None
    compromise: dict[str, Any] | None = None
    best: dict[str, Any] | None = None
    knees: list[int] | None = None
    hypervolume: list[float | None] | None = None
    ref_point: list[float | None] | None = None
    n_gen: int | None = None
    n_eval: int | None = None
    stopped: bool | None = None
    table: Any = None


class SimulationPublic(PublicModel):
    """A simulation's request, state and (when done) summary; histories on request."""

    id: str
    status: Status
    error: str | None
    request: dict[str, Any]
    summary: dict[str, Any] | None
    histories: dict[str, list[float | None]] | None = None
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None


class SimulationsPublic(BaseModel):
    """A page of simulations."""

    data: list[SimulationPublic]
    count: int


class Message(BaseModel):
    """A plain message."""

    message: str
