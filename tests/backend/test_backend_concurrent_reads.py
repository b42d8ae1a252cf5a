"""No collapse under concurrent requests (issue 22, item 1): 200 at once per read route, on the real server and both
databases, every one answered (no 5xx) and the slowest 1 % within P99_BOUND.

Before the fix a request held its database connection while FastAPI validated its response in the same 40-thread
pool: with 5 + 10 connections, holders waited for threads and threads for connections until the pool's 30 s
timeout, and 80 concurrent list requests gave 40 x 500. Each burst opens a fresh connection per request, as the
report's async client did; the studies read are real ones, run by the worker's own task body in this process.
"""

import asyncio
import time

import httpx
import numpy as np

from backend.app.core.config import Settings
from backend.app.jobs import KINDS
from worker.job import run_job

API = "/api/v1"
CONCURRENT = 200
# the pool's checkout timeout is 30 s: a collapse shows as 500s after it; a healthy service answers 200 reads of
# these sizes within a few seconds even on a loaded 2-core machine
P99_BOUND = 12.0
STUDY = {"variables": {"K_s": [10_000, 20_000]}, "scenarios": [{"kind": "step", "duration": 0.3}], "pop_size": 6, "n_gen": 2}
SIMULATION = {"scenario": {"kind": "step", "duration": 0.3}}


async def _burst(url: str, method: str, path: str, body: dict | None = None) -> tuple[list[int], list[float]]:
    """`CONCURRENT` requests sent at once, each on its own new connection: their status codes (0: no answer) and seconds."""
    limits = httpx.Limits(max_connections=None, max_keepalive_connections=0)
    async with httpx.AsyncClient(base_url=f"{url}{API}", limits=limits, timeout=60) as client:
        async def one() -> tuple[int, float]:
            started = time.perf_counter()
            try:
                code = (await client.request(method, path, json=body)).status_code
            except httpx.HTTPError:  # no answer within the timeout (the collapse): 0
                code = 0
            return code, time.perf_counter() - started

        results = await asyncio.gather(*(one() for _ in range(CONCURRENT)))
    return [code for code, _ in results], [seconds for _, seconds in results]


def _finished(url: str, db_url: str, path: str, body: dict) -> str:
    """A job submitted through the API and run to its end by the worker's task body (worker.job.run_job)."""
    job = httpx.post(f"{url}{API}/{path}/", json=body, timeout=30).json()
    kind = next(k for k in KINDS.values() if k.path == path)
    assert run_job(kind, job["id"], Settings(_env_file=None, DATABASE_URL=db_url)) == "done"
    return job["id"]


def test_200_concurrent_requests_per_read_route_get_answers_within_the_bound(db_url, live_api):
    url = live_api(db_url)
    a, b = (_finished(url, db_url, "optimisations", STUDY | {"seed": seed}) for seed in (1, 2))
    sim = _finished(url, db_url, "simulations", SIMULATION)
    routes = [
        ("GET", "/optimisations/?limit=5", None), ("GET", "/simulations/?limit=5", None),
        ("GET", f"/optimisations/{a}", None), ("GET", f"/optimisations/{a}/progress", None),
        ("GET", f"/optimisations/{a}/front", None), ("GET", f"/optimisations/{a}/front.json", None),
        ("GET", f"/optimisations/{a}/front.csv", None), ("GET", f"/optimisations/compare?ids={a},{b}", None),
        ("GET", f"/simulations/{sim}", None), ("PATCH", f"/optimisations/{b}", {"notes": "concurrent"}),
        ("GET", "/health/", None),
    ]
    report = {}
    for method, path, body in routes:
        codes, seconds = asyncio.run(_burst(url, method, path, body))
        p99 = float(np.percentile(seconds, 99))
        report[f"{method} {path.split('?')[0]}"] = (sorted(set(codes)), round(p99, 2))
        assert codes == [200] * CONCURRENT, f"{method} {path}: {sorted(codes)[-5:]} ({report})"
        assert p99 <= P99_BOUND, f"{method} {path}: p99 {p99:.1f} s over {P99_BOUND} s ({report})"
    print(f"\n{db_url.split(':')[0]}: {CONCURRENT} at once, status codes and p99 (s) per route: {report}")

