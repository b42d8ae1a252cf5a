"""Command line: `python -m wheelchair simulate ...` (and more sub-commands).

Bad input exits with status 2 and a message that names the flag (argparse's
convention); a failed integration exits with status 1.
"""
from __future__ import annotations

import argparse
import json
import sys

from .parameters import PARAMETER_INFO, PARAMETER_NAMES, ParameterError
from .scenarios import SCENARIOS, Scenario, ScenarioError
from .simulate import SimulationError, simulate_design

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
    p.add_argument("--start", choices=["equilibrium", "zero"], default="equilibrium",
                   help="initial state: static equilibrium (default) or the paper's y = 0")
    p.add_argument("--rtol", type=float, default=1e-9, help="relative tolerance of the integrator (default 1e-9)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", help="also draw the time histories to a PNG")
    p.set_defaults(run=run_simulate)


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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m wheelchair", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    _add_simulate(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    sub = parser._subparsers._group_actions[0].choices[args.command]  # the sub-command's parser, for its errors
    return args.run(sub, args)


if __name__ == "__main__":
    sys.exit(main())
