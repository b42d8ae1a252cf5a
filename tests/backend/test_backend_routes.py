"""Routes that need no worker: defaults, health, docs, and the queued-job life cycle (both DBs)."""

from fastapi.testclient import TestClient

from backend.app.jobs import protocol
from backend.app.jobs.simulation import Simulation
from backend.app.jobs.simulation import store as store_simulation
from backend.app.main import create_app
from wheelchair.model import PARAMETER_INFO
from wheelchair.metrics import METRICS
from wheelchair.study import DESIGN_VARIABLES, OBJECTIVES

API = "/api/v1"
SMALL = {"pop_size": 12, "n_gen": 4, "variables": {"K_s": [10000, 20000], "N_s": [1000, 2500]}}


def test_defaults(client):
    body = client.get(f"{API}/defaults/").json()
    assert {p["name"] for p in body["parameters"]} == set(PARAMETER_INFO)
    assert all(p["unit"] for p in body["parameters"])
    assert {v["name"]: (v["lb"], v["ub"]) for v in body["design_variables"]} == {
        name: (lb, ub) for name, (_unit, lb, ub) in DESIGN_VARIABLES.items()
    }
    assert {o["name"] for o in body["objectives"]} == set(METRICS)  # any metric can be an objective
    assert {o["name"] for o in body["objectives"] if o["paper"]} == set(OBJECTIVES)
    # the unit once, as its own field: the description is the catalogue's, with no unit appended
    assert [(o["unit"], o["description"]) for o in body["objectives"]] == [(m.unit, m.description) for m in METRICS.values()]
    assert not any(o["description"].endswith(", " + o["unit"]) for o in body["objectives"])
    assert set(body["presets"]) == {"paper", "engineering"}
    posted = client.post(f"{API}/optimisations/", json=body["presets"]["engineering"] | {"n_gen": 2, "pop_size": 8})
    assert posted.status_code == 202, posted.text  # a preset is a request body as it is
    assert "B" in body["scenarios"]["road_classes"]
    assert {k["kind"] for k in body["scenarios"]["kinds"]} >= {"random", "step", "bump"}
    assert body["study"]["pop_size"] == 250
    models = {m["name"]: m for m in body["models"]}
    assert list(models) == ["paper", "pitch"]  # the default first
    assert {p["name"] for p in models["pitch"]["parameters"]} == set(PARAMETER_INFO)
    assert {p["name"] for p in models["paper"]["parameters"]} == set(PARAMETER_INFO) - {"k_s", "k_u", "user_x",
                                                                                         "user_z", "m_u"}
    assert all(p["unit"] for m in models.values() for p in m["parameters"])
    assert {v["name"] for v in models["pitch"]["design_variables"]} >= {"k_s", "k_u", "user_x", "user_z", "d_zf"}
    assert "k_s" not in {v["name"] for v in models["paper"]["design_variables"]}
    for part in ("parameters", "models", "design-variables", "objectives", "scenarios", "presets"):
        assert client.get(f"{API}/defaults/{part}").status_code == 200


def test_health(make_settings, db_url):
    with TestClient(create_app(make_settings(db_url))) as client:
        r = client.get(f"{API}/health/")
        details = client.get(f"{API}/health/details").json()
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["database"] == {"ok": True} and body["broker"] == {"ok": True} and body["api"] == {"ok": True}
    assert db_url.rsplit("/", 1)[-1] not in r.text  # the public check names no database
    assert details["database"]["revision"] == details["database"]["head"]
    assert details["database"]["url"].rsplit("/", 1)[-1] == db_url.rsplit("/", 1)[-1]


def test_health_reports_unreachable_broker(make_settings, tmp_path):
    settings = make_settings(f"sqlite:///{tmp_path / 'h.db'}", CELERY_BROKER_URL="redis://127.0.0.1:1/0")
    with TestClient(create_app(settings)) as client:
        r = client.get(f"{API}/health/")
        details = client.get(f"{API}/health/details")
    assert r.status_code == 503 and details.status_code == 503
    assert r.json()["broker"] == {"ok": False} and r.json()["database"] == {"ok": True}
    assert "127.0.0.1:1" in details.json()["broker"]["url"] and details.json()["broker"]["error"]


def test_docs_and_openapi(client):
    assert client.get("/docs").status_code == 200
    paths = client.get(f"{API}/openapi.json").json()["paths"]
    assert f"{API}/optimisations/{{job_id}}/events" in paths


def test_queued_job_life_cycle(make_settings, db_url):
    with TestClient(create_app(make_settings(db_url))) as client:
        r = client.post(f"{API}/optimisations/", json=SMALL | {"name": "first"})
        assert r.status_code == 202, r.text
        job = r.json()
        assert job["status"] == "queued" and job["n_gen"] == 4 and job["generation"] == 0
        assert r.headers["location"].endswith(job["id"])
        second = client.post(f"{API}/optimisations/", json=SMALL).json()

        page = client.get(f"{API}/optimisations/", params={"limit": 1}).json()
        assert page["count"] == 2 and len(page["data"]) == 1
        assert page["data"][0]["id"] == second["id"]  # newest first

        r = client.post(f"{API}/optimisations/{job['id']}/cancel")
        assert r.status_code == 202 and r.json()["status"] == "cancelled"
        cancelled = client.get(f"{API}/optimisations/", params={"status": "cancelled"}).json()
        assert [j["id"] for j in cancelled["data"]] == [job["id"]]

        front = client.get(f"{API}/optimisations/{job['id']}/front").json()
        assert front["final"] is False and front["X"] == []
        events = client.get(f"{API}/optimisations/{job['id']}/events").text
        assert "event: status" in events and "event: end" in events and "cancelled" in events

        assert client.delete(f"{API}/optimisations/{job['id']}").status_code == 204
        assert client.get(f"{API}/optimisations/{job['id']}").status_code == 404
        assert client.get(f"{API}/optimisations/{job['id']}/events").status_code == 404
        assert client.get(f"{API}/optimisations/", params={"status": "queued"}).json()["count"] == 1


def test_simulation_is_queued(client):
    r = client.post(f"{API}/simulations/", json={"scenario": {"kind": "step", "duration": 1.0}, "overrides": {"K_s": 12000}})
    assert r.status_code == 202, r.text
    sim = r.json()
    assert sim["status"] == "queued" and sim["request"]["overrides"] == {"K_s": 12000.0}
    assert client.get(f"{API}/simulations/{sim['id']}/histories").status_code == 409
    assert client.get(f"{API}/simulations/").json()["count"] == 1
    assert client.delete(f"{API}/simulations/{sim['id']}").status_code == 204
    assert client.get(f"{API}/simulations/{sim['id']}").status_code == 404


def test_simulation_cancel_and_events(client):
    """The generic routes serve simulations too: cancel, and an event stream that ends."""
    step = {"scenario": {"kind": "step", "duration": 0.5}}
    queued = client.post(f"{API}/simulations/", json=step).json()
    r = client.post(f"{API}/simulations/{queued['id']}/cancel")
    assert r.status_code == 202 and r.json()["status"] == "cancelled"
    again = client.post(f"{API}/simulations/{queued['id']}/cancel")  # nothing left to stop (issue 22)
    assert again.status_code == 409 and "already cancelled" in again.json()["detail"]
    listed = client.get(f"{API}/simulations/", params={"status": "cancelled"}).json()
    assert [s["id"] for s in listed["data"]] == [queued["id"]]
    events = client.get(f"{API}/simulations/{queued['id']}/events").text
    assert "event: status" in events and "event: end" in events and "cancelled" in events
    assert "event: progress" not in events

    done = client.post(f"{API}/simulations/", json=step).json()
    with client.app.state.sessionmaker() as s:  # a worker ran it
        protocol.claim(s, Simulation, done["id"], stale_after=60, max_attempts=5)
        outcome = {"summary": {"f1": 1.0}, "histories": {"t": [0.0, 1.0]}, "stopped": False}
        assert protocol.finish(s, Simulation, done["id"], outcome, store_simulation)
    r = client.post(f"{API}/simulations/{done['id']}/cancel")
    assert r.status_code == 409 and "already succeeded" in r.json()["detail"]
    events = client.get(f"{API}/simulations/{done['id']}/events").text
    assert "succeeded" in events and "event: end" in events and '"t"' not in events  # histories left out
    assert client.get(f"{API}/simulations/{done['id']}", params={"max_points": 2}).json()["histories"] == {"t": [0.0, 1.0]}
    assert client.get(f"{API}/simulations/nope/events").status_code == 404
