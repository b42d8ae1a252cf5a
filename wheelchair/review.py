"""`python -m wheelchair evaluate`, and the review `optimise` prints for its compromise.

Both build an `EvaluationRequest` (evaluate.py) and print what a designer reads first: each
metric's spread over the scenarios per design, the elasticities of the metrics' means over the
scenarios, and the flat directions.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from pydantic import ValidationError

from .cli import EVALUATE_MATRIX_FLAGS, _value
from .evaluate import Evaluation, EvaluationRequest, RobustnessMatrix, evaluate
from .front import Front
from .metrics import METRICS
from .presets import PRESETS
from .scenarios import RandomRoadScenario
from .study import StudySpec

# the metrics a review shows, in this order (every metric is in --json)
REVIEWED = ("f1w", "vdv", "f2d", "dlc_f", "liftoff_f", "liftoff_r", "travel_rms", "travel_peak", "sag", "peak_acc")


def read_json_object(parser: argparse.ArgumentParser, flag: str, path: str, what: str = "") -> dict:
    """The one JSON object in the file a flag names (exit 2 naming the flag otherwise)."""
    try:
        data = json.loads(Path(path).read_text())
    except OSError as err:
        parser.error(f"{flag}: cannot read {path}: {err.strerror}")
    except ValueError as err:
        parser.error(f"{flag}: {path} is not JSON: {err}")
    if not isinstance(data, dict):
        parser.error(f"{flag}: {path} must hold one JSON object" + (f", {what}" if what else ""))
    return data


def _matrix_flags(args) -> dict:
    given = {name: getattr(args, flag[2:].replace("-", "_")) for name, flag in EVALUATE_MATRIX_FLAGS.items()}
    given = {name: v for name, v in given.items() if v is not None}
    if given.get("curb_heights") == ["none"]:
        given["curb_heights"] = []
    return {name: [_value(x) for x in v] if isinstance(v, list) else _value(v) for name, v in given.items()}


def evaluation_from_args(parser: argparse.ArgumentParser, args) -> EvaluationRequest:
    """The EvaluationRequest of the `evaluate` flags (exit 2 naming the flag if it is refused)."""
    data = read_json_object(parser, "--spec", args.spec, "the evaluation") if args.spec else {}
    data.pop("label", None)
    designs = list(data.get("designs", [])) + args.design
    study = None
    if args.front:
        study, compromise = _read_front(parser, args.front)
        designs += [dict(study.parameters), study.parameters | compromise]  # its nominal, its compromise
        data.setdefault("model", study.model)
    data["designs"] = designs or [{}]
    matrix = _matrix_flags(args)
    if args.preset:
        data["scenarios"] = [s.model_dump(mode="json") for s in _scenarios_of(PRESETS[args.preset])]
        data.pop("matrix", None)
    elif matrix or ("scenarios" not in data and "matrix" not in data):
        data["matrix"] = dict(data.get("matrix") or {}) | matrix
        band = study_band(study) if study is not None else None
        if band is not None:
            data["matrix"].setdefault("band_hz", list(band))  # the front's study's roads' band
    if args.model is not None:
        data["model"] = args.model
    if args.sensitivity is not None:
        data["sensitivity"] = args.sensitivity
    if args.step is not None:
        data["step"] = _value(args.step)
    flags = {"designs": "--design", "sensitivity": "--sensitivity", "step": "--step", "scenarios": "--preset",
             "model": "--model"}
    try:
        return EvaluationRequest.model_validate(data)
    except ValidationError as err:  # the flag of its first error
        first = err.errors()[0]
        loc = [str(part) for part in first["loc"]]
        if loc[0] == "matrix" and len(loc) > 1:
            flag = EVALUATE_MATRIX_FLAGS.get(loc[1], "--spec")
        else:
            flag = flags.get(loc[0], "--spec")
        parser.error(f"{flag}: {first['msg']}")


def _read_front(parser: argparse.ArgumentParser, path: str) -> tuple[StudySpec, dict[str, float]]:
    """The study beside the front of `optimise --out` (the paper's default study if it has none), and the
    front's compromise."""
    stored = read_json_object(parser, "--front", path, "a front")
    spec = stored.pop("spec", None)
    try:
        front = Front.model_validate(stored)
        study = StudySpec.from_dict(spec) if isinstance(spec, dict) else StudySpec()
    except ValidationError as err:
        parser.error(f"--front: {path} is not a front (optimise --out): {err.errors()[0]['msg']}")
    if front.compromise is None:
        parser.error(f"--front: {path} has no compromise (an empty front)")
    return study, front.compromise.x


def study_band(spec: StudySpec) -> tuple[float, float] | None:
    """The band (Hz) of the study's random roads if they share one (None: the paper's band, or several): the
    band its robustness matrix runs by default, so that a review's roads have the spectrum the study chose."""
    bands = {s.band_hz for s in spec.scenarios if isinstance(s, RandomRoadScenario)}
    return next(iter(bands)) if len(bands) == 1 else None


def _scenarios_of(spec: StudySpec):
    """A study's scenarios with its user on board as each scenario's own (user_mass adds the paper's)."""
    return [s.model_copy(update={"user_mass_kg": mass}) for s, mass in zip(spec.scenarios, spec.user_masses)]


def run_evaluate(parser, args) -> int:
    request = evaluation_from_args(parser, args)
    result = evaluate(request)
    print(json.dumps(result.to_dict()) if args.json else "\n".join(describe(result)))
    return 0


def describe(result: Evaluation, names: list[str] | None = None) -> list[str]:
    """Each reviewed metric's mean [min, max] over the scenarios per design, then the sensitivity and flat directions."""
    request = result.request
    names = names or [_design_name(d) for d in request.designs]
    lines = [f"{len(request.designs)} designs in {len(request.cases)} scenarios: mean [min, max] over the scenarios",
             f"{'':>12}" + "".join(f"{n[:28]:>30}" for n in names)]
    summary = result.summary()
    for metric in REVIEWED:
        s = summary[metric]
        cells = [f"{_g(m)} [{_g(lo)}, {_g(hi)}]" for m, lo, hi in zip(s["mean"], s["min"], s["max"])]
        lines.append(f"{metric:>12}" + "".join(f"{c:>30}" for c in cells) + f"  {METRICS[metric].unit}")
    for name, scenarios in zip(names, result.diverged()):
        if scenarios:
            lines.append(f"{name}: the kernel's run diverged in {len(scenarios)} scenarios, left out above: "
                         + ", ".join(scenarios))
    if request.sensitivity:
        lines += _sensitivity(result, names)
    return lines


def _sensitivity(result: Evaluation, names: list[str]) -> list[str]:
    request, flat = result.request, result.flat_directions()
    lines = []
    for d, name in enumerate(names):
        lines += [f"sensitivity of {name}: d ln(mean over the scenarios) / d ln variable, at +-{request.step:g}",
                  f"{'':>12}" + "".join(f"{v:>12}" for v in request.sensitivity)]
        for metric in REVIEWED:
            row = result.elasticity[metric][-1, d]
            lines.append(f"{metric:>12}" + "".join(f"{_g(e, 3):>12}" for e in row))
        lines.append("flat directions (no metric of " + ", ".join(request.flat_metrics) + " moves by 5 % per 100 %): "
                     + (", ".join(flat[d]) or "none"))
    return lines


def _design_name(design: dict) -> str:
    return "paper's chair" if not design else ", ".join(f"{k}={v:g}" for k, v in design.items())


def _g(value, digits: int = 4) -> str:
    return "-" if value is None or value != value else f"{value:.{digits}g}"


def review_compromise(spec: StudySpec, front: Front) -> list[str]:
    """What `optimise` prints after its front: the compromise's sensitivity in the study's scenarios, and
    its robustness over the default matrix (RobustnessMatrix) beside the paper's chair."""
    if front.compromise is None:
        return []
    nominal, x = dict(spec.parameters), spec.parameters | front.compromise.x
    flat = [m for m in spec.objective_names if m in METRICS]
    sensitivity = evaluate(EvaluationRequest(designs=[x], scenarios=_scenarios_of(spec), sensitivity=list(front.compromise.x),
                                             flat_metrics=flat, model=spec.model))
    band = study_band(spec)
    robustness = evaluate(EvaluationRequest(designs=[nominal, x], matrix=RobustnessMatrix(band_hz=band),
                                            model=spec.model))
    roads = "the paper's band" if band is None else f"the study's band, {band[0]:g}-{band[1]:g} Hz"
    return (["", "the compromise in the study's scenarios"] + _sensitivity(sensitivity, ["the compromise"])
            + ["", f"robustness over scenarios the study did not see, roads in {roads} "
                   "(python -m wheelchair evaluate --front FRONT.json):"]
            + describe(robustness, ["nominal chair", "compromise"]))
