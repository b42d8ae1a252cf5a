"""Load test (not a test in CI): concurrent clients submit small simulations and poll them to the end.

    python scripts/load_test.py --url http://127.0.0.1:8000          # a running service
    python scripts/load_test.py --spawn --workers 2                  # own API + worker (this environment's settings)
    DATABASE_URL=postgresql+psycopg://postgres@127.0.0.1:5432/load REDIS_URL=redis://127.0.0.1:6379/14 \\
        python scripts/load_test.py --spawn --workers 2 --clients 50 --duration 60

Each of `--clients` clients (default 50) loops for `--duration` s (default 60): POST a small
simulation (step input, 0.5 s), then GET it every `--poll` s until it is finished, then the
next. Bounded: loopback addresses only, at most 600 s and `--max-requests` requests in all.
Prints requests served, errors (transport errors, 5xx, unexpected statuses), 429s, latency
p50 / p99 / max per request kind, simulations completed and their submit-to-result time.
"""

import argparse
import asyncio
import ipaddress
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path
from urllib.parse import urlsplit

import httpx

import local_service  # scripts/, beside this file

BODY = {"scenario": {"kind": "step", "duration": 0.5}}
MAX_DURATION = 600.0


def percentile(values: list[float], q: float) -> float:
    """Nearest-rank percentile (nan for no values)."""
    if not values:
        return float("nan")
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, round(q / 100 * len(ordered)) - 1))]


def require_loopback(url: str) -> None:
    """Refuse any host but this machine's loopback."""
    host = urlsplit(url).hostname or ""
    try:
        loopback = host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = False
    if not loopback:
        raise SystemExit(f"refusing to load {host!r}: only 127.0.0.1, ::1 or localhost")


class Stats:
    """Latencies by request kind, statuses, errors, completed simulations."""

    def __init__(self, max_requests: int):
        self.max_requests = max_requests
        self.latency: dict[str, list[float]] = {"submit": [], "poll": []}
        self.statuses: dict[int, int] = {}
        self.errors: list[str] = []
        self.refused = 0
        self.completed: list[float] = []
        self.failed = 0

    @property
    def requests(self) -> int:
        return sum(len(v) for v in self.latency.values()) + len(self.errors)

    def record(self, kind: str, seconds: float, status: int, expected: set[int]) -> None:
        self.latency[kind].append(seconds)
        self.statuses[status] = self.statuses.get(status, 0) + 1
        if status == 429:
            self.refused += 1
        elif status not in expected:
            self.errors.append(f"{kind}: HTTP {status}")


async def client(http: httpx.AsyncClient, stats: Stats, deadline: float, poll: float) -> None:
    """Submit, poll to the end, repeat until the deadline."""
    while time.monotonic() < deadline and stats.requests < stats.max_requests:
        t0 = time.monotonic()
        try:
            r = await http.post("/simulations/", json=BODY)
        except httpx.HTTPError as exc:
            stats.errors.append(f"submit: {type(exc).__name__}")
            await asyncio.sleep(poll)
            continue
        stats.record("submit", time.monotonic() - t0, r.status_code, {202})
        if r.status_code != 202:
            await asyncio.sleep(poll)
            continue
        sim_id, submitted = r.json()["id"], t0
        while time.monotonic() < deadline and stats.requests < stats.max_requests:
            await asyncio.sleep(poll)
            t1 = time.monotonic()
            try:
                r = await http.get(f"/simulations/{sim_id}")
            except httpx.HTTPError as exc:
                stats.errors.append(f"poll: {type(exc).__name__}")
                continue
            stats.record("poll", time.monotonic() - t1, r.status_code, {200})
            status = r.json().get("status") if r.status_code == 200 else None
            if status == "succeeded":
                stats.completed.append(time.monotonic() - submitted)
                break
            if status in {"failed", "cancelled"}:
                stats.failed += 1
                break


async def run(api: str, clients: int, duration: float, poll: float, key: str | None, max_requests: int) -> Stats:
    stats = Stats(max_requests)
    headers = {"Authorization": f"Bearer {key}"} if key else {}
    limits = httpx.Limits(max_connections=clients, max_keepalive_connections=clients)
    async with httpx.AsyncClient(base_url=api, headers=headers, timeout=30, limits=limits) as http:
        deadline = time.monotonic() + duration
        await asyncio.gather(*(client(http, stats, deadline, poll) for _ in range(clients)))
    return stats


def report(stats: Stats, seconds: float, args, api: str) -> None:
    ms = lambda v: f"{1000 * v:.0f} ms"  # noqa: E731
    print(f"machine: {platform.node()} {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"target: {api}  clients: {args.clients}  duration: {seconds:.1f} s  poll: {args.poll} s")
    print(f"requests served: {stats.requests - len(stats.errors)} ({(stats.requests - len(stats.errors)) / seconds:.1f}/s)")
    print(f"errors: {len(stats.errors)}" + (f" (first: {stats.errors[:3]})" if stats.errors else ""))
    print(f"refused with 429: {stats.refused}   statuses: {dict(sorted(stats.statuses.items()))}")
    every = stats.latency["submit"] + stats.latency["poll"]
    for kind, values in (("all", every), *stats.latency.items()):
        print(f"latency {kind:6s} n={len(values):6d}  p50 {ms(percentile(values, 50))}  "
              f"p99 {ms(percentile(values, 99))}  max {ms(max(values, default=float('nan')))}")
    print(f"simulations completed: {len(stats.completed)} ({len(stats.completed) / seconds:.1f}/s), failed: {stats.failed}; "
          f"submit-to-result p50 {percentile(stats.completed, 50):.2f} s, p99 {percentile(stats.completed, 99):.2f} s")
    if stats.completed:
        print(f"mean submit-to-result {statistics.mean(stats.completed):.2f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--url", default="http://127.0.0.1:8000", help="service root (ignored with --spawn)")
    parser.add_argument("--spawn", action="store_true", help="start scripts/run.py for the test")
    parser.add_argument("--workers", type=int, default=2, help="pool processes of each queue's worker with --spawn")
    parser.add_argument("--clients", type=int, default=50)
    parser.add_argument("--duration", type=float, default=60.0, help=f"s, at most {MAX_DURATION:g}")
    parser.add_argument("--poll", type=float, default=0.25, help="s between polls of one simulation")
    parser.add_argument("--max-requests", type=int, default=100_000, help="stop after this many requests")
    parser.add_argument("--key", default=os.environ.get("LOAD_API_KEY"), help="API key (or LOAD_API_KEY)")
    args = parser.parse_args()
    if not 1 <= args.clients <= 500 or not 0 < args.duration <= MAX_DURATION:
        raise SystemExit(f"--clients must be 1..500 and --duration 0..{MAX_DURATION:g} s")
    proc = None
    with tempfile.TemporaryDirectory(prefix="wheelchair-load-") as tmp:
        if args.spawn:
            proc, api = local_service.start(Path(tmp), local_service.free_port(), WORKER_CONCURRENCY=str(args.workers))
        else:
            require_loopback(args.url)
            api = args.url.rstrip("/") + "/api/v1"
        try:
            t0 = time.monotonic()
            stats = asyncio.run(run(api, args.clients, args.duration, args.poll, args.key, args.max_requests))
            report(stats, time.monotonic() - t0, args, api)
        finally:
            if proc is not None:
                proc.terminate()
                proc.wait(timeout=30)


if __name__ == "__main__":
    main()
