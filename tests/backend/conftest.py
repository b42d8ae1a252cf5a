"""Fixtures for backend tests: a fresh SQLite file or a throwaway PostgreSQL database (tests/conftest.py) per test."""

import pytest

from wheelchair.front import Front
from wheelchair.study import StudySpec, run_study


@pytest.fixture(params=["sqlite", "postgresql"])
def db_url(request, tmp_path):
    """An empty database: once SQLite, once PostgreSQL."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'wheelchair.db'}"
    return request.getfixturevalue("pg_factory")()


@pytest.fixture
def make_settings(tmp_path):
    """Settings for an app on `db_url` with an embedded broker in tmp_path (no worker attached)."""
    from backend.app.core.config import Settings

    def make(db_url: str, **extra):
        values = dict(
            DATABASE_URL=db_url,
            REDIS_URL=None,
            CELERY_BROKER_URL=None,
            EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp_path / 'broker.db'}",
            FRONTEND_DIR=tmp_path / "no-frontend",
            SSE_POLL_INTERVAL=0.05,
        )
        return Settings(_env_file=None, **(values | extra))

    return make


@pytest.fixture
def client(make_settings, tmp_path):
    """A TestClient on a fresh SQLite database (migrated by the app's start-up)."""
    from fastapi.testclient import TestClient

    from backend.app.main import create_app

    app = create_app(make_settings(f"sqlite:///{tmp_path / 'wheelchair.db'}"))
    with TestClient(app) as test_client:
        yield test_client


@pytest.fixture
def live_api(tmp_path):
    """Starts the real server (uvicorn as `make run` starts it) on `db_url` with extra settings; its base URL.

    Every server started is stopped at the end of the test; a server that does not come up fails with its log.
    """
    import os
    import socket
    import subprocess
    import sys
    import time
    from pathlib import Path

    import httpx

    from backend.app.core.config import Settings

    repo = Path(__file__).resolve().parents[2]
    sys.path.insert(0, str(repo))
    from scripts.run import api_command

    procs = []

    def start(db_url: str, **settings) -> str:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        n = len(procs)
        env = {k: v for k, v in os.environ.items() if k not in {"REDIS_URL", "CELERY_BROKER_URL", "API_KEYS"}}
        env |= dict(PYTHONPATH=str(repo), DATABASE_URL=db_url, EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp_path / f'broker{n}.db'}",
                    FRONTEND_DIR=str(tmp_path / "no-frontend"), **{k: str(v) for k, v in settings.items()})
        command = api_command(Settings(_env_file=None, **settings, API_HOST="127.0.0.1", API_PORT=port))
        log_path = tmp_path / f"api{n}.log"
        with open(log_path, "wb") as log:
            proc = subprocess.Popen(command, cwd=repo, env=env, stdout=log, stderr=subprocess.STDOUT)
        procs.append(proc)
        url = f"http://127.0.0.1:{port}"
        for _ in range(240):
            if proc.poll() is not None:
                break
            try:
                if httpx.get(f"{url}/api/v1/health/", timeout=2).status_code == 200:
                    return url
            except httpx.HTTPError:
                pass
            time.sleep(0.25)
        raise RuntimeError(f"the API did not start:\n{log_path.read_text()}")

    yield start
    for proc in procs:
        proc.terminate()
    for proc in procs:
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()


TINY_STUDY = StudySpec(variables={"K_s": (1e4, 2e4), "N_s": (1e3, 2.5e3)}, objectives=["f1", "f2"],
                       scenarios=[{"kind": "step", "duration": 0.1}], pop_size=4, n_gen=1)


@pytest.fixture(scope="session")
def tiny_study() -> StudySpec:
    return TINY_STUDY


@pytest.fixture(scope="session")
def tiny_front() -> Front:
    """The front of a real study small enough to run in a second (two variables, one short step)."""
    return Front.of_study(run_study(TINY_STUDY))
