"""Command line: `python -m wheelchair simulate ...` (and more sub-commands).

Bad input exits with status 2 and a message that names the flag (argparse's
convention); a failed integration exits with status 1.
"""
from __future__ import annotations

import argparse
import json
import sys

from pathlib import Path

from . import bench
from .objectives import OBJECTIVES
from .parameters import PARAMETER_INFO, PARAMETER_NAMES, ParameterError
from .scenarios import SCENARIOS, Scenario, ScenarioError
from .simulate import START_OPTIONS, SimulationError, simulate_design
from .study import DESIGN_VARIABLES, StudyError, StudySpec, run_study

_SCENARIO_FLAGS = {"kind": "--scenario", "road_class": "--road-class", "phi0": "--phi0", "speed_kmh": "--speed-kmh",
                   "duration": "--duration", "road_seed": "--road-seed", "n_sines": "--n-sines"}


def _assignment(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    if name not in PARAMETER_INFO:
        raise argparse.ArgumentTypeError(f"unknown parameter {name!r}; known: {' '.join(PARAMETER_NAMES)}")
    try:
        return name, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name}: {value!r} is not a number") from None


def add_road_flags(parser: argparse.ArgumentParser) -> None:
    """The flags that choose a road: shared by `simulate` and `optimise`."""
    road = parser.add_mutually_exclusive_group()
    road.add_argument("--road-class", choices=list("ABCDEFGH"), help="ISO 8608 class, by its mean Phi_0")
    road.add_argument("--phi0", type=float, help="road roughness Phi_0 at 1 rad/m, m^2/(rad/m) (default 5e-6)")
    parser.add_argument("--speed-kmh", type=float, default=8.0, help="driving speed, km/h (default 8)")
    parser.add_argument("--duration", type=float, help="run length, s (default: step 3, bump 2, random 5)")
    parser.add_argument("--road-seed", type=int, default=0, help="seed of the road's random phases (default 0)")
    parser.add_argument("--n-sines", type=int, default=200, help="number of sines of the random road (default 200)")
    parser.add_argument("--user-mass", action="store_true", help="add the user's 80 kg to the sprung mass")


def scenario_from_args(parser: argparse.ArgumentParser, args, kind: str) -> Scenario:
    if kind not in ("random", "road_bump") and (args.road_class or args.phi0 is not None):
        parser.error(f"{'--road-class' if args.road_class else '--phi0'}: applies to road scenarios only, not {kind!r}")
    try:
        return Scenario(kind=kind, road_class=args.road_class, phi0=args.phi0, speed_kmh=args.speed_kmh,
                        duration=args.duration, road_seed=args.road_seed, n_sines=args.n_sines)
    except ScenarioError as err:
        parser.error(f"{_SCENARIO_FLAGS.get(err.name, err.name)}: {err.reason}")


def _add_simulate(sub) -> None:
    p = sub.add_parser("simulate", help="simulate one design on a scenario")
    p.add_argument("--scenario", choices=list(SCENARIOS), default="random", help="load case (default random)")
    p.add_argument("--set", dest="overrides", action="append", type=_assignment, default=[], metavar="NAME=VALUE",
                   help=f"override a parameter (SI units); names: {' '.join(PARAMETER_NAMES)}")
    add_road_flags(p)
    p.add_argument("--start", choices=list(START_OPTIONS), default="equilibrium",
                   help="initial state: " + "; ".join(f"{k}: {v}" for k, v in START_OPTIONS.items()))
    p.add_argument("--rtol", type=float, default=1e-9, help="relative tolerance of the integrator (default 1e-9)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", help="also draw the time histories to a PNG")
    p.set_defaults(run=run_simulate, parser=p)


def run_simulate(parser, args) -> int:
    scenario = scenario_from_args(parser, args, args.scenario)
    if not 0 < args.rtol < 1:
        parser.error("--rtol: must be between 0 and 1")
    try:
        result = simulate_design(scenario, dict(args.overrides), args.user_mass, start=args.start, rtol=args.rtol)
    except ParameterError as err:
        parser.error(f"--set {err.name}: {err.reason}")
    except SimulationError as err:
        print(f"simulation failed: {err}", file=sys.stderr)
        return 1
    summary = result.summary()
    if args.plot:
        from .plotting import plot_histories
        plot_histories({"design": result}, args.plot, f"{scenario.kind}: {SCENARIOS[scenario.kind]}")
    print(json.dumps(summary, indent=2) if args.json else _readable(summary))
    return 0


def _readable(s: dict) -> str:
    o, eq = s["objectives"], s["equilibrium"]
    lines = [
        f"scenario     {s['scenario']['kind']} ({s['scenario']['run_time']:g} s), m_s = {s['parameters']['m_s']:g} kg",
        f"f1 comfort   {o['f1']:.4f} m/s^2 RMS   (ISO 2631 W_k weighted {o.get('f1w', float('nan')):.4f} m/s^2: "
        f"{s['comfort']})",
        f"f2 holding   {o['f2']:.3f} N",
        f"f3 travel    {o['f3']:.5f} m RMS spring deformation",
        f"peak |z''|   {s['peak_acceleration']:.3f} m/s^2",
    ]
    if eq:
        lines.append(f"equilibrium  z = {eq['z']:.6f} m, gamma = {eq['gamma']:.6f} rad, "
                     f"F_zf = {eq['F_zf']:.2f} N, F_zr = {eq['F_zr']:.2f} N")
    for tyre, spans in s["lift_off"].items():
        text = ", ".join(f"{a:.3f}-{b:.3f} s" for a, b in spans) or "none"
        lines.append(f"lift-off     {tyre}: {text}")
    return "\n".join(lines)


_STUDY_FLAGS = {"pop_size": "--pop-size", "n_gen": "--generations", "seed": "--seed", "objectives": "--objectives",
                "crossover_prob": "--crossover-prob", "crossover_eta": "--crossover-eta",
                "mutation_prob": "--mutation-prob", "mutation_eta": "--mutation-eta", "ftol": "--ftol",
                "termination": "--termination"}


def _bound(text: str) -> tuple[str, tuple[float, float]]:
    name, sep, rest = text.partition("=")
    low, sep2, high = rest.partition(":")
    if not (sep and sep2):
        raise argparse.ArgumentTypeError(f"expected NAME=LOWER:UPPER, got {text!r}")
    try:
        return name, (float(low), float(high))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name}: bounds {rest!r} are not numbers") from None


def _add_optimise(sub) -> None:
    p = sub.add_parser("optimise", help="NSGA-II over the suspension design variables")
    p.add_argument("--scenario", choices=list(SCENARIOS), default="random", help="load case (default random)")
    p.add_argument("--variables", default=",".join(DESIGN_VARIABLES),
                   help=f"comma-separated design variables (default all: {','.join(DESIGN_VARIABLES)})")
    p.add_argument("--bounds", action="append", type=_bound, default=[], metavar="NAME=LOWER:UPPER",
                   help="bounds of a design variable (default: the paper's Tab. 5)")
    p.add_argument("--objectives", default="f1,f2,f3", help=f"two or three of {','.join(OBJECTIVES)} (default f1,f2,f3)")
    p.add_argument("--pop-size", type=int, default=250, help="population (default 250, the paper's)")
    p.add_argument("--generations", type=int, default=400, help="generations (default 400, the paper's)")
    p.add_argument("--seed", type=int, default=1, help="seed of the genetic algorithm (default 1)")
    p.add_argument("--crossover-prob", type=float, help="SBX probability (pymoo default 0.9; the paper's 0.8)")
    p.add_argument("--crossover-eta", type=float, help="SBX distribution index (pymoo default 15)")
    p.add_argument("--mutation-prob", type=float, help="polynomial mutation probability (pymoo default 0.9)")
    p.add_argument("--mutation-eta", type=float, help="polynomial mutation distribution index (pymoo default 20)")
    p.add_argument("--termination", choices=["n_gen", "tolerance"], default="n_gen",
                   help="stop after --generations, or earlier by pymoo's tolerance (--ftol)")
    p.add_argument("--ftol", type=float, default=1e-4, help="objective-space tolerance (default 1e-4)")
    add_road_flags(p)
    p.add_argument("--checkpoint", metavar="FILE", help="write a checkpoint here after every generation")
    p.add_argument("--resume", metavar="FILE", help="continue the run saved in this checkpoint")
    p.add_argument("--out", metavar="FRONT.json", help="write the front (X, F, norms, compromise) as JSON")
    p.add_argument("--csv", metavar="FRONT.csv", help="write the front as CSV")
    p.add_argument("--json", action="store_true", help="print the front as one JSON object")
    p.set_defaults(run=run_optimise, parser=p)


def study_from_args(parser: argparse.ArgumentParser, args) -> StudySpec:
    scenario = scenario_from_args(parser, args, args.scenario)
    names = [n for n in args.variables.split(",") if n]
    bounds = dict(args.bounds)
    for name in bounds:
        if name not in names:
            parser.error(f"--bounds {name}: not among --variables")
    variables = {n: bounds.get(n, DESIGN_VARIABLES.get(n, (None, 0.0, 0.0))[1:]) for n in names}
    try:
        return StudySpec(variables=variables, objectives=tuple(o for o in args.objectives.split(",") if o),
                         scenario=scenario, user_mass=args.user_mass, pop_size=args.pop_size, n_gen=args.generations,
                         seed=args.seed, crossover_prob=args.crossover_prob, crossover_eta=args.crossover_eta,
                         mutation_prob=args.mutation_prob, mutation_eta=args.mutation_eta,
                         termination=args.termination, ftol=args.ftol)
    except StudyError as err:
        if err.name.startswith("variables"):
            variable = err.name.partition(".")[2]
            flag = f"--bounds {variable}" if variable in bounds else "--variables"
            parser.error(f"{flag}: {variable + ': ' if flag == '--variables' and variable else ''}{err.reason}")
        parser.error(f"{_STUDY_FLAGS.get(err.name, err.name)}: {err.reason}")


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
    checkpoint = (lambda state: Path(args.checkpoint).write_bytes(state)) if args.checkpoint else None
    try:
        result = run_study(spec, progress=_progress_bar if sys.stderr.isatty() else None,
                           checkpoint=checkpoint, resume=resume)
    except ValueError as err:  # a checkpoint that does not belong to this study
        parser.error(f"--resume: {err}")
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    front = result.to_dict() | {"spec": spec.to_dict()}
    if args.out:
        Path(args.out).write_text(json.dumps(front, indent=1))
    if args.csv:
        Path(args.csv).write_text(result.to_csv())
    print(json.dumps(front) if args.json else _front_summary(front))
    return 0


def _front_summary(front: dict) -> str:
    """The paper's Tab. 8: compromise and best design per criterion, variables included."""
    table = front["table"]
    if table is None:
        return "no feasible design found"
    rows = table["rows"]
    names = table["variables"] + table["objectives"]
    lines = [f"{len(front['F'])} non-dominated designs after {front['n_gen']} generations, "
             f"{front['n_eval']} evaluations, hypervolume {front['hypervolume'][-1]:.5g}",
             f"{'':>12}" + "".join(f"{r['label']:>14}" for r in rows)]
    for name in names:
        values = [r["x"].get(name, r["f"].get(name)) for r in rows]
        lines.append(f"{name:>12}" + "".join(f"{v:>14.6g}" for v in values))
    return "\n".join(lines)


def _add_bench(sub) -> None:
    p = sub.add_parser("bench", help="speed and accuracy of the batched evaluator; the paper-scale study")
    p.add_argument("--designs", type=int, default=50, help="random designs compared with the accurate simulator")
    p.add_argument("--pop-size", type=int, default=250, help="population of the timed study (default 250)")
    p.add_argument("--generations", type=int, default=400, help="generations of the timed study (default 400)")
    p.set_defaults(run=run_bench, parser=p)


def run_bench(parser, args) -> int:
    for name in ("designs", "pop_size", "generations"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')}: must be >= 1")
    bench.run(args.designs, args.pop_size, args.generations)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m wheelchair", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    _add_simulate(sub)
    _add_optimise(sub)
    _add_bench(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    return args.run(args.parser, args)  # the sub-command's parser, so errors show its usage


if __name__ == "__main__":
    sys.exit(main())
