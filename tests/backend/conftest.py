"""Fixtures for backend tests: a fresh SQLite file or a throwaway PostgreSQL database (tests/conftest.py) per test."""

import pytest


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
