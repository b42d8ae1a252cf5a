"""A wheelchair design study: NSGA-II over suspension variables on a set of scenarios.

This binds the generic optimiser (optimise.py) to the chair: a `StudySpec` names
the design variables and bounds (MODEL.md §8), the objectives and constraints (each a
metric of metrics.py aggregated over the scenarios by mean or max), the scenarios (load
cases, each with its own user mass) and the GA settings; `run_study` evaluates whole
populations on every scenario with the batched integrator (roads tabulated once), and
returns the front with every metric per scenario and the decision support of MODEL.md §9.
The workers, the API and the CLI all call `run_study`; presets.py names ready studies.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, Field, field_validator, model_serializer, model_validator

from . import model, pitch_model
from .fields import (DESIGN_VARIABLES, EXTRA_VARIABLES, MAX_CONSTRAINTS, MAX_SCENARIOS, PHYSICAL_LIMITS, PRECISIONS,
                     STUDY)
from .ga import GASettings
from .metrics import AGGREGATES, METRICS, WEIGHTED, aggregate
from .objectives import OBJECTIVES
from .parameters import INDEX, L0, USER_MASS, ParameterError, Parameters
from .request import Request, error, refuse, refuse_together
from .scenarios import PAPER_DURATION, AnyScenario, ParameterName, RandomRoadScenario, Scenario
from .simulate import ModelName, chair_parameters, lacking, lacks_message

# The kernel (numba), the optimiser and the decision support (pymoo) are imported where a study runs,
# so that the declarations below load without them: start-up time (docs/performance.md "Start-up").
if TYPE_CHECKING:
    from .optimise import OptimisationResult

__all__ = ["DESIGN_VARIABLES", "MAX_CONSTRAINTS", "MAX_SCENARIOS", "OBJECTIVES", "PHYSICAL_LIMITS", "Constraint",
           "Objective", "StudySpec", "StudyResult", "run_study"]


VARIABLE_NAMES = tuple(DESIGN_VARIABLES) + tuple(EXTRA_VARIABLES)
METRIC_NAMES, OPERATORS = tuple(METRICS), ("<=", ">=")
VariableName = Literal[VARIABLE_NAMES]  # type: ignore[valid-type]
MetricName = Literal[METRIC_NAMES]  # type: ignore[valid-type]
Aggregate = Literal[AGGREGATES]  # type: ignore[valid-type]
Operator = Literal[OPERATORS]  # type: ignore[valid-type]
PRECISION_NAMES = tuple(PRECISIONS)
Precision = Literal[PRECISION_NAMES]  # type: ignore[valid-type]


def _lower_below_upper(bounds: tuple[float, float]) -> tuple[float, float]:
    lb, ub = bounds
    if not lb < ub:
        raise error(f"lower bound {lb:g} must be below upper bound {ub:g}")
    return bounds


Bounds = Annotated[tuple[float, float], AfterValidator(_lower_below_upper)]


def _default_variables() -> dict[str, tuple[float, float]]:
    return {name: (lb, ub) for name, (_, lb, ub) in DESIGN_VARIABLES.items()}


def _known(metric: str, how: str | None) -> None:
    """A text form's metric and aggregate, refused at the text's own place (it has no fields to point at)."""
    if metric not in METRICS:
        raise error(f"{metric!r} is not a metric; the metrics are " + ", ".join(METRICS))
    if how is not None and how not in AGGREGATES:
        raise error(f"{how!r} is not an aggregate; use mean or max")


class Objective(Request):
    """A metric to minimise, aggregated over the study's scenarios. Text form: 'f2d:max' ('f1' means 'f1:mean')."""

    metric: MetricName = Field(description="a metric of the catalogue: " + ", ".join(METRICS))
    aggregate: Aggregate = Field(default="mean", description="over the scenarios: mean or max")

    @model_validator(mode="before")
    @classmethod
    def _from_text(cls, data: Any) -> Any:
        if isinstance(data, str):
            metric, colon, how = data.partition(":")
            _known(metric, how if colon else None)
            return {"metric": metric, "aggregate": how} if colon else {"metric": metric}
        if not isinstance(data, (dict, Objective)):  # one message in python and JSON modes
            raise error("expected a metric's name, 'metric:aggregate' or {metric, aggregate}")
        return data

    def __str__(self) -> str:
        return f"{self.metric}:{self.aggregate}"


_CONSTRAINT_TEXT = re.compile(r"^\s*(?P<metric>[^:<>=\s]+)\s*(:\s*(?P<aggregate>[^<>=\s]*))?\s*"
                              r"(?P<op><=|>=)\s*(?P<limit>[^@]*?)\s*(@(?P<scenarios>.*))?$")


class Constraint(Request):
    """aggregate(metric) op limit over the study's scenarios, or over the named ones.

    Text form: 'liftoff_f:max<=0.02' (max unless given), 'travel_peak<=0.025@curb 10 cm,road' (only there).
    Its value G is aggregate - limit for '<=' and limit - aggregate for '>=': G <= 0 is satisfied.
    """

    metric: MetricName = Field(description="a metric of the catalogue: " + ", ".join(METRICS))
    aggregate: Aggregate = Field(default="max", description="over the scenarios: max (in every scenario) or mean")
    op: Operator = Field(default="<=", description="<= (at most the limit) or >= (at least)")
    limit: float = Field(description="the limit, in the metric's unit")
    scenarios: list[str] | None = Field(default=None, min_length=1, max_length=MAX_SCENARIOS,
                                        description="the names of the scenarios it applies to (unset: every scenario)")

    @model_validator(mode="before")
    @classmethod
    def _from_text(cls, data: Any) -> Any:
        if not isinstance(data, str):
            if not isinstance(data, (dict, Constraint)):  # one message in python and JSON modes
                raise error("expected 'metric[:aggregate]<=limit' (or >=) or {metric, aggregate, op, limit}")
            return data
        found = _CONSTRAINT_TEXT.match(data)
        if found is None:
            raise error("expected METRIC[:AGGREGATE]<=LIMIT or METRIC[:AGGREGATE]>=LIMIT, e.g. liftoff_f:max<=0.02")
        _known(found["metric"], found["aggregate"])
        parts = {"metric": found["metric"], "op": found["op"], "limit": found["limit"]}
        if found["scenarios"] is not None:
            parts["scenarios"] = [name.strip() for name in found["scenarios"].split(",")]
        return parts if found["aggregate"] is None else parts | {"aggregate": found["aggregate"]}

    def value(self, aggregated):
        """G of the aggregated metric (<= 0: satisfied)."""
        return aggregated - self.limit if self.op == "<=" else self.limit - aggregated

    @model_serializer(mode="wrap")
    def _only_named_scenarios(self, handler):
        """`scenarios` is written only when set: a constraint over every scenario keeps its four fields."""
        data = handler(self)
        return {k: v for k, v in data.items() if k != "scenarios" or v is not None}

    def per_scenario(self, values):
        """G of each scenario's own metric (rows of `values`): where it is largest, the constraint is violated most."""
        return self.value(values)

    def __str__(self) -> str:
        where = "" if self.scenarios is None else "@" + ",".join(self.scenarios)
        return f"{self.metric}:{self.aggregate}{self.op}{self.limit:g}{where}"


PAPER_OBJECTIVES = (Objective(metric="f1"), Objective(metric="f2"), Objective(metric="f3"))
ONE_USER = (f"adds the paper's {USER_MASS:g} kg user to every scenario: give it or the scenarios' user_mass_kg, "
            "not both")


class StudySpec(GASettings):
    """Everything that defines a study: variables and bounds, objectives, constraints, scenarios, GA settings.

    The defaults are the paper's study (presets.PRESETS["paper"]). The GA settings are ga.GASettings'
    (its fields come first); `ga_settings()` hands them to the optimiser.
    `model_dump(mode="json")` (alias `to_dict`) is the JSON a service stores; `model_validate`
    (alias `from_dict`) reads it back.
    """

    # Defaults, bounds and descriptions: fields.STUDY (the command line's help reads them too).
    variables: dict[VariableName, Bounds] = Field(default_factory=_default_variables, **STUDY["variables"])
    parameters: dict[ParameterName, float] = Field(default_factory=dict, **STUDY["parameters"])
    objectives: list[Objective] = Field(default_factory=lambda: list(PAPER_OBJECTIVES), **STUDY["objectives"])
    constraints: list[Constraint] = Field(default_factory=list, **STUDY["constraints"])
    scenarios: list[AnyScenario] = Field(default_factory=lambda: [RandomRoadScenario(duration=PAPER_DURATION)],
                                         **STUDY["scenarios"])
    user_mass: bool = Field(**STUDY["user_mass"])
    model: ModelName = Field(**STUDY["model"])
    precision: Precision = Field(**STUDY["precision"])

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
    def _different_metrics(cls, objectives: list[Objective]) -> list[Objective]:
        names = [o.metric for o in objectives]
        if len(set(names)) != len(names):
            raise error("choose two or three different metrics (each at most once)")
        if "f1" in names and "f1w" in names:
            raise error("f1w is the ISO-weighted alternative to f1: choose one of them")
        return objectives

    @field_validator("scenarios")
    @classmethod
    def _unique_names(cls, scenarios: list[Scenario]) -> list[Scenario]:
        seen: dict[str, int] = {}
        for i, scenario in enumerate(scenarios):
            if scenario.name is not None and scenario.name in seen:
                refuse((i, "name"), f"scenario {seen[scenario.name] + 1} has this name already: names must be unique",
                       scenario.name)
            seen.setdefault(scenario.name or "", i)
        return scenarios

    @model_validator(mode="after")
    def _the_models_variables(self) -> "StudySpec":
        name = lacking(self.model, self.variables)
        if name is not None:
            refuse(("variables", name), lacks_message(self.model, name), list(self.variables[name]))
        name = lacking(self.model, self.parameters)
        if name is not None:
            refuse(("parameters", name), lacks_message(self.model, name), self.parameters[name])
        for i, scenario in enumerate(self.scenarios):
            name = lacking(self.model, scenario.overrides)
            if name is not None:
                refuse(("scenarios", i, "overrides", name), lacks_message(self.model, name), scenario.overrides[name])
        if self.model == "paper":  # the kernel keeps the paper's tyres (batch._undamped_tyre)
            self._no_tyre_damping()
        return self

    def _no_tyre_damping(self) -> None:
        undamped = "a study of the paper model runs the paper's undamped tyres: choose model pitch for tyre damping"
        for damper in ("d_zf", "d_zr"):
            if damper in self.variables:
                refuse(("variables", damper), undamped, list(self.variables[damper]))
            if self.parameters.get(damper, 0.0) != 0.0:
                refuse(("parameters", damper), undamped, self.parameters[damper])
            for i, scenario in enumerate(self.scenarios):
                if scenario.overrides.get(damper, 0.0) != 0.0:
                    refuse(("scenarios", i, "overrides", damper), undamped, scenario.overrides[damper])

    @model_validator(mode="after")
    def _a_valid_chair(self) -> "StudySpec":
        """The fixed parameters give a valid chair in every scenario; one that is also a variable is refused."""
        for name in self.parameters:
            if name in self.variables:
                refuse(("parameters", name), "is also a design variable: give it bounds or a fixed value, not both",
                       self.parameters[name])
        for i, scenario in enumerate(self.scenarios):
            try:
                chair = scenario.chair(fixed=self.parameters)
            except ParameterError as err:
                refuse(("parameters", err.name), err.reason, self.parameters.get(err.name))
            try:
                model.design_spring_length(chair)
            except ValueError as err:  # the geometry's spring meets no design condition
                self._refuse_geometry(i, str(err))
        return self

    def _refuse_geometry(self, scenario: int, reason: str) -> None:
        """At the fixed geometry parameters, else at the scenario's overrides."""
        geometry = {name: value for name, value in self.parameters.items() if name in model.GEOMETRY}
        if not geometry:
            refuse(("scenarios", scenario, "overrides"), reason, self.scenarios[scenario].overrides)
        refuse_together("parameters", geometry, reason)

    @model_serializer(mode="wrap")
    def _without_defaults_of_later_fields(self, handler: Any) -> Any:
        """No fixed parameters, no key; the default precision, no key: a study's record stays as it was before
        studies had them (and every stored study reads back as the current code writes it)."""
        data = handler(self)
        if isinstance(data, dict):
            if not self.parameters:
                data.pop("parameters", None)
            if self.precision == "double":
                data.pop("precision", None)
        return data

    @model_validator(mode="after")
    def _constraints_name_scenarios(self) -> "StudySpec":
        names = self.scenario_names
        for i, constraint in enumerate(self.constraints):
            unknown = [n for n in constraint.scenarios or [] if n not in names]
            if unknown:
                refuse(("constraints", i, "scenarios"), f"no scenario is named {unknown[0]!r}; the study's scenarios "
                       "are " + ", ".join(repr(n) for n in names), constraint.scenarios)
        return self

    def constraint_rows(self, constraint: Constraint) -> list[int]:
        """The indices of the scenarios a constraint applies to."""
        names = self.scenario_names
        return list(range(len(names))) if constraint.scenarios is None else [names.index(n) for n in constraint.scenarios]

    @model_validator(mode="after")
    def _one_user(self) -> "StudySpec":
        if self.user_mass and any(s.user_mass_kg > 0 for s in self.scenarios):
            refuse(("user_mass",), ONE_USER, self.user_mass)
        return self

    @property
    def names(self) -> list[str]:
        """The design variables."""
        return list(self.variables)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lb, ub = zip(*self.variables.values())
        return np.array(lb), np.array(ub)

    @property
    def objective_names(self) -> list[str]:
        """The objectives' metrics: the columns of F (unique)."""
        return [o.metric for o in self.objectives]

    @property
    def user_masses(self) -> list[float]:
        """The user's mass on board in each scenario, kg (user_mass adds the paper's user)."""
        return [s.user_mass_kg + (USER_MASS if self.user_mass else 0.0) for s in self.scenarios]

    @property
    def scenario_names(self) -> list[str]:
        """Each scenario's name: its own, else its label, numbered ('road #2') where labels repeat."""
        taken = {s.name for s in self.scenarios if s.name is not None}
        names = []
        for scenario, mass in zip(self.scenarios, self.user_masses):
            name = scenario.name
            if name is None:
                label, n = scenario.label(mass), 1
                name = label
                while name in taken:
                    n += 1
                    name = f"{label} #{n}"
                taken.add(name)
            names.append(name)
        return names

    def to_dict(self) -> dict:
        """The stored JSON: {"variables": {name: [lb, ub]}, "objectives": [{metric, aggregate}], "scenarios": [...]}."""
        return self.model_dump(mode="json")

    @classmethod
    def from_dict(cls, d: dict) -> "StudySpec":
        """The inverse of to_dict."""
        return cls.model_validate(d)


def kernel_time_step(scenario: Scenario, model_name: str = "paper") -> float:
    """The kernel's RK4 step for a scenario in a model: the scenario's, halved for the pitch model's sharp
    edges. At 2.5 ms the pitch model's pitch_acc_rms on a 5 cm curb came out 0.7 % off the accurate
    simulator, its peak_acc on the rig's step 0.6 %; at 1.25 ms every metric is within 0.2 %."""
    return scenario.time_step / 2 if model_name == "pitch" and scenario.kind != "random" else scenario.time_step


def case_evaluator(cases, time_steps, max_wheelbase: float, weighted: bool = True, model_name: str = "paper",
                   precision: str = "double"):
    """The kernel's evaluator of every case at once (imported here: start-up time, docs/performance.md "Start-up")."""
    from .batch import CaseEvaluator

    return CaseEvaluator(cases, time_steps, max_wheelbase=max_wheelbase, weighted=weighted, model_name=model_name,
                         precision=precision)


def objective_values(spec: StudySpec, metrics: dict[str, np.ndarray]) -> np.ndarray:
    """F (n_designs, n_obj): each objective's metric aggregated over the cases (axis 0)."""
    return np.stack([aggregate(metrics[o.metric], o.aggregate) for o in spec.objectives], axis=1)


def constraint_values(spec: StudySpec, metrics: dict[str, np.ndarray]) -> np.ndarray:
    """G (n_designs, n_constraints): each constraint's value, <= 0 where satisfied."""
    n = next(iter(metrics.values())).shape[1]
    columns = [c.value(aggregate(metrics[c.metric][spec.constraint_rows(c)], c.aggregate)) for c in spec.constraints]
    return np.stack(columns, axis=1) if columns else np.empty((n, 0))


def worst_scenarios(spec: StudySpec, metrics: dict[str, np.ndarray]) -> list[list[str]]:
    """Per design, per constraint: the scenario where its G is largest (the one that violates it, if any)."""
    names = spec.scenario_names
    columns = []
    for c in spec.constraints:
        rows = spec.constraint_rows(c)
        G = np.nan_to_num(c.per_scenario(metrics[c.metric][rows]), nan=np.inf)
        columns.append([names[rows[i]] for i in np.argmax(G, axis=0)])
    n = next(iter(metrics.values())).shape[1]
    return [list(row) for row in zip(*columns)] if columns else [[] for _ in range(n)]


class StudyProblem:
    """Maps design-variable rows (physical units) to objectives F and constraints G, on every scenario at once."""

    def __init__(self, spec: StudySpec):
        self.spec = spec
        chairs = [chair_parameters(s, fixed=spec.parameters) for s in spec.scenarios]
        vector = pitch_model.vector if spec.model == "pitch" else model.vector
        self.bases = np.stack([vector(chair) for chair in chairs])  # l_0 is geometry: one value for all
        self.masses = spec.user_masses
        self.user = INDEX["m_u" if spec.model == "pitch" else "m_s"]  # the paper's user adds to m_s
        self.columns = [INDEX[name] for name in spec.names]
        self.moves_mounts = any(name in model.GEOMETRY for name in spec.names)  # then l_0 is each design's own
        self.cases = [(s.excitation(), s.run_time) for s in spec.scenarios]
        self.max_wheelbase = max(chair.d2 + chair.d for chair in chairs)
        needed = {o.metric for o in spec.objectives} | {c.metric for c in spec.constraints}
        steps = [kernel_time_step(s, spec.model) for s in spec.scenarios]
        self.evaluator = case_evaluator(self.cases, steps, self.max_wheelbase,
                                        weighted=bool(needed & set(WEIGHTED)), model_name=spec.model,
                                        precision=spec.precision)

    def parameter_rows(self, X: np.ndarray) -> np.ndarray:
        """(n_cases, n_designs, n_vector): each design in each scenario, its user's mass on top of the design's m_s."""
        X = np.atleast_2d(X)
        P = np.repeat(self.bases[:, None, :], len(X), axis=1)
        P[:, :, self.columns] = X
        if self.moves_mounts:
            P[:, :, L0] = model.spring_lengths(P.reshape(-1, P.shape[2])).reshape(P.shape[:2])
        for c, mass in enumerate(self.masses):
            if mass > 0:
                P[c, :, self.user] += mass
        return P

    def nominal_rows(self) -> np.ndarray:
        """(n_cases, 1, n_vector): the paper's chair of each scenario (its own m_s) with the scenario's user on board.

        The chair the accurate simulator runs for a scenario without overrides, so that the study's
        nominal design and "simulate the nominal design" are the same chair in every scenario.
        """
        P = self.bases[:, None, :].copy()
        for c, mass in enumerate(self.masses):
            P[c, :, self.user] += mass
        return P

    def parameter_vectors(self, X: np.ndarray) -> np.ndarray:
        """(n_designs, n_vector): the rows of the first scenario, those of a one-scenario study."""
        return self.parameter_rows(X)[0]

    def metrics(self, X: np.ndarray, evaluator=None) -> dict[str, np.ndarray]:
        """{metric: (n_cases, n_designs)} of designs X."""
        return (evaluator or self.evaluator).evaluate_cases(self.parameter_rows(X))

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(F, G) of designs X: the optimiser's call."""
        values = self.metrics(X)
        return objective_values(self.spec, values), constraint_values(self.spec, values)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return self.evaluate(X)[0]

    def every_metric(self, X: np.ndarray | None = None, rows: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Every metric the evaluator computes for designs X, or for parameter rows (n_cases, n, n_vector),
        the weighted ones included, on the same tables."""
        if rows is None:
            if X is None:
                raise ValueError("give designs X or parameter rows")
            rows = self.parameter_rows(X)
        return self.evaluator.weighted_too().evaluate_cases(rows)


def _finite(values) -> list:
    """A JSON list: non-finite values (a metric the evaluator does not compute) become null."""
    return [float(v) if np.isfinite(v) else None for v in np.asarray(values, dtype=float).ravel()]


@dataclass
class StudyResult:
    """The front of a study, every metric of its designs per scenario, and the figures that help choose on it.

    `metrics` holds {metric: (n_cases, n_front)}; `G` (n_front, n_constraints) the constraints' values.
    `nominal` is the paper's chair (see `nominal_design`) evaluated the same way, the reference a
    user compares the front with. Its record, as stored, served and written, is front.Front.of_study.
    """

    spec: StudySpec
    run: OptimisationResult
    metrics: dict[str, np.ndarray] = field(default_factory=dict)
    G: np.ndarray | None = None
    nominal: dict | None = None

    @property
    def feasible(self) -> np.ndarray:
        G = self.G if self.G is not None else np.empty((len(self.run.X), 0))
        return np.all(G <= 0.0, axis=1)

    def scenarios(self) -> list[dict]:
        """Each scenario's settings with its name and the user's mass on board (user_mass included)."""
        return [s.as_dict() | {"name": name, "mass_on_board_kg": mass}
                for s, name, mass in zip(self.spec.scenarios, self.spec.scenario_names, self.spec.user_masses)]

    def worst_scenarios(self) -> list[list[str]]:
        """Per front design, per constraint: the scenario where G is largest (worst_scenarios)."""
        if len(self.run.X) == 0:
            return []
        return worst_scenarios(self.spec, self.metrics)

    def scenario_metrics(self) -> dict[str, dict[str, list]]:
        """{scenario name: {metric: [value per front design]}} (null where not computed)."""
        names = self.spec.scenario_names
        return {name: {metric: _finite(values[c]) for metric, values in self.metrics.items()}
                for c, name in enumerate(names)}


def nominal_design(spec: StudySpec) -> np.ndarray:
    """The paper's chair (Tab. 1, parameters.Parameters) as a design of the study: its variables' values.

    It may lie outside the study's bounds; it is the reference, not a candidate. m_s is the first
    scenario's chair's (the paper's 50 kg, 130 kg for the actuator bump); in each scenario the nominal
    design is that scenario's own paper chair (StudyProblem.nominal_rows), as `simulate` runs it.
    """
    chair = chair_parameters(spec.scenarios[0], fixed=spec.parameters) if spec.scenarios else Parameters()
    return np.array([getattr(chair, name) for name in spec.names], dtype=float)


def evaluate_nominal(spec: StudySpec, problem: StudyProblem) -> dict:
    """The nominal design through the study's own evaluator: {X, F, G, feasible, metrics} (null where not computed)."""
    X = nominal_design(spec)[None, :]
    values = problem.every_metric(rows=problem.nominal_rows())
    F, G = objective_values(spec, values)[0], constraint_values(spec, values)[0]
    feasible = bool(np.all(np.isfinite(G)) and np.all(G <= 0.0))
    return {"X": X[0].tolist(), "F": _finite(F), "G": _finite(G), "G_scenario": worst_scenarios(spec, values)[0],
            "feasible": feasible,
            "metrics": {name: {metric: _finite(v[c])[0] for metric, v in values.items()}
                        for c, name in enumerate(spec.scenario_names)}}


def front_result(spec: StudySpec, problem: StudyProblem, run: OptimisationResult) -> StudyResult:
    """The StudyResult of a run: every metric of its front on every scenario, the constraints' values, the nominal."""
    nominal = evaluate_nominal(spec, problem)
    if len(run.X) == 0:
        empty = {name: np.empty((len(spec.scenarios), 0)) for name in METRICS}
        return StudyResult(spec, run, empty, np.empty((0, len(spec.constraints))), nominal)
    values = problem.every_metric(run.X)
    return StudyResult(spec, run, values, constraint_values(spec, values), nominal)


def run_study(spec: StudySpec, callbacks=(), resume: bytes | None = None, stop=None, evaluate=None) -> StudyResult:
    """Run (or resume) a study; `callbacks` (pymoo Callbacks: optimise.Reporter, optimise.Checkpointer)
    and `stop` (a pymoo Termination: optimise.Cancel) are those of optimise.optimise.

    `evaluate(X)` -> (F, G) replaces the study's own StudyProblem(spec).evaluate: a service spreads each
    generation over workers that way. A design's F and G do not depend on the batch it is evaluated in
    (batch.py), so the front is the same bits however the population is split."""
    from .optimise import ScaledProblem, optimise

    problem = StudyProblem(spec)
    xl, xu = spec.bounds
    box = ScaledProblem(evaluate or problem.evaluate, xl, xu, len(spec.objectives), len(spec.constraints))
    run = optimise(box, spec.ga_settings(), callbacks, stop=stop, resume=resume)
    return front_result(spec, problem, run)
