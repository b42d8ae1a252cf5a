"""Named load cases: the paper's step, bump and random road, a bump on the road and a curb descent.

A `Scenario` is a request (request.py): plain, validated data that a user names on the command
line or in a request body; its `excitation()` builds the input functions the simulators read.
A scenario carries its own load: `user_mass_kg` on top of the chair's sprung mass.
"""
from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, ValidationError, model_validator

from .fields import (BUMP_REAR_DELAY, DEFAULT_DURATION, MAX_DURATION, PAPER_DURATION, PAPER_PHI0, ROAD_CLASSES, SCENARIO,
                     SCENARIOS)
from .request import Request, error, refuse
from .road import RandomRoad, RoadBump, RoadCurb, RoadExcitation, bump_inputs, step_inputs

# The batched kernel's RK4 step, s (batch.py; docs/performance.md): 5 ms on a random road, where every
# metric is within 0.2 % of the accurate simulator; half of it on a sharp edge (step, bump, curb), where
# 5 ms gives peaks and VDV only within 0.7 % and 2.5 ms within 0.2 %.
ROAD_TIME_STEP, SHOCK_TIME_STEP = 5e-3, 2.5e-3
PAPER_MASS = {"random": 50.0, "step": 50.0, "bump": 130.0, "road_bump": 50.0, "curb": 50.0}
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

    # Defaults, bounds and descriptions: fields.SCENARIO (the command line's help reads them too).
    name: str | None = Field(**SCENARIO["name"])
    kind: ScenarioKind = Field(**SCENARIO["kind"])
    road_class: RoadClass | None = Field(**SCENARIO["road_class"])
    phi0: float | None = Field(**SCENARIO["phi0"])
    speed_kmh: float = Field(**SCENARIO["speed_kmh"])
    duration: float | None = Field(**SCENARIO["duration"])
    road_seed: int = Field(**SCENARIO["road_seed"])
    n_sines: int = Field(**SCENARIO["n_sines"])
    bump_start: float = Field(**SCENARIO["bump_start"])
    bump_length: float = Field(**SCENARIO["bump_length"])
    bump_height: float = Field(**SCENARIO["bump_height"])
    step_time: float = Field(**SCENARIO["step_time"])
    step_height: float = Field(**SCENARIO["step_height"])
    pulse_time: float = Field(**SCENARIO["pulse_time"])
    pulse_height: float = Field(**SCENARIO["pulse_height"])
    curb_start: float = Field(**SCENARIO["curb_start"])
    curb_height: float = Field(**SCENARIO["curb_height"])
    user_mass_kg: float = Field(**SCENARIO["user_mass_kg"])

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

    @property
    def time_step(self) -> float:
        """The batched kernel's RK4 step for this scenario, s (ROAD_TIME_STEP or SHOCK_TIME_STEP)."""
        return ROAD_TIME_STEP if self.kind == "random" else SHOCK_TIME_STEP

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
