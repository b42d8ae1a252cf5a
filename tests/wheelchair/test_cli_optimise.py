"""`python -m wheelchair optimise`: files, JSON, resume and bad flags (issue 3)."""
import contextlib
import io
import json
import subprocess
import sys

import pytest

from wheelchair import cli, commands
from wheelchair.presets import ENGINEERING, PAPER
from wheelchair.study import Constraint, Objective, StudySpec

SMALL = ["--pop-size", "12", "--generations", "4", "--variables", "m_s,K_s", "--duration", "1", "--seed", "3", "--no-review"]


def run(*args):
    return subprocess.run([sys.executable, "-m", "wheelchair", "optimise", *args], capture_output=True, text=True,
                          timeout=300)


def test_optimise_writes_the_front_as_json_and_csv(tmp_path):
    out, csv = tmp_path / "front.json", tmp_path / "front.csv"
    done = run(*SMALL, "--bounds", "K_s=12000:18000", "--out", str(out), "--csv", str(csv))
    assert done.returncode == 0, done.stderr
    assert "compromise" in done.stdout and "best f1" in done.stdout
    front = json.loads(out.read_text())
    assert front["variables"] == ["m_s", "K_s"] and front["n_gen"] == 4
    assert all(12_000 <= x[1] <= 18_000 for x in front["X"])
    assert front["spec"]["variables"]["K_s"] == [12_000.0, 18_000.0]
    spec_line, model_line, header, *rows = csv.read_text().splitlines()
    assert spec_line.startswith("# spec: {") and json.loads(spec_line[len("# spec: "):]) == front["spec"]
    assert model_line == "# model: paper" and front["model"] == "paper"  # the file names the chair's model
    assert header.startswith("index,m_s [kg],K_s [N/m],f1 [m/s^2],f2 [N],f3 [m],feasible,f1 @ paper road [m/s^2],")
    assert header.endswith(",norm_1 [-],norm_2 [-],norm_inf [-],norm_f1f2 [-],norm_f2f3 [-],norm_f1f3 [-],compromise,best_for")
    assert len(rows) == len(front["F"]) + 1 and rows[-1].startswith(f"nominal,{front['nominal']['X'][0]!r},")
    assert [float(v) for v in rows[0].split(",")[1:6]] == front["X"][0] + front["F"][0]  # to the bit


def test_checkpoint_file_resumes_to_the_same_front(tmp_path):
    """The file mechanics; resuming from the middle of a run is tested in test_study.py."""
    checkpoint = tmp_path / "run.ckpt"
    first = run(*SMALL, "--checkpoint", str(checkpoint), "--json")
    assert first.returncode == 0, first.stderr
    assert checkpoint.stat().st_size > 0
    resumed = run(*SMALL, "--resume", str(checkpoint), "--json")
    assert json.loads(resumed.stdout)["F"] == json.loads(first.stdout)["F"]


@pytest.mark.parametrize("args, flag", [
    (["--variables", "m_s,wheels"], "--variables"),
    (["--bounds", "K_s=3:2"], "--bounds K_s"),
    (["--bounds", "K_s=a:b"], "--bounds"),
    (["--bounds", "m_c=1:2", "--variables", "K_s"], "--bounds m_c"),
    (["--objectives", "f1"], "--objectives"),
    (["--pop-size", "1"], "--pop-size"),
    (["--generations", "0"], "--generations"),
    (["--road-class", "Q"], "--road-class"),
    (["--resume", "/nonexistent/ckpt"], "--resume"),
])
def test_bad_flags_exit_2_naming_the_flag(args, flag):
    done = run(*args)
    assert done.returncode == 2
    assert flag in done.stderr.splitlines()[-1]


def study(*argv):
    """The StudySpec the flags build, or the last line of the error when they exit 2 (in-process)."""
    parser, stderr = cli.build_parser(), io.StringIO()
    with contextlib.redirect_stderr(stderr):
        try:
            args = parser.parse_args(["optimise", *argv])
            return commands.study_from_args(args.parser, args)
        except SystemExit as exit_:
            assert exit_.code == 2
    return stderr.getvalue().strip().splitlines()[-1]


def test_presets_and_study_files_build_the_same_specification(tmp_path):
    assert study() == study("--preset", "paper") == PAPER == StudySpec()
    assert study("--preset", "engineering") == ENGINEERING
    body = tmp_path / "study.json"
    body.write_text(json.dumps(ENGINEERING.to_dict() | {"name": "a label, as the API body may carry"}))
    assert study("--spec", str(body)) == ENGINEERING
    older = tmp_path / "older.json"  # the body of before scenario sets: one scenario (refused since migration 0007)
    older.write_text(json.dumps({"scenario": {"kind": "step"}, "objectives": ["f1", "f2"], "pop_size": 8}))
    assert study("--spec", str(older)).endswith("error: --spec scenario: Extra inputs are not permitted")


def test_flags_change_a_preset_and_a_scenario_flag_each_of_its_scenarios():
    spec = study("--preset", "engineering", "--duration", "2", "--road-seed", "3", "--pop-size", "10",
                 "--bounds", "K_s=20000:30000", "--set", "d_zf=200")
    assert [(s.duration, getattr(s, "road_seed", None), s.user_mass_kg) for s in spec.scenarios] == [
        (2.0, None if s.kind == "curb" else 3, s.user_mass_kg) for s in ENGINEERING.scenarios]  # a curb has no seed
    assert spec.pop_size == 10 and spec.constraints == ENGINEERING.constraints
    assert spec.variables == ENGINEERING.variables | {"K_s": (20_000.0, 30_000.0)}
    assert spec.parameters == ENGINEERING.parameters | {"d_zf": 200.0}  # --set fixes a parameter
    spec = study("--objectives", "f1w:mean,f2d:max", "--constraint", "liftoff_f<=0.01",
                 "--constraint", "sag:mean>=-0.03", "--user-mass-kg", "95", "--scenario", "curb")
    assert spec.objectives == [Objective(metric="f1w"), Objective(metric="f2d", aggregate="max")]
    assert spec.constraints == [Constraint(metric="liftoff_f", limit=0.01),
                                Constraint(metric="sag", aggregate="mean", op=">=", limit=-0.03)]
    assert spec.scenarios[0].kind == "curb" and spec.scenarios[0].user_mass_kg == 95.0
    assert study("--preset", "engineering", "--constraint", "f1<=3").constraints == [
        Constraint(metric="f1", limit=3.0)]  # the flags replace the preset's constraints


@pytest.mark.parametrize("argv, message", [
    (["--preset", "engineering", "--user-mass"], "--user-mass: adds the paper's 80 kg user"),
    (["--preset", "engineering", "--speed-kmh", "61"], "--speed-kmh: Input should be less than or equal to 60"),
    (["--preset", "engineering", "--spec", "x.json"], "--spec: give --preset or --spec, not both"),
    (["--preset", "engineering", "--set", "K_s=20000"], "--set K_s: is also a design variable"),
    (["--set", "k_s=0.3"], "--set k_s: the paper model has no parameter k_s"),
    (["--spec", "/nonexistent/study.json"], "--spec: cannot read"),
    (["--constraint", "liftoff_f<0.02"], "--constraint: expected METRIC[:AGGREGATE]<=LIMIT"),
    (["--constraint", "liftoff_f:max<=x"], "--constraint: Input should be a valid number"),
    (["--objectives", "f1,f2:median"], "--objectives: 'median' is not an aggregate; use mean or max"),
    (["--objectives", "f2d:max,f2d"], "--objectives: choose two or three different metrics"),
    (["--objectives", "f1,comfort"], "--objectives: 'comfort' is not a metric; the metrics are f1, f2, f3, f1w"),
    (["--constraint", "lift<=1"], "--constraint: 'lift' is not a metric"),
    (["--preset", "cobbles"], "argument --preset: invalid choice"),
])
def test_bad_study_flags_exit_2_naming_the_flag(argv, message):
    assert message in study(*argv)


def test_an_error_in_a_study_file_names_its_place(tmp_path):
    body = tmp_path / "study.json"
    body.write_text(json.dumps({"scenarios": [{}, {"speed_kmh": 99}]}))
    assert study("--spec", str(body)).endswith("error: --spec scenarios.1.speed_kmh: "
                                               "Input should be less than or equal to 60")
    body.write_text("[1, 2]")
    assert "--spec: " in study("--spec", str(body)) and "one JSON object" in study("--spec", str(body))
    body.write_text("{")
    assert "is not JSON" in study("--spec", str(body))


def test_optimise_writes_a_scenario_set_with_constraints(tmp_path):
    out = tmp_path / "front.json"
    done = run(*SMALL, "--user-mass-kg", "0", "--objectives", "f1:max,f2", "--constraint", "f3:max<=0.05",
               "--out", str(out))
    assert done.returncode == 0, done.stderr
    front = json.loads(out.read_text())
    assert front["objectives"] == ["f1", "f2"] and front["aggregates"] == ["max", "mean"]
    assert front["constraints"] == [{"metric": "f3", "aggregate": "max", "op": "<=", "limit": 0.05}]
    assert len(front["G"]) == len(front["feasible"]) == len(front["F"]) and front["feasible_found"]
    assert set(front["metrics"]) == {"paper road"} and "compromise in each scenario" in done.stdout
    assert "constraint f3:max<=0.05: G = " in done.stdout


def test_optimise_says_when_the_function_tolerance_stopped_it():
    """Issue 11: a run stopped by ftol says so (the stop reason the API stores as stop_reason)."""
    args = ["optimise", "--pop-size", "12", "--generations", "300", "--variables", "K_s,N_s", "--termination",
            "tolerance", "--ftol", "0.5", "--duration", "0.5", "--scenario", "step"]
    out = subprocess.run([sys.executable, "-m", "wheelchair", *args], capture_output=True, text=True, check=True).stdout
    assert "stopped by the function tolerance after" in out
    capped = subprocess.run([sys.executable, "-m", "wheelchair", *args[:4], "3", *args[5:]], capture_output=True,
                            text=True, check=True).stdout
    assert "stopped by the function tolerance" not in capped


def test_optimise_reviews_its_compromise(tmp_path):
    """Its sensitivity in the study's scenarios, then its robustness beside the nominal chair (issue 19)."""
    done = run(*SMALL[:-1])
    assert done.returncode == 0, done.stderr
    review = done.stdout.split("the compromise in the study's scenarios", 1)[1]
    assert "sensitivity of the compromise" in review and "flat directions" in review
    assert "robustness over scenarios the study did not see, roads in the paper's band" in review
    assert "56 scenarios" in review and "nominal chair" in review and "compromise" in review


def test_the_review_runs_the_roads_in_the_studys_band(tmp_path):
    """A study of roads in 0.5-20 Hz is reviewed on roads in 0.5-20 Hz, not on the paper's band."""
    done = run(*SMALL[:-1], "--band-hz", "0.5,20")
    assert done.returncode == 0, done.stderr
    assert "roads in the study's band, 0.5-20 Hz" in done.stdout


@pytest.mark.parametrize("parameters, where", [({"r0_f": 1.8}, "parameters.r0_f"), ({"f": -5.0}, "parameters.f")])
def test_a_fixed_geometry_whose_spring_meets_no_design_condition_is_refused_at_its_parameter(tmp_path, parameters,
                                                                                            where):
    """Refused with the spec, not when the study starts (where it was reported as a bad --resume)."""
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"parameters": parameters}))
    message = study("--spec", str(spec))
    assert isinstance(message, str) and f"--spec {where}: " in message and "no static equilibrium" in message, message
