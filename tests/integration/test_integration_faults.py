"""Faults with the real worker, Redis and PostgreSQL: each study still completes, every generation once.

- the whole worker (main process and pool child) SIGKILLed at random generations, a new one started;
- Redis restarted mid-study (it keeps nothing on disk: the queue is lost);
- the API SIGKILLed mid-study and started again.

Recovery is sped up (conftest: HEARTBEAT_TIMEOUT=4 s, RECOVERY_INTERVAL=0.5 s, REQUEUE_AFTER=3 s).
"""

import os
import random
import subprocess
import time

import numpy as np
import pytest
import redis


REDIS_BASE = os.environ.get("TEST_REDIS_URL", "redis://127.0.0.1:6379")
STUDY = {
    "variables": {"K_s": [10000, 20000], "N_s": [1000, 2500]},
    "scenarios": [{"kind": "random", "road_class": "B", "duration": 1.0}],
    "pop_size": 12,
    "seed": 11,
}
DONE = {"succeeded", "failed", "cancelled"}
REDIS_START = [
    "redis-server", "--daemonize", "yes", "--bind", "127.0.0.1", "-::1", "--port", "6379", "--save", "",
    "--appendonly", "no", "--dir", "/var/lib/redis", "--logfile", "/var/log/redis/ci.log",
]


@pytest.fixture(scope="module")
def svc(fault_service):
    return fault_service


def _generations(svc, job_id: str) -> list[int]:
    return [p["generation"] for p in svc.http.get(f"/optimisations/{job_id}/progress").json()["history"]]


def _assert_complete(svc, job_id: str, n_gen: int, spec: dict | None = None) -> dict:
    done = svc.wait(f"/optimisations/{job_id}", lambda b: b["status"] in DONE, timeout=240)
    assert done["status"] == "succeeded", done
    assert _generations(svc, job_id) == list(range(1, n_gen + 1)), "a generation lost or repeated"
    if spec is not None:  # resumed runs repeat the uninterrupted one exactly: the same study, run by the
        # same service's worker without interruption, gives the same front
        front = svc.http.get(f"/optimisations/{job_id}/front").json()
        reference = svc.http.post("/optimisations/", json=done["spec"] | {"name": "uninterrupted"}).json()
        svc.wait(f"/optimisations/{reference['id']}", lambda b: b["status"] in DONE, timeout=240)
        uninterrupted = svc.http.get(f"/optimisations/{reference['id']}/front").json()
        np.testing.assert_array_equal(np.array(front["F"], float), np.array(uninterrupted["F"], float))
    return done


def test_whole_worker_killed_at_random_generations(svc):
    seed = int(os.environ.get("FAULT_SEED", time.time_ns() % 10**6))
    rng = random.Random(seed)
    # the kills in the first half: the second lasts long enough (1 s and more at 2 ms a generation, the fastest
    # machine's) for the poll to see the study running after each restart
    n_gen, trials = 1000, 5
    targets = sorted(rng.sample(range(5, n_gen // 2), trials))
    job = svc.http.post("/optimisations/", json=STUDY | {"name": "sigkill", "n_gen": n_gen}).json()
    killed_at: list[int] = []
    attempts = 0  # the job's attempts when the worker was last killed: the next kill waits for a new start
    for trial, target in enumerate(targets):
        floor = max([target, *(g + 1 for g in killed_at)])
        body = svc.wait(
            f"/optimisations/{job['id']}",
            lambda b: b["status"] in DONE or (b["attempts"] > attempts and b["generation"] >= floor),  # noqa: B023  (called in this iteration)
            timeout=120,
        )
        assert body["status"] == "running", f"seed {seed}: study ended before kill {trial + 1}: {body}"
        svc.kill_worker()
        killed = svc.http.get(f"/optimisations/{job['id']}").json()
        killed_at.append(killed["generation"])
        attempts = killed["attempts"]
        svc.start_worker()
    print(f"FAULT_SEED={seed}: worker SIGKILLed at generations {killed_at} of {n_gen}")
    done = _assert_complete(svc, job["id"], n_gen, spec=STUDY)
    # one start per kill and the last; a late heartbeat on a loaded machine may add more, MAX_JOB_ATTEMPTS bounds them
    assert trials + 1 <= done["attempts"] <= int(svc.env["MAX_JOB_ATTEMPTS"]), done


def _restart_redis() -> None:
    client = redis.Redis.from_url(REDIS_BASE, socket_timeout=3)
    try:
        client.shutdown(nosave=True)
    except redis.ConnectionError:
        pass  # the server closes the connection as it goes
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        try:
            client.ping()
        except redis.ConnectionError:
            break
        time.sleep(0.1)
    subprocess.run(REDIS_START, check=True)
    while time.monotonic() < deadline:
        try:
            if client.ping():
                return
        except redis.ConnectionError:
            time.sleep(0.1)
    raise RuntimeError("Redis did not come back")


def test_redis_restart_mid_study_loses_nothing(redis_server, svc):
    running = svc.http.post("/optimisations/", json=STUDY | {"name": "redis-running", "n_gen": 150}).json()
    queued = svc.http.post("/optimisations/", json=STUDY | {"name": "redis-queued", "n_gen": 20}).json()
    sim = svc.http.post("/simulations/", json={"scenario": {"kind": "step", "duration": 0.5}}).json()
    svc.wait(f"/optimisations/{running['id']}", lambda b: b["generation"] >= 10, timeout=120)
    _restart_redis()  # the queued study's and the simulation's messages are gone
    _assert_complete(svc, running["id"], 150)
    _assert_complete(svc, queued["id"], 20)
    done = svc.wait(f"/simulations/{sim['id']}", lambda b: b["status"] in DONE, timeout=120)
    assert done["status"] == "succeeded", done
    assert svc.http.get("/health/").json()["broker"]["ok"]


def test_api_restart_mid_study_loses_nothing(svc):
    n_gen = 150
    job = svc.http.post("/optimisations/", json=STUDY | {"name": "api-restart", "n_gen": n_gen}).json()
    seen = svc.wait(f"/optimisations/{job['id']}", lambda b: b["generation"] >= 10, timeout=120)["generation"]
    svc.restart_api()  # SIGKILL, then a new API process on the same port
    # an event stream picks up where it left off (Last-Event-ID) on the new API
    with svc.http.stream("GET", f"/optimisations/{job['id']}/events", headers={"Last-Event-ID": str(seen)}) as r:
        ids = [int(line[3:]) for line in r.iter_lines() if line.startswith("id:")]
    assert ids == list(range(seen + 1, n_gen + 1))
    _assert_complete(svc, job["id"], n_gen)
