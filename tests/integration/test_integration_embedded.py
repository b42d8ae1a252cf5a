"""The embedded default: SQLite database and kombu's SQLAlchemy transport on SQLite; no Redis, no PostgreSQL."""

import numpy as np

from wheelchair.front import Front
from wheelchair.study import StudySpec, run_study

SMALL = {
    "variables": {"K_s": [10000, 20000], "m_s": [46, 80]},
    "scenarios": [{"kind": "random", "duration": 1.0}],
    "pop_size": 12,
    "n_gen": 4,
}


def test_embedded_broker_runs_an_optimisation(embedded_service):
    health = embedded_service.http.get("/health/details", headers=embedded_service._any_key()).json()
    assert health["broker"]["url"].startswith("sqla+sqlite:///")
    assert health["database"]["url"].startswith("sqlite:///")
    job = embedded_service.http.post("/optimisations/", json=SMALL).json()
    events = embedded_service.follow_events(job["id"])
    assert events[-1][0] == "end" and events[-1][1]["status"] == "succeeded", events[-1]
    assert len([e for e, _ in events if e == "progress"]) == SMALL["n_gen"]
    front = embedded_service.http.get(f"/optimisations/{job['id']}/front").json()
    X = np.array(front["X"])
    assert len(X) > 0 and np.all(X >= [10000, 46]) and np.all(X <= [20000, 80])


def test_embedded_broker_runs_a_simulation(embedded_service):
    sim = embedded_service.http.post("/simulations/", json={"scenario": {"kind": "bump"}}).json()
    done = embedded_service.wait(f"/simulations/{sim['id']}", lambda b: b["status"] in {"succeeded", "failed"}, 120)
    assert done["status"] == "succeeded", done["error"]
    assert done["summary"]["objectives"]["f1"] > 0


def test_embedded_broker_recovers_a_killed_worker(embedded_service):
    """The whole worker SIGKILLed mid-study: the sweep requeues the job and a new worker finishes it."""
    n_gen = 1000  # a fast machine runs a generation of this in about 2 ms: long enough to be running at the kill
    job = embedded_service.http.post("/optimisations/", json=SMALL | {"n_gen": n_gen}).json()
    embedded_service.wait(f"/optimisations/{job['id']}", lambda b: b["generation"] >= 5)
    embedded_service.kill_worker()
    embedded_service.start_worker()
    done = embedded_service.wait(f"/optimisations/{job['id']}", lambda b: b["status"] in {"succeeded", "failed"})
    # at least the redelivery after the kill; a late heartbeat on a loaded machine may add more
    assert done["status"] == "succeeded" and 2 <= done["attempts"] <= int(embedded_service.env["MAX_JOB_ATTEMPTS"]), done
    history = embedded_service.http.get(f"/optimisations/{job['id']}/progress").json()["history"]
    assert [p["generation"] for p in history] == list(range(1, n_gen + 1))
    front = embedded_service.http.get(f"/optimisations/{job['id']}/front").json()
    direct = Front.of_study(run_study(StudySpec.from_dict(done["spec"]))).model_dump(mode="json")  # the resumed run repeats the uninterrupted one
    np.testing.assert_allclose(np.array(front["F"], float), np.asarray(direct["F"]), rtol=1e-9)
