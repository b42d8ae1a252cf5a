"""The commands of `python -m wheelchair`: the requests their flags build, the runs, what they print.

`cli` parses the flags (with the standard library only); `__main__.main` imports this module once
a command is to run, since the requests need pydantic and numpy, and a study the kernel and pymoo.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from .cli import MAX_ROAD_SEEDS, SIMULATE_FLAGS, STUDY_FLAGS, _dest, _value, scenario_flags
from .metrics import METRICS
from .fields import PAPER_DURATION
from .front import Front, front_csv
from .parameters import ParameterError
from .presets import PRESETS
from .review import read_json_object, review_compromise, run_evaluate
from .scenarios import KINDS, Scenario, scenario_schema
from .simulate import SimulationError, SimulationRequest
from .fields import EXTRA_VARIABLES
from .study import DESIGN_VARIABLES, StudySpec, run_study


def _given(args, flags: dict[str, str]) -> dict:
    """The fields whose flags were given (the others keep the declaration's defaults)."""
    values = {name: getattr(args, _dest(flag)) for name, flag in flags.items()}
    return {name: _value(v) if isinstance(v, str) else v for name, v in values.items() if v is not None}


def _dotted(loc: tuple) -> str:
    return ".".join(map(str, loc))


def _scenario_flags() -> dict[str, str]:
    """field -> flag of every declared kind's fields (the parser's, unless a kind was declared since)."""
    return scenario_flags(scenario_schema())


def _flag_of(loc: tuple, flags: dict[str, str]) -> str:
    """The flag of a field, a scenario field included (`scenario.x`, or `scenarios.i.x` of a study)."""
    if loc[0] == "scenario" and len(loc) > 1:
        return _scenario_flags().get(loc[1], _dotted(loc))
    if loc[0] == "scenarios" and len(loc) > 2:
        return _scenario_flags().get(loc[2], _dotted(loc))
    return flags.get(loc[0], _dotted(loc))


def build(parser: argparse.ArgumentParser, model, data: dict, flag_of):
    """`model` validated from `data`, or exit 2 with `FLAG: MESSAGE` of its first error."""
    try:
        return model.model_validate(data)
    except ValidationError as err:
        first = err.errors()[0]
        parser.error(f"{flag_of(tuple(first['loc']))}: {first['msg']}")


def scenario_fields(args) -> dict:
    return _given(args, {name: flag for name, flag in _scenario_flags().items() if hasattr(args, _dest(flag))})


def check_scenario_flags(parser: argparse.ArgumentParser, args, scenarios: list[Scenario]) -> None:
    """A usage rule of the command line: a scenario flag must be a field of a scenario's kind (a field of
    another kind is dropped, as stored scenarios of the flat shape need), else it would do nothing."""
    for name in scenario_fields(args):
        if not any(name in type(s).model_fields for s in scenarios):
            kinds = sorted({s.kind for s in scenarios})
            owners = [kind for kind, cls in KINDS.items() if name in cls.model_fields]
            parser.error(f"{_scenario_flags()[name]}: applies to {' and '.join(owners)} scenarios only, "
                         f"not {' or '.join(map(repr, kinds))}")


def simulation_from_args(parser: argparse.ArgumentParser, args) -> SimulationRequest:
    """The SimulationRequest of the `simulate` flags (exit 2 naming the flag if it is refused)."""
    data = _given(args, SIMULATE_FLAGS) | {"scenario": scenario_fields(args), "overrides": dict(args.overrides)}

    def flag_of(loc):
        if loc[0] == "overrides":
            return f"--set {loc[1]}" if len(loc) > 1 else "--set"
        return _flag_of(loc, SIMULATE_FLAGS)

    request = build(parser, SimulationRequest, data, flag_of)
    check_scenario_flags(parser, args, [request.scenario])
    return request


def _simulate_once(parser, request: SimulationRequest, rtol: float):
    """The run of a request, or None (reported) if the integration failed; exit 2 if the chair has no equilibrium."""
    try:
        return request.run(rtol=rtol)
    except ParameterError as err:  # no static equilibrium for this design
        parser.error(f"--set {err.name}: {err.reason}")
    except SimulationError as err:
        print(f"simulation failed: {err}", file=sys.stderr)
    return None


def run_simulate(parser, args) -> int:
    request = simulation_from_args(parser, args)
    scenario = request.scenario
    if not 0 < args.rtol < 1:
        parser.error("--rtol: must be between 0 and 1")
    if args.road_seeds is not None:
        return run_road_seeds(parser, args, request)
    result = _simulate_once(parser, request, args.rtol)
    if result is None:
        return 1
    summary = result.summary()
    if args.plot:
        from .plotting import plot_histories
        plot_histories({"design": result}, args.plot, f"{scenario.kind}: {scenario.description()}")
    print(strict_json(summary) if args.json else _readable(summary))
    return 0


def strict_json(data) -> str:
    """JSON with null for a NaN or an infinity (json.dumps would write NaN, which JSON does not have): a crest
    factor of a run that does not move, say. The API stores null too."""
    def plain(value):
        if isinstance(value, dict):
            return {k: plain(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        return None if isinstance(value, float) and not np.isfinite(value) else value
    return json.dumps(plain(data), indent=2, allow_nan=False)


def seed_requests(parser, args, request: SimulationRequest) -> list[SimulationRequest]:
    """The request once per seed of --road-seeds (exit 2 naming the flag if one is refused)."""
    if args.road_seed is not None:
        parser.error("--road-seeds: give --road-seed or --road-seeds, not both")
    if request.scenario.kind != "random":
        parser.error(f"--road-seeds: applies to random roads only, not {request.scenario.kind!r}")
    if len(args.road_seeds) > MAX_ROAD_SEEDS:
        parser.error(f"--road-seeds: at most {MAX_ROAD_SEEDS} seeds, got {len(args.road_seeds)}")
    body = request.model_dump(mode="json")

    def flag_of(loc):
        return "--road-seeds" if loc[-1] == "road_seed" else _flag_of(loc, SIMULATE_FLAGS)

    return [build(parser, SimulationRequest, body | {"scenario": body["scenario"] | {"road_seed": seed}}, flag_of)
            for seed in args.road_seeds]


def spread(values) -> dict[str, float]:
    """Mean, sample standard deviation (n - 1; 0 for one value), minimum and maximum."""
    values = np.asarray(values, dtype=float)
    std = float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
    return {"mean": float(np.mean(values)), "std": std, "min": float(np.min(values)), "max": float(np.max(values))}


def run_road_seeds(parser, args, request: SimulationRequest) -> int:
    """`simulate --road-seeds`: every metric once per road seed, and its spread over the seeds."""
    if args.plot:
        parser.error("--plot: draws one run, not --road-seeds")
    runs = []
    for seeded in seed_requests(parser, args, request):
        result = _simulate_once(parser, seeded, args.rtol)
        if result is None:
            return 1
        runs.append({"road_seed": seeded.scenario.model_dump()["road_seed"], "metrics": result.metrics})
    names = [name for name in METRICS if all(name in r["metrics"] for r in runs)]
    report = {"scenario": request.scenario.as_dict(), "parameters": request.parameters().as_dict(),
              "road_seeds": [r["road_seed"] for r in runs],
              "spread": {name: spread([r["metrics"][name] for r in runs]) for name in names}, "runs": runs}
    print(strict_json(report) if args.json else _readable_spread(report))
    return 0


def _readable_spread(report: dict) -> str:
    seeds = report["road_seeds"]
    lines = [f"{len(seeds)} road seeds ({', '.join(map(str, seeds))}), {report['scenario']['run_time']:g} s each, "
             f"m_s = {report['parameters']['m_s']:g} kg",
             f"{'metric':<12}{'mean':>12}{'std':>12}{'min':>12}{'max':>12}  unit"]
    for name, s in report["spread"].items():
        lines.append(f"{name:<12}" + "".join(f"{s[k]:>12.5g}" for k in ("mean", "std", "min", "max"))
                     + f"  {METRICS[name].unit}")
    return "\n".join(lines)


def _readable(s: dict) -> str:
    o, eq = s["objectives"], s["equilibrium"]
    lines = [
        f"scenario     {s['scenario']['kind']} ({s['scenario']['run_time']:g} s), m_s = {s['parameters']['m_s']:g} kg"
        + (f", user {s['parameters']['m_u']:g} kg (model pitch)" if s.get("model") == "pitch" else ""),
        f"f1 comfort   {o['f1']:.4f} m/s^2 RMS   (ISO 2631 W_k weighted {o.get('f1w', float('nan')):.4f} m/s^2: "
        f"{s['comfort']})",
        f"f2 holding   {o['f2']:.3f} N",
        f"f3 travel    {o['f3']:.5f} m RMS spring deformation",
        f"peak |z''|   {s['peak_acceleration']:.3f} m/s^2",
    ]
    if eq:
        pitch = f"theta = {eq['theta']:.6f} rad, " if "theta" in eq else ""
        lines.append(f"equilibrium  z = {eq['z']:.6f} m, {pitch}gamma = {eq['gamma']:.6f} rad, "
                     f"F_zf = {eq['F_zf']:.2f} N, F_zr = {eq['F_zr']:.2f} N")
    for tyre, spans in s["lift_off"].items():
        text = ", ".join(f"{a:.3f}-{b:.3f} s" for a, b in spans) or "none"
        lines.append(f"lift-off     {tyre}: {text}")
    lines.append("metrics (MODEL.md §7 and §11)")
    for name, value in s["metrics"].items():
        lines.append(f"  {name:<12}{value:>12.5g} {METRICS[name].unit:<9} {METRICS[name].description}")
    if s.get("comfort_note"):
        lines.append(f"note         {s['comfort_note']}")
    return "\n".join(lines)


def study_base(parser: argparse.ArgumentParser, args) -> tuple[dict, str | None]:
    """The study the flags change: a preset's, a file's (its label `name` dropped) or the default; and its source."""
    if args.preset is not None and args.spec is not None:
        parser.error("--spec: give --preset or --spec, not both")
    if args.preset is not None:
        return PRESETS[args.preset].to_dict(), f"--preset {args.preset}"
    if args.spec is None:
        return {}, None
    data = read_json_object(parser, "--spec", args.spec, "the study")
    return {k: v for k, v in data.items() if k != "name"}, "--spec"


def _with_scenario_flags(data: dict, flags: dict) -> dict:
    """The scenario flags in each scenario; a study without `scenarios` gets the default one (the paper's road
    for the paper's 5 s, unless the flags say otherwise) with the flags."""
    if "scenarios" not in data:
        default = {"duration": PAPER_DURATION} if flags.get("kind", "random") == "random" else {}
        return data | {"scenarios": [default | flags]}
    if flags and isinstance(data["scenarios"], list):
        return data | {"scenarios": [s | flags if isinstance(s, dict) else s for s in data["scenarios"]]}
    return data


def study_from_args(parser: argparse.ArgumentParser, args) -> StudySpec:
    """The StudySpec of the `optimise` flags (exit 2 naming the flag if it is refused)."""
    base, source = study_base(parser, args)
    given, scenario_given = _given(args, STUDY_FLAGS), scenario_fields(args)
    bounds = dict(args.bounds)
    base_variables = base.get("variables") if isinstance(base.get("variables"), dict) else None
    names = args.variables if args.variables is not None else list(base_variables or DESIGN_VARIABLES)
    for name in bounds:
        if name not in names:
            parser.error(f"--bounds {name}: not among --variables")
    data = _with_scenario_flags(base | given, scenario_given)
    fixed = dict(args.parameters)
    if fixed:
        stored = base.get("parameters")
        data["parameters"] = (stored if isinstance(stored, dict) else {}) | fixed
    if args.variables is not None or bounds:
        every = DESIGN_VARIABLES | EXTRA_VARIABLES
        default = {name: (lb, ub) for name, (_, lb, ub) in every.items()} | (base_variables or {})
        data["variables"] = {name: bounds.get(name, default.get(name)) for name in names}

    def flag_of(loc):
        if loc[0] == "variables" and (args.variables is not None or bounds):
            if len(loc) > 1:
                return f"--bounds {loc[1]}" if loc[1] in bounds else f"--variables {loc[1]}"
            return "--variables"
        if loc[0] == "parameters" and fixed:  # the chair's error names the parameter it is about
            return f"--set {loc[1]}" if len(loc) > 1 else "--set"
        scenario_field = loc[2] if loc[0] == "scenarios" and len(loc) > 2 else None
        if loc[0] in given or scenario_field in scenario_given or source is None:
            return _flag_of(loc, STUDY_FLAGS)
        return f"{source} {_dotted(loc)}"

    spec = build(parser, StudySpec, data, flag_of)
    check_scenario_flags(parser, args, spec.scenarios)
    return spec


def _progress_bar(p) -> None:
    width = 30
    done = int(width * p.generation / p.n_gen)
    sys.stderr.write(f"\r[{'#' * done}{'.' * (width - done)}] gen {p.generation}/{p.n_gen}  evals {p.n_eval}  "
                     f"HV {p.hypervolume:.4g}  {p.elapsed:.1f} s, ~{p.eta:.0f} s left ")
    sys.stderr.flush()


def run_optimise(parser, args) -> int:
    spec = study_from_args(parser, args)
    resume = None
    if args.resume:
        try:
            resume = Path(args.resume).read_bytes()
        except OSError as err:
            parser.error(f"--resume: cannot read {args.resume}: {err.strerror}")
    from .checkpoint import CheckpointError
    from .optimise import Checkpointer, Reporter  # pymoo where a study runs: start-up time (docs/performance.md)

    callbacks = [Reporter(_progress_bar)] if sys.stderr.isatty() else []
    if args.checkpoint:
        callbacks.append(Checkpointer(Path(args.checkpoint).write_bytes))
    try:
        result = run_study(spec, callbacks, resume=resume)
    except CheckpointError as err:  # not one of ours, or of another study
        parser.error(f"--resume: {err}")
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    front = Front.of_study(result)
    record = front.model_dump(mode="json") | {"spec": spec.to_dict()}
    if args.out:
        Path(args.out).write_text(json.dumps(record, indent=1))
    if args.csv:
        about = [f"spec: {json.dumps(spec.to_dict(), separators=(',', ':'))}", f"model: {spec.model}"]
        Path(args.csv).write_text(front_csv(front, about))
    print(json.dumps(record) if args.json else _front_summary(front))
    if not (args.json or args.no_review):
        print("\n".join(review_compromise(spec, front)))
    return 0


def _front_summary(front: Front) -> str:
    """The paper's Tab. 8 (compromise and best design per criterion, variables included), then the
    compromise's metrics in each scenario and its constraints."""
    table = front.table
    if table is None:
        return "no feasible design found"
    rows = table.rows
    names = table.variables + table.objectives
    lines = [f"{len(front.F)} non-dominated designs after {front.n_gen} generations, "
             f"{front.n_eval} evaluations, hypervolume {front.hypervolume[-1]:.5g}",
             "objectives " + ", ".join(f"{o}:{a}" for o, a in zip(front.objectives, front.aggregates))
             + " over " + "; ".join(f"{s.name} ({s.run_time:.4g} s)" for s in front.scenarios)]
    if front.termination_reason == "ftol":
        lines.append(f"stopped by the function tolerance after {front.n_gen} generations")
    if not front.feasible_found:
        lines.append("no feasible design found: these are the least infeasible")
    lines.append(f"{'':>12}" + "".join(f"{r.label:>14}" for r in rows))
    for name in names:
        values = [r.x.get(name, r.f.get(name)) for r in rows]
        lines.append(f"{name:>12}" + "".join(f"{v:>14.6g}" for v in values))
    return "\n".join(lines + _compromise_metrics(front))


def _compromise_metrics(front: Front) -> list[str]:
    """Every metric of the compromise in each scenario, and each constraint's value G (<= 0 satisfied)."""
    i = front.compromise.index if front.compromise else 0
    scenarios = list(front.metrics)
    lines = ["compromise in each scenario", f"{'':>12}" + "".join(f"{name[:18]:>20}" for name in scenarios)]
    for metric in METRICS:
        values = [front.metrics[name].get(metric, [None] * (i + 1))[i] for name in scenarios]
        if any(v is not None for v in values):
            lines.append(f"{metric:>12}" + "".join(f"{'-' if v is None else f'{v:.5g}':>20}" for v in values)
                         + f"  {METRICS[metric].unit}")
    for c, g in zip(front.constraints, front.G[i]):
        value = "-" if g is None else f"{g:.4g}"
        lines.append(f"constraint {c}: G = {value} ({'satisfied' if g is not None and g <= 0 else 'violated'})")
    return lines


def run_metrics(parser, args) -> int:
    catalogue = [{"name": m.name, "unit": m.unit, "description": m.description} for m in METRICS.values()]
    if args.json:
        print(json.dumps(catalogue, indent=1))
    else:
        print("\n".join(f"{m['name']:<12} {m['unit']:<9} {m['description']}" for m in catalogue))
    return 0


RUNS = {"simulate": run_simulate, "optimise": run_optimise, "evaluate": run_evaluate, "metrics": run_metrics}
