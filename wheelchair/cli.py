"""Command line: `python -m wheelchair simulate ...` (and more sub-commands).

Bad input exits with status 2 and a message that names the flag (argparse's
convention); a failed integration exits with status 1. The flags build the same
requests as the API (Scenario, SimulationRequest, StudySpec), so a refused value
gets the same message here as in the API's 422: `FLAG: MESSAGE`.

This module is the parser; `commands` builds the requests and runs them, and `__main__` calls
one after the other. The parser's help comes from the fields' declarations in `fields` (plain
data) and from the scenario kinds' JSON schema (scenario_schema.json, generated from scenarios.py),
so `--help` and a parse error load neither numpy nor pydantic (docs/performance.md, "Start-up").
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from .fields import (DESIGN_VARIABLES, EXTRA_VARIABLES, PRECISIONS, PRESET_NAMES, SIMULATION, START_OPTIONS, STUDY,
                     TERMINATIONS)
from .parameters import MODELS, PARAMETER_NAMES

# The scenario kinds' schema as scenarios.write_schema() wrote it (tests/wheelchair/test_scenarios.py
# checks that it is today's): each field with its description, default, bounds and flag.
SCENARIO_SCHEMA = json.loads(Path(__file__).with_name("scenario_schema.json").read_text())


def scenario_kinds(schema: dict) -> dict[str, dict]:
    """kind -> its schema (properties, description), in the order the kinds were declared."""
    definitions = [schema["$defs"][choice["$ref"].rsplit("/", 1)[1]] for choice in schema["oneOf"]]
    return {d["properties"]["kind"]["const"]: d for d in definitions}


def scenario_fields(schema: dict) -> dict[str, tuple[dict, list[str]]]:
    """field -> (its schema in the first kind that has it, the kinds that have it)."""
    fields: dict[str, tuple[dict, list[str]]] = {}
    for kind, definition in scenario_kinds(schema).items():
        for name, prop in definition["properties"].items():
            fields.setdefault(name, (prop, []))[1].append(kind)
    return fields


def scenario_flags(schema: dict) -> dict[str, str]:
    """field -> its flag: the `flag` of its metadata, else --NAME (null: none, e.g. a scenario's name)."""
    flags = {name: prop.get("flag", "--" + name.replace("_", "-")) for name, (prop, _) in scenario_fields(schema).items()}
    return {name: flag for name, flag in flags.items() if flag}


# Where each field of a request comes from on the command line. A refused field is reported
# as `FLAG: MESSAGE`, the message being the request's own (the API's 422 says the same).
SCENARIO_FLAGS = scenario_flags(SCENARIO_SCHEMA)
SIMULATE_FLAGS = {"user_mass": "--user-mass", "start": "--start", "model": "--model"}  # and --set NAME=VALUE
STUDY_FLAGS = {"user_mass": "--user-mass", "objectives": "--objectives", "constraints": "--constraint",
               "pop_size": "--pop-size", "n_gen": "--generations", "seed": "--seed",
               "crossover_prob": "--crossover-prob", "crossover_eta": "--crossover-eta",
               "mutation_prob": "--mutation-prob", "mutation_eta": "--mutation-eta", "termination": "--termination",
               "ftol": "--ftol", "model": "--model", "precision": "--precision"}
MAX_ROAD_SEEDS = 100  # simulate --road-seeds: one accurate run per seed


def _dest(flag: str) -> str:
    return flag.lstrip("-").replace("-", "_")


def _help(table: dict[str, dict], name: str, default: bool = True) -> str:
    """A flag's help: the field's description in its declaration (a table of `fields`), and its default."""
    return _described(table[name], default)


def _described(field: dict, default: bool = True) -> str:
    """The help of a field's declaration or JSON schema: its description and its default."""
    text = field["description"]
    value = field.get("default")
    if default and value is not None:
        shown = ",".join(value) if isinstance(value, tuple) else f"{value:g}" if isinstance(value, float) else value
        text += f" (default {shown})"
    return text.replace("%", "%%")


def _choices(values) -> str:
    return "{" + ",".join(values) + "}"


def _value(text: str) -> int | float | str:
    """A flag's text as a JSON body would carry it: a number if it spells one, else the text.

    So `--pop-size 1.5` and {"pop_size": 1.5} are the same value and get the same message.
    """
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _comma_list(text: str) -> list[str]:
    return [name for name in text.split(",") if name]


def _assignment(text: str) -> tuple[str, int | float | str]:
    name, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name, _value(value)  # the request checks the name and the number


def _kind_help(schema: dict) -> str:
    kinds = scenario_kinds(schema)
    return ("the load case: " + "; ".join(f"{k}: {d['description']}" for k, d in kinds.items())
            + f" (default {next(iter(kinds))})").replace("%", "%%")


def _field_help(prop: dict, kinds: list[str], every_kind: bool) -> str:
    """A scenario flag's help: the kinds that read it (unless all do), its description, its default."""
    text = _described(prop)
    return text if every_kind else f"{', '.join(kinds)}: {text}"


def _choices_of(prop: dict) -> list[str] | None:
    for branch in prop.get("anyOf", [prop]):
        if "enum" in branch:
            return branch["enum"]
    return None


def add_scenario_flags(parser: argparse.ArgumentParser, schema: dict) -> None:
    """A flag per field of the scenario kinds (their schema), and --user-mass: shared by `simulate` and `optimise`."""
    every_kind = len(scenario_kinds(schema))
    flags = scenario_flags(schema)
    for name, (prop, kinds) in scenario_fields(schema).items():
        if name not in flags:
            continue
        if name == "kind":
            parser.add_argument(flags[name], metavar=_choices(scenario_kinds(schema)), help=_kind_help(schema))
            continue
        choices = _choices_of(prop)
        parser.add_argument(flags[name], metavar=_choices(choices) if choices else None,
                            help=_field_help(prop, kinds, len(kinds) == every_kind))
    parser.add_argument("--user-mass", action="store_true", default=None,
                        help=_help(SIMULATION, "user_mass", False))


def _add_simulate(sub, schema: dict) -> None:
    p = sub.add_parser("simulate", help="simulate one design on a scenario")
    p.add_argument("--set", dest="overrides", action="append", type=_assignment, default=[], metavar="NAME=VALUE",
                   help=f"override a parameter (SI units); names: {' '.join(PARAMETER_NAMES)}")
    add_scenario_flags(p, schema)
    p.add_argument("--start", metavar=_choices(START_OPTIONS), help=_help(SIMULATION, "start"))
    p.add_argument("--model", metavar=_choices(MODELS), help=_help(SIMULATION, "model"))
    p.add_argument("--rtol", type=float, default=1e-9, help="relative tolerance of the integrator (default 1e-9)")
    p.add_argument("--road-seeds", metavar="0-9", type=_seed_list,
                   help="simulate once per road seed (e.g. 0-9 or 0,3,7) and report each metric's mean, standard "
                   f"deviation (n - 1), minimum and maximum over the seeds; random roads only, at most {MAX_ROAD_SEEDS}")
    p.add_argument("--json", action="store_true", help="print one JSON object (every metric included)")
    p.add_argument("--plot", metavar="FILE.png", help="also draw the time histories to a PNG")
    p.set_defaults(parser=p)


def _seed_list(text: str) -> list[int]:
    """'0-9', '0,3,7' or '0-4,9' as the seeds, in order, each once."""
    seeds: list[int] = []
    try:
        for part in filter(None, text.split(",")):
            low, dash, high = part.partition("-")
            span = range(int(low), int(high) + 1) if dash else [int(low)]
            seeds += [seed for seed in span if seed not in seeds]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seeds like 0-9 or 0,3,7, got {text!r}") from None
    if not seeds:
        raise argparse.ArgumentTypeError(f"expected seeds like 0-9 or 0,3,7, got {text!r}")
    return seeds


def _bound(text: str) -> tuple[str, tuple[int | float | str, int | float | str]]:
    name, sep, rest = text.partition("=")
    low, sep2, high = rest.partition(":")
    if not (sep and sep2):
        raise argparse.ArgumentTypeError(f"expected NAME=LOWER:UPPER, got {text!r}")
    return name, (_value(low), _value(high))  # the study checks the numbers


def _add_optimise(sub, schema: dict) -> None:
    p = sub.add_parser("optimise", help="NSGA-II over the suspension design variables")
    p.add_argument("--preset", choices=PRESET_NAMES, help="start from a ready study (docs/studies.md); "
                   "the other flags change it, a scenario flag in each of its scenarios")
    p.add_argument("--spec", metavar="STUDY.json", help="start from a study file, the API's request body; the other "
                   "flags change it, a scenario flag in each of its scenarios")
    p.add_argument("--variables", type=_comma_list,
                   help=f"comma-separated design variables (default: {','.join(DESIGN_VARIABLES)}; also "
                   f"{','.join(EXTRA_VARIABLES)})")
    p.add_argument("--bounds", action="append", type=_bound, default=[], metavar="NAME=LOWER:UPPER",
                   help="bounds of a design variable (default: the paper's Tab. 5)")
    p.add_argument("--set", dest="parameters", action="append", type=_assignment, default=[], metavar="NAME=VALUE",
                   help="fix a parameter of the chair in every scenario (SI units, as simulate's --set; a scenario's "
                   "overrides and the design variables take precedence), repeatable")
    p.add_argument("--objectives", type=_comma_list, metavar="f1w:mean,f2d:max,...",
                   help=_help(STUDY, "objectives", False) + " (default f1,f2,f3); `python -m wheelchair metrics` lists "
                   "the metrics")
    p.add_argument("--constraint", action="append", metavar="liftoff_f:max<=0.02",
                   help="a constraint, repeatable; the flags replace the preset's or the file's constraints. "
                   + _help(STUDY, "constraints", False))
    for name, flag in STUDY_FLAGS.items():
        if name not in ("user_mass", "objectives", "constraints", "termination", "model", "precision"):
            p.add_argument(flag, help=_help(STUDY, name))
    p.add_argument("--termination", metavar=_choices(TERMINATIONS), help=_help(STUDY, "termination"))
    p.add_argument("--model", metavar=_choices(MODELS), help=_help(STUDY, "model"))
    p.add_argument("--precision", metavar=_choices(PRECISIONS), help=_help(STUDY, "precision"))
    add_scenario_flags(p, schema)
    p.add_argument("--checkpoint", metavar="FILE", help="write a checkpoint here after every generation")
    p.add_argument("--resume", metavar="FILE", help="continue the run saved in this checkpoint")
    p.add_argument("--out", metavar="FRONT.json", help="write the front (X, F, norms, compromise) as JSON")
    p.add_argument("--csv", metavar="FRONT.csv", help="write the front as CSV")
    p.add_argument("--json", action="store_true", help="print the front as one JSON object")
    p.add_argument("--no-review", action="store_true", help="skip the compromise's review: its sensitivity in the "
                   "study's scenarios and its robustness over a matrix of roads, speeds, loads and curbs")
    p.set_defaults(parser=p)


EVALUATE_MATRIX_FLAGS = {"road_seeds": "--seeds", "road_classes": "--classes", "speeds_kmh": "--speeds",
                         "user_masses_kg": "--loads", "curb_heights": "--curbs", "duration": "--duration",
                         "band_hz": "--band-hz"}


def _design(text: str) -> dict[str, int | float | str]:
    """'K_s=15000,N_s=1800' as a design; '' or 'nominal' is the paper's chair."""
    if text.strip() in ("", "nominal"):
        return {}
    return dict(_assignment(part) for part in text.split(","))


def _add_evaluate(sub) -> None:
    p = sub.add_parser("evaluate", help="every metric of given designs on a robustness matrix or a study's scenarios, "
                       "and their sensitivity (the batched kernel: seconds)")
    p.add_argument("--spec", metavar="EVALUATION.json", help="the API's request body (POST /evaluations/); the other "
                   "flags change it")
    p.add_argument("--design", action="append", type=_design, default=[], metavar="NAME=VALUE,...",
                   help="a design, repeatable: parameter values (SI units, as --set); 'nominal' is the paper's chair "
                   "(default: the paper's chair)")
    p.add_argument("--front", metavar="FRONT.json", help="add the compromise of this front (optimise --out) and the "
                   "study's nominal chair (its fixed parameters; the paper's chair if it has none) as designs")
    p.add_argument("--preset", choices=PRESET_NAMES, help="run in this preset study's scenarios instead of a matrix")
    p.add_argument("--model", metavar=_choices(MODELS), help=_help(SIMULATION, "model") + " (default: the --front's "
                   "study's, else paper)")
    p.add_argument("--seeds", type=_seed_list, metavar="1-4", help="the matrix's road seeds (default 1-4)")
    p.add_argument("--classes", type=_comma_list, metavar="B,C,D", help="the matrix's ISO 8608 classes (default B,C,D)")
    p.add_argument("--speeds", type=_comma_list, metavar="4,12", help="the matrix's speeds, km/h (default 4,12)")
    p.add_argument("--loads", type=_comma_list, metavar="0,80", help="the matrix's users on board, kg (default 0,80)")
    p.add_argument("--curbs", type=_comma_list, metavar="0.05,0.1", help="the matrix's curb heights, m (default "
                   "0.05,0.1; 'none' for no curb)")
    p.add_argument("--duration", help="each matrix road's run length, s (default one period of the road)")
    p.add_argument("--band-hz", type=_comma_list, metavar="0.5,20", help="the matrix roads' band in Hz at their "
                   "speed (default: the paper's Tab. 6 band in rad/m)")
    p.add_argument("--sensitivity", type=_comma_list, metavar="K_s,N_s,...", help="variables of which every metric's "
                   "elasticity d ln metric / d ln variable is computed")
    p.add_argument("--step", help="relative step of the central differences (default 0.05)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object (as the API's)")
    p.set_defaults(parser=p)


def _add_metrics(sub) -> None:
    # The catalogue is metrics.TABLE, which needs numpy: this command lists it, not --help (start-up time).
    p = sub.add_parser("metrics", help="list the metrics (objectives and constraints): name, unit, meaning")
    p.add_argument("--json", action="store_true", help="print them as a JSON list, as GET /defaults/objectives")
    p.set_defaults(parser=p)


def build_parser(schema: dict = SCENARIO_SCHEMA) -> argparse.ArgumentParser:
    """The parser, its scenario flags from `schema` (scenarios.scenario_schema() for kinds declared since)."""
    parser = argparse.ArgumentParser(prog="python -m wheelchair", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    _add_simulate(sub, schema)
    _add_optimise(sub, schema)
    _add_evaluate(sub)
    _add_metrics(sub)
    return parser
