"""Ready studies: the paper's, and an engineer's default (docs/studies.md).

- `paper`: the study of the paper (Tab. 5 bounds, f1, f2, f3 on its road for 5 s, the empty
  chair, 250 x 400, seed 1), exactly as before scenario sets; it reproduces the Tab. 8 of docs/studies.md.
- `engineering`: the motion about the static state instead of the static values that dominate
  f2 and f3 (MODEL.md §11), on the paper's road for one full period, with the chair empty and
  with an 80 kg user, so one design serves both load cases; neither tyre may leave the road for
  more than 2 % of the run, and the spring stays within the rattle space RATTLE_SPACE.
"""
from __future__ import annotations

from .fields import PRESET_NAMES
from .parameters import USER_MASS
from .scenarios import PAPER_DURATION, RandomRoadScenario
from .study import Constraint, Objective, StudySpec

# The spring's deflection about its static length, m, that a design may use on the road
# (travel_peak): the nominal chair's spring is compressed 23 mm (empty) to 29.5 mm (laden) at
# rest, so 25 mm of extension is where it reaches its free length, and 25 mm of compression
# swings the arm to about horizontal; the motion ratio is about 1 (25 mm of spring is 25 mm of
# rear-wheel travel). The nominal chair uses 8.8 mm (empty) and 9.3 mm (laden) over one period
# of the paper's road. docs/studies.md gives the measurements.
RATTLE_SPACE = 0.025
LIFTOFF_LIMIT = 0.02  # fraction of the run a tyre may spend off the road

PAPER = StudySpec(
    objectives=[Objective(metric="f1"), Objective(metric="f2"), Objective(metric="f3")],
    scenarios=[RandomRoadScenario(duration=PAPER_DURATION)],
    user_mass=False, pop_size=250, n_gen=400, seed=1)

ENGINEERING = StudySpec(
    objectives=[Objective(metric="f1w", aggregate="mean"), Objective(metric="f2d", aggregate="max"),
                Objective(metric="travel_rms", aggregate="max")],
    constraints=[Constraint(metric="liftoff_f", aggregate="max", op="<=", limit=LIFTOFF_LIMIT),
                 Constraint(metric="liftoff_r", aggregate="max", op="<=", limit=LIFTOFF_LIMIT),
                 Constraint(metric="travel_peak", aggregate="max", op="<=", limit=RATTLE_SPACE)],
    scenarios=[RandomRoadScenario(), RandomRoadScenario(user_mass_kg=USER_MASS)],
    pop_size=250, n_gen=400, seed=1)

PRESETS: dict[str, StudySpec] = dict(zip(PRESET_NAMES, (PAPER, ENGINEERING), strict=True))  # the CLI reads the names
