"""POST /simulations/ with reuse: the caller's identical simulation (queued, running or succeeded) answers
instead of a new run, on both databases; anything else (another request, another key, a failed or
cancelled run, reuse not asked for) makes a new one."""

from fastapi.testclient import TestClient

from backend.app.jobs import protocol
from backend.app.jobs.simulation import Simulation
from backend.app.jobs.simulation import store as store_simulation
from backend.app.main import create_app

API = "/api/v1/simulations"
STEP = {"scenario": {"kind": "step", "duration": 0.5, "user_mass_kg": 80}, "overrides": {"K_s": 12000, "N_s": 1500}}
KEYS = {"Authorization": "Bearer ka"}, {"Authorization": "Bearer kb"}


def post(client, body, key=KEYS[0]):
    r = client.post(f"{API}/", json=body, headers=key)
    assert r.status_code in (200, 202), r.text
    return r


def succeed(client, sim_id):
    """What a worker does to a claimed simulation."""
    with client.app.state.sessionmaker() as s:
        protocol.claim(s, Simulation, sim_id, stale_after=60, max_attempts=5)
        outcome = {"summary": {"metrics": {"f1": 1.0}}, "histories": {"t": [0.0, 0.5]}, "stopped": False}
        assert protocol.finish(s, Simulation, sim_id, outcome, store_simulation)


def test_an_identical_request_is_answered_by_the_simulation_there(db_url, make_settings):
    with TestClient(create_app(make_settings(db_url, API_KEYS="alice:ka,bob:kb"))) as client:
        first = post(client, STEP | {"label": "study x, nominal design"})
        assert first.status_code == 202
        queued = post(client, STEP | {"reuse": True, "label": "another page"})
        assert queued.status_code == 200 and queued.json()["id"] == first.json()["id"]  # in flight: wait for it
        assert queued.json()["label"] == "study x, nominal design" and "reuse" not in queued.json()["request"]
        assert queued.headers["location"].endswith(first.json()["id"])
        succeed(client, first.json()["id"])
        same_order = {"scenario": STEP["scenario"], "overrides": {"N_s": 1500, "K_s": 12000}, "reuse": True}
        done = post(client, same_order)
        assert done.status_code == 200 and done.json()["status"] == "succeeded"
        assert done.json()["id"] == first.json()["id"]

        assert post(client, STEP).status_code == 202  # reuse not asked for: a new run
        other = {**STEP, "overrides": {"K_s": 12001, "N_s": 1500}, "reuse": True}
        assert post(client, other).status_code == 202  # another design
        assert post(client, STEP | {"reuse": True}, key=KEYS[1]).status_code == 202  # another key's runs are not yours
        assert client.get(f"{API}/", headers=KEYS[0]).json()["count"] == 3


def test_failed_and_cancelled_runs_are_not_reused(db_url, make_settings):
    with TestClient(create_app(make_settings(db_url))) as client:
        cancelled = post(client, STEP).json()
        client.post(f"{API}/{cancelled['id']}/cancel")
        failed = post(client, STEP | {"reuse": True})
        assert failed.status_code == 202 and failed.json()["id"] != cancelled["id"]
        with client.app.state.sessionmaker() as s:
            protocol.claim(s, Simulation, failed.json()["id"], stale_after=60, max_attempts=5)
            protocol.fail(s, Simulation, failed.json()["id"], "boom")
        again = post(client, STEP | {"reuse": True})
        assert again.status_code == 202 and again.json()["id"] not in {cancelled["id"], failed.json()["id"]}
