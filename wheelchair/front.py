"""A study's front as one typed record: what the CLI writes, the worker stores and the API serves; its CSV.

`Front` is the final front of a study (StudyResult): its designs (X physical, F, G, feasibility,
every metric per scenario), the nominal design evaluated the same way, how the run went, and the
decision support of MODEL.md §9 (level-diagram norms, compromise, best per objective, knees,
Tab. 8). `LiveFront` is the part a running study already has: its current designs. `front_csv`
is the one CSV of a front, for `optimise --csv` and the API's front.csv alike.
"""
from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, ClassVar, Literal, Self

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from .metrics import METRICS
from .parameters import PARAMETER_INFO
from .study import Aggregate, Constraint, StudySpec

if TYPE_CHECKING:
    from .study import StudyResult

__all__ = ["Design", "Front", "FrontScenario", "LiveFront", "Nominal", "TradeoffTable", "front_csv", "unit_of"]

Value = float | None  # null: not finite (a failed design's) or not computed


class Record(BaseModel):
    """A front's parts: plain JSON data, read back as written."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class Design(Record):
    """One design of the front by its index, with its variables and objectives by name."""

    index: int
    x: dict[str, float]
    f: dict[str, Value]


class TradeoffRow(Design):
    label: str = Field(description="'compromise' or 'best f1', ...")


class TradeoffTable(Record):
    """The paper's Tab. 8: the compromise and the best design per objective."""

    norm: str
    variables: list[str]
    objectives: list[str]
    rows: list[TradeoffRow]


class Nominal(Record):
    """The paper's chair (Tab. 1; in each scenario its own, as a simulation without overrides runs it),
    evaluated as the front's designs are."""

    X: list[float]
    F: list[Value]
    G: list[Value]
    G_scenario: list[str] = Field(description="per constraint, the scenario where its G is largest")
    feasible: bool
    metrics: dict[str, dict[str, Value]] = Field(description="{scenario name: {metric: value}}")


class FrontScenario(BaseModel):
    """A scenario of the study as it ran: the scenario's own fields (wheelchair.scenarios) and these."""

    model_config = ConfigDict(frozen=True, extra="allow", allow_inf_nan=False)

    name: str = Field(description="its own name, else its label ('road, 80 kg'), unique in the study")
    kind: str
    mass_on_board_kg: float = Field(description="the user's mass on board, kg (the study's user_mass included)")
    run_time: float = Field(description="s, the length of its runs")


class LiveFront(Record):
    """The designs a study has now: while it runs, its current front; once done, its final front."""

    model: str = Field("paper", description="the chair model the study ran")
    variables: list[str]
    objectives: list[str] = Field(description="the metric of each column of F")
    aggregates: list[Aggregate] = Field(description="how each objective aggregates over the scenarios")
    constraints: list[Constraint]
    X: list[list[float]] = Field(description="each design's variables, physical units")
    F: list[list[Value]]
    feasible: list[bool]

    @classmethod
    def of_spec(cls, spec: StudySpec, **fields) -> Self:
        """The current front of a running study of `spec`: its X, F and feasible (and a subclass's fields)."""
        return cls(model=spec.model, variables=spec.names, objectives=spec.objective_names,
                   aggregates=[o.aggregate for o in spec.objectives], constraints=spec.constraints, **fields)


class Front(LiveFront):
    """A study's final front, with every metric per scenario, the nominal design and the decision support."""

    DESIGN_COLUMNS: ClassVar[frozenset[str]] = frozenset({"X", "F", "G", "feasible", "metrics"})  # one value per design

    scenarios: list[FrontScenario]
    G: list[list[Value]] = Field(description="each design's constraint values, <= 0 satisfied")
    G_scenario: list[list[str]] = Field(description="per design, per constraint: the scenario where its G is largest "
                                        "(the one that violates it, if any)")
    feasible_found: bool = Field(description="false: no design met the constraints; the front holds the least "
                                 "infeasible designs")
    metrics: dict[str, dict[str, list[Value]]] = Field(description="{scenario name: {metric: [value per design]}}")
    nominal: Nominal | None = Field(description="null for a study run before the nominal was evaluated with it "
                                    "(issue 11)")
    hypervolume: list[Value] = Field(description="of the feasible front after each generation")
    ref_point: list[float] | None = Field(description="the hypervolume's reference point (null: no feasible design)")
    n_gen: int = Field(description="generations run")
    n_eval: int
    stopped: bool = Field(description="true: cancelled before its end")
    termination_reason: Literal["n_gen", "ftol", "cancelled"]
    norms: dict[str, list[Value]] = Field(description="level-diagram norms: 1, 2, inf and pairs such as f1f2")
    norm: str | None = Field(description="the norm the compromise minimises (null: empty front)")
    compromise: Design | None
    best: dict[str, Design] = Field(description="the best design of each objective")
    knees: list[int]
    table: TradeoffTable | None

    @classmethod
    def of_study(cls, result: StudyResult, norm: str = "2") -> Front:
        """The front of a study's result; the compromise is the design of least `norm`."""
        spec, run = result.spec, result.run
        X, F, feasible = run.X, run.F, result.feasible
        G = result.G if result.G is not None else np.empty((len(X), 0))
        common = dict(model=spec.model, variables=spec.names, objectives=spec.objective_names,
                      aggregates=[o.aggregate for o in spec.objectives], constraints=spec.constraints,
                      scenarios=result.scenarios(), X=X.tolist(), F=_rows(F), G=_rows(G),
                      G_scenario=result.worst_scenarios(), feasible=feasible.tolist(),
                      feasible_found=bool(feasible.any()), metrics=result.scenario_metrics(), nominal=result.nominal,
                      hypervolume=_values(run.hypervolume),
                      ref_point=None if run.ref_point is None else _values(run.ref_point),
                      n_gen=run.n_gen, n_eval=run.n_eval, stopped=run.stopped, termination_reason=run.termination_reason)
        return cls(**common, **_decision(spec, X, F, feasible, norm))

    def compromise_index(self, norm: str) -> int | None:
        """The design of least `norm` among the feasible ones (all when none is); None for an empty front.

        KeyError for a norm the front does not have."""
        values = self.norms[norm]
        among = self.feasible if any(self.feasible) else [True] * len(self.X)
        ranked = [(v, i) for i, v in enumerate(values) if among[i] and v is not None and math.isfinite(v)]
        return min(ranked)[1] if ranked else None


def _values(values) -> list[Value]:
    return [float(v) if np.isfinite(v) else None for v in np.asarray(values, dtype=float).ravel()]


def _rows(A: np.ndarray) -> list[list[Value]]:
    return [_values(row) for row in A]


def _decision(spec: StudySpec, X: np.ndarray, F: np.ndarray, feasible: np.ndarray, norm: str) -> dict:
    """Norms, compromise, best per objective, knees and Tab. 8 (MODEL.md §9).

    The compromise and the best designs are chosen among the feasible designs when there are any (else
    among the least infeasible the front then holds); level norms stay over the whole front."""
    if len(F) == 0:
        return {"norms": {}, "norm": None, "compromise": None, "best": {}, "knees": [], "table": None}
    from . import decision  # pymoo: where a front is made, not where it is read (start-up, README "Start-up")

    names, objectives = spec.names, spec.objective_names

    def design(i):
        return {"index": int(i), "x": dict(zip(names, map(float, X[i]))), "f": dict(zip(objectives, map(float, F[i])))}

    among = np.flatnonzero(feasible) if feasible.any() else np.arange(len(F))
    table = decision.tradeoff_table(X[among], F[among], names, objectives, norm)
    for row in table["rows"]:
        row["index"] = int(among[row["index"]])
    return {"norms": {k: _values(v) for k, v in decision.level_norms(F, objectives).items()}, "norm": norm,
            "compromise": design(among[decision.compromise(F[among], objectives, norm)]),
            "best": {name: design(i) for name, i in zip(objectives, among[decision.best_per_objective(F[among])])},
            "knees": decision.knees(F), "table": table}


def unit_of(name: str) -> str:
    """A variable's or a metric's SI unit as plain text ("N/m", "m/s^2"; "-" for a ratio)."""
    if name in PARAMETER_INFO:
        return PARAMETER_INFO[name][0]
    return METRICS[name].unit if name in METRICS else "-"


def front_csv(front: LiveFront, about: Sequence[str] = (), norm: str = "2") -> str:
    """The front as CSV: `about` as '#' lines, a header, one row per design, then the nominal design's row.

    Columns: index, variables, objectives; on a final front also each constraint's G and feasible,
    every metric per scenario ("metric @ scenario"), the level-diagram norms, compromise (1 on the
    design of least `norm`) and best_for. Every header of a quantity ends with its unit: "K_s [N/m]".
    The nominal row has index "nominal" and no norms (it is not a design of the front)."""
    final = front if isinstance(front, Front) else None
    out = io.StringIO()
    out.writelines(f"# {line}".replace("\r", " ") + "\n" for line in about)
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(_header(front, final))
    compromise = final.compromise_index(norm) if final and final.norms else None
    best_for: dict[int, list[str]] = {}
    for name, design in (final.best if final else {}).items():
        best_for.setdefault(design.index, []).append(name)
    for i, (x, f) in enumerate(zip(front.X, front.F)):
        row = [i, *map(_text, x), *map(_text, f)]
        if final:
            row += [*map(_text, final.G[i]), int(final.feasible[i]),
                    *(_text(values[i]) for _, _, values in _metric_columns(final.metrics)),
                    *(_text(values[i]) for values in final.norms.values())]
        writer.writerow(row + [int(i == compromise), " ".join(best_for.get(i, []))])
    if final and final.nominal:
        writer.writerow(_nominal_row(final, final.nominal))
    return out.getvalue()


def _header(front: LiveFront, final: Front | None) -> list[str]:
    def with_unit(name: str) -> str:
        return f"{name} [{unit_of(name)}]"

    header = ["index", *map(with_unit, front.variables), *map(with_unit, front.objectives)]
    if final:
        header += [*(f"G {c} [{unit_of(c.metric)}]" for c in final.constraints), "feasible",
                   *(f"{metric} @ {scenario} [{unit_of(metric)}]" for scenario, metric, _ in _metric_columns(final.metrics)),
                   *(f"norm_{k} [-]" for k in final.norms)]
    return header + ["compromise", "best_for"]


def _nominal_row(front: Front, nominal: Nominal) -> list:
    metrics = [nominal.metrics[scenario].get(metric) for scenario, metric, _ in _metric_columns(front.metrics)]
    return ["nominal", *map(_text, nominal.X), *map(_text, nominal.F), *map(_text, nominal.G), int(nominal.feasible),
            *map(_text, metrics), *([""] * len(front.norms)), 0, ""]


def _metric_columns(metrics: dict[str, dict[str, list[Value]]]):
    """(scenario, metric, values per design) in the front's order."""
    return [(scenario, metric, values) for scenario, by_metric in metrics.items() for metric, values in by_metric.items()]


def _text(value: Value) -> str:
    """A number as it reads back exactly (repr); an empty cell for null."""
    return "" if value is None else repr(value)
