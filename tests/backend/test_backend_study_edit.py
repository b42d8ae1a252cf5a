"""Carrying on from a study (issue 11): rename and notes through PATCH, self-describing exports, why a run stopped.

On both databases: the app migrates the database (so migration 0006 runs), and a finished study is written
through the job protocol as the worker writes it.
"""

import csv
import io
import json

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
from wheelchair.optimise import Cancel
from wheelchair.study import StudySpec, run_study

API = "/api/v1"
SPEC = StudySpec.model_validate({
    "variables": {"K_s": [10_000, 20_000], "N_s": [1_000, 2_500]},
    "scenarios": [{"name": "empty", "kind": "step", "duration": 0.6}],
    "objectives": ["f1", "f2", "f3"], "pop_size": 12, "n_gen": 3,
})


@pytest.fixture(scope="module")
def result():
    return Front.of_study(run_study(SPEC)).model_dump(mode="json")


@pytest.fixture
def client(make_settings, db_url):
    with TestClient(create_app(make_settings(db_url))) as test_client:
        test_client.db_url = db_url
        yield test_client


def finished_study(client, result, name="Class C road, 8 km/h / laden?") -> str:
    """A study the worker has finished with `result` (its id)."""
    sessions = sessionmaker(bind=create_db_engine(client.db_url), expire_on_commit=False)
    with sessions() as s:
        job = crud.create_job(s, Optimisation, spec=SPEC.to_dict(), n_gen=SPEC.n_gen, name=name)
        protocol.claim(s, Optimisation, job.id, stale_after=60.0, max_attempts=5)
        assert protocol.finish(s, Optimisation, job.id, Front.model_validate(result), store_result, job.attempts)
    return job.id


def test_rename_and_notes(client, result):
    job_id = finished_study(client, result)
    notes = "K_s at its upper bound:\nwiden the box next time.\tok"
    r = client.patch(f"{API}/optimisations/{job_id}", json={"name": "paper road", "notes": notes})
    assert r.status_code == 200, r.text
    assert r.json()["name"] == "paper road" and r.json()["notes"] == notes
    read = client.get(f"{API}/optimisations/{job_id}").json()
    assert read["name"] == "paper road" and read["notes"] == notes and read["status"] == "succeeded"
    # a field left out is kept, null clears it
    assert client.patch(f"{API}/optimisations/{job_id}", json={"notes": None}).json() | {} == \
        client.get(f"{API}/optimisations/{job_id}").json()
    read = client.get(f"{API}/optimisations/{job_id}").json()
    assert read["name"] == "paper road" and read["notes"] is None
    listed = client.get(f"{API}/optimisations/").json()["data"][0]
    assert listed["id"] == job_id and listed["name"] == "paper road"


@pytest.mark.parametrize(("body", "field", "words"), [
    ({"name": "a\x00b"}, "name", "U+0000 at position 1"),
    ({"name": "tab\there"}, "name", "U+0009"),
    ({"name": "x" * 201}, "name", "200 characters"),
    ({"notes": "fine\nline\x1b[31m"}, "notes", "U+001B at position 9"),
    ({"notes": "n" * 10_001}, "notes", "10000 characters"),
    ({"notes": 5}, "notes", "string"),
    ({"spec": {}}, "spec", "Extra inputs"),
])
def test_bad_edits_are_a_422_at_the_field(client, result, body, field, words):
    job_id = finished_study(client, result, name="kept")
    r = client.patch(f"{API}/optimisations/{job_id}", json=body)
    assert r.status_code == 422, r.text
    (error,) = r.json()["detail"]
    assert error["loc"] == ["body", field] and words in error["msg"], error
    assert client.get(f"{API}/optimisations/{job_id}").json()["name"] == "kept"


def test_patch_of_an_unknown_study_is_a_404(client):
    r = client.patch(f"{API}/optimisations/{'0' * 32}", json={"name": "x"})
    assert r.status_code == 404 and "0" * 32 in r.json()["detail"]


def _csv(text):
    comments = [line[2:] for line in text.splitlines() if line.startswith("# ")]
    rows = list(csv.DictReader(line for line in io.StringIO(text) if not line.startswith("#")))
    return comments, rows


def test_csv_export_describes_itself(client, result):
    job_id = finished_study(client, result)
    client.patch(f"{API}/optimisations/{job_id}", json={"notes": "first line\nsecond line"})
    r = client.get(f"{API}/optimisations/{job_id}/front.csv")
    assert r.status_code == 200
    assert r.headers["content-disposition"] == 'attachment; filename="front-Class-C-road-8-km-h-laden.csv"'
    comments, rows = _csv(r.text)
    settings = dict(line.split(": ", 1) for line in comments if not line.startswith("notes"))
    assert settings["study"] == "Class C road, 8 km/h / laden?" and settings["id"] == job_id
    assert json.loads(settings["spec"]) == SPEC.to_dict()
    assert settings["stop_reason"] == "n_gen" and "2-norm" in settings["compromise"] and settings["model"] == "paper"
    assert [line for line in comments if line.startswith("notes")] == ["notes: first line", "notes: second line"]
    header = list(rows[0])
    assert header[:6] == ["index", "K_s [N/m]", "N_s [N s/m]", "f1 [m/s^2]", "f2 [N]", "f3 [m]"], header
    assert "f1 @ empty [m/s^2]" in header and "norm_2 [-]" in header
    *designs, nominal = rows
    assert [float(row["K_s [N/m]"]) for row in designs] == [x[0] for x in result["X"]]  # to the bit
    assert nominal["index"] == "nominal" and float(nominal["K_s [N/m]"]) == result["nominal"]["X"][0]


@pytest.mark.parametrize("norm", ["2", "f1f2", "f2f3"])
def test_the_compromise_column_uses_the_norm_asked_for(client, result, norm):
    job_id = finished_study(client, result)
    _, rows = _csv(client.get(f"{API}/optimisations/{job_id}/front.csv", params={"norm": norm}).text)
    flagged = [int(row["index"]) for row in rows[:-1] if row["compromise"] == "1"]  # the last row: the nominal design
    assert flagged == [int(np.argmin(result["norms"][norm]))]
    body = client.get(f"{API}/optimisations/{job_id}/front.json", params={"norm": norm}).json()
    assert body["norm"] == norm and body["compromise"]["index"] == flagged[0]


def test_norms_differ_on_this_front(result):
    """The test above can fail: on its front the 2-norm and the pairs choose three different designs."""
    assert len({int(np.argmin(result["norms"][k])) for k in ("2", "f1f2", "f2f3")}) == 3


def test_an_unknown_norm_is_a_422(client, result):
    job_id = finished_study(client, result)
    for route in ("front.csv", "front.json"):
        r = client.get(f"{API}/optimisations/{job_id}/{route}", params={"norm": "7"})
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["query", "norm"], r.text


def test_json_export_holds_the_settings_and_units(client, result):
    job_id = finished_study(client, result, name=None)
    r = client.get(f"{API}/optimisations/{job_id}/front.json")
    assert r.headers["content-disposition"] == f'attachment; filename="front-study-{job_id[:8]}.json"'
    body = r.json()
    assert body["spec"] == SPEC.to_dict() and body["name"] is None
    assert body["units"] == {"K_s": "N/m", "N_s": "N s/m", "f1": "m/s^2", "f2": "N", "f3": "m"}
    assert body["X"] == result["X"] and body["termination_reason"] == "n_gen"


def test_stop_reason(client, result):
    job_id = finished_study(client, result)
    assert client.get(f"{API}/optimisations/{job_id}").json()["stop_reason"] == "n_gen"
    ftol = finished_study(client, result | {"termination_reason": "ftol", "n_gen": 2})
    assert client.get(f"{API}/optimisations/{ftol}").json()["stop_reason"] == "ftol"
    queued = client.post(f"{API}/optimisations/", json={"pop_size": 8, "n_gen": 2, "variables": {"K_s": [10000, 20000]}}).json()
    assert queued["stop_reason"] is None
    cancelled = client.post(f"{API}/optimisations/{queued['id']}/cancel").json()
    assert cancelled["status"] == "cancelled" and cancelled["stop_reason"] == "cancelled"


def test_the_science_says_why_a_run_stopped():
    short = SPEC.model_copy(update={"n_gen": 2})
    assert run_study(short).run.termination_reason == "n_gen"
    tolerant = StudySpec.model_validate(SPEC.to_dict() | {"n_gen": 300, "termination": "tolerance", "ftol": 0.5})
    run = run_study(tolerant).run
    assert run.termination_reason == "ftol" and run.n_gen < 300
    calls = iter(range(100))
    stopped = run_study(SPEC.model_copy(update={"n_gen": 50}), stop=Cancel(lambda: next(calls) >= 2)).run
    assert stopped.termination_reason == "cancelled" and stopped.stopped


def test_a_running_study_exports_its_live_front(client, result):
    """No norms yet (they come with the final front): both exports answer, with no compromise."""
    sessions = sessionmaker(bind=create_db_engine(client.db_url), expire_on_commit=False)
    with sessions() as s:
        job = crud.create_job(s, Optimisation, spec=SPEC.to_dict(), n_gen=SPEC.n_gen, name="live")
        job.status, job.live_front = "running", {"X": result["X"][:2], "F": result["F"][:2], "feasible": [True, False]}
        s.commit()
    body = client.get(f"{API}/optimisations/{job.id}/front.json").json()
    assert body["final"] is False and body["X"] == result["X"][:2] and "compromise" not in body
    _, rows = _csv(client.get(f"{API}/optimisations/{job.id}/front.csv").text)
    assert len(rows) == 2 and {row["compromise"] for row in rows} == {"0"}
