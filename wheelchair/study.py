"""A wheelchair design study: NSGA-II over suspension variables on one scenario.

This binds the generic optimiser (optimise.py) to the chair: a `StudySpec` names
the design variables and bounds (MODEL.md §8), the objectives, the scenario and
the GA settings; `run_study` evaluates whole populations with the batched
integrator on a road tabulated once, and returns the front with the decision
support of MODEL.md §9. The workers, the API and the CLI all call `run_study`.
"""
from __future__ import annotations

import csv
import dataclasses
import io
import math
from dataclasses import dataclass, field

import numpy as np

from . import decision, model
from .batch import BatchEvaluator
from .objectives import OBJECTIVES
from .optimise import OptimisationResult, optimise
from .parameters import INDEX, USER_MASS
from .scenarios import Scenario
from .simulate import scenario_parameters

__all__ = ["DESIGN_VARIABLES", "OBJECTIVES", "PHYSICAL_LIMITS", "StudyError", "StudySpec", "StudyResult", "run_study"]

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


class StudyError(ValueError):
    """An invalid study setting; `name` is the field, `reason` says why."""

    def __init__(self, name: str, reason: str):
        super().__init__(f"{name}: {reason}")
        self.name, self.reason = name, reason


def _default_variables() -> dict[str, tuple[float, float]]:
    return {name: (lb, ub) for name, (_, lb, ub) in DESIGN_VARIABLES.items()}


@dataclass(frozen=True)
class StudySpec:
    """Everything that defines a study; validated on construction, JSON round trip by to_dict/from_dict.

    GA settings left None take pymoo's defaults (see optimise.py for their relation
    to the paper's gamultiobj settings).
    """

    variables: dict[str, tuple[float, float]] = field(default_factory=_default_variables)
    objectives: tuple[str, ...] = ("f1", "f2", "f3")
    scenario: Scenario = field(default_factory=Scenario)
    user_mass: bool = False
    pop_size: int = 250
    n_gen: int = 400
    seed: int = 1
    crossover_prob: float | None = None
    crossover_eta: float | None = None
    mutation_prob: float | None = None
    mutation_eta: float | None = None
    termination: str = "n_gen"
    ftol: float = 1e-4

    def __post_init__(self):
        object.__setattr__(self, "variables", {k: (float(lb), float(ub)) for k, (lb, ub) in self._checked_variables()})
        object.__setattr__(self, "objectives", tuple(self.objectives))
        self._check_objectives()
        if not isinstance(self.scenario, Scenario):
            raise StudyError("scenario", "must be a Scenario")
        for name, low in (("pop_size", 4), ("n_gen", 1), ("seed", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise StudyError(name, f"must be an integer >= {low}, got {value!r}")
        for name in ("crossover_prob", "mutation_prob"):
            self._check_number(name, 0.0, 1.0, optional=True)
        for name in ("crossover_eta", "mutation_eta", "ftol"):
            self._check_number(name, 0.0, math.inf, optional=name != "ftol", open_low=True)
        if self.termination not in TERMINATIONS:
            raise StudyError("termination", f"must be one of {', '.join(TERMINATIONS)}, got {self.termination!r}")
        if not isinstance(self.user_mass, bool):
            raise StudyError("user_mass", "must be true or false")

    def _checked_variables(self):
        if not self.variables:
            raise StudyError("variables", "choose at least one design variable")
        for name, bounds in self.variables.items():
            if name not in DESIGN_VARIABLES:
                raise StudyError(f"variables.{name}", f"unknown design variable; choose from {', '.join(DESIGN_VARIABLES)}")
            try:
                lb, ub = (float(v) for v in bounds)
            except (TypeError, ValueError):
                raise StudyError(f"variables.{name}", "bounds must be two numbers [lower, upper]") from None
            low, high = PHYSICAL_LIMITS[name]
            if not (math.isfinite(lb) and math.isfinite(ub)):
                raise StudyError(f"variables.{name}", "bounds must be finite")
            if not lb < ub:
                raise StudyError(f"variables.{name}", f"lower bound {lb:g} must be below upper bound {ub:g}")
            if lb < low or ub > high:
                raise StudyError(f"variables.{name}", f"bounds must lie within the physical limits [{low:g}, {high:g}]")
            yield name, (lb, ub)

    def _check_objectives(self):
        names = self.objectives
        unknown = [n for n in names if n not in OBJECTIVES]
        if unknown:
            raise StudyError("objectives", f"unknown objective {unknown[0]!r}; choose from {', '.join(OBJECTIVES)}")
        if len(set(names)) != len(names) or not 2 <= len(names) <= 3:
            raise StudyError("objectives", "choose two or three different objectives")
        if "f1" in names and "f1w" in names:
            raise StudyError("objectives", "f1w is the ISO-weighted alternative to f1: choose one of them")

    def _check_number(self, name, low, high, optional=False, open_low=False):
        value = getattr(self, name)
        if value is None and optional:
            return
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if not ok or value > high or value < low or (open_low and value <= low):
            bounds = f"({low:g}, {high:g}]" if open_low else f"[{low:g}, {high:g}]"
            raise StudyError(name, f"must be a number in {bounds}, got {value!r}")

    @property
    def names(self) -> list[str]:
        return list(self.variables)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lb, ub = zip(*self.variables.values())
        return np.array(lb), np.array(ub)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["variables"] = {k: list(v) for k, v in self.variables.items()}
        d["objectives"] = list(self.objectives)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "StudySpec":
        d = dict(d)
        if isinstance(d.get("scenario"), dict):
            scenario = {k: v for k, v in d["scenario"].items() if k != "run_time"}
            d["scenario"] = Scenario(**scenario)
        if "variables" in d:
            d["variables"] = {k: tuple(v) for k, v in d["variables"].items()}
        return cls(**d)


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
