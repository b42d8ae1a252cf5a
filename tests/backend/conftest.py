"""Fixtures for backend tests: a fresh SQLite file or a throwaway PostgreSQL database per test."""

import os
import uuid

import psycopg
import pytest

# In CI (.ci/run sets REQUIRE_SERVICES=1) a missing Redis or PostgreSQL is a failure, not a skip.
REQUIRE_SERVICES = os.environ.get("REQUIRE_SERVICES") == "1"


def _unavailable(message: str):
    if REQUIRE_SERVICES:
        pytest.fail(message)
    pytest.skip(message)

PG_ADMIN_URL = os.environ.get("TEST_PG_ADMIN_URL", "postgresql://postgres@127.0.0.1:5432/postgres")


@pytest.fixture(scope="session")
def pg_factory():
    """Creates PostgreSQL databases on demand; drops them all at the end of the session."""
    try:
        psycopg.connect(PG_ADMIN_URL, connect_timeout=3).close()
    except psycopg.Error as exc:
        _unavailable(f"PostgreSQL not reachable at {PG_ADMIN_URL}: {exc}")
    created: list[str] = []
    base = PG_ADMIN_URL.rsplit("/", 1)[0].replace("postgresql://", "postgresql+psycopg://", 1)

    def create() -> str:
        name = f"wc_test_{uuid.uuid4().hex[:12]}"
        with psycopg.connect(PG_ADMIN_URL, autocommit=True) as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
        created.append(name)
        return f"{base}/{name}"

    yield create
    with psycopg.connect(PG_ADMIN_URL, autocommit=True) as conn:
        for name in created:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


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
