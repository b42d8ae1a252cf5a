"""A wheelchair design study: NSGA-II over suspension variables on one scenario.

This binds the generic optimiser (optimise.py) to the chair: a `StudySpec` names
the design variables and bounds (MODEL.md §8), the objectives, the scenario and
the GA settings; `run_study` evaluates whole populations with the batched
integrator on a road tabulated once, and returns the front with the decision
support of MODEL.md §9. The workers, the API and the CLI all call `run_study`.
"""
from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import AfterValidator, Field, field_validator

from . import decision, model
from .batch import BatchEvaluator
from .objectives import OBJECTIVES
from .optimise import OptimisationResult, optimise
from .parameters import INDEX, USER_MASS
from .request import Request, error, refuse
from .scenarios import Scenario
from .simulate import scenario_parameters

__all__ = ["DESIGN_VARIABLES", "OBJECTIVES", "PHYSICAL_LIMITS", "StudySpec", "StudyResult", "run_study"]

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
# The widest bounds a user may ask for: a physical chair, and a model that stays valid
# (a softer spring or tyre than this sags the chair beyond the geometry of MODEL.md §2).
PHYSICAL_LIMITS: dict[str, tuple[float, float]] = {
    "m_s": (5.0, 300.0), "m_c": (0.1, 20.0), "m_ft": (0.1, 20.0), "m_rt": (0.1, 40.0),
    "K_s": (1_000.0, 200_000.0), "N_s": (0.0, 20_000.0),
    "c_zf": (10_000.0, 1_000_000.0), "c_zr": (10_000.0, 1_000_000.0),
}
TERMINATIONS = ("n_gen", "tolerance")

VARIABLE_NAMES, OBJECTIVE_NAMES = tuple(DESIGN_VARIABLES), tuple(OBJECTIVES)
VariableName = Literal[VARIABLE_NAMES]  # type: ignore[valid-type]
ObjectiveName = Literal[OBJECTIVE_NAMES]  # type: ignore[valid-type]
Termination = Literal[TERMINATIONS]  # type: ignore[valid-type]


def _lower_below_upper(bounds: tuple[float, float]) -> tuple[float, float]:
    lb, ub = bounds
    if not lb < ub:
        raise error(f"lower bound {lb:g} must be below upper bound {ub:g}")
    return bounds


Bounds = Annotated[tuple[float, float], AfterValidator(_lower_below_upper)]


def _default_variables() -> dict[str, tuple[float, float]]:
    return {name: (lb, ub) for name, (_, lb, ub) in DESIGN_VARIABLES.items()}


class StudySpec(Request):
    """Everything that defines a study: design variables and bounds, objectives, scenario, GA settings.

    GA settings left None take pymoo's defaults (see optimise.py for their relation
    to the paper's gamultiobj settings). `model_dump(mode="json")` (alias `to_dict`) is
    the JSON a service stores; `model_validate` (alias `from_dict`) reads it back.
    """

    variables: dict[VariableName, Bounds] = Field(
        default_factory=_default_variables, min_length=1,
        description="design variable -> [lower, upper] in physical units, within its physical limits ("
        + ", ".join(f"{k} [{lo:g}, {hi:g}]" for k, (lo, hi) in PHYSICAL_LIMITS.items())
        + "); default: all eight at the paper's Tab. 5 bounds")
    objectives: tuple[ObjectiveName, ...] = Field(
        default=("f1", "f2", "f3"), min_length=2, max_length=3,
        description="two or three different objectives to minimise (f1w, the ISO-weighted f1, replaces f1)")
    scenario: Scenario = Field(default_factory=Scenario, description="the load case every design is evaluated on")
    user_mass: bool = Field(default=False, description=f"add the user's {USER_MASS:g} kg to each design's sprung mass")
    pop_size: int = Field(default=250, ge=4, le=5000, description="population size (the default is the paper's)")
    n_gen: int = Field(default=400, ge=1, le=10_000,
                       description="generations, the cap with termination=tolerance (the default is the paper's)")
    seed: int = Field(default=1, ge=0, le=2**32 - 1, description="seed of the genetic algorithm")
    crossover_prob: float | None = Field(
        default=None, ge=0, le=1, description="SBX crossover probability (unset: pymoo's 0.9; the paper's is 0.8)")
    crossover_eta: float | None = Field(
        default=None, gt=0, le=1000, description="SBX distribution index (unset: pymoo's 15)")
    mutation_prob: float | None = Field(
        default=None, ge=0, le=1, description="polynomial mutation probability (unset: pymoo's 0.9)")
    mutation_eta: float | None = Field(
        default=None, gt=0, le=1000, description="polynomial mutation distribution index (unset: pymoo's 20)")
    termination: Termination = Field(
        default="n_gen", description="n_gen: run n_gen generations; tolerance: stop earlier once the front moves "
        "less than ftol")
    ftol: float = Field(
        default=1e-4, gt=0, lt=1, description="objective-space tolerance of termination=tolerance (pymoo's)")

    @field_validator("variables")
    @classmethod
    def _within_physical_limits(cls, variables: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
        for name, (lb, ub) in variables.items():
            low, high = PHYSICAL_LIMITS[name]
            if lb < low or ub > high:
                refuse((name,), f"bounds must lie within the physical limits [{low:g}, {high:g}]", [lb, ub])
        return variables

    @field_validator("objectives")
    @classmethod
    def _different_objectives(cls, names: tuple[str, ...]) -> tuple[str, ...]:
        if len(set(names)) != len(names):
            raise error("choose two or three different objectives")
        if "f1" in names and "f1w" in names:
            raise error("f1w is the ISO-weighted alternative to f1: choose one of them")
        return names

    @property
    def names(self) -> list[str]:
        return list(self.variables)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lb, ub = zip(*self.variables.values())
        return np.array(lb), np.array(ub)

    def to_dict(self) -> dict:
        """The stored JSON: {"variables": {name: [lb, ub]}, "objectives": [...], "scenario": {...}, ...}."""
        return self.model_dump(mode="json")

    @classmethod
    def from_dict(cls, d: dict) -> "StudySpec":
        """The inverse of to_dict (a scenario with its run_time reads too)."""
        return cls.model_validate(d)


class StudyProblem:
    """Maps design-variable rows (physical units) to objective rows with the batched evaluator."""

    def __init__(self, spec: StudySpec):
        self.spec = spec
        self.base = scenario_parameters(spec.scenario)
        self.base_vector = model.vector(self.base)
        self.columns = [INDEX[name] for name in spec.names]
        scenario = spec.scenario
        self.evaluator = BatchEvaluator(scenario.excitation(), scenario.run_time, max_wheelbase=self.base.d2 + self.base.d)
        self.weighted = "f1w" in spec.objectives

    def parameter_vectors(self, X: np.ndarray) -> np.ndarray:
        """One model.vector row per design; the user's mass rides on top of the design's m_s."""
        P = np.tile(self.base_vector, (len(X), 1))
        P[:, self.columns] = X
        if self.spec.user_mass:
            P[:, INDEX["m_s"]] += USER_MASS
        return P  # l_0 is geometry only, so the base value holds for every design

    def __call__(self, X: np.ndarray) -> np.ndarray:
        result = self.evaluator.evaluate(self.parameter_vectors(np.atleast_2d(X)), weighted=self.weighted)
        return result.matrix(self.spec.objectives)


@dataclass
class StudyResult:
    """The front of a study and the figures that help choose on it."""

    spec: StudySpec
    run: OptimisationResult

    def to_dict(self, norm: str = "2") -> dict:
        """JSON-ready: X (physical), F, level-diagram norms, compromise, best per objective, knees, Tab. 8."""
        X, F, names, objectives = self.run.X, self.run.F, self.spec.names, list(self.spec.objectives)
        out = {"variables": names, "objectives": objectives, "X": X.tolist(), "F": F.tolist(),
               "hypervolume": list(self.run.hypervolume),
               "ref_point": None if self.run.ref_point is None else list(map(float, self.run.ref_point)),
               "n_gen": self.run.n_gen, "n_eval": self.run.n_eval, "stopped": self.run.stopped}
        if len(F) == 0:
            return out | {"norms": {}, "compromise": None, "best": {}, "knees": [], "table": None}

        def design(i):
            return {"index": int(i), "x": dict(zip(names, map(float, X[i]))), "f": dict(zip(objectives, map(float, F[i])))}

        return out | {
            "norms": {k: v.tolist() for k, v in decision.level_norms(F, objectives).items()},
            "norm": norm,
            "compromise": design(decision.compromise(F, objectives, norm)),
            "best": {name: design(i) for name, i in zip(objectives, decision.best_per_objective(F))},
            "knees": decision.knees(F),
            "table": decision.tradeoff_table(X, F, names, objectives, norm),
        }

    def to_csv(self) -> str:
        """One row per solution: the variables (physical units), then the objectives."""
        buffer = io.StringIO()
        writer = csv.writer(buffer)
        writer.writerow(self.spec.names + list(self.spec.objectives))
        for x, f in zip(self.run.X, self.run.F):
            writer.writerow([repr(float(v)) for v in (*x, *f)])
        return buffer.getvalue()


def run_study(spec: StudySpec, progress=None, checkpoint=None, resume: bytes | None = None,
              should_stop=None, checkpoint_interval: float = 0.0) -> StudyResult:
    """Run (or resume) a study; the callbacks are those of optimise.optimise."""
    problem = StudyProblem(spec)
    xl, xu = spec.bounds
    run = optimise(problem, xl, xu, len(spec.objectives), pop_size=spec.pop_size, n_gen=spec.n_gen, seed=spec.seed,
                   crossover_prob=spec.crossover_prob, crossover_eta=spec.crossover_eta,
                   mutation_prob=spec.mutation_prob, mutation_eta=spec.mutation_eta,
                   termination=spec.termination, ftol=spec.ftol, progress=progress,
                   checkpoint=checkpoint, checkpoint_interval=checkpoint_interval, resume=resume,
                   should_stop=should_stop)
    return StudyResult(spec, run)
