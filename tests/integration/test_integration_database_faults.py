"""Transient database faults on a PostgreSQL this test runs itself (issue 22, items 3 and 5), with the real API,
worker and Redis: every study still succeeds with every generation once and the front of an uninterrupted run.

- the database's backends (the worker's connections among them) terminated with pg_terminate_backend, over and
  over, while a study writes its progress 20 times a second;
- the server stopped for a few seconds and started again mid-study; meanwhile the API answers a JSON 503 with
  Retry-After, and /health/ names the database as the component that is down.

Before, one terminated connection left the study failed at attempt 1, its error holding the SQL statement.
The cluster is a throwaway one: initdb in a temporary folder with the machine's PostgreSQL binaries, on a free
port, run as the postgres user when the test runs as root (PostgreSQL refuses to run as root).
"""

import contextlib
import glob
import os
import shutil
import socket
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import psycopg
import pytest
DONE = {"succeeded", "failed", "cancelled"}
REQUIRE_SERVICES = os.environ.get("REQUIRE_SERVICES") == "1"  # CI: missing binaries are a failure, not a skip

# long enough to be caught writing on a fast machine (3-4 ms a generation on a Zen 5 EPYC, 2026-12-24)
STUDY = {"variables": {"K_s": [10000, 20000], "N_s": [1000, 2500]},
         "scenarios": [{"kind": "random", "road_class": "B", "duration": 5.0}], "pop_size": 24, "n_gen": 1000, "seed": 5}


class OwnPostgres:
    """A PostgreSQL cluster in a temporary folder on a free port: start, stop, terminate its backends."""

    def __init__(self, bin_dir: Path, root: Path):
        self.bin, self.root, self.data = bin_dir, root, root / "data"
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        self.admin = f"postgresql://postgres@127.0.0.1:{self.port}/postgres"
        self.url = f"postgresql+psycopg://postgres@127.0.0.1:{self.port}/wheelchair"

    def _run(self, *args: str) -> None:
        as_postgres = ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []
        subprocess.run([*as_postgres, *args], check=True, capture_output=True, timeout=120)

    def init(self) -> None:
        self._run(str(self.bin / "initdb"), "-D", str(self.data), "-U", "postgres", "--auth=trust", "-E", "UTF8")
        self.start()
        with psycopg.connect(self.admin, autocommit=True) as conn:
            conn.execute("CREATE DATABASE wheelchair")

    def start(self) -> None:
        options = f"-p {self.port} -k {self.root} -c listen_addresses=127.0.0.1 -c fsync=off"
        self._run(str(self.bin / "pg_ctl"), "-D", str(self.data), "-o", options, "-l", str(self.root / "log"), "-w", "start")

    def stop(self, mode: str = "fast") -> None:
        self._run(str(self.bin / "pg_ctl"), "-D", str(self.data), "-m", mode, "-w", "stop")

    def terminate_writers(self, conn: psycopg.Connection) -> int:
        """pg_terminate_backend on the worker's connections inside a progress write (as in the report; an idle
        pooled one would be replaced by the pool's ping unseen); how many."""
        return len(conn.execute(
            "SELECT pg_terminate_backend(pid) FROM pg_stat_activity WHERE datname = 'wheelchair' AND "
            "pid <> pg_backend_pid() AND xact_start IS NOT NULL AND "
            "(query ILIKE 'UPDATE optimisations SET%' OR query ILIKE '%optimisation_progress%')").fetchall())


@pytest.fixture(scope="module")
def own_postgres():
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"))
    if not found:
        (pytest.fail if REQUIRE_SERVICES else pytest.skip)("no PostgreSQL binaries under /usr/lib/postgresql/*/bin")
    root = Path(tempfile.mkdtemp(prefix="wc-own-pg-"))
    if os.geteuid() == 0:
        shutil.chown(root, "postgres", "postgres")
    cluster = OwnPostgres(Path(found[-1]).parent, root)
    cluster.init()
    try:
        yield cluster
    finally:
        with contextlib.suppress(subprocess.CalledProcessError):
            cluster.stop("immediate")
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture(scope="module")
def svc(own_postgres, tmp_path_factory, redis_url, service_on):
    with service_on(tmp_path_factory.mktemp("own-pg"), own_postgres.url, redis_url, MAX_JOB_ATTEMPTS="20") as service:
        yield service


def _started(svc, body: dict) -> str:
    job = svc.http.post("/optimisations/", json=body).json()
    svc.wait(f"/optimisations/{job['id']}", lambda b: b["generation"] >= 3, timeout=300)  # a cold worker compiles first
    return job["id"]


def _assert_complete_and_identical(svc, job_id: str) -> None:
    """Succeeded, every generation once, and the front of the same study run without a fault."""
    done = svc.wait(f"/optimisations/{job_id}", lambda b: b["status"] in DONE, timeout=240)
    assert done["status"] == "succeeded", done
    history = svc.http.get(f"/optimisations/{job_id}/progress").json()["history"]
    assert [p["generation"] for p in history] == list(range(1, STUDY["n_gen"] + 1))
    reference = svc.http.post("/optimisations/", json=done["spec"] | {"name": "uninterrupted"}).json()["id"]
    svc.wait(f"/optimisations/{reference}", lambda b: b["status"] in DONE, timeout=240)
    F = [np.array(svc.http.get(f"/optimisations/{i}/front").json()["F"], float) for i in (job_id, reference)]
    np.testing.assert_array_equal(*F)


def test_a_study_survives_its_connections_being_terminated(svc, own_postgres):
    job_id = _started(svc, STUDY)
    terminated, deadline, checked = 0, time.monotonic() + 30.0, time.monotonic()
    with psycopg.connect(own_postgres.admin, autocommit=True) as conn:
        while time.monotonic() < deadline and not terminated:  # one, as in the report (20 writes a second)
            terminated += own_postgres.terminate_writers(conn)
            if time.monotonic() > checked + 0.5:  # a study that has ended writes no more
                checked = time.monotonic()
                if svc.http.get(f"/optimisations/{job_id}").json()["status"] != "running":
                    break
    assert terminated > 0, "no write was caught under way"
    _assert_complete_and_identical(svc, job_id)


def test_a_study_survives_a_database_restart_and_the_api_answers_503_meanwhile(svc, own_postgres):
    job_id = _started(svc, STUDY | {"seed": 6})
    own_postgres.stop()
    try:
        listed = svc.http.get("/optimisations/")
        assert listed.status_code == 503, listed.text
        assert listed.json()["detail"].startswith("the database is unavailable") and int(listed.headers["retry-after"]) > 0
        assert "SELECT" not in listed.text and "postgres" not in listed.text
        health = svc.http.get("/health/")
        assert health.status_code == 503 and health.json()["down"] == ["database"], health.text
        time.sleep(3.0)
    finally:
        own_postgres.start()
    _assert_complete_and_identical(svc, job_id)
