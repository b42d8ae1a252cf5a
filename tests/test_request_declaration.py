"""One declaration of every request, three doors: the CLI, the science and the API agree on every field.

The walk goes through every field of SimulationRequest and StudySpec, and of the Scenario inside
each (the declarations of wheelchair/): the study's list of scenarios, walked in its first entry
(spelled on the command line by a flag on `--preset paper`); objectives and constraints, in their object and text
forms. It derives values from the field's own constraints and type (at each bound and just past it,
a wrong type, null, each choice of a Literal, each key of a dict), and puts each value through
- the science: Model.model_validate(body);
- the API: POST of the same JSON body to the real app (SQLite, embedded broker, no worker), its
  MAX_* ceilings lifted far above the declaration's bounds, so that the bounds seen are the
  declaration's and a ceiling set too wide cannot widen them;
- the CLI: the flags that spell the same value, through the parser and the function the command
  runs (`simulation_from_args`, `study_from_args`), which exit 2 with `FLAG: MESSAGE`.
All three must accept (and build the same request) or refuse with the same loc and message.
A value the CLI cannot spell (null, a wrong JSON type, an unknown field) is said so per case;
fields the CLI has no flag for are listed in NO_CLI_FLAG, and a field in neither list fails.
"""

import contextlib
import io
import json
import math
import types
import typing
from dataclasses import dataclass
from typing import Any

import pytest
from fastapi.testclient import TestClient
from pydantic import BaseModel, ValidationError
from pydantic.fields import FieldInfo

from backend.app.core.config import Settings
from backend.app.main import create_app
from wheelchair import cli, commands
from wheelchair.fields import DESIGN_VARIABLES
from wheelchair.metrics import METRICS
from wheelchair.parameters import PARAMETER_RULES, PITCH_ONLY, Parameters
from wheelchair.presets import ENGINEERING, PAPER
from wheelchair.scenarios import KINDS, PAPER_DURATION, Scenario
from wheelchair.simulate import SimulationRequest
from wheelchair.study import MAX_CONSTRAINTS, MAX_SCENARIOS, PHYSICAL_LIMITS, Constraint, Objective, StudySpec

API = "/api/v1"
COMMANDS = {"simulate": (SimulationRequest, "simulations"), "optimise": (StudySpec, "optimisations")}

# How the CLI spells each field (this test's own table; cli.py has its own and must agree).
SCENARIO_FIELD_FLAGS = {"kind": "--scenario", "road_class": "--road-class", "phi0": "--phi0",
                        "speed_kmh": "--speed-kmh", "duration": "--duration", "road_seed": "--road-seed",
                        "n_sines": "--n-sines", "curb_start": "--curb-start", "curb_height": "--curb-height",
                        "user_mass_kg": "--user-mass-kg", "step_time": "--step-time", "step_height": "--step-height",
                        "pulse_time": "--pulse-time", "pulse_height": "--pulse-height", "bump_start": "--bump-start",
                        "bump_length": "--bump-length", "bump_height": "--bump-height", "band_hz": "--band-hz"}
SCENARIO_FLAGS = {("scenario", name): flag for name, flag in SCENARIO_FIELD_FLAGS.items()}
# A study's scenarios: the scenario flags on a preset set the field in each of its scenarios.
STUDY_SCENARIO_FLAGS = {("scenarios", 0, name): flag for name, flag in SCENARIO_FIELD_FLAGS.items()}
ON_PRESET = ["--preset=paper"]
PAPER_SCENARIO = PAPER.scenarios[0].model_dump(mode="json")
CLI_FLAGS = {
    "simulate": SCENARIO_FLAGS | {("overrides",): "--set", ("user_mass",): "--user-mass", ("start",): "--start",
                                  ("model",): "--model"},
    "optimise": STUDY_SCENARIO_FLAGS | {
        ("variables",): "--variables/--bounds", ("objectives",): "--objectives", ("constraints",): "--constraint",
        ("user_mass",): "--user-mass", ("pop_size",): "--pop-size", ("n_gen",): "--generations", ("seed",): "--seed",
        ("crossover_prob",): "--crossover-prob", ("crossover_eta",): "--crossover-eta",
        ("mutation_prob",): "--mutation-prob", ("mutation_eta",): "--mutation-eta",
        ("termination",): "--termination", ("ftol",): "--ftol", ("model",): "--model", ("parameters",): "--set",
        ("precision",): "--precision"},
}
# Fields the command line has no flag for: a scenario's name (a study file names its scenarios), the
# list of scenarios itself (a preset or a study file gives it), and `weighted` (the CLI always reports
# the weighted f1). They are walked through the science and the API only.
NO_FLAG_FIELDS = ("name", "overrides")  # a scenario's own overrides: a preset or a study file gives them
# A scenario field is walked in the first kind that has it (the body and the flags name that kind);
# `kind` and the fields of every kind without one (a body without a kind is a random road).
KIND_OF = {name: kind for kind, cls in reversed(KINDS.items()) for name in cls.model_fields}
COMMON = set.intersection(*(set(cls.model_fields) for cls in KINDS.values()))
ANY_KIND = FieldInfo.from_annotation(typing.Literal[tuple(KINDS)])  # the union's choice of kind
NO_CLI_FLAG = {"simulate": [("scenario", name) for name in NO_FLAG_FIELDS] + [("weighted",)],
               "optimise": [("scenarios", 0, name) for name in NO_FLAG_FIELDS] + [("scenarios",)]}
BOOLEAN_FLAGS = {"--user-mass"}  # store_true: the CLI spells True (flag given) and False (not given) only


@dataclass
class Case:
    """One value at one field: the JSON body, the CLI's flags (None: it cannot spell it), the expected verdict."""

    command: str
    path: tuple[str, ...]
    value: Any
    body: dict
    argv: list[str] | None
    expect: bool | None  # None: a cross-field rule decides; the doors must still agree

    @property
    def id(self) -> str:
        return f"{self.command}:{'.'.join(map(str, self.path))}={self.value!r}"[:120]


def _is_model(annotation) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, BaseModel)


def _is_scenario(annotation) -> bool:
    """Scenario, or AnyScenario (the union of the kinds, Annotated on Scenario) inside a list."""
    return annotation is Scenario or typing.get_args(annotation)[:1] == (Scenario,)


def _scenario_leaves(prefix) -> list[tuple[tuple, Any]]:
    """Every kind's fields, each once (in the first kind that has it), and `kind` over every kind."""
    fields = {name: field for cls in reversed(KINDS.values()) for name, field in cls.model_fields.items()}
    return [((*prefix, name), ANY_KIND if name == "kind" else field) for name, field in fields.items()]


def _kind_of(path) -> dict:
    """The kind a scenario field is walked in, as a body gives it ({} for kind and the common fields)."""
    name = path[-1]
    return {} if name in COMMON else {"kind": KIND_OF[name]}


def _leaves(model: type[BaseModel], prefix=()) -> list[tuple[tuple, Any]]:
    """(path, FieldInfo) of every field, nested request models walked into, a list of them in its first entry.

    A list of scenarios is a field itself (its length) and its entry's fields; a list of another
    model (objectives, constraints) is one field, its values made by a COMPOUND function.
    """
    out = []
    for name, field in model.model_fields.items():
        inner = field.annotation
        (item,) = typing.get_args(inner) if typing.get_origin(inner) is list else (None,)
        if inner is Scenario:
            out += _scenario_leaves((*prefix, name))
        elif _is_model(inner):
            out += _leaves(inner, (*prefix, name))
        elif item is not None and _is_scenario(item):
            out += [((*prefix, name), field)] + _scenario_leaves((*prefix, name, 0))
        else:
            out.append(((*prefix, name), field))
    return out


def paths(command) -> list[tuple[tuple, Any]]:
    """Every field a command's request has."""
    model, _ = COMMANDS[command]
    return _leaves(model)


def _constraints(field) -> dict[str, Any]:
    found = {}
    for item in field.metadata:
        for name in ("ge", "gt", "le", "lt", "min_length", "max_length"):
            if getattr(item, name, None) is not None:
                found[name] = getattr(item, name)
    return found


def _split_optional(annotation) -> tuple[Any, bool]:
    """(X, True) for X | None, else (annotation, False)."""
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) in (typing.Union, types.UnionType) and type(None) in args:
        (inner,) = [a for a in args if a is not type(None)]
        return inner, True
    return annotation, False


def _down(x, kind):
    return x - 1 if kind is int else math.nextafter(x, -math.inf)


def _up(x, kind):
    return x + 1 if kind is int else math.nextafter(x, math.inf)


def _number_values(kind, c) -> list[tuple[Any, bool]]:
    """At each bound and just past it, then wrong types: the verdict each constraint implies."""
    values = []
    if "ge" in c:
        values += [(c["ge"], True), (_down(c["ge"], kind), False)]
    if "gt" in c:
        values += [(_up(c["gt"], kind), True), (c["gt"], False)]
    if "le" in c:
        values += [(c["le"], True), (_up(c["le"], kind), False)]
    if "lt" in c:
        values += [(_down(c["lt"], kind), True), (c["lt"], False)]
    values.append(("abc", False))
    values += [(1.5, False)] if kind is int else [(math.inf, False), (-math.inf, False), (math.nan, False)]
    return values


def _leaf_values(field) -> list[tuple[Any, bool]]:
    kind, optional = _split_optional(field.annotation)
    if typing.get_origin(kind) is typing.Literal:
        values = [(choice, True) for choice in typing.get_args(kind)] + [("no-such-choice", False), (12, False)]
    elif kind is bool:
        values = [(True, True), (False, True), ("maybe", False)]
    elif kind in (int, float):
        values = _number_values(kind, _constraints(field))
    elif kind is str:
        c = _constraints(field)
        values = [("x" * c["min_length"], True), ("x" * (c["min_length"] - 1), False), ("x" * c["max_length"], True),
                  ("x" * (c["max_length"] + 1), False), (12, False)]
    elif typing.get_origin(kind) is tuple:  # a band [low, high]: in order, two numbers
        values = [([1.0, 2.0], True), ([2.0, 1.0], False), ([1.0], False), ("abc", False), (["a", "b"], False)]
    else:
        raise AssertionError(f"no values for {field.annotation}: teach the walk this type")
    return values + [(None, optional)]


def _with(path: tuple, value) -> dict:
    """The body with `value` at `path`; a study's scenario is the paper's with that one field changed."""
    if path[:2] == ("scenarios", 0):
        return {"scenarios": [PAPER_SCENARIO | _kind_of(path) | {path[2]: value}]}
    body: dict = {}
    node = body
    for key in path[:-1]:
        node = node.setdefault(key, {})
    if path[0] == "scenario":
        node |= _kind_of(path)
    node[path[-1]] = value
    return body


def _text(value) -> str:
    if isinstance(value, list):  # a band as the CLI spells it, LOW,HIGH
        return ",".join(map(_text, value))
    return repr(value) if isinstance(value, float) and math.isfinite(value) else str(value)


def _leaf_argv(command, path, value) -> list[str] | None:
    flag = CLI_FLAGS[command].get(path)
    if flag is None or value is None:
        return None
    if flag in BOOLEAN_FLAGS:
        return {True: [flag], False: []}.get(value) if isinstance(value, bool) else None
    kind = [f"--scenario={_kind_of(path)['kind']}"] if path[0].startswith("scenario") and _kind_of(path) else []
    return (ON_PRESET if path[0] == "scenarios" else []) + kind + [f"{flag}={_text(value)}"]


def _objective_cases(field) -> list[tuple[Any, list[str] | None, bool | None]]:
    """Two or three metrics, as text ('f2d:max', 'f1' = mean) or objects; each aggregate; every metric once."""
    c, names = _constraints(field), list(METRICS)
    assert names[:3] == ["f1", "f2", "f3"]
    lists = [(names[: c["min_length"]], True), (names[: c["max_length"]], True),
             (names[: c["min_length"] - 1], False), (names[: c["max_length"] + 1], False),
             (["f1", "no-such"], False), (["f1", "f1"], False), (["f1", "f1w"], False), (["f2", "f1w"], True),
             (["f1w:mean", "f2d:max", "travel_rms:max"], True), (["f2:median", "f3"], False), (["f2:", "f3"], False),
             (["f2d:max", "f2d:mean"], False), (["f2:max:mean", "f3"], False)]
    lists += [([name, "f3" if name != "f3" else "f2"], True) for name in names if name not in ("f1", "f2", "f3")]
    cases = [(v, [f"--objectives={','.join(v)}"], ok) for v, ok in lists]
    objects = [([{"metric": "f1w"}, {"metric": "f2d", "aggregate": "max"}], True),
               ([{"metric": "f1w", "aggregate": "max"}, "f2d:max"], True),
               ([{"metric": "f1"}, {"aggregate": "max"}], False), ([{"metric": "f1", "weight": 2}, "f2"], False),
               (["f1", 12], False)]
    return cases + [(v, None, ok) for v, ok in objects] + [("f1,f2", None, False), (None, None, False)]


def _constraint_argv(constraints) -> list[str]:
    return [f"--constraint={text}" for text in constraints]


def _constraint_cases(field) -> list[tuple[Any, list[str] | None, bool | None]]:
    """None to the most, as text ('liftoff_f:max<=0.02', max by default) or objects; each part wrong in turn."""
    most = MAX_CONSTRAINTS
    assert _constraints(field) == {"max_length": most}
    texts = [([], True), (["liftoff_f:max<=0.02"], True), (["liftoff_f<=0.02", "sag:mean>=-0.03"], True),
             ([f"travel_peak<={0.01 * i}" for i in range(most)], True),
             ([f"travel_peak<={0.01 * i}" for i in range(most + 1)], False),
             (["liftoff_f<0.02"], False), (["liftoff_f:median<=0.02"], False), (["lift<=0.02"], False),
             (["liftoff_f<=abc"], False), (["liftoff_f<=inf"], False), (["liftoff_f<=nan"], False),
             (["liftoff_f<="], False), (["<=0.02"], False), (["liftoff_f:max<=0.02<=1"], False)]
    texts += [([f"{name}>=0"], True) for name in METRICS]
    cases = [(v, _constraint_argv(v), ok) for v, ok in texts]
    objects = [([{"metric": "liftoff_f", "limit": 0.02}], True),
               ([{"metric": "f2d", "aggregate": "mean", "op": ">=", "limit": -1e300}], True),
               ([{"metric": "f2d", "op": "==", "limit": 1}], False), ([{"metric": "f2d"}], False),
               ([{"metric": "f2d", "limit": math.inf}], False), ([{"metric": "f2d", "limit": 1, "why": 0}], False),
               ([{"metric": "f2d", "limit": "abc"}], False), ([12], False)]
    return cases + [(v, None, ok) for v, ok in objects] + [("liftoff_f<=0.02", None, False), (None, None, False)]


def _scenario_list_cases(field) -> list[tuple[Any, list[str] | None, bool | None]]:
    """The list itself: one to the most scenarios, names unique (unset names are made unique)."""
    assert _constraints(field) == {"min_length": 1, "max_length": MAX_SCENARIOS}
    short = {"duration": 1.0}
    lists = [([], False), ([short], True), ([short] * MAX_SCENARIOS, True), ([short] * (MAX_SCENARIOS + 1), False),
             ([short | {"name": "a"}, short | {"name": "b"}], True),
             ([short | {"name": "a"}, short | {"name": "a"}], False), ([short, short | {"name": "road"}], True),
             ([{"kind": "curb"}, {"kind": "random"}, {"kind": "step", "user_mass_kg": 80}], True),
             ([short, 12], False), ({"duration": 1.0}, False)]
    return [(v, None, ok) for v, ok in lists] + [(None, None, False)]


def _bounds_argv(bounds: dict) -> list[str]:
    argv = [f"--variables={','.join(bounds) or ','}"]
    return argv + [f"--bounds={name}={_text(lo)}:{_text(hi)}" for name, (lo, hi) in bounds.items()]


def _variable_cases(field) -> list[tuple[Any, list[str] | None, bool | None]]:
    """Per design variable: its physical limits, just past each, reversed, equal, not a number; unknown; none."""
    cases = []
    for name, (low, high) in PHYSICAL_LIMITS.items():
        for bounds, ok in [((low, high), True), ((_down(low, float), high), False), ((low, _up(high, float)), False),
                           ((high, low), False), ((low, low), False), (("abc", high), False)]:
            # the default model (paper) refuses the pitch model's variables and tyre damping, each at its name
            refused = name in PITCH_ONLY or name in ("d_zf", "d_zr")
            cases.append(({name: list(bounds)}, _bounds_argv({name: bounds}), ok and not refused))
    cases += [({"wheels": [1.0, 2.0]}, _bounds_argv({"wheels": (1.0, 2.0)}), False), ({}, _bounds_argv({}), False)]
    return cases + [({"K_s": [1e4, math.inf]}, _bounds_argv({"K_s": (1e4, math.inf)}), False),
                    ({"K_s": 1e4}, None, False), (None, None, False)]


def _override_cases(field) -> list[tuple[Any, list[str] | None, bool | None]]:
    """Per parameter: its paper value, each side of the rule's bound (0), not a number, infinite; unknown; none."""
    nominal, cases = Parameters(), []
    for name, rule in PARAMETER_RULES.items():
        values = [(getattr(nominal, name), True), ("abc", False), (math.inf, False), (math.nan, False)]
        if rule == "positive":
            values += [(_up(0.0, float), None), (0.0, False)]  # None: the chair's geometry may still refuse it
        elif rule == "nonnegative":
            values += [(0.0, None), (_down(0.0, float), False)]
        for value, ok in values:
            # the default model (paper) refuses the pitch model's parameters, each at its name
            cases.append(({name: value}, [f"--set={name}={_text(value)}"], False if name in PITCH_ONLY else ok))
        cases.append(({name: None}, None, False))
    return cases + [({"spring": 1.0}, ["--set=spring=1.0"], False), ("K_s", None, False), (None, None, False)]


def _scenario_override_cases(field) -> list[tuple[Any, list[str] | None, bool | None]]:
    """A scenario's own overrides: judged as --set's (no flag of their own), at scenario(s).N.overrides.NAME."""
    return [(value, None, ok) for value, _, ok in _override_cases(field)]


def _fixed_parameter_cases(field) -> list[tuple[Any, list[str] | None, bool | None]]:
    """A study's fixed parameters: judged as --set's, and refused where one is also a design variable (the
    default study varies m_s..c_zr)."""
    cases = []
    for value, argv, ok in _override_cases(field):
        name = next(iter(value), None) if isinstance(value, dict) else None
        cases.append((value, argv, False if name in DESIGN_VARIABLES else ok))
    return cases


COMPOUND = {("objectives",): _objective_cases, ("parameters",): _fixed_parameter_cases, ("constraints",): _constraint_cases, ("variables",): _variable_cases,
            ("overrides",): _override_cases, ("scenarios",): _scenario_list_cases,
            ("scenario", "overrides"): _scenario_override_cases, ("scenarios", 0, "overrides"): _scenario_override_cases}


def _verdict(command, path, value, ok):
    """A road without a duration runs one period, which must fit in the longest run: at a speed near 0 that
    cross-field rule decides. A study's scenarios here have the paper's duration."""
    if command == "simulate" and path == ("scenario", "speed_kmh") and ok and isinstance(value, (int, float)):
        return ok if value >= 1 else None
    return ok


def walk() -> list[Case]:
    cases = []
    for command in COMMANDS:
        for path, field in paths(command):
            if path in COMPOUND:
                found = COMPOUND[path](field)
            else:
                found = [(v, _leaf_argv(command, path, v), _verdict(command, path, v, ok))
                         for v, ok in _leaf_values(field)]
            cases += [Case(command, path, v, _with(path, v), argv, ok) for v, argv, ok in found]
    return cases


# Cross-field rules and readings the field walk does not reach, each through every door it can.
ALONE = {"duration": PAPER_DURATION}  # the scenario that the scenario flags alone give a study (the paper's road)
RULES = [
    Case("simulate", ("scenario",), "road_class+phi0", {"scenario": {"road_class": "B", "phi0": 1e-5}},
         ["--road-class=B", "--phi0=1e-05"], False),
    Case("optimise", ("scenarios",), "road_class+phi0", {"scenarios": [ALONE | {"road_class": "B", "phi0": 1e-5}]},
         ["--road-class=B", "--phi0=1e-05"], False),
    Case("simulate", ("scenario",), "as_dict", {"scenario": Scenario(kind="step").as_dict()}, None, True),
    Case("simulate", ("scenario",), "run_time", {"scenario": {"kind": "step", "run_time": 4.0}}, None, False),
    Case("simulate", ("overrides",), "geometry", {"overrides": {"d": 0.01}}, ["--set=d=0.01"], False),
    Case("simulate", ("overrides",), "user_mass", {"overrides": {"m_s": 1.0}, "user_mass": True},
         ["--set=m_s=1.0", "--user-mass"], True),
    Case("simulate", (), "unknown", {"no_such_field": 1}, None, False),
    Case("optimise", (), "unknown", {"scenarios": [{"no_such_field": 1}]}, None, False),
    Case("optimise", (), "pairs", {"variables": {"K_s": [1e4, 2e4], "N_s": [2e3, 1e3]}, "objectives": ["f3", "f1w"]},
         _bounds_argv({"K_s": (1e4, 2e4), "N_s": (2e3, 1e3)}) + ["--objectives=f3,f1w"], False),
    # issue 10: one road period, one user, presets, the older shape beside the new
    Case("simulate", ("scenario",), "period", {"scenario": {"speed_kmh": 0.2}}, ["--speed-kmh=0.2"], False),
    Case("simulate", ("scenario",), "period+duration", {"scenario": {"speed_kmh": 0.2, "duration": 10}},
         ["--speed-kmh=0.2", "--duration=10"], True),
    Case("optimise", ("scenarios",), "period", {"scenarios": [{"speed_kmh": 0.2}]}, None, False),
    Case("optimise", ("scenarios",), "flags alone", {"scenarios": [ALONE | {"speed_kmh": 0.2}]}, ["--speed-kmh=0.2"],
         True),
    Case("simulate", ("user_mass",), "two users", {"user_mass": True, "scenario": {"user_mass_kg": 70}},
         ["--user-mass", "--user-mass-kg=70"], False),
    Case("optimise", ("user_mass",), "two users", {"user_mass": True, "scenarios": [ALONE | {"user_mass_kg": 70}]},
         ["--user-mass", "--user-mass-kg=70"], False),
    Case("optimise", ("user_mass",), "engineering", ENGINEERING.to_dict() | {"user_mass": True},
         ["--preset=engineering", "--user-mass"], False),
    Case("optimise", (), "engineering", ENGINEERING.to_dict(), ["--preset=engineering"], True),
    Case("optimise", (), "engineering, 2 s", ENGINEERING.to_dict() | {
        "scenarios": [s | {"duration": 2.0} for s in ENGINEERING.to_dict()["scenarios"]]},
        ["--preset=engineering", "--duration=2"], True),
    Case("optimise", (), "paper", PAPER.to_dict(), ["--preset=paper"], True),
    # the single scenario of before scenario sets is refused: migration 0007 rewrote the stored ones
    Case("optimise", (), "single scenario", {"scenario": {"kind": "random"}, "objectives": ["f1", "f2"]}, None, False),
    Case("optimise", ("scenarios",), "as_dict", {"scenarios": [Scenario(kind="curb").as_dict()]}, None, True),
]
# The drift that issue 9 found: bounds the API had and the science did not, now in the declaration.
DRIFT = [Case("simulate", ("scenario", "speed_kmh"), 61, {"scenario": {"speed_kmh": 61}}, ["--speed-kmh=61"], False),
         Case("optimise", ("ftol",), 1, {"ftol": 1}, ["--ftol=1"], False),
         Case("optimise", ("crossover_eta",), 1001, {"crossover_eta": 1001}, ["--crossover-eta=1001"], False)]
CASES = walk()


@pytest.fixture(scope="module")
def api(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("declaration")
    wide = 10**12  # far above every bound of the declaration: the ceilings cannot widen it
    settings = Settings(_env_file=None, DATABASE_URL=f"sqlite:///{tmp / 'w.db'}", REDIS_URL=None,
                        CELERY_BROKER_URL=None, EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp / 'broker.db'}",
                        FRONTEND_DIR=tmp / "no-frontend", MAX_POP_SIZE=wide, MAX_GENERATIONS=wide,
                        MAX_EVALUATIONS=wide, MAX_RUN_DURATION=wide, MAX_SINES=wide, MAX_SCENARIOS=wide, MAX_SIMULATED_SECONDS=wide,
                        MAX_ROAD_TERMS=wide, MAX_ACTIVE_STUDIES_PER_KEY=wide, MAX_ACTIVE_SIMULATIONS_PER_KEY=wide)
    with TestClient(create_app(settings)) as client:
        yield client


def _science(model, body):
    try:
        return model.model_validate(body), None
    except ValidationError as err:
        return None, [(tuple(e["loc"]), e["msg"]) for e in err.errors()]


def _api(client, route, body):
    """(the stored request, None) for a 202, (None, [(loc, msg)]) for a 422."""
    r = client.post(f"{API}/{route}/", content=json.dumps(body), headers={"content-type": "application/json"})
    if r.status_code == 202:
        return r.json()["request" if route == "simulations" else "spec"], None
    assert r.status_code == 422, r.text
    return None, [(tuple(e["loc"])[1:], e["msg"]) for e in r.json()["detail"]]


def _cli(command, argv):
    """(the request the command would run, None), or (None, its last stderr line) when it exits 2."""
    parser = cli.build_parser()
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        try:
            args = parser.parse_args([command, *argv])
            build = commands.simulation_from_args if command == "simulate" else commands.study_from_args
            return build(args.parser, args), None
        except SystemExit as exit_:
            assert exit_.code == 2
    return None, stderr.getvalue().strip().splitlines()[-1]


def _flag(command, loc) -> str:
    """The flag the CLI must name for an error at loc."""
    if loc[0] in ("overrides", "parameters"):
        return f"--set {loc[1]}"
    if loc[0] == "variables":
        return f"--bounds {loc[1]}" if len(loc) > 1 else "--variables"
    for n in range(len(loc), 0, -1):
        if loc[:n] in CLI_FLAGS[command]:
            return CLI_FLAGS[command][loc[:n]]
    raise AssertionError(f"no flag for {loc}")


def check(api, case: Case):
    model, route = COMMANDS[case.command]
    accepted, errors = _science(model, case.body)
    if case.expect is not None:
        assert (accepted is not None) == case.expect, errors
    stored, api_errors = _api(api, route, case.body)
    assert api_errors == errors, "the API and the science disagree"
    if accepted is not None:
        assert stored == accepted.model_dump(mode="json") and model.model_validate(stored) == accepted
    if case.argv is None:
        return
    built, message = _cli(case.command, case.argv)
    if accepted is not None:
        assert built == accepted, message
    else:
        loc, msg = errors[0]
        assert message.endswith(f"error: {_flag(case.command, loc)}: {msg}"), (message, errors[0])


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_every_field_is_judged_alike_by_the_cli_the_science_and_the_api(api, case):
    check(api, case)


@pytest.mark.parametrize("case", RULES + DRIFT, ids=[c.id for c in RULES + DRIFT])
def test_cross_field_rules_and_the_old_drift_alike_everywhere(api, case):
    check(api, case)


def test_every_field_has_a_flag_or_is_listed_without_one():
    for command in COMMANDS:
        found = {path for path, _ in paths(command)}
        flagged, listed = set(CLI_FLAGS[command]), set(NO_CLI_FLAG[command])
        assert found == flagged | listed and not flagged & listed, command


def test_the_walk_reaches_every_field_and_both_verdicts():
    for command in COMMANDS:
        walked = {c.path for c in CASES if c.command == command}
        assert walked == {path for path, _ in paths(command)}
        for path in walked:
            verdicts = {c.expect for c in CASES if c.command == command and c.path == path}
            assert {True, False} <= verdicts, (command, path)
    spelled = [c for c in CASES if c.argv is not None]
    assert len(spelled) > 450 and len(CASES) > 700  # the walk is real, not a handful of cases
    assert {("scenarios", 0, "curb_height"), ("scenario", "user_mass_kg"), ("constraints",)} <= {c.path for c in spelled}


@pytest.mark.parametrize("command", COMMANDS)
def test_no_flags_build_the_declarations_defaults(command):
    model, _ = COMMANDS[command]
    built, message = _cli(command, [])
    assert built == model(), message


def test_cli_flag_table_matches_the_cli():
    """This test's table and the CLI's own agree (a renamed flag shows here first)."""
    assert {path[1]: flag for path, flag in SCENARIO_FLAGS.items()} == cli.SCENARIO_FLAGS
    optimise = {path[0]: flag for path, flag in CLI_FLAGS["optimise"].items() if len(path) == 1}
    assert optimise == cli.STUDY_FLAGS | {"variables": "--variables/--bounds", "parameters": "--set"}
    simulate = {path[0]: flag for path, flag in CLI_FLAGS["simulate"].items() if len(path) == 1}
    assert simulate == cli.SIMULATE_FLAGS | {"overrides": "--set"}


# A simulation request as the API stored it before the declaration was pydantic: a scenario as
# Scenario.as_dict() wrote it, with its run_time.
STORED_SCENARIO = {"kind": "random", "road_class": "C", "phi0": None, "speed_kmh": 12, "duration": None,
                   "road_seed": 0, "n_sines": 200, "bump_start": 1.0, "bump_length": 0.5, "bump_height": 0.02,
                   "run_time": 5.0}
STORED_SIMULATION = {"scenario": {**STORED_SCENARIO, "kind": "step", "road_class": None, "run_time": 3.0},
                     "overrides": {"K_s": 12000.0}, "user_mass": False, "start": "equilibrium", "weighted": True}


def test_a_stored_simulation_request_decodes():
    request = SimulationRequest.model_validate(STORED_SIMULATION)
    assert request.scenario.kind == "step" and request.overrides == {"K_s": 12000.0}
    assert request.parameters().K_s == 12000.0
    assert SimulationRequest.model_validate(request.model_dump(mode="json")) == request


def test_the_openapi_request_bodies_are_the_declarations(api):
    """POST bodies refer to the science's models; every field's description and bounds come from them."""
    doc = api.get(f"{API}/openapi.json").json()
    body = {route: doc["paths"][f"{API}/{route}/"]["post"]["requestBody"]["content"]["application/json"]["schema"]
            for route in ("simulations", "optimisations")}
    assert body == {"simulations": {"$ref": "#/components/schemas/SimulationCreate"},
                    "optimisations": {"$ref": "#/components/schemas/OptimisationCreate"}}
    schemas = doc["components"]["schemas"]
    keys = {"ge": "minimum", "gt": "exclusiveMinimum", "le": "maximum", "lt": "exclusiveMaximum",
            "min_length": "minItems", "max_length": "maxItems"}
    kinds = [(cls.__name__, cls) for cls in KINDS.values()]
    for name, model in kinds + [("SimulationCreate", SimulationRequest),
                                ("OptimisationCreate", StudySpec), ("Objective", Objective), ("Constraint", Constraint)]:
        for field_name, field in model.model_fields.items():
            prop = schemas[name]["properties"][field_name]
            assert prop["description"] == field.description, (name, field_name)
            number = next((b for b in prop.get("anyOf", [prop]) if b.get("type") in ("number", "integer")), {})
            text = next((b for b in prop.get("anyOf", [prop]) if b.get("type") == "string"), {})
            array = next((b for b in prop.get("anyOf", [prop]) if b.get("type") == "array"), prop)
            for constraint, value in _constraints(field).items():
                where = (text or array) if constraint.endswith("length") else number
                key = "minProperties" if prop.get("type") == "object" and "min" in constraint else keys[constraint]
                if text:
                    key = {"min_length": "minLength", "max_length": "maxLength"}[constraint]
                assert where[key] == value, (name, field_name, constraint)
