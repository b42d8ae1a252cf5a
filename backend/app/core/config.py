"""One settings object for the API, the worker and Alembic (env vars and `.env`)."""

from functools import lru_cache
from pathlib import Path
from typing import Literal

from pydantic import computed_field
from pydantic_settings import BaseSettings, SettingsConfigDict

REPO_ROOT = Path(__file__).resolve().parents[3]


class Settings(BaseSettings):
    """Service configuration; every field is an environment variable of the same name."""

    model_config = SettingsConfigDict(env_file=".env", env_file_encoding="utf-8", extra="ignore")

    PROJECT_NAME: str = "Wheelchair suspension designer"
    API_V1_STR: str = "/api/v1"
    ENVIRONMENT: Literal["local", "test", "production"] = "local"

    # Database: SQLite file by default, PostgreSQL with postgresql+psycopg://user:pw@host/db
    DATABASE_URL: str = "sqlite:///./data/wheelchair.db"
    # At start-up the API compares the database revision with Alembic's head:
    # true = upgrade to head, false = refuse to start with a message naming both revisions.
    AUTO_MIGRATE: bool = True

    # Broker: Redis when REDIS_URL is set, else the embedded SQLite broker (kombu's SQLAlchemy
    # transport). CELERY_BROKER_URL, when set, wins over both.
    REDIS_URL: str | None = None
    CELERY_BROKER_URL: str | None = None
    EMBEDDED_BROKER_URL: str = "sqla+sqlite:///./data/broker.db"
    # Prefix of the two queue names; lets several deployments (or test runs) share one Redis.
    QUEUE_PREFIX: str = ""
    # Redis only: seconds before an unacknowledged message is handed to another worker.
    # Must exceed the longest study, or a running study is delivered twice.
    BROKER_VISIBILITY_TIMEOUT: int = 86_400

    # Server-Sent Events: how often a stream looks for new progress rows, and keep-alive.
    SSE_POLL_INTERVAL: float = 0.5
    SSE_PING_INTERVAL: int = 15

    # Time histories stored per simulation are capped at this many samples (downsampled on write).
    SIMULATION_STORE_MAX_POINTS: int = 20_000

    # Static dashboard directory served at "/" when it exists.
    FRONTEND_DIR: Path = REPO_ROOT / "frontend"

    # `make run` / scripts/run.py
    API_HOST: str = "127.0.0.1"
    API_PORT: int = 8000
    WORKER_CONCURRENCY: int = 1

    @computed_field  # type: ignore[prop-decorator]
    @property
    def broker_url(self) -> str:
        """The Celery broker URL actually used."""
        return self.CELERY_BROKER_URL or self.REDIS_URL or self.EMBEDDED_BROKER_URL

    @computed_field  # type: ignore[prop-decorator]
    @property
    def queue_optimisations(self) -> str:
        """Name of the queue for long optimisation jobs."""
        return f"{self.QUEUE_PREFIX}optimisations"

    @computed_field  # type: ignore[prop-decorator]
    @property
    def queue_simulations(self) -> str:
        """Name of the queue for short simulation jobs."""
        return f"{self.QUEUE_PREFIX}simulations"


@lru_cache
def get_settings() -> Settings:
    """The process-wide settings, read once."""
    return Settings()


def sqlite_path(url: str) -> Path | None:
    """File path of a sqlite URL (sqlite:///rel or sqlite:////abs, optional sqla+), else None."""
    for prefix in ("sqla+sqlite:///", "sqlite+pysqlite:///", "sqlite:///"):
        if url.startswith(prefix):
            path = url[len(prefix):].split("?", 1)[0]
            return None if path in ("", ":memory:") else Path(path)
    return None


def ensure_sqlite_dirs(settings: Settings) -> None:
    """Create the parent directories of SQLite files named in the settings."""
    for url in (settings.DATABASE_URL, settings.broker_url):
        path = sqlite_path(url)
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
