"""Schemathesis against the app's own OpenAPI schema: no 5xx, and every 4xx says what is wrong.

The real app (in-process ASGI, its lifespan included) on a SQLite file with the embedded broker,
with API keys on. Half of the examples of a route with a job id get the id of a real job (a
cancelled study with progress and a front, a finished simulation), so the code behind the 404
is exercised too. test_zz_request_count checks that at least MIN_REQUESTS requests were made.
"""

import shutil
import tempfile
import zlib
from pathlib import Path

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from sqlalchemy.orm import sessionmaker

from backend.app import crud
from backend.app.core.config import Settings
from backend.app.jobs import protocol
from backend.app.jobs.optimisation import Optimisation
from backend.app.jobs.optimisation import store as study
from backend.app.jobs.simulation import Simulation
from backend.app.jobs.simulation import store as store_simulation
from backend.app.main import create_app

API = "/api/v1"
AUTH = {"Authorization": "Bearer fuzz-key"}
MIN_REQUESTS = 1000
COUNT = {"requests": 0, "by_status": {}}


def _fuzz_app(tmp: Path):
    return create_app(
        Settings(
            _env_file=None,
            DATABASE_URL=f"sqlite:///{tmp / 'fuzz.db'}",
            REDIS_URL=None,
            CELERY_BROKER_URL=None,
            EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp / 'broker.db'}",
            FRONTEND_DIR=tmp / "no-frontend",
            API_KEYS="fuzzer:fuzz-key",
            MAX_ACTIVE_STUDIES_PER_KEY=5,
            SSE_POLL_INTERVAL=0.01,
        )
    )


# Loaded at import: schemathesis' lazy `from_fixture` does not work with pytest 9. Its lifespan
# (migrations, broker tables, the recovery sweep) starts with the first request.
TMP = Path(tempfile.mkdtemp(prefix="wheelchair-fuzz-"))
APP = _fuzz_app(TMP)
schema = schemathesis.openapi.from_asgi(f"{API}/openapi.json", APP)


@pytest.fixture(scope="module", autouse=True)
def _remove_tmp():
    yield
    shutil.rmtree(TMP, ignore_errors=True)


def _claim(s, table, job_id):
    return protocol.claim(s, table, job_id, stale_after=60.0, max_attempts=5)


def _real_ids(app) -> dict[str, str]:
    """Ids of a finished-looking study and simulation of the fuzzer's key, made again if deleted."""
    sessions: sessionmaker = app.state.sessionmaker
    ids = getattr(app.state, "fuzz_ids", {})
    with sessions() as s:
        if not ids or crud.get_job(s, Optimisation, ids["job_id"]) is None:
            job = crud.create_job(s, Optimisation, spec={"variables": {"K_s": [1e4, 2e4]}, "objectives": ["f1", "f2"]},
                                  n_gen=3, name="fuzz", owner="fuzzer")
            _claim(s, Optimisation, job.id)
            study.record_progress(s, job.id, attempt=1, generation=1, n_gen=3, n_eval=8, elapsed=0.1, eta=0.2,
                                  hypervolume=0.5, X=[[1.5e4]], F=[[1.0, 2.0]])
            protocol.request_cancel(s, job)
            protocol.finish(s, Optimisation, job.id, {"X": [[1.5e4]], "F": [[1.0, 2.0]], "n_gen": 1, "n_eval": 8,
                                                      "stopped": True, "norms": {"2": [0.0]}, "compromise": {"index": 0},
                                                      "best": {"f1": {"index": 0}}, "knees": [0]},
                            study.store_result, attempt=1)
            ids["job_id"] = job.id
        if "sim_id" not in ids or crud.get_job(s, Simulation, ids["sim_id"]) is None:
            sim = crud.create_job(s, Simulation, request={"scenario": {"kind": "step"}}, owner="fuzzer")
            _claim(s, Simulation, sim.id)
            outcome = {"summary": {"objectives": {"f1": 1.0}}, "histories": {"t": [0.0, 0.5, 1.0], "z": [0.0, 0.1, 0.0]}}
            protocol.finish(s, Simulation, sim.id, outcome, store_simulation)
            ids["sim_id"] = sim.id
    app.state.fuzz_ids = ids
    return ids


def _check(response, label: str) -> None:
    COUNT["requests"] += 1
    COUNT["by_status"][response.status_code] = COUNT["by_status"].get(response.status_code, 0) + 1
    assert response.status_code < 500, f"{label}: {response.status_code} {response.text[:500]}"
    if 400 <= response.status_code < 500:
        detail = response.json().get("detail")
        assert detail, f"{label}: {response.status_code} without a detail: {response.text[:300]}"
        if isinstance(detail, list):
            assert all(e.get("msg") and "loc" in e for e in detail), f"{label}: {detail}"


@schema.parametrize()
@settings(max_examples=50, deadline=None, suppress_health_check=list(HealthCheck), database=None)
def test_api(case):
    label = f"{case.method} {case.formatted_path}"
    case.headers = {**(case.headers or {}), **AUTH}  # the schema's bearer scheme makes schemathesis invent keys
    _check(case.call(timeout=20), label)
    params = set(case.path_parameters or {}) & {"job_id", "sim_id"}
    if params and zlib.crc32(repr(case.path_parameters).encode()) % 2 == 0:
        ids = _real_ids(APP)
        case.path_parameters = {**case.path_parameters, **{p: ids[p] for p in params}}
        _check(case.call(timeout=20), f"{label} (real id)")


def test_zz_request_count():
    """Runs after test_api (file order): enough requests were made, none of them a 5xx."""
    if COUNT["requests"] == 0:
        pytest.skip("run the whole module")
    print(f"schemathesis: {COUNT['requests']} requests, by status {sorted(COUNT['by_status'].items())}")
    assert COUNT["requests"] >= MIN_REQUESTS
