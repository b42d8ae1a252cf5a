"""Slow clients against the real server (uvicorn with TimedH11Protocol, as `make run` starts it)."""

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from backend.app.core.config import Settings

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))
from scripts.run import api_command  # noqa: E402

READ_TIMEOUT = 1.0
SLOW_CLIENTS = 60


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("server")
    port = _free_port()
    env = dict(os.environ, PYTHONPATH=str(REPO), DATABASE_URL=f"sqlite:///{tmp / 'w.db'}",
               EMBEDDED_BROKER_URL=f"sqla+sqlite:///{tmp / 'b.db'}", REDIS_URL="", CELERY_BROKER_URL="",
               REQUEST_READ_TIMEOUT=str(READ_TIMEOUT), KEEP_ALIVE_TIMEOUT="1")
    env.pop("REDIS_URL"), env.pop("CELERY_BROKER_URL")
    command = api_command(Settings(_env_file=None, API_HOST="127.0.0.1", API_PORT=port, KEEP_ALIVE_TIMEOUT=1))
    with open(tmp / "api.log", "wb") as log:
        proc = subprocess.Popen(command, cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        for _ in range(120):
            try:
                if httpx.get(f"{url}/api/v1/health/", timeout=2).status_code == 200:
                    break
            except httpx.HTTPError:
                time.sleep(0.25)
        else:
            raise RuntimeError((tmp / "api.log").read_text())
        yield port, url
    finally:
        proc.terminate()
        proc.wait(timeout=20)


def _closed(sock: socket.socket, deadline: float) -> bool:
    """True once the server closed the socket (EOF or reset) before `deadline`."""
    sock.settimeout(max(0.01, deadline - time.monotonic()))
    try:
        while True:
            data = sock.recv(4096)
            if not data:
                return True
            if b"HTTP/1.1 " in data and time.monotonic() < deadline:
                continue  # an answer (e.g. 400) before the close also counts as let go
    except ConnectionResetError:
        return True
    except TimeoutError:
        return False


PARTIAL = [
    b"",  # connects and says nothing
    b"GET /api/v1/health/ HT",  # half a request line
    b"GET /api/v1/health/ HTTP/1.1\r\nHost: x\r\nX-Slow: ",  # headers never finished
    b"POST /api/v1/simulations/ HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{",
]


def test_slow_clients_are_cut_off_and_the_service_answers(server):
    port, url = server
    socks = []
    for i in range(SLOW_CLIENTS):
        sock = socket.create_connection(("127.0.0.1", port))
        sock.sendall(PARTIAL[i % len(PARTIAL)])
        socks.append(sock)
    started = time.monotonic()
    assert httpx.get(f"{url}/api/v1/health/", timeout=1).status_code == 200  # meanwhile, others are served
    deadline = started + READ_TIMEOUT + 4.0
    still_open = [s for s in socks if not _closed(s, deadline)]
    for s in socks:
        s.close()
    assert not still_open, f"{len(still_open)} of {SLOW_CLIENTS} slow connections still open after {deadline - started:.1f} s"


def test_a_prompt_client_and_an_idle_keep_alive(server):
    port, url = server
    with httpx.Client(base_url=url) as client:
        assert client.get("/api/v1/health/").status_code == 200
        time.sleep(READ_TIMEOUT + 0.5)  # a request that arrives whole is never cut, however long it runs
        assert client.get("/api/v1/health/").status_code == 200
    sock = socket.create_connection(("127.0.0.1", port))
    sock.sendall(b"GET /api/v1/health/ HTTP/1.1\r\nHost: x\r\n\r\n")
    assert _closed(sock, time.monotonic() + 1 + 4.0)  # answered, then closed by the keep-alive timeout
    sock.close()
