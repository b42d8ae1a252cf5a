"""`make run`: migrate the database, then run the API and a Celery worker per queue until Ctrl-C.

`make run EVALUATORS=N` (`--evaluators N`) adds N evaluation workers of one process and one thread
each, and has every study send each generation to them in N chunks (EVALUATION_CHUNKS, issue 21);
without it a study evaluates in its own worker.

Reads the same settings as the service (environment, .env): with nothing set it uses
SQLite under ./data and the embedded SQLite broker, so neither Redis nor PostgreSQL is needed.
"""

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from backend.app.core.config import ensure_sqlite_dirs, get_settings  # noqa: E402
from backend.app.core.migrate import upgrade  # noqa: E402
from backend.app.core.queue import create_celery, prepare_broker, queue_names  # noqa: E402
from backend.app.jobs.optimisation.evaluations import evaluation_queue  # noqa: E402


# glibc keeps the memory of large freed blocks in its heaps by default (its mmap threshold grows
# up to 32 MB); a fixed threshold returns each large block to the system when freed. With it the
# API's RSS after 100 concurrent 8 MB time-history reads stays 30 MB above where it started
# instead of 100 (docs/reliability.md).
API_ENV = {"MALLOC_MMAP_THRESHOLD_": "131072"}


def api_command(settings, python: str = sys.executable) -> list[str]:
    """uvicorn with the service's connection timeouts (backend/app/core/server.py)."""
    return [python, "-m", "uvicorn", "backend.app.main:app", "--host", settings.API_HOST, "--port", str(settings.API_PORT),
            "--http", "backend.app.core.server:TimedH11Protocol", "--timeout-keep-alive", str(settings.KEEP_ALIVE_TIMEOUT)]


def worker_command(queue: str, concurrency: int, python: str = sys.executable, name: str | None = None) -> list[str]:
    """A Celery worker consuming one queue."""
    return [python, "-m", "celery", "-A", "worker.celery_app", "worker", "-Q", queue, "-n", f"{name or queue}@%h",
            "--concurrency", str(concurrency), "--loglevel", "INFO"]


def evaluator_commands(settings, n: int) -> dict[str, list[str]]:
    """n evaluation workers of one process each, named apart (they share this host)."""
    queue = evaluation_queue(settings)
    return {f"evaluator-{i}": worker_command(queue, 1, name=f"{queue}-{i}") for i in range(1, n + 1)}


def commands(settings) -> dict[str, list[str]]:
    """The API and one worker per queue, so that a simulation never waits behind a study."""
    workers = {f"worker-{queue}": worker_command(queue, settings.WORKER_CONCURRENCY) for queue in queue_names(settings)}
    return {"api": api_command(settings)} | workers


def evaluators_from_args() -> int:
    parser = argparse.ArgumentParser(description="the API and its workers (make run)")
    parser.add_argument("--evaluators", type=int, default=0, metavar="N",
                        help="evaluation workers: each study's generations go to them in N chunks (default 0: none)")
    n = parser.parse_args().evaluators
    if n < 0:
        parser.error(f"--evaluators: must be 0 or more, not {n}")
    return n


def main() -> int:
    """Start everything; stop everything when one part exits or on SIGINT/SIGTERM."""
    n_evaluators = evaluators_from_args()
    os.chdir(REPO)
    if n_evaluators:
        os.environ.setdefault("EVALUATION_CHUNKS", str(n_evaluators))
    settings = get_settings()
    ensure_sqlite_dirs(settings)
    print(f"database {settings.DATABASE_URL}: upgrading to head", flush=True)
    upgrade(settings.DATABASE_URL)
    prepare_broker(create_celery(settings), settings)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")])))
    procs = {name: subprocess.Popen(cmd, env=(API_ENV | env) if name == "api" else env)
             for name, cmd in commands(settings).items()}
    for name, cmd in evaluator_commands(settings, n_evaluators).items():  # one thread each: N processes, N cores
        procs[name] = subprocess.Popen(cmd, env=env | {"NUMBA_NUM_THREADS": "1"})
    print(f"API on http://{settings.API_HOST}:{settings.API_PORT}/docs (Ctrl-C stops)", flush=True)
    stopping = False

    def stop(*_):
        nonlocal stopping
        stopping = True

    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    while not stopping and all(p.poll() is None for p in procs.values()):
        time.sleep(0.5)
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    deadline = time.monotonic() + 20
    for p in procs.values():
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
    return max((p.returncode or 0) for p in procs.values()) if not stopping else 0


if __name__ == "__main__":
    sys.exit(main())
