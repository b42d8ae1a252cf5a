"""A real service per test module: uvicorn + a Celery worker subprocess, on Redis or the embedded broker.

Redis: a dedicated db number (TEST_REDIS_DB, default 15) and a per-session queue prefix, so
parallel runs do not collide. PostgreSQL: throwaway databases from tests/conftest.py.
"""

import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import uuid
from pathlib import Path

import httpx
import pytest
import redis

# In CI (.ci/run sets REQUIRE_SERVICES=1) a missing Redis is a failure, not a skip (PostgreSQL: tests/conftest.py).
REQUIRE_SERVICES = os.environ.get("REQUIRE_SERVICES") == "1"


def _unavailable(message: str):
    if REQUIRE_SERVICES:
        pytest.fail(message)
    pytest.skip(message)


REPO = Path(__file__).resolve().parents[2]
REDIS_BASE = os.environ.get("TEST_REDIS_URL", "redis://127.0.0.1:6379")
REDIS_DB = int(os.environ.get("TEST_REDIS_DB", "15"))
SESSION_PREFIX = f"t{uuid.uuid4().hex[:8]}-"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def redis_url():
    """URL of the test Redis db; skips when Redis is down. Removes this session's keys at the end."""
    url = f"{REDIS_BASE}/{REDIS_DB}"
    client = redis.Redis.from_url(url, socket_timeout=3)
    try:
        client.ping()
    except redis.RedisError as exc:
        _unavailable(f"Redis not reachable at {url}: {exc}")
    yield url
    for key in client.scan_iter(match=f"*{SESSION_PREFIX}*"):
        client.delete(key)
    client.close()


@pytest.fixture
def redis_server() -> None:
    """For tests that restart Redis: the redis-server binary is on PATH, or the test skips (fails in CI)."""
    if shutil.which("redis-server") is None:
        _unavailable("redis-server not found on PATH: needed to restart Redis")


class Service:
    """A running API + worker pair and helpers to talk to them."""

    def __init__(self, env: dict[str, str], logs: Path):
        self.env, self.logs = env, logs
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.api_url = f"{self.url}/api/v1"
        self.procs: dict[str, subprocess.Popen] = {}
        self.http = httpx.Client(base_url=self.api_url, timeout=30)

    def _spawn(self, name: str, cmd: list[str]) -> None:
        log = open(self.logs / f"{name}.log", "ab")
        self.procs[name] = subprocess.Popen(cmd, cwd=REPO, env=self.env, stdout=log, stderr=subprocess.STDOUT)

    def start_worker(self) -> None:
        """`celery -A worker.celery_app worker`, prefork with one child (so a lost child is detectable)."""
        queues = f"{self.env['QUEUE_PREFIX']}simulations,{self.env['QUEUE_PREFIX']}optimisations"
        self._spawn(
            "worker",
            [sys.executable, "-m", "celery", "-A", "worker.celery_app", "worker", "--pool=prefork",
             "--concurrency=1", "-Q", queues, "-n", f"{self.env['QUEUE_PREFIX']}{uuid.uuid4().hex[:6]}@%h",
             "--without-gossip", "--without-mingle", "--loglevel=INFO"],
        )

    def start_evaluator(self, name: str) -> None:
        """An evaluation worker (`-Q evaluations` only) of one process and one thread, as `make run EVALUATORS=N` starts it."""
        queue = f"{self.env['QUEUE_PREFIX']}evaluations"
        log = open(self.logs / f"{name}.log", "ab")
        self.procs[name] = subprocess.Popen(
            [sys.executable, "-m", "celery", "-A", "worker.celery_app", "worker", "--pool=prefork", "--concurrency=1",
             "-Q", queue, "-n", f"{queue}-{name}-{uuid.uuid4().hex[:6]}@%h", "--without-gossip", "--without-mingle",
             "--loglevel=INFO"],
            cwd=REPO, env=self.env | {"NUMBA_NUM_THREADS": "1"}, stdout=log, stderr=subprocess.STDOUT)

    def kill(self, name: str) -> None:
        """SIGKILL a worker `name` whole: its main process and its pool children."""
        proc = self.procs[name]
        children = Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()
        proc.send_signal(signal.SIGKILL)
        for pid in children:
            with contextlib.suppress(ProcessLookupError):
                os.kill(int(pid), signal.SIGKILL)
        proc.wait()

    def kill_worker(self) -> None:
        """SIGKILL the whole worker: its main process and its pool children (a vanished machine)."""
        children = self.worker_children()
        proc = self.procs["worker"]
        proc.send_signal(signal.SIGKILL)
        for pid in children:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        proc.wait()

    def restart_api(self, sig: int = signal.SIGKILL) -> None:
        """Stop the API with `sig` and start a new one on the same port."""
        proc = self.procs["api"]
        proc.send_signal(sig)
        proc.wait(timeout=30)
        self.start_api()

    def start_api(self) -> None:
        self._spawn(
            "api",
            [sys.executable, "-m", "uvicorn", "backend.app.main:app", "--host", "127.0.0.1", "--port", str(self.port),
             "--http", "backend.app.core.server:TimedH11Protocol"],  # as make run serves it
        )
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if self.procs["api"].poll() is not None:
                raise RuntimeError(f"API exited:\n{self.log('api')}")
            with contextlib.suppress(httpx.HTTPError):
                health = self.http.get("/health/details", headers=self._any_key())
                if health.status_code == 200:
                    # make sure it is ours, not another service that got the port first
                    assert health.json()["database"]["url"] == self.env["DATABASE_URL"], "another service has this port"
                    assert self.procs["api"].poll() is None, f"API exited:\n{self.log('api')}"
                    return
            time.sleep(0.3)
        raise RuntimeError(f"API not healthy:\n{self.log('api')}")

    def _any_key(self) -> dict[str, str]:
        """An Authorization header with the OPERATOR_KEY (/health/details needs it when API keys are set)."""
        return {"Authorization": f"Bearer {self.env['OPERATOR_KEY']}"}

    def log(self, name: str) -> str:
        path = self.logs / f"{name}.log"
        return path.read_text(errors="replace")[-6000:] if path.exists() else ""

    def worker_children(self) -> list[int]:
        """PIDs of the worker's pool processes."""
        pid = self.procs["worker"].pid
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
        return [int(p) for p in text.split()]

    def wait(self, job_path: str, predicate, timeout: float = 300.0) -> dict:
        """Poll GET job_path until predicate(body) holds."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            body = self.http.get(job_path).json()
            if predicate(body):
                return body
            if self.procs["worker"].poll() is not None:
                raise RuntimeError(f"worker exited:\n{self.log('worker')}")
            time.sleep(0.2)
        raise TimeoutError(f"{job_path}: {body}\nworker log:\n{self.log('worker')}")

    def follow_events(self, job_id: str, timeout: float = 300.0, path: str = "optimisations") -> list[tuple[str, dict]]:
        """Read the SSE stream of a job (of the kind at `path`) to its `end` event; returns (event, data) pairs."""
        events, event, data = [], "message", []
        with self.http.stream("GET", f"/{path}/{job_id}/events", timeout=timeout) as response:
            assert response.status_code == 200
            assert response.headers["content-type"].startswith("text/event-stream")
            for line in response.iter_lines():
                if line.startswith(":"):
                    continue
                if line == "":
                    if data:
                        events.append((event, json.loads("\n".join(data))))
                        if event == "end":
                            return events
                    event, data = "message", []
                elif line.startswith("event:"):
                    event = line[6:].strip()
                elif line.startswith("data:"):
                    data.append(line[5:].strip())
        return events

    def stop(self) -> None:
        self.http.close()
        for proc in self.procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        for proc in self.procs.values():
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


@contextlib.contextmanager
def running_service(tmp: Path, database_url: str, redis_url: str | None, **extra_env: str):
    """Start API + worker on the given database and broker; stop them afterwards.

    Recovery runs fast here: a heartbeat older than 4 s is stale, the sweep runs twice a second. On a
    loaded machine a live worker's heartbeat may come late, so a job may be redelivered more often than
    it was killed: tests bound the attempts by MAX_JOB_ATTEMPTS rather than count them.
    """
    prefix = f"{SESSION_PREFIX}{uuid.uuid4().hex[:4]}-"
    env = {k: v for k, v in os.environ.items() if k not in {"REDIS_URL", "CELERY_BROKER_URL", "DATABASE_URL", "API_KEYS"}}
    env.update(
        DATABASE_URL=database_url,
        EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp / 'broker.db'}",
        QUEUE_PREFIX=prefix,
        FRONTEND_DIR=str(tmp / "no-frontend"),
        SSE_POLL_INTERVAL="0.1",
        HEARTBEAT_TIMEOUT="4",
        RECOVERY_INTERVAL="0.5",
        REQUEUE_AFTER="3",
        MAX_JOB_ATTEMPTS="5",
        # progress is written in batches per checkpoint: short batches, so tests can stop a study mid-run
        CHECKPOINT_INTERVAL="0.05",
        PYTHONPATH=os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")])),
        PYTHONUNBUFFERED="1",
        OPERATOR_KEY=f"operator-{uuid.uuid4().hex}",
    )
    if redis_url:
        env["REDIS_URL"] = redis_url
    env.update(extra_env)
    service = Service(env, tmp)
    try:
        service.start_api()  # migrates the empty database (AUTO_MIGRATE default)
        service.start_worker()
        yield service
    finally:
        service.stop()


@pytest.fixture(scope="session")
def service_on():
    """running_service itself, for a test module that brings its own database."""
    return running_service


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def service(request, tmp_path_factory, redis_url):
    """API + real worker on Redis, once with SQLite and once with PostgreSQL."""
    tmp = tmp_path_factory.mktemp(f"service-{request.param}")
    db = f"sqlite:///{tmp / 'wheelchair.db'}" if request.param == "sqlite" else request.getfixturevalue("pg_factory")()
    with running_service(tmp, db, redis_url) as svc:
        yield svc


@pytest.fixture(scope="module")
def embedded_service(tmp_path_factory):
    """API + real worker with no Redis and no PostgreSQL: SQLite database, SQLite broker."""
    tmp = tmp_path_factory.mktemp("service-embedded")
    with running_service(tmp, f"sqlite:///{tmp / 'wheelchair.db'}", None) as svc:
        yield svc


@pytest.fixture(scope="module")
def fault_service(tmp_path_factory, redis_url, pg_factory):
    """API + real worker on Redis and PostgreSQL, allowing 20 starts per job (for repeated kills)."""
    tmp = tmp_path_factory.mktemp("service-faults")
    with running_service(tmp, pg_factory(), redis_url, MAX_JOB_ATTEMPTS="20") as svc:
        yield svc


@pytest.fixture(scope="module")
def evaluation_service(tmp_path_factory, redis_url):
    """API + a study worker on Redis that sends each generation in 4 chunks to the evaluation workers a
    test starts (Service.start_evaluator); a chunk unanswered for 8 s is evaluated by the study's worker."""
    tmp = tmp_path_factory.mktemp("service-evaluations")
    with running_service(tmp, f"sqlite:///{tmp / 'wheelchair.db'}", redis_url, EVALUATION_CHUNKS="4",
                         EVALUATION_TIMEOUT="8") as svc:
        yield svc
