"""Named load cases: the paper's step, bump and random road, and a bump on the road.

A `Scenario` is a request (request.py): plain, validated data that a user names on the command
line or in a request body; its `excitation()` builds the input functions the simulators read.
"""
from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, model_validator

from .request import Request, refuse
from .road import ROAD_CLASSES, RandomRoad, RoadBump, RoadExcitation, bump_inputs, step_inputs

SCENARIOS: dict[str, str] = {
    "random": "random road of an ISO 8608 spectrum driven at constant speed (paper Tab. 6: Phi_0 = 5e-6, 8 km/h)",
    "step": "rear actuator steps up 5 cm in 10 ms at t = 1.5 s (paper's quarter-car case, m_s = 50 kg)",
    "bump": "2 cm actuator pulse under the front at 0.25 s and the rear at 0.75 s (paper's bump case, m_s = 130 kg)",
    "road_bump": "a cosine bump on a flat road driven at constant speed",
}
DEFAULT_DURATION = {"random": 5.0, "step": 3.0, "bump": 2.0, "road_bump": 3.0}
PAPER_MASS = {"random": 50.0, "step": 50.0, "bump": 130.0, "road_bump": 50.0}
PAPER_PHI0 = 5e-6  # m^2/(rad/m), the paper's Tab. 6 (between ISO classes B and C)


# Literal types of the names above (a name, not a call, inside Literal[] keeps mypy's alias: Any).
SCENARIO_KINDS, ROAD_CLASS_NAMES = tuple(SCENARIOS), tuple(ROAD_CLASSES)
ScenarioKind = Literal[SCENARIO_KINDS]  # type: ignore[valid-type]
RoadClass = Literal[ROAD_CLASS_NAMES]  # type: ignore[valid-type]


def _without_derived_run_time(data: Any) -> Any:
    """A scenario as `as_dict` writes it reads back: its run_time, if it is the one kind and duration give, is dropped.

    Any other run_time stays and is refused as an unknown field: the run time is set by `duration`.
    """
    if isinstance(data, dict) and "run_time" in data:
        duration = data.get("duration")
        derived = duration if duration is not None else DEFAULT_DURATION.get(data.get("kind", "random"))
        if data["run_time"] == derived:
            return {k: v for k, v in data.items() if k != "run_time"}
    return data


class Scenario(Request):
    """A load case. Roads: `road_class` (ISO 8608 mean) or `phi0`, else the paper's Phi_0."""

    kind: ScenarioKind = Field(
        default="random", description="the load case: " + "; ".join(f"{k}: {v}" for k, v in SCENARIOS.items()))
    road_class: RoadClass | None = Field(
        default=None, description="random road: ISO 8608 class A..H, by its mean Phi_0 (give this or phi0, not both)")
    phi0: float | None = Field(
        default=None, gt=0, le=1, description="random road: roughness Phi_0 at 1 rad/m, m^2/(rad/m) "
        f"(unset, and no road_class: the paper's {PAPER_PHI0:g})")
    speed_kmh: float = Field(default=8.0, gt=0, le=60, description="driving speed on a road (random, road_bump), km/h")
    duration: float | None = Field(
        default=None, gt=0, le=600, description="run length, s (unset: the scenario's default, "
        + ", ".join(f"{k} {v:g}" for k, v in DEFAULT_DURATION.items()) + ")")
    road_seed: int = Field(default=0, ge=0, le=2**32 - 1, description="random road: seed of the random phases")
    n_sines: int = Field(default=200, ge=2, le=5000, description="random road: number of sines")
    bump_start: float = Field(default=1.0, ge=0, le=1000, description="road_bump: start of the bump along the road, m")
    bump_length: float = Field(default=0.5, gt=0, le=100, description="road_bump: length of the bump, m")
    bump_height: float = Field(default=0.02, ge=-0.5, le=0.5, description="road_bump: bump height, m (< 0: a dip)")

    @model_validator(mode="before")
    @classmethod
    def _read_run_time(cls, data: Any) -> Any:
        return _without_derived_run_time(data)

    @model_validator(mode="after")
    def _one_road_roughness(self) -> "Scenario":
        if self.road_class is not None and self.phi0 is not None:
            refuse(("phi0",), "give either road_class or phi0, not both", self.phi0)
        return self

    @property
    def run_time(self) -> float:
        """The length of the run, s."""
        return float(self.duration if self.duration is not None else DEFAULT_DURATION[self.kind])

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

    def road(self) -> RandomRoad | RoadBump | None:
        if self.kind == "random":
            return RandomRoad(phi0=self.road_phi0, n_sines=self.n_sines, seed=self.road_seed)
        if self.kind == "road_bump":
            return RoadBump(self.bump_start, self.bump_length, self.bump_height)
        return None

    def excitation(self):
        """The input functions U_f, U_r of this case (see road.py)."""
        if self.kind == "step":
            return step_inputs()
        if self.kind == "bump":
            return bump_inputs()
        return RoadExcitation(self.road(), self.speed)

    def as_dict(self) -> dict:
        """The JSON of the scenario with its run time (which reads back, see _without_derived_run_time)."""
        return self.model_dump(mode="json") | {"run_time": self.run_time}
