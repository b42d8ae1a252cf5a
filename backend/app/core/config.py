"""One settings object for the API, the worker and Alembic (env vars and `.env`)."""

from functools import lru_cache
from pathlib import Path
from typing import Literal

from pydantic import SecretStr, computed_field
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
    # Prefix of the queue names (one per job kind, see backend/app/jobs/); lets several
    # deployments (or test runs) share one Redis.
    QUEUE_PREFIX: str = ""
    # Redis only: seconds before an unacknowledged message is handed to another worker.
    # Must exceed the longest study, or a running study is delivered twice.
    BROKER_VISIBILITY_TIMEOUT: int = 86_400

    # Server-Sent Events: how often a stream looks for new progress rows, and keep-alive.
    SSE_POLL_INTERVAL: float = 0.5
    SSE_PING_INTERVAL: int = 15
    # Open event streams per API process: of one key, and in all (429 beyond; each stream polls the database).
    MAX_EVENT_STREAMS_PER_KEY: int = 10
    MAX_EVENT_STREAMS: int = 100

    # Time histories stored per simulation are capped at this many samples (downsampled on write);
    # a read may ask for at most as many (max_points, 422 beyond).
    SIMULATION_STORE_MAX_POINTS: int = 20_000
    # A simulation that takes more wall time than this fails with its reason, so no design holds a worker
    # forever (the longest accepted request, 600 s of road in the pitch model, takes about 70 s on 2 cores).
    SIMULATION_TIME_LIMIT: float = 900.0
    # Time-history bodies loaded, encoded and sent at once per API process (the others wait, holding
    # no thread), and the s a client may take to accept each chunk before it is cut off.
    MAX_HISTORY_READS: int = 2
    HISTORY_SEND_TIMEOUT: float = 30.0

    # Static dashboard directory served at "/" when it exists.
    FRONTEND_DIR: Path = REPO_ROOT / "frontend"

    # Access control. API_KEYS: comma-separated `name:key` (or plain `key`, named key-<sha256 prefix>);
    # empty = open local mode (no key asked, said in the start-up log and in /health).
    API_KEYS: SecretStr = SecretStr("")
    # The key of /health/details (the deployment's URLs, revisions and errors), not one of API_KEYS. Empty: the
    # details are open in open local mode and refused (403) to every API key otherwise.
    OPERATOR_KEY: SecretStr = SecretStr("")
    # /docs and the OpenAPI schema without a key (they hold no data).
    DOCS_PUBLIC: bool = True
    # Comma-separated browser origins allowed by CORS ("*" for any); empty = no cross-origin access.
    CORS_ORIGINS: str = ""

    # Limits on what one request may ask for (422 naming the setting), on the request body
    # (413) and on the unfinished jobs of one key (429).
    MAX_POP_SIZE: int = 1000
    MAX_GENERATIONS: int = 2000
    MAX_EVALUATIONS: int = 500_000  # pop_size * n_gen of one study
    MAX_RUN_DURATION: float = 60.0  # simulated seconds of one run (scenario duration)
    MAX_SINES: int = 2000  # sines of a random road
    # work of one random road: its sines x its points tabulated every 0.5 mm over the distance driven (the
    # study's road table, built once per scenario, and the simulator's cost both grow with it). The presets
    # use 4.4 to 11.3 million; 2000 sines over 1000 m (60 s at 60 km/h) would be 4 billion (4 minutes, and 30
    # GiB before the table was built in slices)
    MAX_ROAD_TERMS: int = 100_000_000
    MAX_SCENARIOS: int = 12  # scenarios of one study (the engineering preset has 10)
    MAX_SIMULATED_SECONDS: float = 1e7  # pop_size * n_gen * the durations of a study's scenarios
    MAX_BODY_BYTES: int = 65_536
    MAX_HEADER_BYTES: int = 16_384  # request line's target and headers together (431 beyond)
    MAX_ACTIVE_STUDIES_PER_KEY: int = 4  # queued + running optimisations
    MAX_ACTIVE_SIMULATIONS_PER_KEY: int = 100  # queued + running simulations
    MAX_EVALUATION_SECONDS: float = 200_000  # simulated seconds of one evaluation (about 20 s of the kernel)
    MAX_ACTIVE_EVALUATIONS_PER_KEY: int = 20  # queued + running evaluations

    # Recovery. A running job's worker writes heartbeat_at every HEARTBEAT_TIMEOUT / 3 s and at
    # each generation; the API's sweep (every RECOVERY_INTERVAL s) requeues a running job whose
    # heartbeat is older than HEARTBEAT_TIMEOUT and re-sends a queued job whose message was sent
    # more than REQUEUE_AFTER s ago (the broker may have lost it). A job started MAX_JOB_ATTEMPTS
    # times without finishing fails with that reason.
    HEARTBEAT_TIMEOUT: float = 60.0
    RECOVERY_INTERVAL: float = 10.0
    REQUEUE_AFTER: float = 120.0
    MAX_JOB_ATTEMPTS: int = 5

    # Seconds between a running study's writes: the progress rows since the last write, the
    # optimiser checkpoint and the live front, in one transaction; the cancel flag is read as
    # often. A worker lost between two writes costs the generations since the last one, which
    # the resumed run repeats exactly. 0 = every generation.
    CHECKPOINT_INTERVAL: float = 1.0

    # Slow clients (uvicorn with backend.app.core.server:TimedH11Protocol, as `make run` and the
    # compose file start it): a request's line, headers and body must arrive within
    # REQUEST_READ_TIMEOUT s, and an idle keep-alive connection is closed after KEEP_ALIVE_TIMEOUT s.
    REQUEST_READ_TIMEOUT: float = 10.0
    KEEP_ALIVE_TIMEOUT: int = 5

    # `make run` / scripts/run.py: the API, and one worker per queue (each with WORKER_CONCURRENCY
    # processes) so that a simulation never waits behind a study
    API_HOST: str = "127.0.0.1"
    API_PORT: int = 8000
    WORKER_CONCURRENCY: int = 1

    # One study over many workers (issue 21, docs/performance.md): with EVALUATION_CHUNKS > 0 each
    # generation's designs go out in that many chunks to the workers of the `evaluations` queue
    # (`make run EVALUATORS=N`, compose's `--scale evaluator=N`); 0 evaluates them in the study's own
    # worker. A chunk without an answer after EVALUATION_TIMEOUT s (its worker vanished) is evaluated there.
    # Chunk results come back through the Redis of REDIS_URL, or without it a SQLite file.
    EVALUATION_CHUNKS: int = 0
    EVALUATION_TIMEOUT: float = 120.0
    EMBEDDED_RESULT_URL: str = "db+sqlite:///./data/results.db"

    @property
    def cors_origins(self) -> list[str]:
        """CORS_ORIGINS as a list."""
        return [origin.strip() for origin in self.CORS_ORIGINS.split(",") if origin.strip()]

    @computed_field  # type: ignore[prop-decorator]
    @property
    def broker_url(self) -> str:
        """The Celery broker URL actually used."""
        return self.CELERY_BROKER_URL or self.REDIS_URL or self.EMBEDDED_BROKER_URL

    @property
    def result_url(self) -> str:
        """Where the evaluation workers' chunk results go: the broker's Redis, else EMBEDDED_RESULT_URL."""
        return self.broker_url if self.broker_url.startswith(("redis://", "rediss://")) else self.EMBEDDED_RESULT_URL


@lru_cache
def get_settings() -> Settings:
    """The process-wide settings, read once."""
    return Settings()


def sqlite_path(url: str) -> Path | None:
    """File path of a sqlite URL (sqlite:///rel or sqlite:////abs, optional sqla+), else None."""
    for prefix in ("sqla+sqlite:///", "db+sqlite:///", "sqlite+pysqlite:///", "sqlite:///"):
        if url.startswith(prefix):
            path = url[len(prefix):].split("?", 1)[0]
            return None if path in ("", ":memory:") else Path(path)
    return None


def ensure_sqlite_dirs(settings: Settings) -> None:
    """Create the parent directories of SQLite files named in the settings."""
    for url in (settings.DATABASE_URL, settings.broker_url, settings.result_url):
        path = sqlite_path(url)
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
