"""Every stored study in the current shape (wheelchair.study.StudySpec, wheelchair.front.Front); the
front's per-design columns g, feasible and metrics not null

Studies stored before scenario sets (issue 10) have a single `scenario` in their spec, objectives
as plain names, and a result without aggregates, scenarios, constraints or G, feasible and metrics
per design; before issue 11 no nominal design, no termination_reason and a live front without
`feasible`; before named pair norms (issue 9), pair norms named by column ("f1f2": the first two
objectives). This rewrites each of them as it was meant when it ran, so that the code reads one
shape only. A stored scenario whose run time was written beside it (Scenario.as_dict) gets it as
its duration where it had none; a study's and a simulation's scenarios get every field; a
simulation's summary of before the metrics catalogue gets its objectives as its metrics.

The shapes are written out here as they are at this revision, on purpose: the migration must do
the same thing on any later code. What was never computed stays absent: an old front's metrics are
its objectives (the only ones it measured), its nominal design null.

Revision ID: 0007
Revises: 0006
Create Date: 2026-12-18
"""

from collections.abc import Sequence
from typing import Any

import sqlalchemy as sa
from alembic import op

revision: str = "0007"
down_revision: str | None = "0006"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

PAPER_DURATION = 5.0  # s: what a random road without a duration ran for before issue 10
USER_MASS = 80.0  # kg: StudySpec.user_mass
SCENARIO = {"name": None, "kind": "random", "road_class": None, "phi0": None, "speed_kmh": 8.0, "duration": None,
            "road_seed": 0, "n_sines": 200, "bump_start": 1.0, "bump_length": 0.5, "bump_height": 0.02,
            "step_time": 1.5, "step_height": 0.05, "pulse_time": 0.25, "pulse_height": 0.02, "curb_start": 1.0,
            "curb_height": 0.05, "user_mass_kg": 0.0}  # every field of a Scenario and its default
DEFAULT_DURATION = {"step": 3.0, "bump": 2.0, "road_bump": 3.0, "curb": 3.0}
KIND_LABELS = {"random": "road", "road_bump": "road bump"}
COLUMN_PAIRS = {"f1f2": (0, 1), "f2f3": (1, 2), "f1f3": (0, 2)}  # pair norms by column, before issue 9

studies = sa.table("optimisations", sa.column("id", sa.String), sa.column("spec", sa.JSON),
                   sa.column("result", sa.JSON), sa.column("live_front", sa.JSON), sa.column("stop_reason", sa.String))
solutions = sa.table("pareto_solutions", sa.column("id", sa.Integer), sa.column("optimisation_id", sa.String),
                     sa.column("position", sa.Integer), sa.column("f", sa.JSON), sa.column("g", sa.JSON),
                     sa.column("feasible", sa.Boolean), sa.column("metrics", sa.JSON))
simulations = sa.table("simulations", sa.column("id", sa.String), sa.column("request", sa.JSON),
                       sa.column("summary", sa.JSON))


def scenario(stored: dict[str, Any]) -> dict[str, Any]:
    """A scenario with every field; a run time written beside it becomes its duration (the same run)."""
    fields = {k: v for k, v in stored.items() if k != "run_time"}
    if fields.get("duration") is None and "run_time" in stored:
        fields["duration"] = stored["run_time"]
    return SCENARIO | fields


def spec(stored: dict[str, Any]) -> dict[str, Any]:
    """A study's spec with `scenarios` (the single `scenario` of before issue 10 as it ran), objectives
    {metric, aggregate} and constraints."""
    new = dict(stored)
    if "scenario" in new:
        single = new.pop("scenario")
        if single.get("kind", "random") == "random" and single.get("duration") is None and "run_time" not in single:
            single = single | {"duration": PAPER_DURATION}
        new["scenarios"] = [single]
    if "scenarios" in new:
        new["scenarios"] = [scenario(s) for s in new["scenarios"]]
    if "objectives" in new:
        new["objectives"] = [o if isinstance(o, dict) else {"metric": o, "aggregate": "mean"} for o in new["objectives"]]
    return new | {"constraints": new.get("constraints", [])}


def scenario_records(spec: dict[str, Any]) -> list[dict[str, Any]]:
    """The front's scenarios of a study stored before they were in its result (one unnamed scenario)."""
    records = []
    for s in spec["scenarios"]:
        mass = s["user_mass_kg"] + (USER_MASS if spec.get("user_mass") else 0.0)
        label = KIND_LABELS.get(s["kind"], s["kind"])
        name = s["name"] or (f"{label}, {mass:g} kg" if mass > 0 else label)
        run_time = s["duration"] if s["duration"] is not None else DEFAULT_DURATION[s["kind"]]
        records.append(s | {"run_time": run_time, "name": name, "mass_on_board_kg": mass})
    return records


def named_norms(norms: dict[str, Any], objectives: list[str]) -> dict[str, Any]:
    """Pair norms named by their objectives ("f2f3" on a study of (f2, f3)), not by column."""
    pairs = {k for k in norms if k not in ("1", "2", "inf")}
    named = {objectives[i] + objectives[j] for i, j in COLUMN_PAIRS.values() if j < len(objectives)}
    if pairs == named:
        return norms
    return {(objectives[COLUMN_PAIRS[k][0]] + objectives[COLUMN_PAIRS[k][1]] if k in COLUMN_PAIRS else k): v
            for k, v in norms.items()}


def termination_reason(result: dict[str, Any], spec: dict[str, Any]) -> str:
    """Why a run stored before issue 11 ended: a cancel, the tolerance before the cap, or every generation."""
    if result.get("stopped"):
        return "cancelled"
    if spec.get("termination") == "tolerance" and result["n_gen"] < spec["n_gen"]:
        return "ftol"
    return "n_gen"


def worst_scenarios(constraints: list[dict[str, Any]], metrics: dict[str, dict[str, Any]]) -> list[str]:
    """Per constraint, the scenario where its G is largest (the first of equal ones; a missing value counts as
    the largest), from one design's {scenario: {metric: value}}."""
    def g(constraint: dict[str, Any], name: str) -> float:
        value = metrics[name].get(constraint["metric"])
        if value is None:
            return float("inf")
        return value - constraint["limit"] if constraint["op"] == "<=" else constraint["limit"] - value

    return [max(c.get("scenarios") or list(metrics), key=lambda name: g(c, name)) for c in constraints]


def result(stored: dict[str, Any], spec: dict[str, Any], metrics: list[dict[str, Any]]) -> dict[str, Any]:
    """A front's result (its columns but the per-design ones) in the current shape; `metrics`: each design's
    {scenario: {metric: value}}."""
    new = dict(stored)
    new["scenarios"] = [SCENARIO | s for s in new["scenarios"]] if "scenarios" in new else scenario_records(spec)
    new.setdefault("aggregates", [o["aggregate"] for o in spec["objectives"]])
    new.setdefault("constraints", spec["constraints"])
    new.setdefault("G_scenario", [worst_scenarios(new["constraints"], m) for m in metrics])
    new.setdefault("feasible_found", len(metrics) > 0)  # no constraints before scenario sets
    new.setdefault("nominal", None)
    if new["nominal"] is not None and "G_scenario" not in new["nominal"]:
        new["nominal"] = new["nominal"] | {"G_scenario": worst_scenarios(new["constraints"], new["nominal"]["metrics"])}
    new.setdefault("termination_reason", termination_reason(new, spec))
    new.setdefault("norm", None)  # an empty front had none
    return {"model": "paper"} | new | {"norms": named_norms(new["norms"], new["objectives"])}


def upgrade() -> None:
    connection = op.get_bind()
    for row in connection.execute(sa.select(studies)).mappings().all():
        _upgrade_study(connection, row)
    for row in connection.execute(sa.select(simulations)).mappings().all():
        _upgrade_simulation(connection, row)
    with op.batch_alter_table("pareto_solutions") as batch:
        batch.alter_column("g", existing_type=sa.JSON(), nullable=False)
        batch.alter_column("feasible", existing_type=sa.Boolean(), nullable=False)
        batch.alter_column("metrics", existing_type=sa.JSON(), nullable=False)


def _upgrade_simulation(connection: sa.Connection, row: sa.RowMapping) -> None:
    """Its scenario with every field; a summary of before the metrics catalogue gets its objectives as its metrics."""
    request, summary = row["request"], row["summary"]
    values: dict[str, Any] = {}
    if isinstance(request.get("scenario"), dict) and scenario(request["scenario"]) != request["scenario"]:
        values["request"] = request | {"scenario": scenario(request["scenario"])}
    if summary is not None and "metrics" not in summary:
        values["summary"] = summary | {"metrics": summary["objectives"]}
    if values:
        connection.execute(simulations.update().where(simulations.c.id == row["id"]).values(**values))


def _upgrade_study(connection: sa.Connection, row: sa.RowMapping) -> None:
    new_spec = spec(row["spec"])
    values: dict[str, Any] = {"spec": new_spec} if new_spec != row["spec"] else {}
    live = row["live_front"]
    if live is not None and "feasible" not in live:  # before issue 11: known only without constraints
        values["live_front"] = sa.null() if new_spec["constraints"] else live | {"feasible": [True] * len(live["X"])}
    if row["result"] is not None:
        designs = connection.execute(sa.select(solutions).where(solutions.c.optimisation_id == row["id"])
                                     .order_by(solutions.c.position)).mappings().all()
        metrics = _upgrade_designs(connection, designs, new_spec, row["result"])
        new_result = result(row["result"], new_spec, metrics)
        if new_result != row["result"]:
            values["result"] = new_result
        if row["stop_reason"] is None:
            values["stop_reason"] = new_result["termination_reason"]
    if values:
        connection.execute(studies.update().where(studies.c.id == row["id"]).values(**values))


def _upgrade_designs(connection: sa.Connection, designs: Sequence[sa.RowMapping], spec: dict[str, Any],
                     stored: dict[str, Any]) -> list[dict[str, Any]]:
    """Rows stored before scenario sets get no constraint values, feasible, and their objectives as their
    metrics (in their one scenario); each design's metrics."""
    metrics = []
    for design in designs:
        metrics.append(design["metrics"])
        if design["g"] is not None and design["feasible"] is not None and design["metrics"] is not None:
            continue
        if design["metrics"] is None:
            (only,) = scenario_records(spec)  # such a study has one scenario
            metrics[-1] = {only["name"]: dict(zip(stored["objectives"], design["f"]))}
        connection.execute(solutions.update().where(solutions.c.id == design["id"]).values(
            g=[] if design["g"] is None else design["g"], feasible=design["feasible"] is not False, metrics=metrics[-1]))
    return metrics


def downgrade() -> None:
    """The columns nullable again; the data stays in the current shape, which revision 0006 also reads."""
    with op.batch_alter_table("pareto_solutions") as batch:
        batch.alter_column("metrics", existing_type=sa.JSON(), nullable=True)
        batch.alter_column("feasible", existing_type=sa.Boolean(), nullable=True)
        batch.alter_column("g", existing_type=sa.JSON(), nullable=True)
