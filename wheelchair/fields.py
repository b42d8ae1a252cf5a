"""The requests' fields as plain data: each field's default, bounds and description, and the names they cite.

The request models (`simulate.SimulationRequest`, `study.StudySpec`) declare a field as its type and
`Field(**TABLE[name])` of the tables below, adding only what needs their own code (a default factory,
a validator); the command line builds its flags' help from the same entries. A scenario's fields are
its kind's class (scenarios.py), which the command line reads from the generated scenario_schema.json.
This module imports neither numpy nor pydantic (0.3 s to import together on the 2-core machine), so
`python -m wheelchair optimise --help` needs only the standard library (docs/performance.md "Start-up").
"""
from __future__ import annotations

from typing import Any

from .parameters import MODELS, USER_MASS

PAPER_DURATION = 5.0  # s: the paper's study
PAPER_PHI0 = 5e-6  # m^2/(rad/m), the paper's Tab. 6 (between ISO classes B and C)
MAX_DURATION = 600.0  # s, a given duration or a road's period
# ISO 8608 class means of Phi_0 at Omega_0 = 1 rad/m, m^2/(rad/m) (MODEL.md §6).
ROAD_CLASSES: dict[str, float] = {c: 4.0 ** i * 1e-6 for i, c in enumerate("ABCDEFGH")}

PRECISIONS = {  # of the batched kernel (docs/performance.md)
    "double": "float64 throughout, the paper preset's numbers bit for bit",
    "single": "the state, the RK4 stages and the samples in float32, the sums and results in float64: about 1.4x "
              "the design-seconds per second of double on AVX-512, within 2e-4 of it for chairs that keep their tyres on "
              "the road",
}
START_OPTIONS = {
    "equilibrium": "static equilibrium in z and gamma with phi = 0 (MODEL.md §5; the rear slip spring is pre-loaded)",
    "rest": "static equilibrium in every coordinate (phi chosen so that the rear slip spring is slack)",
    "zero": "the paper's y = 0 (the rear tyre hangs above the road and the chair drops)",
}


# name: (unit, lower bound, upper bound) of the paper's Tab. 5.
DESIGN_VARIABLES: dict[str, tuple[str, float, float]] = {
    "m_s": ("kg", 46.0, 80.0),
    "m_c": ("kg", 0.9, 3.5),
    "m_ft": ("kg", 2.5, 4.5),
    "m_rt": ("kg", 5.0, 14.0),
    "K_s": ("N/m", 10_000.0, 20_000.0),
    "N_s": ("N s/m", 1_000.0, 2_500.0),
    "c_zf": ("N/m", 90_000.0, 100_000.0),
    "c_zr": ("N/m", 90_000.0, 100_000.0),
}
# More design variables, not in the default set: tyre damping (both models), the pitch model's inertias and
# seat (MODEL.md §12) and the spring's mounts (both models: l_0 follows them, MODEL.md §3), with suggested bounds: 50-300 N s/m spans small solid to pneumatic tyres; k from a
# compact to a long chassis; the seat within a hand's width of S and up to a seat height above it.
EXTRA_VARIABLES: dict[str, tuple[str, float, float]] = {
    "d_zf": ("N s/m", 50.0, 300.0),
    "d_zr": ("N s/m", 50.0, 300.0),
    "k_s": ("m", 0.2, 0.4),
    "k_u": ("m", 0.2, 0.4),
    "user_x": ("m", -0.15, 0.15),
    "user_z": ("m", 0.0, 0.3),
    # the spring's mounts, which set the motion ratio (wheel travel per spring travel, 0.55-1.1 over these
    # bounds; 0.99 for the paper's chair): E along the arm from its joint, D behind and above S
    "e": ("m", 0.15, 0.30),
    "f": ("m", 0.05, 0.25),
    "h": ("m", 0.0, 0.15),
}
# The widest bounds a user may ask for: a physical chair, and a model that stays valid
# (a softer spring or tyre than this sags the chair beyond the geometry of MODEL.md §2).
PHYSICAL_LIMITS: dict[str, tuple[float, float]] = {
    "m_s": (5.0, 300.0), "m_c": (0.1, 20.0), "m_ft": (0.1, 20.0), "m_rt": (0.1, 40.0),
    "K_s": (1_000.0, 200_000.0), "N_s": (0.0, 20_000.0),
    "c_zf": (10_000.0, 1_000_000.0), "c_zr": (10_000.0, 1_000_000.0),
    "d_zf": (0.0, 5_000.0), "d_zr": (0.0, 5_000.0), "k_s": (0.05, 1.0), "k_u": (0.05, 1.0),
    "user_x": (-0.5, 0.5), "user_z": (-0.3, 1.0), "e": (0.05, 0.6), "f": (-0.4, 0.4), "h": (-0.3, 0.4),
}
TERMINATIONS = ("n_gen", "tolerance")
MAX_SCENARIOS, MAX_CONSTRAINTS = 20, 10
PRESET_NAMES = ("paper", "engineering")  # presets.PRESETS, in this order

# Field name -> the keyword arguments of its pydantic `Field` (default, bounds, description); a scenario's
# fields are its kind's class (scenarios.py) and reach the command line through scenario_schema.json.
SIMULATION: dict[str, dict[str, Any]] = {
    "scenario": dict(description="the load case"),
    "overrides": dict(description="parameter name -> value (SI units) replacing the paper's; the scenario's m_s "
                      "unless m_s is given"),
    "user_mass": dict(default=False, description=f"add the paper's user, {USER_MASS:g} kg, to the sprung mass (the "
                      "scenario's user_mass_kg sets any other mass)"),
    "start": dict(default="equilibrium", description="initial state: "
                  + "; ".join(f"{k}: {v}" for k, v in START_OPTIONS.items())),
    "weighted": dict(default=True, description="also compute f1w, the ISO 2631-1 W_k-weighted f1"),
    "model": dict(default="paper", description="the chair's model: " + "; ".join(f"{k}: {v}" for k, v in MODELS.items())),
}

STUDY: dict[str, dict[str, Any]] = {
    "variables": dict(min_length=1, description="design variable -> [lower, upper] in physical units, within its "
                      "physical limits (" + ", ".join(f"{k} [{lo:g}, {hi:g}]" for k, (lo, hi) in PHYSICAL_LIMITS.items())
                      + "); default: all eight at the paper's Tab. 5 bounds"),
    "parameters": dict(description="the chair's fixed parameters, name -> value in SI units, replacing the paper's "
                       "in every scenario (a scenario's overrides and the design variables take precedence); "
                       "unset: the paper's chair"),
    "objectives": dict(min_length=2, max_length=3, description="two or three metrics to minimise, each {metric, "
                       "aggregate} or the text 'metric[:aggregate]', aggregated over the scenarios by mean (the "
                       "default) or max; no metric twice, and f1w (the ISO-weighted f1) replaces f1"),
    "constraints": dict(max_length=MAX_CONSTRAINTS, description="constraints {metric, aggregate, op, limit} or the "
                        "text 'metric[:aggregate]<=limit' (or >=), aggregated over the scenarios by max (the default) "
                        "or mean; the search puts feasible designs first"),
    "scenarios": dict(min_length=1, max_length=MAX_SCENARIOS, description="the load cases every design is evaluated "
                      "on, each with its own user_mass_kg; names unique (unset names are made from kind and load)"),
    "user_mass": dict(default=False, description=f"the paper's shorthand: the user's {USER_MASS:g} kg on board in "
                      "every scenario"),
    "model": dict(default="paper", description="the chair's model: " + "; ".join(f"{k}: {v}" for k, v in MODELS.items())),
    "precision": dict(default="double", description="the batched kernel's arithmetic: "
                      + "; ".join(f"{k}: {v}" for k, v in PRECISIONS.items())),
    "pop_size": dict(default=250, ge=4, le=5000, description="population size (the default is the paper's)"),
    "n_gen": dict(default=400, ge=1, le=10_000, description="generations, the cap with termination=tolerance (the "
                  "default is the paper's)"),
    "seed": dict(default=1, ge=0, le=2**32 - 1, description="seed of the genetic algorithm"),
    "crossover_prob": dict(default=None, ge=0, le=1, description="SBX crossover probability (unset: pymoo's 0.9; the "
                           "paper's is 0.8)"),
    "crossover_eta": dict(default=None, gt=0, le=1000, description="SBX distribution index (unset: pymoo's 15)"),
    "mutation_prob": dict(default=None, ge=0, le=1, description="polynomial mutation probability (unset: pymoo's 0.9)"),
    "mutation_eta": dict(default=None, gt=0, le=1000, description="polynomial mutation distribution index (unset: "
                         "pymoo's 20)"),
    "termination": dict(default="n_gen", description="n_gen: run n_gen generations; tolerance: stop earlier once the "
                        "front moves less than ftol"),
    # 0.05, not the paper's 1e-4: with pymoo's measure 1e-4 (and 0.01) never stopped a paper-scale run
    # (250 x 400) before its 400 generations; 0.05 stopped them after 81-198 generations (seeds 1-3, empty
    # and laden) with a final hypervolume at or above the full run's (docs/studies.md, "Function tolerance")
    "ftol": dict(default=0.05, gt=0, lt=1, description="objective-space tolerance of termination=tolerance (pymoo's "
                 "DefaultMultiObjectiveTermination; 0.05 stops a paper-scale study after about 140 generations)"),
}
