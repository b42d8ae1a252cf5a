"""Time histories (issue 13, item 4): max_points bounded by the samples stored, bodies streamed, reads bounded.

In-process on both databases for the answers; the real server for a reader that stops reading.
"""

import socket
import time

import httpx
import numpy as np
import pytest
from fastapi.testclient import TestClient

from backend.app.jobs import protocol
from backend.app.jobs.simulation import Simulation, downsample
from backend.app.jobs.simulation import store as store_simulation
from backend.app.main import create_app

API = "/api/v1"
STORED = 1000  # SIMULATION_STORE_MAX_POINTS in these tests
STEP = {"scenario": {"kind": "step", "duration": 0.5}}


def _finish(sessions, sim_id: str, histories: dict) -> None:
    """What a worker does when the simulation is done."""
    with sessions() as s:
        protocol.claim(s, Simulation, sim_id, stale_after=60, max_attempts=5)
        assert protocol.finish(s, Simulation, sim_id, {"summary": {"f1": 1.0}, "histories": histories}, store_simulation)


@pytest.fixture
def client(make_settings, db_url):
    with TestClient(create_app(make_settings(db_url, SIMULATION_STORE_MAX_POINTS=STORED))) as test_client:
        yield test_client


def test_histories_are_streamed_as_the_model_says(client):
    rng = np.random.default_rng(1)
    histories = {"t": np.linspace(0, 1, STORED).tolist(), "z": rng.normal(size=STORED).tolist(),
                 "F_zf": [None, *rng.normal(size=STORED - 1).tolist()]}
    sim = client.post(f"{API}/simulations/", json=STEP).json()
    _finish(client.app.state.sessionmaker, sim["id"], histories)
    plain = client.get(f"{API}/simulations/{sim['id']}").json()
    assert plain["histories"] is None and plain["status"] == "succeeded"
    for max_points in (None, 2, 100, 999, STORED):
        params = {"histories": True} | ({} if max_points is None else {"max_points": max_points})
        r = client.get(f"{API}/simulations/{sim['id']}", params=params)
        assert r.status_code == 200 and r.headers["content-type"] == "application/json"
        body = r.json()
        assert body.pop("histories") == downsample(histories, max_points)
        assert body == {k: v for k, v in plain.items() if k != "histories"}
        alone = client.get(f"{API}/simulations/{sim['id']}/histories", params=params)
        assert alone.json() == downsample(histories, max_points)
    assert len(client.get(f"{API}/simulations/{sim['id']}", params={"max_points": 100}).json()["histories"]["t"]) == 100


def test_a_simulation_without_histories(client):
    sim = client.post(f"{API}/simulations/", json=STEP).json()
    r = client.get(f"{API}/simulations/{sim['id']}", params={"histories": True})
    assert r.status_code == 200 and r.json()["histories"] is None and r.json()["id"] == sim["id"]
    r = client.get(f"{API}/simulations/{sim['id']}/histories")
    assert r.status_code == 409 and "no histories yet" in r.json()["detail"]


@pytest.mark.parametrize("route", ["", "/histories"])
def test_max_points_over_the_samples_stored_is_a_422(client, route):
    sim = client.post(f"{API}/simulations/", json=STEP).json()
    _finish(client.app.state.sessionmaker, sim["id"], {"t": [0.0, 1.0]})
    r = client.get(f"{API}/simulations/{sim['id']}{route}", params={"max_points": STORED + 1})
    assert r.status_code == 422, r.text
    (error,) = r.json()["detail"]
    assert error["loc"] == ["query", "max_points"] and f"SIMULATION_STORE_MAX_POINTS={STORED}" in error["msg"]
    assert client.get(f"{API}/simulations/{sim['id']}{route}", params={"max_points": 1_000_000}).status_code == 422
    assert client.get(f"{API}/simulations/{sim['id']}{route}", params={"max_points": STORED}).status_code == 200


def test_a_reader_that_stops_reading_is_cut_off_and_others_are_served(tmp_path, live_api, make_settings):
    """One read at a time (MAX_HISTORY_READS=1): a client that takes no more bytes loses its place after the timeout."""
    db_url = f"sqlite:///{tmp_path / 'w.db'}"
    url = live_api(db_url, MAX_HISTORY_READS=1, HISTORY_SEND_TIMEOUT=2)
    sim = httpx.post(f"{url}{API}/simulations/", json=STEP).json()
    rng = np.random.default_rng(0)
    app = create_app(make_settings(db_url))
    with TestClient(app):  # the same database, to store what a worker would
        _finish(app.state.sessionmaker, sim["id"], {f"s{i}": rng.normal(size=20_000).tolist() for i in range(20)})
    port = int(url.rsplit(":", 1)[1])
    stalled = socket.socket()
    stalled.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # a small window, so the server's sends block
    stalled.connect(("127.0.0.1", port))
    stalled.sendall(f"GET {API}/simulations/{sim['id']}/histories HTTP/1.1\r\nHost: x\r\n\r\n".encode())
    try:
        time.sleep(0.5)  # it has the only place and reads nothing
        started = time.monotonic()
        health = httpx.get(f"{url}{API}/health/", timeout=5)
        assert health.status_code == 200 and time.monotonic() - started < 1.0  # other routes are not held up
        r = httpx.get(f"{url}{API}/simulations/{sim['id']}/histories", params={"max_points": 10}, timeout=30)
        waited = time.monotonic() - started
        assert r.status_code == 200 and len(r.json()["s0"]) == 10
        assert 1.0 < waited < 10.0, f"the second read waited {waited:.1f} s for the stalled one to be cut off"
    finally:
        stalled.close()
