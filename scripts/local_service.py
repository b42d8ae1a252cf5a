"""Start `scripts/run.py` (API + a worker per queue) on a loopback port for a benchmark script, and wait until it is healthy.

Shared by bench_service.py and load_test.py. The service reads this environment's settings;
with none set it gets a SQLite database and the embedded broker in `tmp`.
"""

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[1]


def free_port() -> int:
    """A TCP port nobody listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(tmp: Path, port: int, **settings: str) -> tuple[subprocess.Popen, str]:
    """(process, API root URL) of a healthy service on 127.0.0.1:port; `settings` override the environment's."""
    with socket.socket() as s:
        if s.connect_ex(("127.0.0.1", port)) == 0:
            raise RuntimeError(f"port {port} is already in use: not benchmarking someone else's service")
    env = dict(os.environ, PYTHONPATH=str(REPO), API_HOST="127.0.0.1", API_PORT=str(port))
    env.setdefault("DATABASE_URL", f"sqlite:///{tmp / 'service.db'}")
    env.setdefault("EMBEDDED_BROKER_URL", f"sqla+sqlite:///{tmp / 'broker.db'}")
    env.update(settings)
    log_path = tmp / "service.log"
    with open(log_path, "ab") as log:
        proc = subprocess.Popen([sys.executable, str(REPO / "scripts" / "run.py")], cwd=REPO, env=env,
                                stdout=log, stderr=subprocess.STDOUT)
    return proc, _healthy(proc, f"http://127.0.0.1:{port}/api/v1", log_path, "service", interval=0.5)


def _healthy(proc: subprocess.Popen, api: str, log_path: Path, what: str, interval: float) -> str:
    """`api` once its /health answers 200 (240 tries `interval` s apart); stops `proc` and raises otherwise."""
    for _ in range(240):
        if proc.poll() is not None:
            raise RuntimeError(f"{what} exited; see {log_path}:\n{log_path.read_text()}")
        try:
            if httpx.get(f"{api}/health/", timeout=2).status_code == 200:
                return api
        except httpx.HTTPError:
            pass
        time.sleep(interval)
    proc.terminate()
    raise RuntimeError(f"{what} did not start; see {log_path}")


def start_api(tmp: Path, port: int, **settings: str) -> tuple[subprocess.Popen, str]:
    """(process, API root URL) of the API alone (uvicorn as `make run` starts it, no worker) on 127.0.0.1:port.

    Its database is a SQLite file in `tmp` unless `settings` give DATABASE_URL; the broker is embedded.
    """
    sys.path.insert(0, str(REPO))
    from backend.app.core.config import Settings
    from scripts.run import API_ENV, api_command

    env = API_ENV | {k: v for k, v in os.environ.items() if k not in {"REDIS_URL", "CELERY_BROKER_URL"}}
    env |= dict(PYTHONPATH=str(REPO), DATABASE_URL=f"sqlite:///{tmp / 'service.db'}", FRONTEND_DIR=str(tmp / "none"),
                EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp / 'broker.db'}") | settings
    log_path = tmp / "api.log"
    with open(log_path, "ab") as log:
        proc = subprocess.Popen(api_command(Settings(_env_file=None, API_HOST="127.0.0.1", API_PORT=port)), cwd=REPO,
                                env=env, stdout=log, stderr=subprocess.STDOUT)
    return proc, _healthy(proc, f"http://127.0.0.1:{port}/api/v1", log_path, "API", interval=0.25)
