"""A scenario kind declared outside wheelchair/, as a new kind is declared: its class is all of it (issue 17).

Rolling up a ramp at constant speed: the road rises by ramp_height over ramp_length, along the cubic
step of MODEL.md §6 that the curb falls along (road.RoadCurb with a negative drop). `declare()` makes
the class, which joins the scenario union; tests/test_declared_kind.py drives it through the science,
the command line and the API, and tests/e2e/test_dashboard_kinds.py through the dashboard's forms, in a
service whose processes declare it at start-up (sitecustomize.py beside this file).
"""
from typing import ClassVar, Literal

from wheelchair.road import RoadCurb
from wheelchair.scenarios import KINDS, OnTheRoad, Scenario, described


def declare() -> type[Scenario]:
    """The ramp kind, declared once per process."""
    if "ramp" in KINDS:
        return KINDS["ramp"]

    class RampScenario(OnTheRoad):
        """rolling up a ramp of ramp_height over ramp_length at constant speed"""

        label_text: ClassVar[str] = "ramp"
        default_duration: ClassVar[float | None] = 4.0

        kind: Literal["ramp"] = described("ramp", "Excitation", "the load case", flag="--scenario")
        ramp_start: float = described(1.0, "Ramp starts at", "distance to the foot of the ramp, m", "m", ge=0, le=100)
        ramp_length: float = described(1.0, "Ramp length", "length of the ramp along the road, m", "m", gt=0, le=20)
        ramp_height: float = described(0.08, "Ramp height", "height the ramp rises by, m", "m", gt=0, le=0.3,
                                       help="e.g. 0.08 over 1 m")

        def road(self) -> RoadCurb:
            return RoadCurb(self.ramp_start, -self.ramp_height, self.ramp_length)

        def title(self) -> str:
            return f"ramp {100 * self.ramp_height:g} cm"

    return RampScenario
