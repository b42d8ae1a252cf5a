"""`python -m wheelchair simulate`: the paper's three cases from the command line, flags and their errors.

The three scenarios run as real subprocesses (in parallel); the flag checks call `__main__.main` in-process, which
is the same code without paying the interpreter start-up for every case.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wheelchair import commands, model
from wheelchair.__main__ import main
from wheelchair.metrics import METRICS
from wheelchair.parameters import Parameters
from wheelchair.road import RandomRoad
from wheelchair.scenarios import Scenario

ROOT = Path(__file__).resolve().parents[2]
# MODEL.md §5
UNLADEN = dict(z=-0.0031805, gamma=-0.0677209, F_zf=313.92, F_zr=313.92)
LADEN = dict(z=-0.0104050, gamma=-0.0432559, F_zf=1026.97, F_zr=385.67)


@pytest.fixture(scope="module")
def paper_cases():
    """{kind: parsed JSON} for step, bump and random, each from its own `python -m wheelchair` process."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""), MPLBACKEND="Agg")
    procs = {kind: subprocess.Popen([sys.executable, "-m", "wheelchair", "simulate", "--scenario", kind, "--json"],
                                    cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for kind in ("step", "bump", "random")}
    out = {}
    for kind, proc in procs.items():
        stdout, stderr = proc.communicate(timeout=120)
        assert proc.returncode == 0, stderr
        out[kind] = json.loads(stdout)
    return out


def assert_equilibrium(eq, expected):
    assert eq["z"] == pytest.approx(expected["z"], abs=1e-6)
    assert eq["gamma"] == pytest.approx(expected["gamma"], abs=1e-6)
    assert eq["F_zf"] == pytest.approx(expected["F_zf"], abs=0.01)
    assert eq["F_zr"] == pytest.approx(expected["F_zr"], abs=0.01)


@pytest.mark.parametrize("kind", ["step", "bump", "random"])
def test_paper_case_from_the_command_line(paper_cases, kind):
    s = paper_cases[kind]
    assert {"f1", "f2", "f3"} <= set(s["objectives"])
    assert {"z", "gamma", "F_zf", "F_zr"} <= set(s["equilibrium"])
    assert set(s["lift_off"]) == {"front", "rear"}
    assert np.isfinite(s["peak_acceleration"]) and s["peak_acceleration"] >= s["objectives"]["f1"]
    o = s["objectives"]
    assert all(np.isfinite(o[k]) and o[k] > 0 for k in ("f1", "f2", "f3"))
    # both tyres loaded at rest, carrying the whole weight
    eq = s["equilibrium"]
    assert eq["F_zf"] > 0 and eq["F_zr"] > 0
    P = s["parameters"]
    weight = (P["m_s"] + P["m_c"] + P["m_ft"] + P["m_rt"]) * P["g"]
    assert eq["F_zf"] + eq["F_zr"] == pytest.approx(weight, rel=1e-9)
    if kind == "random":  # at rest on the road heights under the tyres at t = 0, the rear one a wheelbase back
        road = RandomRoad(phi0=5e-6)
        params = Parameters(**P)
        expected = model.equilibrium(params, lambda wheelbase: (road.height(0.0), road.height(-wheelbase)))
        assert_equilibrium(eq, expected.as_dict())
        assert road.height(0.0) != 0.0
    else:  # on flat actuators; the paper's masses: bump laden, step unladen
        assert_equilibrium(eq, LADEN if kind == "bump" else UNLADEN)
    # sensible sizes: accelerations of a few m/s^2, tyre loads of the order of the static ones, cm of travel
    assert 0.1 < o["f1"] < 20.0
    assert 0.5 * np.sqrt(0.36 * eq["F_zf"] ** 2 + 0.16 * eq["F_zr"] ** 2) < o["f2"] < 3 * weight
    assert 0.001 < o["f3"] < 0.1


def test_json_reports_every_metric_and_a_road_runs_one_period(paper_cases):
    for s in paper_cases.values():
        assert set(s["metrics"]) == set(METRICS) and all(np.isfinite(v) for v in s["metrics"].values())
        assert s["metrics"]["f1"] == s["objectives"]["f1"]
    assert paper_cases["random"]["scenario"]["run_time"] == pytest.approx(Scenario().run_time) == pytest.approx(
        17.165, abs=5e-4)


def test_step_lifts_a_tyre(paper_cases):
    lift = paper_cases["step"]["lift_off"]
    assert lift["front"] or lift["rear"]
    assert all(1.5 <= t_off < t_on <= 3.0 for t_off, t_on in lift["front"] + lift["rear"])


def test_random_unladen_road_holding_is_paper_sized(paper_cases):
    """MODEL.md §8: the paper's unladen f_2 lies between ~220 and ~310 N."""
    assert 200.0 < paper_cases["random"]["objectives"]["f2"] < 350.0


def run(argv, capsys):
    code = main(argv)
    return code, capsys.readouterr()


def simulate_json(argv, capsys):
    code, captured = run(["simulate", *argv, "--json"], capsys)
    assert code == 0, captured.err
    return json.loads(captured.out)


def test_mass_override_and_user_mass_move_the_equilibrium(capsys):
    short = ["--scenario", "step", "--duration", "0.2"]  # at rest on flat ground: the step comes at 1.5 s
    base = simulate_json(short, capsys)
    heavy = simulate_json([*short, "--set", "m_s=130"], capsys)
    user = simulate_json([*short, "--user-mass"], capsys)
    assert_equilibrium(base["equilibrium"], UNLADEN)
    assert_equilibrium(heavy["equilibrium"], LADEN)
    assert user["parameters"]["m_s"] == 130.0
    assert user["equilibrium"] == pytest.approx(heavy["equilibrium"], rel=1e-12)
    assert heavy["equilibrium"]["z"] < base["equilibrium"]["z"]  # the chair sags under the load
    stiffer = simulate_json([*short, "--set", "m_s=130", "--set", "c_zf=120000"], capsys)
    assert stiffer["parameters"]["c_zf"] == 120000.0
    assert stiffer["equilibrium"]["z"] > heavy["equilibrium"]["z"]


def test_readable_output(capsys):
    code, captured = run(["simulate", "--scenario", "step", "--duration", "0.2"], capsys)
    assert code == 0
    assert "f1" in captured.out and "-0.003181" in captured.out and "313.92" in captured.out
    assert all(f"  {name} " in captured.out for name in METRICS)  # every metric, with its unit and meaning


def test_road_seeds_report_each_metric_over_the_seeds(capsys):
    """The oracle: one run per seed through the same command, and numpy's statistics of them."""
    short = ["--duration", "0.5", "--set", "K_s=15000"]
    report = simulate_json([*short, "--road-seeds", "0-2,5"], capsys)
    assert report["road_seeds"] == [0, 1, 2, 5] and len(report["runs"]) == 4
    single = [simulate_json([*short, "--road-seed", str(seed)], capsys)["metrics"] for seed in (0, 1, 2, 5)]
    assert [r["metrics"] for r in report["runs"]] == single
    assert set(report["spread"]) == set(METRICS)
    for name, s in report["spread"].items():
        values = np.array([m[name] for m in single])
        assert s == pytest.approx({"mean": values.mean(), "std": values.std(ddof=1), "min": values.min(),
                                   "max": values.max()}, rel=1e-12), name
    assert report["spread"]["f1"]["std"] > 0  # the seeds make different roads
    code, captured = run(["simulate", *short, "--road-seeds", "3,4"], capsys)
    assert code == 0 and "2 road seeds (3, 4)" in captured.out and captured.out.count("\n") == len(METRICS) + 2


@pytest.mark.parametrize("argv, message", [
    (["--road-seeds", "0-2", "--road-seed", "1"], "--road-seeds: give --road-seed or --road-seeds"),
    (["--road-seeds", "0-2", "--scenario", "curb"], "--road-seeds: applies to random roads only"),
    (["--road-seeds", "a-b"], "argument --road-seeds: expected seeds like 0-9"),
    (["--road-seeds", "0-200"], "--road-seeds: at most 100 seeds"),
    (["--road-seeds", "4294967296"], "--road-seeds: Input should be less than or equal to 4294967295"),
    (["--user-mass-kg", "251"], "--user-mass-kg: Input should be less than or equal to 250"),
    (["--user-mass-kg", "70", "--user-mass"], "--user-mass: adds the paper's 80 kg user"),
    (["--curb-height", "0", "--scenario", "curb"], "--curb-height: Input should be greater than 0"),
])
def test_bad_seed_and_load_flags_exit_2_naming_the_flag(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["simulate", *argv, "--duration", "0.1"])
    assert exit_.value.code == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("argv, flag", [
    (["--set", "m_x=3"], "--set"),
    (["--set", "m_s=heavy"], "--set"),
    (["--set", "m_s"], "--set"),
    (["--set", "m_s=-1"], "--set m_s"),
    (["--set", "m_s=nan"], "--set m_s"),
    (["--set", "d=0.01"], "--set d"),
    (["--speed-kmh", "nan"], "--speed-kmh"),
    (["--speed-kmh", "-3"], "--speed-kmh"),
    (["--duration", "0"], "--duration"),
    (["--road-class", "Z"], "--road-class"),
    (["--road-class", "B", "--scenario", "step"], "--road-class"),
    (["--phi0", "1e-6", "--scenario", "bump"], "--phi0"),
    (["--road-class", "B", "--phi0", "1e-6"], "--phi0"),
    (["--scenario", "cobbles"], "--scenario"),
    (["--n-sines", "1"], "--n-sines"),
    (["--rtol", "2"], "--rtol"),
])
def test_bad_input_exits_2_naming_the_flag(argv, flag, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["simulate", *argv, "--duration", "0.1"] if "--duration" not in argv else ["simulate", *argv])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert flag in err, err


def test_bad_input_exit_status_in_a_real_process():
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, "-m", "wheelchair", "simulate", "--set", "m_s=-1"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "--set m_s" in proc.stderr and proc.stdout == ""


def test_plot_writes_a_png(tmp_path, capsys):
    target = tmp_path / "run.png"
    code, _ = run(["simulate", "--scenario", "random", "--duration", "0.5", "--plot", str(target)], capsys)
    assert code == 0
    data = target.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_metrics_lists_the_catalogue(capsys):
    """`metrics` prints metrics.TABLE (the --help only points to it: it needs numpy); --json as /defaults/objectives."""
    assert main(["metrics", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [(m["name"], m["unit"], m["description"]) for m in listed] == [
        (m.name, m.unit, m.description) for m in METRICS.values()]
    assert main(["metrics"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == list(METRICS)
    assert "ride comfort" in lines[0] and "m/s^2" in lines[0]


def test_json_output_writes_null_for_a_nan_or_an_infinity():
    """json.dumps writes NaN, which is not JSON: a crest factor of a run that does not move came out so."""
    text = commands.strict_json({"metrics": {"crest": float("nan"), "f1": 0.5}, "peaks": [1.0, float("inf")]})
    assert json.loads(text) == {"metrics": {"crest": None, "f1": 0.5}, "peaks": [1.0, None]}
