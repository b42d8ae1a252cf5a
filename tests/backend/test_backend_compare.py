"""GET /optimisations/compare on both databases: common objectives, one reference point, pymoo's hypervolumes
against a hand-computed area, and each refusal (422 ids, 404 unknown, 422 nothing in common, 409 no front)."""

import numpy as np
import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import sessionmaker

from backend.app import crud
from backend.app.core.db import create_db_engine
from backend.app.jobs import protocol
from backend.app.jobs.optimisation import Optimisation
from backend.app.jobs.optimisation.store import store_result
from backend.app.main import create_app
from wheelchair.front import Front
from wheelchair.study import StudySpec, run_study

API = "/api/v1/optimisations"
BASE = {"variables": {"K_s": [10_000, 20_000], "N_s": [1_000, 2_500]},
        "scenarios": [{"kind": "step", "duration": 0.6}, {"kind": "step", "duration": 0.6, "user_mass_kg": 80}],
        "pop_size": 8, "n_gen": 3}
SPECS = {
    "two": BASE | {"objectives": ["f1", "f2"]},
    "three": BASE | {"objectives": ["f1", "f2", "f3"], "seed": 7},
    "weighted": BASE | {"objectives": ["f1w", "f3"]},  # nothing in common with "two"
    "max": BASE | {"objectives": ["f1", "f2:max"]},  # f2 by max is not f2 by mean: one in common with "two"
    "infeasible": BASE | {"objectives": ["f1", "f2"], "constraints": ["f1:max<=0.01"]},  # no chair is that smooth
}


@pytest.fixture(scope="module")
def results():
    return {name: Front.of_study(run_study(StudySpec.model_validate(body))).model_dump(mode="json") for name, body in SPECS.items()}


@pytest.fixture
def api(db_url, make_settings, results):
    """The app on db_url with the four finished studies and a queued one; (client, {name: id})."""
    with TestClient(create_app(make_settings(db_url))) as client:
        sessions = sessionmaker(bind=create_db_engine(db_url), expire_on_commit=False)
        ids = {}
        with sessions() as s:
            for name, result in results.items():
                spec = StudySpec.model_validate(SPECS[name])
                job = crud.create_job(s, Optimisation, spec=spec.to_dict(), n_gen=spec.n_gen, name=f"study {name}")
                protocol.claim(s, Optimisation, job.id, stale_after=60.0, max_attempts=5)
                assert protocol.finish(s, Optimisation, job.id, Front.model_validate(result), store_result, job.attempts)
                ids[name] = job.id
            queued = crud.create_job(s, Optimisation, spec=StudySpec.model_validate(SPECS["two"]).to_dict(), n_gen=3)
            ids["queued"] = queued.id
        yield client, ids


def _area(points, ref):
    """The 2-D hypervolume by hand: the staircase of the non-dominated points under ref."""
    area, best_f2 = 0.0, ref[1]
    for f1, f2 in sorted(map(tuple, points)):
        if f2 < best_f2:
            area += (ref[0] - f1) * (best_f2 - f2)
            best_f2 = f2
    return area


def test_two_studies_on_their_common_objectives(api, results):
    client, ids = api
    r = client.get(f"{API}/compare", params={"ids": f"{ids['two']},{ids['three']}"})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["objectives"] == [{"metric": "f1", "aggregate": "mean"}, {"metric": "f2", "aggregate": "mean"}]
    F_two, F_three = (np.array(results[n]["F"]) for n in ("two", "three"))
    worst = np.vstack([F_two[:, :2], F_three[:, :2]]).max(axis=0)
    np.testing.assert_allclose(body["ref_point"], 1.1 * worst + 1e-9)
    two, three = body["studies"]
    assert (two["id"], three["id"], two["name"]) == (ids["two"], ids["three"], "study two")
    np.testing.assert_allclose(three["F"], F_three[:, :2])  # f3 left out
    for study, F in ((two, F_two), (three, F_three[:, :2])):
        assert study["hypervolume"] == pytest.approx(_area(F, body["ref_point"]), rel=1e-12)
        assert study["hypervolume"] > 0
    assert three["compromise"]["index"] == results["three"]["compromise"]["index"]
    assert len(two["nominal"]["F"]) == 2 and two["scenarios"] == ["step", "step, 80 kg"]


def test_a_study_without_a_feasible_design_has_no_hypervolume(api, results):
    """Its least infeasible designs are drawn, but measure nothing and leave the reference point alone."""
    client, ids = api
    assert results["infeasible"]["feasible_found"] is False
    body = client.get(f"{API}/compare", params={"ids": f"{ids['two']},{ids['infeasible']}"}).json()
    two, infeasible = body["studies"]
    assert infeasible["hypervolume"] is None and infeasible["feasible_found"] is False and infeasible["F"]
    worst = np.array(results["two"]["F"])[:, :2].max(axis=0)
    np.testing.assert_allclose(body["ref_point"], 1.1 * worst + 1e-9)
    assert two["hypervolume"] == pytest.approx(_area(np.array(results["two"]["F"]), body["ref_point"]), rel=1e-12)


def test_refusals(api):
    client, ids = api

    def get(value):
        return client.get(f"{API}/compare", params={"ids": value})

    for value in (ids["two"], f"{ids['two']},{ids['two']}", ",".join([ids["two"], ids["three"], ids["max"],
                                                                       ids["weighted"], ids["queued"]])):
        r = get(value)
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["query", "ids"], r.text
    unknown = "0" * 32
    r = get(f"{ids['two']},{unknown}")
    assert r.status_code == 404 and unknown in r.json()["detail"]
    assert get(f"{ids['two']},not-an-id").status_code == 404
    for other in ("weighted", "max"):  # nothing in common, or one objective only
        r = get(f"{ids['two']},{ids[other]}")
        assert r.status_code == 422 and "share" in r.json()["detail"][0]["msg"], r.text
    r = get(f"{ids['two']},{ids['queued']}")
    assert r.status_code == 409 and ids["queued"] in r.json()["detail"]
    assert client.get(f"{API}/compare").status_code == 422  # ids is required
