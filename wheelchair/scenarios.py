"""Named load cases: the paper's step, bump and random road, a bump on the road and a curb descent.

A `Scenario` is a request (request.py): plain, validated data that a user names on the command
line or in a request body; its `excitation()` builds the input functions the simulators read.
A scenario carries its own load: `user_mass_kg` on top of the chair's sprung mass.
"""
from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, ValidationError, model_validator

from .request import Request, error, refuse
from .road import ROAD_CLASSES, RandomRoad, RoadBump, RoadCurb, RoadExcitation, bump_inputs, step_inputs

SCENARIOS: dict[str, str] = {
    "random": "random road of an ISO 8608 spectrum driven at constant speed (paper Tab. 6: Phi_0 = 5e-6, 8 km/h)",
    "step": "rear actuator steps up 5 cm in 10 ms at t = 1.5 s (paper's quarter-car case, m_s = 50 kg)",
    "bump": "2 cm actuator pulse under the front at 0.25 s and the rear at 0.75 s (paper's bump case, m_s = 130 kg)",
    "road_bump": "a cosine bump on a flat road driven at constant speed",
    "curb": "rolling off a kerb of curb_height at constant speed; the rear tyre follows by the wheelbase (MODEL.md §11)",
}
# Run length (s) when `duration` is unset; a random road runs one period of its sum of sines instead.
DEFAULT_DURATION = {"step": 3.0, "bump": 2.0, "road_bump": 3.0, "curb": 3.0}
PAPER_DURATION = 5.0  # s: the paper's study (and, before issue 10, every random road without a duration)
PAPER_MASS = {"random": 50.0, "step": 50.0, "bump": 130.0, "road_bump": 50.0, "curb": 50.0}
PAPER_PHI0 = 5e-6  # m^2/(rad/m), the paper's Tab. 6 (between ISO classes B and C)
MAX_DURATION = 600.0  # s, a given duration or a road's period
BUMP_REAR_DELAY = 0.5  # s between the bump case's pulse under the front and under the rear (the paper's)
CURB_RAMP = 0.005  # m over which the kerb's edge falls (RoadCurb): a tyre at walking speed leaves the road


# Literal types of the names above (a name, not a call, inside Literal[] keeps mypy's alias: Any).
SCENARIO_KINDS, ROAD_CLASS_NAMES = tuple(SCENARIOS), tuple(ROAD_CLASSES)
ScenarioKind = Literal[SCENARIO_KINDS]  # type: ignore[valid-type]
RoadClass = Literal[ROAD_CLASS_NAMES]  # type: ignore[valid-type]


def _without_derived_run_time(data: Any) -> Any:
    """A scenario as `as_dict` writes it reads back: its run_time, if it is the one the other fields give, is dropped.

    A random road written before issue 10 without a duration ran for PAPER_DURATION; that record
    reads back as the duration it ran for. Any other run_time stays and is refused as an unknown
    field: the run time is set by `duration`.
    """
    if not (isinstance(data, dict) and "run_time" in data):
        return data
    rest = {k: v for k, v in data.items() if k != "run_time"}
    try:
        derived = Scenario.model_validate(rest).run_time
    except ValidationError:
        return rest  # refused for its own fields
    if data["run_time"] == derived:
        return rest
    if rest.get("duration") is None and rest.get("kind", "random") == "random" and data["run_time"] == PAPER_DURATION:
        return rest | {"duration": PAPER_DURATION}
    return data


class Scenario(Request):
    """A load case. Roads: `road_class` (ISO 8608 mean) or `phi0`, else the paper's Phi_0."""

    name: str | None = Field(
        default=None, min_length=1, max_length=60, description="the scenario's name in a study's results (unset: "
        "made from its kind and load, e.g. 'road, 80 kg'; names are unique within a study)")
    kind: ScenarioKind = Field(
        default="random", description="the load case: " + "; ".join(f"{k}: {v}" for k, v in SCENARIOS.items()))
    road_class: RoadClass | None = Field(
        default=None, description="random road: ISO 8608 class A..H, by its mean Phi_0 (give this or phi0, not both)")
    phi0: float | None = Field(
        default=None, gt=0, le=1, description="random road: roughness Phi_0 at 1 rad/m, m^2/(rad/m) "
        f"(unset, and no road_class: the paper's {PAPER_PHI0:g})")
    speed_kmh: float = Field(
        default=8.0, gt=0, le=60, description="driving speed on a road (random, road_bump, curb), km/h")
    duration: float | None = Field(
        default=None, gt=0, le=MAX_DURATION, description="run length, s (unset: a random road runs one period of its "
        "sum of sines, 2 pi / (dOmega v), 17.165 s for the paper's road at 8 km/h; otherwise "
        + ", ".join(f"{k} {v:g}" for k, v in DEFAULT_DURATION.items()) + ")")
    road_seed: int = Field(default=0, ge=0, le=2**32 - 1, description="random road: seed of the random phases")
    n_sines: int = Field(default=200, ge=2, le=5000, description="random road: number of sines")
    bump_start: float = Field(default=1.0, ge=0, le=1000, description="road_bump: start of the bump along the road, m")
    bump_length: float = Field(default=0.5, gt=0, le=100, description="road_bump: length of the bump, m")
    bump_height: float = Field(default=0.02, ge=-0.5, le=0.5, description="road_bump: bump height, m (< 0: a dip)")
    step_time: float = Field(default=1.5, ge=0, le=MAX_DURATION, description="step: when the rear actuator steps, s")
    step_height: float = Field(
        default=0.05, ge=-0.2, le=0.2, description="step: height of the rear actuator's step, m (< 0: a step down)")
    pulse_time: float = Field(
        default=0.25, ge=0, le=MAX_DURATION, description="bump: when the pulse passes under the front, s (the rear "
        f"follows {BUMP_REAR_DELAY:g} s later)")
    pulse_height: float = Field(default=0.02, ge=-0.2, le=0.2, description="bump: height of the actuator pulse, m")
    curb_start: float = Field(default=1.0, ge=0, le=1000, description="curb: distance to the kerb's edge, m")
    curb_height: float = Field(
        default=0.05, gt=0, le=0.3, description="curb: height of the kerb the chair rolls off, m (e.g. 0.05, 0.10, 0.15)")
    user_mass_kg: float = Field(
        default=0.0, ge=0, le=250, description="the user's mass on board, kg, on top of the chair's sprung mass "
        "(0: an empty chair)")

    @model_validator(mode="before")
    @classmethod
    def _read_run_time(cls, data: Any) -> Any:
        if not isinstance(data, (dict, Scenario)):  # one message in python and JSON modes
            raise error("expected an object of the scenario's fields")
        return _without_derived_run_time(data)

    @model_validator(mode="after")
    def _one_road_roughness(self) -> "Scenario":
        if self.road_class is not None and self.phi0 is not None:
            refuse(("phi0",), "give either road_class or phi0, not both", self.phi0)
        return self

    @model_validator(mode="after")
    def _one_period_within_bounds(self) -> "Scenario":
        if self.duration is None and self.run_time > MAX_DURATION:
            refuse(("duration",), f"one period of this road lasts {self.run_time:.4g} s, more than {MAX_DURATION:g} s: "
                   "give a duration", None)
        return self

    @property
    def run_time(self) -> float:
        """The length of the run, s: `duration`, else one road period (random) or the kind's default."""
        if self.duration is not None:
            return float(self.duration)
        if self.kind == "random":
            return self.road_period() * 3.6 / self.speed_kmh  # not / speed, which underflows to 0 for tiny speeds
        return DEFAULT_DURATION[self.kind]

    def road_period(self) -> float:
        """One period of a random road's sum of sines, 2 pi / dOmega, m (MODEL.md §11): the beats between its
        sines repeat over it (the profile itself only if omega_min is a multiple of dOmega)."""
        return RandomRoad(n_sines=self.n_sines).period()

    @property
    def speed(self) -> float:
        """Driving speed, m/s."""
        return self.speed_kmh / 3.6

    @property
    def road_phi0(self) -> float:
        if self.road_class is not None:
            return ROAD_CLASSES[self.road_class]
        return PAPER_PHI0 if self.phi0 is None else float(self.phi0)

    def default_mass(self) -> float:
        """The sprung mass the paper uses for this case, kg."""
        return PAPER_MASS[self.kind]

    def road(self) -> RandomRoad | RoadBump | RoadCurb | None:
        if self.kind == "random":
            return RandomRoad(phi0=self.road_phi0, n_sines=self.n_sines, seed=self.road_seed)
        if self.kind == "road_bump":
            return RoadBump(self.bump_start, self.bump_length, self.bump_height)
        if self.kind == "curb":
            return RoadCurb(self.curb_start, self.curb_height, CURB_RAMP)
        return None

    def excitation(self):
        """The input functions U_f, U_r of this case (see road.py)."""
        if self.kind == "step":
            return step_inputs(t_step=self.step_time, height=self.step_height)
        if self.kind == "bump":
            return bump_inputs(t_front=self.pulse_time, t_rear=self.pulse_time + BUMP_REAR_DELAY, height=self.pulse_height)
        return RoadExcitation(self.road(), self.speed)

    def label(self, user_mass_kg: float | None = None) -> str:
        """The name a study gives an unnamed scenario: its kind and load, e.g. 'road, 80 kg' or 'curb 10 cm'.

        `user_mass_kg` is the mass on board if the study adds to the scenario's own (StudySpec.user_mass).
        """
        mass = self.user_mass_kg if user_mass_kg is None else user_mass_kg
        kind = {"random": "road", "road_bump": "road bump", "curb": f"curb {100 * self.curb_height:g} cm"}
        text = kind.get(self.kind, self.kind)
        return f"{text}, {mass:g} kg" if mass > 0 else text

    def as_dict(self) -> dict:
        """The JSON of the scenario with its run time (which reads back, see _without_derived_run_time)."""
        return self.model_dump(mode="json") | {"run_time": self.run_time}
