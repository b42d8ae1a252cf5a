"""A simulation's time histories as CSV (issue 11, the Simulate page's export), and its label; both databases."""

import csv
import io
import json

import numpy as np
import pytest
from fastapi.testclient import TestClient

from backend.app.jobs import protocol
from backend.app.jobs.simulation import Simulation, downsample
from backend.app.jobs.simulation import store as store_simulation
from backend.app.main import create_app

API = "/api/v1"
STEP = {"scenario": {"kind": "step", "duration": 0.5, "step_height": 0.08}}


@pytest.fixture
def client(make_settings, db_url):
    with TestClient(create_app(make_settings(db_url))) as test_client:
        yield test_client


def _finish(sessions, sim_id: str, histories: dict) -> None:
    with sessions() as s:
        protocol.claim(s, Simulation, sim_id, stale_after=60, max_attempts=5)
        assert protocol.finish(s, Simulation, sim_id, {"summary": {"f1": 1.0}, "histories": histories}, store_simulation)


def test_histories_csv_has_units_and_the_request(client):
    rng = np.random.default_rng(2)
    histories = {"t": np.linspace(0, 0.5, 300).tolist(), "zdd": rng.normal(size=300).tolist(),
                 "F_zf": [None, *rng.normal(size=299).tolist()], "U_r": rng.normal(size=300).tolist()}
    sim = client.post(f"{API}/simulations/", json=STEP | {"label": "study paper road, design #3"}).json()
    assert sim["label"] == "study paper road, design #3" and "label" not in sim["request"]
    assert client.get(f"{API}/simulations/{sim['id']}/histories.csv").status_code == 409  # nothing yet
    _finish(client.app.state.sessionmaker, sim["id"], histories)
    assert client.get(f"{API}/simulations/").json()["data"][0]["label"] == "study paper road, design #3"
    for max_points in (None, 50):
        r = client.get(f"{API}/simulations/{sim['id']}/histories.csv",
                       params={} if max_points is None else {"max_points": max_points})
        assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
        assert r.headers["content-disposition"] == f'attachment; filename="simulation-{sim["id"]}.csv"'
        comments = [line[2:] for line in r.text.splitlines() if line.startswith("# ")]
        assert comments[1] == "label: study paper road, design #3"
        assert json.loads(comments[2].removeprefix("request: "))["scenario"]["step_height"] == 0.08
        rows = list(csv.reader(line for line in io.StringIO(r.text) if not line.startswith("#")))
        assert rows[0] == ["t [s]", "zdd [m/s^2]", "F_zf [N]", "U_r [m]"]
        expected = downsample(histories, max_points)
        assert len(rows) - 1 == len(expected["t"])
        assert [float(row[1]) for row in rows[1:]] == expected["zdd"]  # repr: every digit
        assert rows[1][2] == "" and float(rows[2][2]) == expected["F_zf"][1]


def test_a_bad_label_is_a_422(client):
    r = client.post(f"{API}/simulations/", json=STEP | {"label": "a\nb"})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "label"], r.text
