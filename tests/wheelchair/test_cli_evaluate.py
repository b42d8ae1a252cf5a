"""python -m wheelchair evaluate: designs on a matrix or a preset's scenarios, their sensitivity; flags in errors."""

import json
import subprocess
import sys

import pytest

from wheelchair.evaluate import EvaluationRequest, evaluate

SMALL = ["--classes", "B", "--seeds", "1", "--speeds", "8", "--loads", "0,80", "--curbs", "none", "--duration", "2"]


def run(*args):
    return subprocess.run([sys.executable, "-m", "wheelchair", "evaluate", *args], capture_output=True, text=True,
                          timeout=300)


def test_evaluate_prints_the_apis_result():
    done = run(*SMALL, "--design", "nominal", "--design", "K_s=15000,N_s=1800", "--sensitivity", "K_s", "--json")
    assert done.returncode == 0, done.stderr
    printed = json.loads(done.stdout)
    request = EvaluationRequest(designs=[{}, {"K_s": 15000, "N_s": 1800}], sensitivity=["K_s"],
                                matrix={"road_classes": ["B"], "road_seeds": [1], "speeds_kmh": [8],
                                        "user_masses_kg": [0, 80], "curb_heights": [], "duration": 2})
    assert printed == json.loads(json.dumps(evaluate(request).to_dict()))
    assert list(printed["metrics"]) == ["class B, 8 km/h, 0 kg, seed 1", "class B, 8 km/h, 80 kg, seed 1"]


def test_evaluate_reads_a_front_and_a_presets_scenarios(tmp_path):
    front = tmp_path / "front.json"
    made = subprocess.run([sys.executable, "-m", "wheelchair", "optimise", "--pop-size", "8", "--generations", "2",
                           "--variables", "K_s", "--duration", "1", "--no-review", "--out", str(front)],
                          capture_output=True, text=True, timeout=300)
    assert made.returncode == 0, made.stderr
    done = run("--front", str(front), "--preset", "paper")
    assert done.returncode == 0, done.stderr
    assert "2 designs in 1 scenarios" in done.stdout and "paper's chair" in done.stdout and "K_s=" in done.stdout


def test_a_fronts_matrix_runs_its_studys_band_unless_told(tmp_path):
    """The roads of a front's robustness matrix have its study's band (0.5-20 Hz here); --band-hz overrides it."""
    front = tmp_path / "front.json"
    made = subprocess.run([sys.executable, "-m", "wheelchair", "optimise", "--pop-size", "8", "--generations", "2",
                           "--variables", "K_s", "--duration", "1", "--band-hz", "0.5,20", "--no-review", "--out",
                           str(front)], capture_output=True, text=True, timeout=300)
    assert made.returncode == 0, made.stderr
    printed = {}
    for band in (None, [1.0, 30.0]):
        done = run("--front", str(front), *SMALL, "--json", *(["--band-hz", "1,30"] if band else []))
        assert done.returncode == 0, done.stderr
        printed[None if band is None else tuple(band)] = json.loads(done.stdout)
    designs = printed[None]["designs"]
    matrix = {"road_classes": ["B"], "road_seeds": [1], "speeds_kmh": [8], "user_masses_kg": [0, 80],
              "curb_heights": [], "duration": 2}
    for band, result in ((None, printed[None]), ((1.0, 30.0), printed[(1.0, 30.0)])):
        request = EvaluationRequest(designs=designs, matrix=matrix | {"band_hz": band or (0.5, 20.0)})
        assert result == json.loads(json.dumps(evaluate(request).to_dict())), band
    assert printed[None]["summary"]["f1"] != printed[(1.0, 30.0)]["summary"]["f1"]


def test_evaluate_runs_a_fronts_model_with_its_studys_fixed_parameters(tmp_path):
    """A front of a pitch study is evaluated in the pitch model: its nominal chair is the study's fixed
    parameters, and the compromise is evaluated with them."""
    front = tmp_path / "front.json"
    made = subprocess.run([sys.executable, "-m", "wheelchair", "optimise", "--model", "pitch", "--set", "d_zr=150",
                           "--pop-size", "8", "--generations", "2", "--variables", "K_s", "--duration", "1",
                           "--no-review", "--out", str(front)], capture_output=True, text=True, timeout=300)
    assert made.returncode == 0, made.stderr
    done = run("--front", str(front), "--classes", "B", "--seeds", "1", "--speeds", "8", "--loads", "80", "--curbs",
               "none", "--duration", "1", "--json")
    assert done.returncode == 0, done.stderr
    printed = json.loads(done.stdout)
    assert printed["designs"][0] == {"d_zr": 150.0} and printed["designs"][1]["d_zr"] == 150.0
    pitch = printed["metrics"]["class B, 8 km/h, 80 kg, seed 1"]["pitch_acc_rms"]
    assert all(value > 0 for value in pitch)  # the pitch model's, 0 in the paper's


@pytest.mark.parametrize("args, message", [
    (["--design", "K_s=-1"], "--design: "),
    (["--design", "nope=1"], "--design: "),
    (["--speeds", "100"], "--speeds: "),
    (["--sensitivity", "K_s,nope"], "--sensitivity: "),
    (["--classes", "Z"], "--classes: "),
    (["--step", "2"], "--step: "),
    (["--model", "quarter"], "--model: "),
    (["--design", "k_s=0.3"], "--design: the paper model has no parameter k_s"),
])
def test_bad_flags_are_named(args, message):
    done = run(*SMALL, *args)
    assert done.returncode == 2 and message in done.stderr, done.stderr
