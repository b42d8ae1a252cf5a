"""A running simulation or study stops within seconds of a cancel or a delete (issue 22, item 2), on the real worker.

Before, a simulation ran to its end whatever happened to its job: one ran on for over 10 minutes after its
delete while a quick one waited behind it. STOPPED_WITHIN is the bound: the worker looks for a cancel about
once a second (simulation) or once per CHECKPOINT_INTERVAL (study), plus the writes and this test's polling.
"""

import time

DONE = {"succeeded", "failed", "cancelled"}
STOPPED_WITHIN = 10.0  # s from the cancel's answer to the job's end
# about a minute of the accurate simulator on a loaded 2-core machine (1000 sines over 44 m: 89 million road terms)
LONG_SIMULATION = {"scenario": {"kind": "random", "n_sines": 1000, "duration": 20.0}}
LONG_STUDY = {"variables": {"K_s": [10000, 20000]}, "scenarios": [{"kind": "random", "duration": 5.0}],
              "pop_size": 100, "n_gen": 2000}
QUICK = {"scenario": {"kind": "step", "duration": 0.2}}


def _running(service, path: str, body: dict) -> str:
    job = service.http.post(f"/{path}/", json=body)
    assert job.status_code == 202, job.text
    service.wait(f"/{path}/{job.json()['id']}", lambda b: b["status"] == "running", timeout=300)  # a cold worker compiles first
    time.sleep(1.0)  # well inside its run
    return job.json()["id"]


def _finished_within(service, path: str, job_id: str, seconds: float) -> dict:
    return service.wait(f"/{path}/{job_id}", lambda b: b["status"] in DONE, timeout=seconds)


def test_a_cancelled_simulation_stops_within_seconds(service):
    sim = _running(service, "simulations", LONG_SIMULATION)
    assert service.http.post(f"/simulations/{sim}/cancel").status_code == 202
    assert _finished_within(service, "simulations", sim, STOPPED_WITHIN)["status"] == "cancelled"


def test_a_deleted_simulation_frees_its_worker_within_seconds(service):
    sim = _running(service, "simulations", LONG_SIMULATION)
    assert service.http.delete(f"/simulations/{sim}").status_code == 204
    quick = service.http.post("/simulations/", json=QUICK).json()["id"]  # behind it on the one worker process
    assert _finished_within(service, "simulations", quick, STOPPED_WITHIN + 10)["status"] == "succeeded"


def test_a_cancelled_or_deleted_study_stops_within_seconds(service):
    study = _running(service, "optimisations", LONG_STUDY)
    assert service.http.post(f"/optimisations/{study}/cancel").status_code == 202
    assert _finished_within(service, "optimisations", study, STOPPED_WITHIN)["status"] == "cancelled"
    study = _running(service, "optimisations", LONG_STUDY)
    assert service.http.delete(f"/optimisations/{study}").status_code == 204
    quick = service.http.post("/simulations/", json=QUICK).json()["id"]
    assert _finished_within(service, "simulations", quick, STOPPED_WITHIN + 10)["status"] == "succeeded"
