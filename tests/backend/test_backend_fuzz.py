"""Schemathesis against the app's own OpenAPI schema: no 5xx, and every 4xx says what is wrong.

The real app (in-process ASGI, its lifespan included) with the embedded broker and API keys on,
once on a SQLite file and once on a throwaway PostgreSQL database. Half of the examples of a
route with a job id get the id of a real job (a cancelled study with progress and a front, a
finished simulation), so the code behind the 404 is exercised too. Strings UTF-8 or PostgreSQL
cannot carry are mixed in: schemathesis puts NUL bytes in strings and paths by itself but never
a lone surrogate, so half of the bodies get one of their strings or keys (or a new key) replaced
by control characters and lone UTF-16 surrogates, and half of the ids a NUL.
test_zz_request_count checks that at least MIN_REQUESTS requests were made on each database.
"""

import functools
import os
import shutil
import tempfile
import uuid
import zlib
from pathlib import Path
from typing import Any

import psycopg
import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from sqlalchemy.orm import sessionmaker

from backend.app import crud
from backend.app.core.config import Settings
from backend.app.jobs import protocol
from backend.app.jobs.optimisation import Optimisation
from backend.app.jobs.optimisation import store as study
from backend.app.jobs.simulation import Simulation
from backend.app.jobs.simulation import store as store_simulation
from backend.app.main import create_app
from wheelchair.front import Front
from wheelchair.study import StudySpec, run_study

API = "/api/v1"
AUTH = {"Authorization": "Bearer fuzz-key"}
MIN_REQUESTS = 1000
PG_ADMIN_URL = os.environ.get("TEST_PG_ADMIN_URL", "postgresql://postgres@127.0.0.1:5432/postgres")
COUNT: dict[str, dict[str, Any]] = {}


def _fuzz_app(tmp: Path, database_url: str):
    tmp.mkdir(parents=True, exist_ok=True)
    return create_app(
        Settings(
            _env_file=None,
            DATABASE_URL=database_url,
            REDIS_URL=None,
            CELERY_BROKER_URL=None,
            EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp / 'broker.db'}",
            FRONTEND_DIR=tmp / "no-frontend",
            API_KEYS="fuzzer:fuzz-key",
            MAX_ACTIVE_STUDIES_PER_KEY=5,
            SSE_POLL_INTERVAL=0.01,
        )
    )


def _postgresql_database() -> tuple[str | None, str]:
    """A new PostgreSQL database for the run (its URL and name), or (None, why not)."""
    name = f"wc_test_fuzz_{uuid.uuid4().hex[:10]}"
    try:
        with psycopg.connect(PG_ADMIN_URL, autocommit=True, connect_timeout=3) as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
    except psycopg.Error as exc:
        return None, f"PostgreSQL not reachable at {PG_ADMIN_URL}: {exc}"
    return f"{PG_ADMIN_URL.rsplit('/', 1)[0].replace('postgresql://', 'postgresql+psycopg://', 1)}/{name}", name


# Loaded at import: schemathesis' lazy `from_fixture` does not work with pytest 9. Each app's
# lifespan (migrations, broker tables, the recovery sweep) starts with its first request.
TMP = Path(tempfile.mkdtemp(prefix="wheelchair-fuzz-"))
PG_URL, PG_NAME = _postgresql_database()
APPS = {"sqlite": _fuzz_app(TMP / "sqlite", f"sqlite:///{TMP / 'fuzz.db'}")}
if PG_URL is not None:
    APPS["postgresql"] = _fuzz_app(TMP / "postgresql", PG_URL)
SCHEMAS = {name: schemathesis.openapi.from_asgi(f"{API}/openapi.json", app) for name, app in APPS.items()}


@pytest.fixture(scope="module", autouse=True)
def _remove_tmp():
    yield
    shutil.rmtree(TMP, ignore_errors=True)
    if PG_URL is not None:
        with psycopg.connect(PG_ADMIN_URL, autocommit=True) as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{PG_NAME}" WITH (FORCE)')


# Strings UTF-8 cannot carry (lone surrogates) and control characters (NUL: PostgreSQL text cannot hold it)
HOSTILE = st.sampled_from(["\x00", "a\x00b", "\udfff", "\ud800x", "\x1b[0m", "\x7f"]) | st.text(
    st.characters(categories=["Cc", "Cs"]), min_size=1, max_size=3)


def _places(value: Any, path: tuple = ()) -> list[tuple[tuple, str]]:
    """Where a hostile string can go in a JSON value: (path, "value" | "key" | "new key")."""
    if isinstance(value, str):
        return [(path, "value")]
    if isinstance(value, list):
        return [place for i, item in enumerate(value) for place in _places(item, (*path, i))]
    if isinstance(value, dict):
        inner = [place for key, item in value.items() for place in _places(item, (*path, key))]
        return [(path, "new key"), *[((*path, key), "key") for key in value], *inner]
    return []


def _replaced(value: Any, path: tuple, how: str, text: str) -> Any:
    """A copy of `value` with the string (or key) at `path` replaced by `text`, or a key `text` added."""
    if not path:
        return {**value, text: 1} if how == "new key" else text
    head, rest = path[0], path[1:]
    if isinstance(value, list):
        return [_replaced(item, rest, how, text) if i == head else item for i, item in enumerate(value)]
    if how == "key" and not rest:
        return {(text if key == head else key): item for key, item in value.items()}
    return {key: _replaced(item, rest, how, text) if key == head else item for key, item in value.items()}


def flatmap_body(_context, body):
    """The body as generated, or with one of its strings or keys (or a new key) made hostile."""
    places = _places(body)
    if not places:
        return st.just(body)
    hostile = st.tuples(st.sampled_from(places), HOSTILE).map(lambda pick: _replaced(body, *pick[0], pick[1]))
    return st.just(body) | hostile


def flatmap_path_parameters(_context, parameters):
    """The ids as generated, or with a NUL in them (a 500 on PostgreSQL before issue 13)."""
    ids = {name: value for name, value in (parameters or {}).items() if name in {"job_id", "sim_id"}}
    if not ids:
        return st.just(parameters)
    nul = st.sampled_from(["\x00", "a\x00", "0" * 31 + "\x00"]).map(
        lambda text: {**parameters, **{name: text for name in ids}})
    return st.just(parameters) | nul


for _schema in SCHEMAS.values():
    _schema.hook(flatmap_body)
    _schema.hook(flatmap_path_parameters)


def _claim(s, table, job_id):
    return protocol.claim(s, table, job_id, stale_after=60.0, max_attempts=5)


FUZZ_STUDY = StudySpec(variables={"K_s": (1e4, 2e4)}, objectives=["f1", "f2"],
                       scenarios=[{"kind": "step", "duration": 0.1}], pop_size=4, n_gen=1)


@functools.cache
def _fuzz_front() -> Front:
    """A real study's front, cancelled after its one generation (run once)."""
    return Front.of_study(run_study(FUZZ_STUDY)).model_copy(update={"stopped": True, "termination_reason": "cancelled"})


def _real_ids(app) -> dict[str, str]:
    """Ids of a finished-looking study and simulation of the fuzzer's key, made again if deleted."""
    sessions: sessionmaker = app.state.sessionmaker
    ids = getattr(app.state, "fuzz_ids", {})
    with sessions() as s:
        if not ids or crud.get_job(s, Optimisation, ids["job_id"]) is None:
            job = crud.create_job(s, Optimisation, spec=FUZZ_STUDY.to_dict(), n_gen=1, name="fuzz", owner="fuzzer")
            _claim(s, Optimisation, job.id)
            study.record_progress(s, job.id, attempt=1, generation=1, n_gen=3, n_eval=8, elapsed=0.1, eta=0.2,
                                  hypervolume=0.5, X=[[1.5e4]], F=[[1.0, 2.0]])
            protocol.request_cancel(s, job)
            protocol.finish(s, Optimisation, job.id, _fuzz_front(), study.store_result, attempt=1)
            ids["job_id"] = job.id
        if "sim_id" not in ids or crud.get_job(s, Simulation, ids["sim_id"]) is None:
            sim = crud.create_job(s, Simulation, request={"scenario": {"kind": "step"}}, owner="fuzzer")
            _claim(s, Simulation, sim.id)
            outcome = {"summary": {"objectives": {"f1": 1.0}}, "histories": {"t": [0.0, 0.5, 1.0], "z": [0.0, 0.1, 0.0]}}
            protocol.finish(s, Simulation, sim.id, outcome, store_simulation)
            ids["sim_id"] = sim.id
    app.state.fuzz_ids = ids
    return ids


def _check(database: str, response, label: str) -> None:
    count = COUNT.setdefault(database, {"requests": 0, "by_status": {}})
    count["requests"] += 1
    count["by_status"][response.status_code] = count["by_status"].get(response.status_code, 0) + 1
    assert response.status_code < 500, f"{database}: {label}: {response.status_code} {response.text[:500]}"
    if 400 <= response.status_code < 500:
        detail = response.json().get("detail")
        assert detail, f"{label}: {response.status_code} without a detail: {response.text[:300]}"
        if isinstance(detail, list):
            assert all(e.get("msg") and "loc" in e for e in detail), f"{label}: {detail}"


def _call(database: str, case) -> None:
    label = f"{case.method} {case.formatted_path}"
    case.headers = {**(case.headers or {}), **AUTH}  # the schema's bearer scheme makes schemathesis invent keys
    _check(database, case.call(timeout=20), label)
    params = set(case.path_parameters or {}) & {"job_id", "sim_id"}
    if params and zlib.crc32(repr(case.path_parameters).encode()) % 2 == 0:
        ids = _real_ids(APPS[database])
        case.path_parameters = {**case.path_parameters, **{p: ids[p] for p in params}}
        _check(database, case.call(timeout=20), f"{label} (real id)")


FUZZ = settings(max_examples=50, deadline=None, suppress_health_check=list(HealthCheck), database=None)


@SCHEMAS["sqlite"].parametrize()
@FUZZ
def test_api_sqlite(case):
    _call("sqlite", case)


if "postgresql" in SCHEMAS:
    @SCHEMAS["postgresql"].parametrize()
    @FUZZ
    def test_api_postgresql(case):
        _call("postgresql", case)
else:
    def test_api_postgresql():
        (pytest.fail if os.environ.get("REQUIRE_SERVICES") == "1" else pytest.skip)(PG_NAME)


@pytest.mark.parametrize("database", ["sqlite", "postgresql"])
def test_zz_request_count(database):
    """Runs after test_api_* (file order): enough requests were made, none of them a 5xx."""
    if database not in COUNT:
        pytest.skip("run the whole module")
    count = COUNT[database]
    print(f"schemathesis on {database}: {count['requests']} requests, by status {sorted(count['by_status'].items())}")
    assert count["requests"] >= MIN_REQUESTS
