"""A simulation has a wall-time limit (SIMULATION_TIME_LIMIT): one that takes longer fails with its reason and
frees its worker, instead of holding it until someone cancels it."""

import pytest
from fastapi.testclient import TestClient

from backend.app.jobs import KINDS
from backend.app.main import create_app
from wheelchair.scenarios import Scenario
from wheelchair.simulate import SimulationError, simulate, scenario_parameters
from worker.job import run_job

ROAD = {"scenario": {"kind": "random", "duration": 60.0}}  # about 5 s of wall time


def test_a_simulation_past_its_time_limit_fails_with_the_reason(db_url, make_settings):
    settings = make_settings(db_url, SIMULATION_TIME_LIMIT=0.3)
    with TestClient(create_app(settings)) as client:
        sim = client.post("/api/v1/simulations/", json=ROAD)
        assert sim.status_code == 202, sim.text
        assert run_job(KINDS["simulation"], sim.json()["id"], settings) == "failed"
        done = client.get(f"/api/v1/simulations/{sim.json()['id']}").json()
    assert done["status"] == "failed" and done["summary"] is None
    assert "not finished within its time limit of 0.3 s of wall time: stopped at t = " in done["error"], done["error"]
    assert done["error"].endswith(" s of 60 s")


def test_the_science_stops_at_the_limit_and_runs_without_one():
    scenario = Scenario(kind="step", duration=0.5)
    params = scenario_parameters(scenario)
    with pytest.raises(SimulationError, match="time limit of 0.001 s"):
        simulate(params, scenario.excitation(), 30.0, time_limit=1e-3)
    assert simulate(params, scenario.excitation(), 0.5, time_limit=60.0).metrics["f1"] > 0
