"""Ready studies: the paper's, and a chair designer's (docs/studies.md).

- `paper`: the study of the paper (Tab. 5 bounds, f1, f2, f3 on its road for 5 s, the empty
  chair, 250 x 400, seed 1), exactly as before scenario sets; it reproduces the Tab. 8 of docs/studies.md.
- `engineering`: a designer's study on the pitch model (MODEL.md §12): the variables a designer
  chooses (spring, damper, tyres and the spring's mounts), the chair's masses and inertias fixed at
  consistent component values, and a load-case matrix (empty and laden, walking pace and top speed,
  ISO 8608 classes B and C, a curb descent) with a constraint per load case where it applies. The
  README and docs/studies.md give the reason for each choice.
"""
from __future__ import annotations

from .fields import PRESET_NAMES
from .parameters import USER_MASS
from .scenarios import PAPER_DURATION, CurbScenario, RandomRoadScenario
from .study import Constraint, Objective, StudySpec

# The spring's deflection about its static length, m, that a design may use in any load case
# (travel_peak): 25 mm either way, as on the paper's chair (its spring is compressed 23-30 mm at
# rest, so 25 mm of extension reaches its free length, and 25 mm of compression swings the arm to
# about horizontal). docs/studies.md gives the measurements.
RATTLE_SPACE = 0.025
LIFTOFF_LIMIT = 0.02  # fraction of the run a tyre may spend off the road
STATIC_PITCH_LIMIT = 0.035  # rad (2°): how far the chair may sit tipped at rest, empty or laden

# The designer's chair (SI): the paper's masses, with inertias that fit them (the paper's Θ_c = 0.6 kg m²
# on a 2 kg arm is a 0.55 m radius of gyration): the arm's Θ_c = m_c k² with k = 8 cm; the wheels' spin
# inertias at the top of what such wheels have (a 200 mm caster wheel 0.006-0.02, an 8 kg hub-motor wheel
# 0.06-0.12 kg m²), as lower ones make the tyres' slip mode too stiff for the kernel's 5 ms step
# (docs/studies.md gives what that costs); tyre damping 150 N s/m, the middle of small solid to pneumatic
# tyres; the user seated 5 cm behind and 15 cm above S.
DESIGNER_CHAIR = {"theta_c": 0.013, "theta_rt": 0.12, "theta_ft": 0.05, "d_zf": 150.0, "d_zr": 150.0,
                  "user_x": -0.05, "user_z": 0.15}
# What a designer chooses, over what can be bought or built: a coil-over spring and damper (damping ratio
# about 0.1 to 0.8 laden; a stronger damper is beyond the kernel's 5 ms step on the 10 kg arm), tyres from
# pneumatic to solid (60-200 kN/m), and the spring's mounts (the motion ratio, 0.55-1.1).
DESIGNER_VARIABLES = {"K_s": (15_000.0, 60_000.0), "N_s": (500.0, 3_000.0), "c_zf": (60_000.0, 200_000.0),
                      "c_zr": (60_000.0, 200_000.0), "e": (0.15, 0.30), "f": (0.05, 0.25), "h": (0.0, 0.15)}
WALKING_PACE, TOP_SPEED = 4.0, 10.0  # km/h
BAND_HZ = (0.5, 20.0)  # the road's band at every speed: the body modes up to the seat's comfort band


def _load_cases() -> list:
    """Empty and laden x walking pace and top speed x ISO classes B and C, then a 5 cm curb, empty and laden."""
    cases: list = []
    for mass in (0.0, USER_MASS):
        load = f", {mass:g} kg" if mass else ""
        cases += [RandomRoadScenario(name=f"class {c}, {speed:g} km/h{load}", road_class=c, speed_kmh=speed,
                                     band_hz=BAND_HZ, user_mass_kg=mass)
                  for speed in (WALKING_PACE, TOP_SPEED) for c in ("B", "C")]
        cases.append(CurbScenario(name=f"curb 5 cm{load}", curb_height=0.05, speed_kmh=WALKING_PACE,
                                  user_mass_kg=mass))
    return cases


DESIGNER_CASES = _load_cases()
ROADS = [s.name for s in DESIGNER_CASES if s.kind == "random"]
# The caster leaves a class C road at top speed whatever its suspension (it is on the chassis): its
# lift-off is held on the other roads, and class C at top speed counts through the objectives.
HOLDING_ROADS = [name for name in ROADS if not name.startswith(f"class C, {TOP_SPEED:g}")]

PAPER = StudySpec(
    objectives=[Objective(metric="f1"), Objective(metric="f2"), Objective(metric="f3")],
    scenarios=[RandomRoadScenario(duration=PAPER_DURATION)],
    user_mass=False, pop_size=250, n_gen=400, seed=1)

ENGINEERING = StudySpec(
    model="pitch", parameters=DESIGNER_CHAIR, variables=DESIGNER_VARIABLES, scenarios=DESIGNER_CASES,
    objectives=[Objective(metric="f1w", aggregate="mean"), Objective(metric="f2d", aggregate="max"),
                Objective(metric="travel_rms", aggregate="max")],
    constraints=[Constraint(metric="liftoff_f", limit=LIFTOFF_LIMIT, scenarios=HOLDING_ROADS),
                 Constraint(metric="liftoff_r", limit=LIFTOFF_LIMIT, scenarios=ROADS),
                 Constraint(metric="travel_peak", limit=RATTLE_SPACE),
                 Constraint(metric="static_pitch", limit=STATIC_PITCH_LIMIT)],
    pop_size=100, n_gen=150, seed=1)

PRESETS: dict[str, StudySpec] = dict(zip(PRESET_NAMES, (PAPER, ENGINEERING), strict=True))  # the CLI reads the names
