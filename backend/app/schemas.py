"""Request and response bodies.

The request bodies are the science's own declarations (wheelchair.scenarios.Scenario,
wheelchair.simulate.SimulationRequest, wheelchair.study.StudySpec): they refuse unknown
fields, NaN and inf and check every bound, and the OpenAPI schema is generated from them.
The service adds only its label `name` here and its own ceilings (MAX_* settings, api/convert.py).
"""

import unicodedata
from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, StringConstraints

from wheelchair.front import Front, LiveFront
from wheelchair.request import error
from wheelchair.evaluate import EvaluationRequest
from wheelchair.simulate import SimulationRequest
from wheelchair.study import StudySpec

Status = Literal["queued", "running", "succeeded", "failed", "cancelled"]



def _printable(text: str) -> str:
    """A label without control characters (NUL cannot be stored in PostgreSQL text; the rest breaks lists)."""
    for position, char in enumerate(text):
        if unicodedata.category(char) == "Cc":
            raise error(f"must not contain control characters: U+{ord(char):04X} at position {position}")
    return text


Label = Annotated[str, StringConstraints(max_length=200), AfterValidator(_printable)]

NOTES_MAX_LENGTH = 10_000
LINE_BREAKS = frozenset("\n\r\t")  # notes are text of several lines; every other control character is refused


def _printable_text(text: str) -> str:
    """Notes: like a label, but line breaks and tabs are allowed."""
    _printable("".join(" " if char in LINE_BREAKS else char for char in text))  # same positions
    return text


Notes = Annotated[str, StringConstraints(max_length=NOTES_MAX_LENGTH), AfterValidator(_printable_text)]


def reuse_field(kind: str) -> Any:
    return Field(default=False, description=f"answer with the caller's {kind} of the same request if one is queued, "
                 f"running or succeeded (200, that {kind} and its label) instead of running it again (202, a new one): "
                 f"a {kind} is deterministic")


class SimulationCreate(SimulationRequest):
    """A simulation (wheelchair.simulate.SimulationRequest) with a label saying where it came from."""

    label: Label | None = Field(default=None, description="where the run came from, for lists, e.g. 'study "
                                "class C road, design #3' (no control characters)")
    reuse: bool = reuse_field("simulation")


class EvaluationCreate(EvaluationRequest):
    """Designs to evaluate on scenarios (wheelchair.evaluate.EvaluationRequest) with a label for lists."""

    label: Label | None = Field(default=None, description="what is evaluated, for lists, e.g. 'study 3, compromise' "
                                "(no control characters)")
    reuse: bool = reuse_field("evaluation")


class OptimisationCreate(StudySpec):
    """An NSGA-II study (wheelchair.study.StudySpec) with a label for lists."""

    name: Label | None = Field(default=None, description="a label for lists (no control characters)")

    def spec(self) -> StudySpec:
        """The study without its label."""
        return StudySpec.model_validate(self.model_dump(exclude={"name"}))


class OptimisationUpdate(BaseModel):
    """What a user may change on a study after it was created: its label and notes (a field left out is kept;
    null clears it)."""

    model_config = ConfigDict(extra="forbid")

    name: Label | None = Field(default=None, description="a label for lists (no control characters)")
    notes: Notes | None = Field(default=None, description=f"free text, at most {NOTES_MAX_LENGTH} characters "
                                "(line breaks and tabs allowed, no other control characters)")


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
    notes: str | None = Field(None, description="the user's notes on the study (PATCH)")
    status: Status
    error: str | None
    cancel_requested: bool
    stop_reason: Literal["n_gen", "ftol", "cancelled"] | None = Field(
        None, description="why the run ended: n_gen (every generation run), ftol (the function tolerance "
        "stopped it before n_gen), cancelled; null while it runs or when it failed")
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


class FrontPublic(Front):
    """A finished study's front (wheelchair.front.Front): its designs, every metric per scenario, the nominal
    design, how the run went and the decision support (level-diagram norms, compromise, Tab. 8)."""

    id: str
    status: Status
    final: Literal[True] = True


class LiveFrontPublic(LiveFront):
    """The current front of a study that has not finished (or failed): its designs so far."""

    id: str
    status: Status
    final: Literal[False] = False


class SimulationPublic(PublicModel):
    """A simulation's request, state and (when done) summary; histories on request."""

    id: str
    status: Status
    error: str | None
    label: str | None = Field(None, description="where the run came from (given at creation)")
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


class EvaluationPublic(PublicModel):
    """An evaluation's request, state and (when done) result: wheelchair.evaluate.Evaluation.to_dict."""

    id: str
    status: Status
    error: str | None
    label: str | None = None
    request: dict[str, Any]
    result: dict[str, Any] | None
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None


class EvaluationsPublic(BaseModel):
    """A page of evaluations."""

    data: list[EvaluationPublic]
    count: int


class Message(BaseModel):
    """A plain message."""

    message: str
