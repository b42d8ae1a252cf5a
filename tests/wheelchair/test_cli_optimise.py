"""`python -m wheelchair optimise`: files, JSON, resume and bad flags (issue 3)."""
import json
import subprocess
import sys

import pytest

SMALL = ["--pop-size", "12", "--generations", "4", "--variables", "m_s,K_s", "--duration", "1", "--seed", "3"]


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
    assert csv.read_text().splitlines()[0] == "m_s,K_s,f1,f2,f3"
    assert len(csv.read_text().splitlines()) == len(front["F"]) + 1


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
