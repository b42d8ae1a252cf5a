"""The robustness comparison of README.md: the designer's chair with four suspensions, in the pitch model, over a
matrix of roads, speeds, loads and curbs that the studies did not see.

    .venv/bin/python -m wheelchair optimise --preset engineering --out front.json
    .venv/bin/python scripts/compare_designs.py front.json

The designs: the nominal chair (the preset's fixed parameters with the paper's Tab. 1 suspension), the paper
preset's compromise and the paper-model engineering compromise of docs/studies.md (their masses, spring, damper
and tyres on the designer's chair), and the compromise of the given front. Prints two Markdown tables: the README's, and every metric.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from wheelchair.evaluate import EvaluationRequest, RobustnessMatrix, evaluate
from wheelchair.metrics import METRICS
from wheelchair.presets import BAND_HZ, ENGINEERING, LIFTOFF_LIMIT, RATTLE_SPACE, STATIC_PITCH_LIMIT

# docs/studies.md, "The paper preset's compromise beside the engineering preset's" (250 x 400, seed 1)
PAPER_COMPROMISE = {"m_s": 46.0, "m_c": 0.9, "m_ft": 2.503, "m_rt": 5.0, "K_s": 19_993.0, "N_s": 1_000.5,
                    "c_zf": 90_068.0, "c_zr": 90_005.0}
PAPER_MODEL_ENGINEERING = {"m_s": 79.382, "m_c": 0.908, "m_ft": 2.504, "m_rt": 5.002, "K_s": 14_944.0,
                           "N_s": 2_494.0, "c_zf": 90_000.0, "c_zr": 99_642.0}
LIMITS = {"liftoff_f": LIFTOFF_LIMIT, "liftoff_r": LIFTOFF_LIMIT, "travel_peak": RATTLE_SPACE,
          "static_pitch": STATIC_PITCH_LIMIT}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("front", help="FRONT.json of optimise --preset engineering --out")
    parser.add_argument("--speeds", default="4,12", help="the matrix's speeds, km/h (default 4,12)")
    args = parser.parse_args()
    compromise = json.loads(Path(args.front).read_text())["compromise"]["x"]
    chair = dict(ENGINEERING.parameters)
    names = ["nominal", "paper compromise", "paper-model engineering compromise", "designer compromise"]
    designs = [chair, chair | PAPER_COMPROMISE, chair | PAPER_MODEL_ENGINEERING, chair | compromise]
    matrix = RobustnessMatrix(band_hz=BAND_HZ, speeds_kmh=[float(v) for v in args.speeds.split(",")])
    result = evaluate(EvaluationRequest(designs=designs, matrix=matrix, model="pitch"))
    print(f"{len(matrix.scenarios())} scenarios: seeds {matrix.road_seeds}, classes {matrix.road_classes}, "
          f"{matrix.speeds_kmh} km/h, {matrix.user_masses_kg} kg, curbs {matrix.curb_heights} m, band {BAND_HZ} Hz")
    for line in table(result, names):
        print(line)
    print()
    for line in every_metric(result, names):
        print(line)


def table(result, names: list[str]) -> list[str]:
    v = result.values
    roads = np.array([s.kind == "random" for s in result.request.cases])
    ran = np.isfinite(v["f1"])
    better = np.sum(ran & ran[:, :1] & (v["f1w"] < v["f1w"][:, :1]), axis=0)
    both = np.sum(ran & ran[:, :1], axis=0)
    rows = {
        "f1w, mean over the roads (m/s²)": _cells(np.nanmean(np.where(roads[:, None], v["f1w"], np.nan), axis=0)),
        "f1w, mean over the curbs (m/s²)": _cells(np.nanmean(np.where(~roads[:, None], v["f1w"], np.nan), axis=0)),
        "f2d, worst (N)": _cells(np.nanmax(v["f2d"], axis=0)),
        "travel_peak, worst (mm)": _cells(1000 * np.nanmax(v["travel_peak"], axis=0)),
        "static pitch, worst (°)": _cells(np.degrees(np.nanmax(v["static_pitch"], axis=0))),
        "f1w better than the nominal's (scenarios)": [f"{b} of {n}" for b, n in zip(better, both)],
    }
    for metric, limit in LIMITS.items():
        broken = np.sum(np.nan_to_num(v[metric], nan=np.inf) > limit, axis=0)
        rows[f"{metric} > {limit:g} (scenarios)"] = [str(b) for b in broken]
    rows["runs that diverged"] = [str(len(d)) for d in result.diverged()]
    lines = ["| | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    return lines + [f"| {label} | " + " | ".join(cells) + " |" for label, cells in rows.items()]


def every_metric(result, names: list[str]) -> list[str]:
    """Each metric's mean over the scenarios that ran, and in how many scenarios a design beats the nominal chair
    (smaller is better; the sag by its size)."""
    lines = ["| metric (mean over the matrix; better than the nominal in) | " + " | ".join(names) + " |",
             "|---" * (len(names) + 1) + "|"]
    for metric, v in result.values.items():
        size = np.abs(v)
        ran = np.isfinite(v) & np.isfinite(v[:, :1])
        wins = np.sum(ran & (size < size[:, :1]), axis=0)
        means = np.nanmean(v, axis=0)
        cells = [f"{m:.4g}" if d == 0 else f"{m:.4g} ({w} of {n})"
                 for d, (m, w, n) in enumerate(zip(means, wins, ran.sum(axis=0)))]
        lines.append(f"| {metric} ({METRICS[metric].unit}) | " + " | ".join(cells) + " |")
    return lines


def _cells(values) -> list[str]:
    return [f"{x:.3g}" for x in values]


if __name__ == "__main__":
    main()
