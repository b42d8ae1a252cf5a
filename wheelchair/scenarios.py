"""Named load cases: the paper's step, bump and random road, and a bump on the road.

A `Scenario` is plain, validated data (what a user or a request names); its
`excitation()` builds the input functions the simulators read.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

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


class ScenarioError(ValueError):
    """An invalid scenario setting; `name` is the field, `reason` says why."""

    def __init__(self, name: str, reason: str):
        super().__init__(f"{name}: {reason}")
        self.name, self.reason = name, reason


@dataclass(frozen=True)
class Scenario:
    """A load case. Roads: `road_class` (ISO 8608 mean) or `phi0`, else the paper's Phi_0.

    duration None means the scenario's default (step 3 s, bump 2 s, random 5 s).
    bump_start, bump_length, bump_height (m) shape the road bump.
    """

    kind: str = "random"
    road_class: str | None = None
    phi0: float | None = None
    speed_kmh: float = 8.0
    duration: float | None = None
    road_seed: int = 0
    n_sines: int = 200
    bump_start: float = 1.0
    bump_length: float = 0.5
    bump_height: float = 0.02

    def __post_init__(self):
        if self.kind not in SCENARIOS:
            raise ScenarioError("kind", f"unknown scenario {self.kind!r}; choose from {', '.join(SCENARIOS)}")
        if self.road_class is not None and self.road_class not in ROAD_CLASSES:
            raise ScenarioError("road_class", f"unknown ISO 8608 class {self.road_class!r}; choose from A to H")
        if self.road_class is not None and self.phi0 is not None:
            raise ScenarioError("phi0", "give either road_class or phi0, not both")
        for name in ("phi0", "speed_kmh", "duration", "bump_length"):
            self._positive(name)
        for name in ("bump_start", "bump_height"):
            if not math.isfinite(getattr(self, name)):
                raise ScenarioError(name, "must be a finite number")
        for name, low in (("road_seed", 0), ("n_sines", 2)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ScenarioError(name, f"must be an integer >= {low}, got {value!r}")

    def _positive(self, name: str) -> None:
        value = getattr(self, name)
        if value is None and name in ("phi0", "duration"):
            return
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise ScenarioError(name, f"must be a finite number > 0, got {value!r}")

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
        return dataclasses.asdict(self) | {"run_time": self.run_time}
