"""End to end through HTTP, a real Celery worker and real Redis, on SQLite and on PostgreSQL."""

import csv
import io
import os
import signal

import numpy as np
import pytest

from wheelchair.evaluate import EvaluationRequest, evaluate
from wheelchair.front import Front
from wheelchair.study import StudySpec, run_study

SMALL = {
    "name": "small",
    "variables": {"K_s": [10000, 20000], "N_s": [1000, 2500]},
    "scenarios": [{"kind": "random", "road_class": "B", "duration": 1.0}],
    "pop_size": 12,
    "n_gen": 4,
    "seed": 7,
}


def non_dominated(F: np.ndarray) -> bool:
    for i in range(len(F)):
        dominated = np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1)
        if dominated.any():
            return False
    return True


def test_optimisation_end_to_end(service):
    r = service.http.post("/optimisations/", json=SMALL)
    assert r.status_code == 202, r.text
    job = r.json()
    events = service.follow_events(job["id"])
    kinds = [e for e, _ in events]
    assert kinds[-1] == "end" and events[-1][1]["status"] == "succeeded", events[-1]
    generations = [d["generation"] for e, d in events if e == "progress"]
    assert generations == sorted(set(generations)) and len(generations) == SMALL["n_gen"]
    assert all(d["n_gen"] == SMALL["n_gen"] for e, d in events if e == "progress")

    done = service.http.get(f"/optimisations/{job['id']}").json()
    assert done["status"] == "succeeded" and done["generation"] == SMALL["n_gen"] and done["fraction"] == 1.0
    progress = service.http.get(f"/optimisations/{job['id']}/progress").json()
    assert [p["generation"] for p in progress["history"]] == generations

    front = service.http.get(f"/optimisations/{job['id']}/front").json()
    assert front["final"] is True and front["variables"] == ["K_s", "N_s"]
    X, F = np.array(front["X"], float), np.array(front["F"], float)
    assert len(X) > 0 and F.shape == (len(X), 3)
    assert non_dominated(F)
    lb, ub = np.array([10000, 1000]), np.array([20000, 2500])
    assert np.all(X >= lb) and np.all(X <= ub)
    assert set(front["norms"]) >= {"1", "2", "inf"}
    assert 0 <= front["compromise"]["index"] < len(X)
    assert set(front["best"]) == {"f1", "f2", "f3"}

    direct = Front.of_study(run_study(StudySpec.from_dict(done["spec"]))).model_dump(mode="json")
    np.testing.assert_allclose(F, np.asarray(direct["F"]), rtol=1e-9)
    np.testing.assert_allclose(X, np.asarray(direct["X"]), rtol=1e-9)

    r = service.http.get(f"/optimisations/{job['id']}/front.csv")
    assert r.headers["content-type"].startswith("text/csv") and "attachment" in r.headers["content-disposition"]
    rows = list(csv.DictReader(line for line in io.StringIO(r.text) if not line.startswith("#")))  # '#': settings
    assert len(rows) == len(X) + 1 and rows[-1]["index"] == "nominal"  # the front's designs, then the nominal's row
    assert [float(rows[i]["K_s [N/m]"]) for i in range(len(X))] == pytest.approx(X[:, 0].tolist())
    assert [float(rows[i]["f2 [N]"]) for i in range(len(X))] == pytest.approx(F[:, 1].tolist())
    assert sum(int(row["compromise"]) for row in rows) == 1
    r = service.http.get(f"/optimisations/{job['id']}/front.json")
    assert r.json()["X"] == front["X"]


def test_cancel_mid_run_keeps_what_it_has(service):
    long = SMALL | {"name": "long", "n_gen": 2000}
    job = service.http.post("/optimisations/", json=long).json()
    service.wait(f"/optimisations/{job['id']}", lambda b: b["generation"] >= 2)
    r = service.http.post(f"/optimisations/{job['id']}/cancel")
    assert r.status_code == 202 and r.json()["cancel_requested"] is True
    done = service.wait(f"/optimisations/{job['id']}", lambda b: b["status"] in {"cancelled", "succeeded", "failed"})
    assert done["status"] == "cancelled", done
    assert 2 <= done["generation"] < long["n_gen"]
    front = service.http.get(f"/optimisations/{job['id']}/front").json()
    assert front["final"] is True and front["stopped"] is True and len(front["X"]) > 0
    assert service.http.post(f"/optimisations/{job['id']}/cancel").status_code == 409  # already cancelled
    listed = service.http.get("/optimisations/", params={"status": "cancelled"}).json()
    assert job["id"] in [j["id"] for j in listed["data"]]


def test_simulation_end_to_end(service):
    r = service.http.post(
        "/simulations/", json={"scenario": {"kind": "step", "duration": 2.0}, "overrides": {"K_s": 12000.0}}
    )
    assert r.status_code == 202, r.text
    events = service.follow_events(r.json()["id"], timeout=120, path="simulations")  # the generic event stream
    assert events[-1][0] == "end" and {e for e, _ in events} <= {"status", "end"}
    assert [d["status"] for e, d in events if e == "status"][-1] == events[-1][1]["status"]
    sim = service.http.get(f"/simulations/{r.json()['id']}").json()
    assert sim["status"] == "succeeded", sim["error"]
    assert {"f1", "f2", "f3"} <= set(sim["summary"]["objectives"])
    assert sim["summary"]["parameters"]["K_s"] == 12000.0
    body = service.http.get(f"/simulations/{sim['id']}", params={"max_points": 50}).json()
    series = body["histories"]
    assert {"t", "z", "zdd", "F_zf", "F_zr", "spring_deformation"} <= set(series)
    assert 2 <= len(series["t"]) <= 50 and series["t"][-1] == pytest.approx(2.0, abs=0.05)
    full = service.http.get(f"/simulations/{sim['id']}/histories").json()
    assert len(full["t"]) >= len(series["t"])


def test_worker_lost_mid_run_resumes_from_checkpoint(service):
    n_gen = 1000  # 2 s and more at 2 ms a generation (the fastest machine yet): still running at the kill
    job = service.http.post("/optimisations/", json=SMALL | {"name": "killed", "n_gen": n_gen}).json()
    service.wait(f"/optimisations/{job['id']}", lambda b: b["generation"] >= 3)
    for pid in service.worker_children():
        os.kill(pid, signal.SIGKILL)  # the pool child dies; the message is rejected and requeued
    at_kill = service.http.get(f"/optimisations/{job['id']}").json()
    assert at_kill["status"] == "running" and at_kill["generation"] < n_gen, "study ended before the kill"
    done = service.wait(f"/optimisations/{job['id']}", lambda b: b["status"] in {"succeeded", "failed", "cancelled"})
    assert done["status"] == "succeeded", done
    # at least the redelivery after the kill; a late heartbeat on a loaded machine may add more
    assert 2 <= done["attempts"] <= int(service.env["MAX_JOB_ATTEMPTS"]), done
    history = service.http.get(f"/optimisations/{job['id']}/progress").json()["history"]
    assert [p["generation"] for p in history] == list(range(1, n_gen + 1))
    front = service.http.get(f"/optimisations/{job['id']}/front").json()
    assert front["n_gen"] == n_gen and len(front["X"]) > 0
    direct = Front.of_study(run_study(StudySpec.from_dict(done["spec"]))).model_dump(mode="json")  # the resumed run repeats the uninterrupted one
    np.testing.assert_allclose(np.array(front["F"], float), np.asarray(direct["F"]), rtol=1e-9)


def test_evaluation_end_to_end(service):
    """Given designs on scenarios through a worker: the same metrics as the science's evaluate, with elasticities."""
    body = {"designs": [{}, {"K_s": 15000.0}], "scenarios": [{"kind": "random", "duration": 1.0, "name": "road"},
                                                             {"kind": "curb", "duration": 1.5}],
            "sensitivity": ["K_s"], "label": "two designs"}
    r = service.http.post("/evaluations/", json=body)
    assert r.status_code == 202, r.text
    events = service.follow_events(r.json()["id"], timeout=300, path="evaluations")  # a cold numba cache compiles first
    assert events[-1][0] == "end"
    job = service.http.get(f"/evaluations/{r.json()['id']}").json()
    assert job["status"] == "succeeded", job["error"]
    assert job["label"] == "two designs"
    expected = evaluate(EvaluationRequest.model_validate({k: v for k, v in body.items() if k != "label"})).to_dict()
    assert job["result"]["metrics"] == expected["metrics"]
    assert job["result"]["sensitivity"]["elasticity"][1]["road"]["f1"]["K_s"] == pytest.approx(
        expected["sensitivity"]["elasticity"][1]["road"]["f1"]["K_s"])
    too_much = service.http.post("/evaluations/", json=body | {"designs": [{"K_s": -1.0}]})
    assert too_much.status_code == 422 and too_much.json()["detail"][0]["loc"][:3] == ["body", "designs", 0]
