"""One study over many evaluation workers (issue 21): real Celery workers on Redis, the `evaluations` queue.

The front is the same bits for 1, 2 and 4 evaluation workers and the same as the CLI's; an evaluation
worker SIGKILLed mid-chunk loses nothing and no design is counted twice.
"""

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

# Chunks of 100 designs x 122 s of road: 120 ms of one evaluator's time on the fastest machine yet (a Zen 5
# EPYC), so that the fault test's kill can land inside one.
STUDY = {
    "variables": {"K_s": [10000, 20000], "N_s": [1000, 2500], "c_zr": [90000, 100000]},
    "scenarios": [{"kind": "random", "road_class": "B", "duration": 60.0},
                  {"kind": "random", "road_class": "C", "road_seed": 1, "duration": 60.0},
                  {"kind": "bump", "user_mass_kg": 80}],
    "objectives": ["f1w:mean", "f2d:max"],
    "constraints": ["travel_peak<=0.025"],
    "pop_size": 400,
    "n_gen": 6,
    "seed": 5,
}
CHUNKS = 4  # EVALUATION_CHUNKS of the evaluation_service fixture
DONE = {"succeeded", "failed", "cancelled"}


@pytest.fixture(scope="module")
def svc(evaluation_service):
    return evaluation_service


@pytest.fixture(scope="module")
def cli_front(tmp_path_factory):
    """The command line's front of STUDY: `python -m wheelchair optimise --spec ... --out ...`."""
    tmp = tmp_path_factory.mktemp("cli")
    (tmp / "spec.json").write_text(json.dumps(STUDY))
    done = subprocess.run([sys.executable, "-m", "wheelchair", "optimise", "--spec", str(tmp / "spec.json"),
                           "--out", str(tmp / "front.json")], cwd=REPO, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads((tmp / "front.json").read_text())


def whole_log(svc, name: str) -> str:
    return (svc.logs / f"{name}.log").read_text(errors="replace")


def chunks(svc, name: str, state: str) -> int:
    """How many chunks evaluation worker `name` has `state` ("received", "succeeded")."""
    return sum(1 for line in whole_log(svc, name).splitlines()
               if "wheelchair.evaluate_chunk[" in line and f"] {state}" in line)


def start_evaluators(svc, n: int) -> list[str]:
    """Evaluation workers up to n in all (started in order, kept running); waits until they have warmed up."""
    names = [name for name in svc.procs if name.startswith("evaluator-")]
    names += [f"evaluator-{i}" for i in range(len(names) + 1, n + 1)]
    for name in names:
        if name not in svc.procs:
            svc.start_evaluator(name)
    deadline = time.monotonic() + 300
    while not all("kernels warm" in whole_log(svc, name) for name in names):  # its pool process is ready to evaluate
        assert time.monotonic() < deadline, {name: svc.log(name) for name in names}
        time.sleep(0.5)
    return names


def run(svc, study: dict) -> tuple[dict, dict]:
    job = svc.http.post("/optimisations/", json=study).json()
    done = svc.wait(f"/optimisations/{job['id']}", lambda b: b["status"] in DONE, timeout=600)
    assert done["status"] == "succeeded", done
    return done, svc.http.get(f"/optimisations/{job['id']}/front").json()


def same_front(front: dict, cli: dict) -> bool:
    return all(front[key] == cli[key] for key in ("X", "F", "G", "feasible"))


def test_the_front_is_the_same_bits_for_1_2_and_4_evaluation_workers_and_the_cli_s(svc, cli_front):
    for n in (1, 2, 4):
        names = start_evaluators(svc, n)
        before = {name: chunks(svc, name, "succeeded") for name in names}
        done, front = run(svc, STUDY | {"name": f"{n} evaluators"})
        assert same_front(front, cli_front)
        assert done["n_eval"] == STUDY["pop_size"] * STUDY["n_gen"]
        served = {name: chunks(svc, name, "succeeded") - before[name] for name in names}
        assert sum(served.values()) == CHUNKS * STUDY["n_gen"], served  # every chunk by an evaluator, once
        assert n == 4 or all(served.values()), served  # with 2, both took chunks (with 4 one may stay idle)
    assert "evaluated by the study's worker" not in whole_log(svc, "worker")


def inside_a_chunk(svc, name: str) -> bool:
    return chunks(svc, name, "received") > chunks(svc, name, "succeeded")


def kill_one_inside_a_chunk(svc, job: dict, names: list[str]) -> str:
    """SIGKILLs an evaluator while it holds a chunk of `job` past its first generation; returns its name.

    A chunk may end between the look at the log and the kill: the dead worker's log tells, and the next
    evaluator is tried.
    """
    deadline = time.monotonic() + 300
    for victim in names:
        while True:
            body = svc.http.get(f"/optimisations/{job['id']}").json()
            if body["generation"] >= 1 and inside_a_chunk(svc, victim):
                break
            assert body["status"] not in DONE and time.monotonic() < deadline, (body, svc.log(victim))
            time.sleep(0.005)
        svc.kill(victim)
        if inside_a_chunk(svc, victim):
            return victim
    raise AssertionError(f"every kill came after its chunk had ended: {names}")


def test_an_evaluation_worker_killed_mid_chunk_loses_nothing(svc, cli_front):
    names = start_evaluators(svc, 3)
    job = svc.http.post("/optimisations/", json=STUDY | {"name": "killed evaluator"}).json()
    kill_one_inside_a_chunk(svc, job, names[:-1])  # one evaluator stays alive whatever happens
    done = svc.wait(f"/optimisations/{job['id']}", lambda b: b["status"] in DONE, timeout=600)
    assert done["status"] == "succeeded", done
    assert done["n_eval"] == STUDY["pop_size"] * STUDY["n_gen"]  # no design counted twice
    front = svc.http.get(f"/optimisations/{job['id']}/front").json()
    assert same_front(front, cli_front)
    assert "evaluated by the study's worker" in whole_log(svc, "worker")  # the lost chunk, after EVALUATION_TIMEOUT
