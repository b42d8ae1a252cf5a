"""Adding a scenario kind is its class (issue 17): a kind declared here, in a test, reaches the science,
the command line and the API with nothing else written for it (tests/e2e/test_dashboard_kinds.py: the forms).

The kind is tests/kinds/ramp.py; it is declared for this module and withdrawn after it, so the other
tests see the kinds of wheelchair/scenarios.py only.
"""
import contextlib
import importlib.util
import io
import json
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from pydantic import ValidationError

from backend.app.core.config import Settings
from backend.app.main import create_app
from wheelchair import cli, commands, scenarios
from wheelchair.scenarios import KINDS, Scenario, scenario_schema
from wheelchair.simulate import SimulationRequest
from wheelchair.study import StudySpec

API = "/api/v1"
RAMP_MODULE = Path(__file__).parent / "kinds" / "ramp.py"


@pytest.fixture(scope="module")
def ramp():
    spec = importlib.util.spec_from_file_location("ramp_kind", RAMP_MODULE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    yield module.declare()
    KINDS.pop("ramp")
    scenarios.rebuild_requests()


def run_cli(schema, *argv) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of `python -m wheelchair ARGV` with the parser of `schema`."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            parser = cli.build_parser(schema)
            args = parser.parse_args(list(argv))
            status = commands.RUNS[args.command](args.parser, args)
        except SystemExit as stop:
            status = stop.code
    return status, out.getvalue(), err.getvalue()


def test_the_science_builds_and_runs_the_declared_kind(ramp):
    scenario = Scenario(kind="ramp", ramp_height=0.05)
    assert type(scenario) is ramp and scenario.run_time == 4.0 and scenario.label(80) == "ramp 5 cm, 80 kg"
    request = SimulationRequest.model_validate({"scenario": {"kind": "ramp", "duration": 2.0}})
    result = request.run()
    assert result.metrics["f1"] > 0 and result.metrics["peak_acc"] > 0  # the chair is lifted by the ramp
    spec = StudySpec(scenarios=[{"kind": "ramp"}, {}])
    assert spec.scenario_names == ["ramp 8 cm", "paper road"] and [s.time_step for s in spec.scenarios] == [2.5e-3, 5e-3]
    with pytest.raises(ValidationError) as err:
        StudySpec(scenarios=[{"kind": "ramp", "ramp_height": 0.5}])
    assert err.value.errors()[0]["loc"] == ("scenarios", 0, "ramp_height")


def test_the_command_line_has_the_kinds_flags_and_runs_it(ramp):
    schema = scenario_schema()
    status, out, _ = run_cli(schema, "simulate", "--help")
    assert status == 0 and "--ramp-height" in out and "ramp: height the ramp rises by, m" in " ".join(out.split())
    status, out, err = run_cli(schema, "simulate", "--scenario", "ramp", "--ramp-height", "0.05", "--duration", "1",
                               "--json")
    assert status == 0, err
    summary = json.loads(out)
    assert summary["scenario"]["kind"] == "ramp" and summary["scenario"]["ramp_height"] == 0.05
    status, _, err = run_cli(schema, "simulate", "--scenario", "ramp", "--ramp-height", "0.5")
    assert status == 2 and err.strip().endswith("error: --ramp-height: Input should be less than or equal to 0.3")
    status, _, err = run_cli(schema, "simulate", "--ramp-height", "0.05")  # a random road has no ramp
    assert status == 2 and err.strip().endswith("error: --ramp-height: applies to ramp scenarios only, not 'random'")
    status, out, err = run_cli(schema, "optimise", "--scenario", "ramp", "--duration", "0.5", "--pop-size", "4",
                               "--generations", "1", "--variables", "K_s", "--objectives", "f1,f2", "--json")
    assert status == 0, err
    front = json.loads(out)
    assert [s["name"] for s in front["scenarios"]] == ["ramp 8 cm"] and len(front["F"]) > 0


def test_the_api_takes_the_kind_and_shows_it_in_its_schema(ramp, tmp_path):
    settings = Settings(_env_file=None, DATABASE_URL=f"sqlite:///{tmp_path / 'w.db'}", REDIS_URL=None,
                        CELERY_BROKER_URL=None, EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp_path / 'broker.db'}",
                        FRONTEND_DIR=tmp_path / "no-frontend")
    with TestClient(create_app(settings)) as api:
        schemas = api.get(f"{API}/openapi.json").json()["components"]["schemas"]
        union = schemas["SimulationCreate"]["properties"]["scenario"]
        assert union["discriminator"]["mapping"]["ramp"] == "#/components/schemas/RampScenario"
        ramp_height = schemas["RampScenario"]["properties"]["ramp_height"]
        assert (ramp_height["label"], ramp_height["unit"], ramp_height["maximum"]) == ("Ramp height", "m", 0.3)
        assert "ramp" in [k["kind"] for k in api.get(f"{API}/defaults/scenarios").json()["kinds"]]
        posted = api.post(f"{API}/simulations/", json={"scenario": {"kind": "ramp", "ramp_height": 0.05}})
        assert posted.status_code == 202, posted.text
        assert posted.json()["request"]["scenario"] == ramp(ramp_height=0.05).model_dump(mode="json")
        study = api.post(f"{API}/optimisations/", json={"scenarios": [{"kind": "ramp", "duration": 1}], "pop_size": 4,
                                                         "n_gen": 1})
        assert study.status_code == 202, study.text
        refused = api.post(f"{API}/simulations/", json={"scenario": {"kind": "ramp", "ramp_length": 0}})
        assert refused.status_code == 422
        assert [(e["loc"], e["msg"]) for e in refused.json()["detail"]] == [
            (["body", "scenario", "ramp_length"], "Input should be greater than 0")]
