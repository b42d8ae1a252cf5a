"""Given designs on a scenario set: every metric per design per scenario, their sensitivity and robustness.

An `EvaluationRequest` names designs (parameter values, as `--set` gives them; an empty design is
the paper's chair), the model to run them in (`paper` or `pitch`) and the scenarios to run them in: a list, or a `RobustnessMatrix` of road seeds,
ISO 8608 classes, speeds, loads and curbs that expands to one. Every design in every scenario is one
row of a single call of the batched kernel, so a matrix of tens of scenarios takes about a second.

The **sensitivity** of a design is the elasticity d ln metric / d ln variable of every metric, in each
scenario and of the metric's mean over the scenarios, by central differences at ±`step` (relative):
an elasticity of 1 means the metric grows by 1 % when the variable does. A variable whose elasticity
stays below `FLAT` for every metric of `flat_metrics` is a **flat direction**: the design can move
along it without changing what the study measures.
"""
from __future__ import annotations

import itertools
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import Field, ValidationError, model_validator

from . import model, pitch_model
from .fields import ROAD_CLASSES
from .metrics import METRICS, aggregate
from .parameters import INDEX, ParameterError, Parameters
from .request import Request, refuse
from .scenarios import AnyScenario, CurbScenario, RandomRoadScenario, RoadClass, Scenario
from .simulate import SIMULATION, ModelName, ParameterName, lacking, lacks_message, scenario_parameters

MAX_DESIGNS = 50
MAX_EVALUATION_SCENARIOS = 200
MAX_RUNS = 5_000  # designs x (1 + 2 x sensitivity variables) x scenarios: about 10 s of the kernel
FLAT = 0.05  # |d ln metric / d ln variable| below this for every metric of interest: a flat direction
DEFAULT_FLAT_METRICS = ("f1w", "f2d", "travel_rms")



# a scenario's field -> the matrix's list it comes from
_MATRIX_FIELD = {"speed_kmh": "speeds_kmh", "user_mass_kg": "user_masses_kg", "curb_height": "curb_heights",
                 "duration": "duration", "road_seed": "road_seeds", "road_class": "road_classes", "band_hz": "band_hz"}


class RobustnessMatrix(Request):
    """Scenarios every combination of which a design is run in: random roads and curb descents."""

    road_seeds: list[int] = Field(default=[1, 2, 3, 4], max_length=20, description="random roads' phase seeds")
    road_classes: list[RoadClass] = Field(default=["B", "C", "D"], max_length=len(ROAD_CLASSES),  # type: ignore[valid-type]
                                          description="ISO 8608 classes of the random roads")
    speeds_kmh: list[float] = Field(default=[4.0, 12.0], min_length=1, max_length=6, description="driving speeds, km/h")
    user_masses_kg: list[float] = Field(default=[0.0, 80.0], min_length=1, max_length=4,
                                        description="users on board, kg (0: the empty chair)")
    curb_heights: list[float] = Field(default=[0.05, 0.10], max_length=4, description="curb descents, m")
    duration: float | None = Field(default=None, gt=0, le=60, description="each road's run length, s (unset: one "
                                   "period of its sum of sines)")
    band_hz: tuple[float, float] | None = Field(default=None, description="the roads' band in Hz at their speed, "
                                                "[low, high] (unset: the paper's Tab. 6 band in rad/m)")

    @model_validator(mode="after")
    def _valid_scenarios(self) -> "RobustnessMatrix":
        """Each combination must be a valid scenario: its error lands at the list it came from."""
        try:
            self.scenarios()
        except ValidationError as err:
            first = err.errors()[0]
            field = _MATRIX_FIELD.get(str(first["loc"][-1]) if first["loc"] else "", "road_classes")
            refuse((field,), first["msg"], getattr(self, field))
        return self

    def scenarios(self) -> list[Scenario]:
        """The matrix as named scenarios (roads first, then curbs)."""
        roads = itertools.product(self.road_classes, self.speeds_kmh, self.user_masses_kg, self.road_seeds)
        curbs = itertools.product(self.curb_heights, self.speeds_kmh, self.user_masses_kg)
        return ([RandomRoadScenario(road_class=c, speed_kmh=v, user_mass_kg=m, road_seed=seed, duration=self.duration,
                                    band_hz=self.band_hz, name=f"class {c}, {v:g} km/h, {m:g} kg, seed {seed}")
                 for c, v, m, seed in roads]
                + [CurbScenario(curb_height=h, speed_kmh=v, user_mass_kg=m,
                                name=f"curb {100 * h:g} cm, {v:g} km/h, {m:g} kg") for h, v, m in curbs])


class EvaluationRequest(Request):
    """Designs to evaluate, the scenarios to run them in, and the variables to differentiate."""

    designs: list[dict[ParameterName, float]] = Field(default=[{}], min_length=1, max_length=MAX_DESIGNS,
                                                      description="each design's parameter values by name (SI "
                                                      "units, as --set); {} is the paper's chair")
    scenarios: list[AnyScenario] | None = Field(default=None, min_length=1, max_length=MAX_EVALUATION_SCENARIOS,
                                             description="the scenarios (give these or a matrix)")
    matrix: RobustnessMatrix | None = Field(default=None, description="a robustness matrix of scenarios")
    model: ModelName = Field(**SIMULATION["model"])
    sensitivity: list[ParameterName] = Field(default=[], max_length=len(INDEX),
                                             description="variables of which every metric's elasticity is computed")
    step: float = Field(default=0.05, gt=0, le=0.25, description="relative step of the central differences")
    flat_metrics: list[str] = Field(default=list(DEFAULT_FLAT_METRICS), min_length=1,
                                    description="metrics a flat direction leaves unchanged")

    @model_validator(mode="after")
    def _scenarios_or_matrix(self) -> "EvaluationRequest":
        if (self.scenarios is None) == (self.matrix is None):
            refuse(("scenarios",), "give either scenarios or a matrix", self.scenarios)
        if len(self.cases) > MAX_EVALUATION_SCENARIOS:
            refuse(("matrix",), f"the matrix makes {len(self.cases)} scenarios, more than {MAX_EVALUATION_SCENARIOS}",
                   None)
        names = [s.label() if s.name is None else s.name for s in self.cases]
        if len(set(names)) < len(names):
            refuse(("scenarios",), "scenario names must be unique", names)
        return self

    @model_validator(mode="after")
    def _valid_designs(self) -> "EvaluationRequest":
        for i, design in enumerate(self.designs):
            try:
                Parameters().replace(**design)
            except ParameterError as err:
                refuse(("designs", i, err.name), err.reason, design.get(err.name))
            name = lacking(self.model, design)
            if name is not None:
                refuse(("designs", i, name), lacks_message(self.model, name), design[name])
            damper = next((n for n in ("d_zf", "d_zr") if design.get(n, 0.0) != 0.0), None)
            if self.model == "paper" and damper is not None:  # as a study: batch._undamped_tyre
                refuse(("designs", i, damper), "the paper model's kernel runs the paper's undamped tyres: choose "
                       "model pitch for tyre damping", design[damper])
        name = lacking(self.model, self.sensitivity)
        if name is not None:
            refuse(("sensitivity",), lacks_message(self.model, name), name)
        for name in self.flat_metrics:
            if name not in METRICS:
                refuse(("flat_metrics",), f"unknown metric {name!r}; known: {', '.join(METRICS)}", name)
        runs = len(self.designs) * (1 + 2 * len(self.sensitivity)) * len(self.cases)
        if runs > MAX_RUNS:
            refuse(("designs",), f"{runs} runs (designs x (1 + 2 x sensitivity variables) x scenarios), more than "
                   f"{MAX_RUNS}", len(self.designs))
        return self

    @property
    def cases(self) -> list[Scenario]:
        return self.scenarios if self.scenarios is not None else self.matrix.scenarios()  # type: ignore[union-attr]

    @property
    def scenario_names(self) -> list[str]:
        return [s.label() if s.name is None else s.name for s in self.cases]


@dataclass
class Evaluation:
    """`values[metric]` (n_scenarios, n_designs); `elasticity[metric]` (n_scenarios + 1, n_designs, n_vars), the
    last row that of the metric's mean over the scenarios; d ln|metric| (sag is negative), NaN where a metric
    is 0 (no lift-off) or a run diverged."""

    request: EvaluationRequest
    values: dict[str, np.ndarray]
    elasticity: dict[str, np.ndarray]

    def flat_directions(self) -> list[list[str]]:
        """Per design, the sensitivity variables that change no metric of `flat_metrics` by more than FLAT."""
        variables = self.request.sensitivity
        if not variables:
            return [[] for _ in self.request.designs]
        stacked = np.stack([np.abs(self.elasticity[m]) for m in self.request.flat_metrics])  # (m, cases+1, d, v)
        largest = np.nanmax(np.where(np.isfinite(stacked), stacked, -1.0), axis=(0, 1))
        return [[v for v, e in zip(variables, row) if 0 <= e < FLAT] for row in largest]

    def diverged(self) -> list[list[str]]:
        """Per design, the scenarios where the kernel's run diverged (every metric NaN but the static ones)."""
        failed = ~np.isfinite(self.values["f1"])
        return [[n for n, bad in zip(self.request.scenario_names, failed[:, d]) if bad]
                for d in range(len(self.request.designs))]

    def summary(self) -> dict[str, dict[str, list[float | None]]]:
        """Each metric's mean, standard deviation (n - 1), minimum and maximum over the scenarios that ran to
        the end (`diverged` names the others), per design."""
        def stats(v):
            with np.errstate(invalid="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # a design that diverged everywhere: None
                std = np.nanstd(v, axis=0, ddof=1) if len(v) > 1 else np.zeros(v.shape[1])
                return {"mean": np.nanmean(v, axis=0), "std": std, "min": np.nanmin(v, axis=0),
                        "max": np.nanmax(v, axis=0)}
        return {m: {k: _finite(s) for k, s in stats(v).items()} for m, v in self.values.items()}

    def to_dict(self) -> dict:
        """JSON-ready: the scenarios, every metric per scenario per design, the summary, the sensitivity."""
        names, variables = self.request.scenario_names, self.request.sensitivity
        out: dict[str, Any] = {"model": self.request.model, "designs": self.request.designs,
               "diverged": self.diverged(),
               "scenarios": [s.as_dict() | {"name": n} for s, n in zip(self.request.cases, names)],
               "metrics": {n: {m: _finite(v[c]) for m, v in self.values.items()} for c, n in enumerate(names)},
               "summary": self.summary(), "sensitivity": None, "flat_directions": None}
        if variables:
            rows = [*names, "mean"]
            out["sensitivity"] = {"variables": variables, "step": self.request.step,
                                  "elasticity": [{row: {m: dict(zip(variables, _finite(e[r, d])))
                                                        for m, e in self.elasticity.items()}
                                                  for r, row in enumerate(rows)}
                                                 for d in range(len(self.request.designs))]}
            out["flat_directions"] = self.flat_directions()
        return out


def _finite(values) -> list[float | None]:
    return [float(v) if np.isfinite(v) else None for v in np.asarray(values, dtype=float).ravel()]


def _perturbed(design: dict[str, float], variables: list[str], step: float) -> list[dict[str, float]]:
    """The design, then each variable at (1 - step) and (1 + step) of its value."""
    base = Parameters().replace(**design).as_dict()
    out = [dict(design)]
    for name in variables:
        out += [dict(design) | {name: base[name] * (1 + sign * step)} for sign in (-1, 1)]
    return out


def parameter_rows(scenarios: list[Scenario], designs: list[dict[str, float]], model_name: str = "paper"
                   ) -> np.ndarray:
    """(n_scenarios, n_designs, n_vector): each design in each scenario's chair, the scenario's user on board."""
    vector = pitch_model.vector if model_name == "pitch" else model.vector
    return np.array([[vector(scenario_parameters(scenario, design, model_name=model_name)) for design in designs]
                     for scenario in scenarios])


def evaluate(request: EvaluationRequest) -> Evaluation:
    """Run every design (and its perturbations) in every scenario in one kernel call."""
    from .batch import CaseEvaluator  # numba: imported where it runs (start-up time)
    from .study import kernel_time_step

    scenarios, variables, h = request.cases, request.sensitivity, request.step
    designs = [p for design in request.designs for p in _perturbed(design, variables, h)]
    per_design = 1 + 2 * len(variables)
    wheelbase = max(Parameters().replace(**d).d2 + Parameters().replace(**d).d for d in designs)
    evaluator = CaseEvaluator([(s.excitation(), s.run_time) for s in scenarios],
                              [kernel_time_step(s, request.model) for s in scenarios], max_wheelbase=wheelbase,
                              weighted=True, model_name=request.model)
    computed = evaluator.evaluate_cases(parameter_rows(scenarios, designs, request.model))
    values = {m: v[:, ::per_design] for m, v in computed.items()}
    elasticity = {m: _elasticities(v, len(request.designs), len(variables), h) for m, v in computed.items()}
    return Evaluation(request, values, elasticity)


def _elasticities(v: np.ndarray, n_designs: int, n_vars: int, h: float) -> np.ndarray:
    """(n_scenarios + 1, n_designs, n_vars) central-difference elasticities from v (n_scenarios, designs x rows)."""
    v = np.vstack([v, aggregate(v, "mean")[None, :]]).reshape(len(v) + 1, n_designs, 1 + 2 * n_vars)
    with np.errstate(divide="ignore", invalid="ignore"):
        logs = np.where(v != 0, np.log(np.abs(np.where(v != 0, v, 1.0))), np.nan)  # ln|m|: sag is negative
        return (logs[:, :, 2::2] - logs[:, :, 1::2]) / (np.log1p(h) - np.log1p(-h))
