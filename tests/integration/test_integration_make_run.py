"""`make run` itself (scripts/run.py) on the embedded default: a simulation never waits behind a study,
and each worker process warms its kernels before it takes a task."""

import signal
import sys
import time
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))
from scripts import local_service  # noqa: E402

LONG_STUDY = {"pop_size": 100, "n_gen": 2000, "scenarios": [{"kind": "random", "duration": 5.0}]}


def _wait(client, path, done, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        body = client.get(path).json()
        if done(body):
            return body
        time.sleep(0.2)
    raise AssertionError(f"{path} not done in {timeout} s: {body}")


def test_simulation_passes_a_running_study_with_one_process_per_queue(tmp_path):
    embedded = dict(REDIS_URL="", CELERY_BROKER_URL="", API_KEYS="", DATABASE_URL=f"sqlite:///{tmp_path / 'w.db'}")
    proc, api = local_service.start(tmp_path, local_service.free_port(), WORKER_CONCURRENCY="1", **embedded)
    try:
        with httpx.Client(base_url=api, timeout=10) as client:
            study = client.post("/optimisations/", json=LONG_STUDY).json()
            _wait(client, f"/optimisations/{study['id']}", lambda b: b["generation"] >= 1, 120)
            sim = client.post("/simulations/", json={"scenario": {"kind": "step", "duration": 0.5}}).json()
            done = _wait(client, f"/simulations/{sim['id']}", lambda b: b["status"] in {"succeeded", "failed"}, 60)
            assert done["status"] == "succeeded", done["error"]
            assert client.get(f"/optimisations/{study['id']}").json()["status"] == "running"  # still going
            client.post(f"/optimisations/{study['id']}/cancel")
        log = (tmp_path / "service.log").read_text().splitlines()
        warm = [i for i, line in enumerate(log) if "kernels warm in" in line]
        start = next(i for i, line in enumerate(log) if f"optimisation {study['id']} attempt 1: starting" in line)
        assert len(warm) >= 2 and warm[0] < start, "each worker process warms its kernels before it takes a task"
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
