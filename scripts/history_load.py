"""The API's memory (RSS) before, during and after many concurrent large time-history reads (issue 13, item 4).

    python scripts/history_load.py --requests 100 --max-points 20000
    DATABASE_URL=postgresql+psycopg://postgres@127.0.0.1:5432/hist python scripts/history_load.py

Makes a database (a SQLite file, or DATABASE_URL, which must be empty) with one finished
simulation whose stored histories have the largest stored size (SIMULATION_STORE_MAX_POINTS
samples of each series, random values), starts the API alone as `make run` does, then sends
`--requests` concurrent `GET /simulations/{id}?histories=true&max_points=N`, each on its own
connection, while sampling the API process's RSS every 20 ms and probing /health every 0.5 s.
Prints the body size, RSS before / peak / 3 s after, the time for all requests and the slowest /health.
"""

import argparse
import os
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))
import local_service  # noqa: E402
from backend.app import crud  # noqa: E402
from backend.app.core.config import Settings  # noqa: E402
from backend.app.core.db import create_db_engine  # noqa: E402
from backend.app.core.migrate import upgrade  # noqa: E402
from backend.app.jobs import protocol  # noqa: E402
from backend.app.jobs.simulation import Simulation  # noqa: E402
from backend.app.jobs.simulation import store as store_simulation  # noqa: E402
from sqlalchemy.orm import sessionmaker  # noqa: E402
from wheelchair.simulate import SimulationRequest  # noqa: E402


def rss_mb(pid: int) -> float:
    """Resident set size of a process, MB."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError(f"no VmRSS for {pid}")


def make_simulation(url: str, n_points: int) -> str:
    """A finished simulation with histories of n_points samples per series (the series of a real run)."""
    upgrade(url)
    names = SimulationRequest.model_validate({"scenario": {"kind": "step", "duration": 0.05}}).run().histories()
    rng = np.random.default_rng(0)
    histories = {name: rng.normal(size=n_points).tolist() for name in names}
    engine = create_db_engine(url)
    with sessionmaker(bind=engine, expire_on_commit=False)() as session:
        sim = crud.create_job(session, Simulation, request={"scenario": {"kind": "step"}})
        protocol.claim(session, Simulation, sim.id, stale_after=60.0, max_attempts=5)
        protocol.finish(session, Simulation, sim.id, {"summary": {}, "histories": histories}, store_simulation)
    engine.dispose()
    return sim.id


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--requests", type=int, default=100)
    parser.add_argument("--max-points", type=int, default=20_000)
    parser.add_argument("--port", type=int, default=0)
    args = parser.parse_args()
    n_points = Settings(_env_file=None).SIMULATION_STORE_MAX_POINTS
    with tempfile.TemporaryDirectory() as tmp:
        url = os.environ.get("DATABASE_URL") or f"sqlite:///{Path(tmp) / 'service.db'}"
        sim_id = make_simulation(url, n_points)
        proc, api = local_service.start_api(Path(tmp), args.port or local_service.free_port(), DATABASE_URL=url)
        try:
            path = f"{api}/simulations/{sim_id}?histories=true&max_points={args.max_points}"
            first = httpx.get(path, timeout=60)
            assert first.status_code == 200, first.text[:300]
            time.sleep(1.0)
            before = rss_mb(proc.pid)
            samples: list[float] = []
            probes: list[float] = []
            done = threading.Event()

            def sample() -> None:
                while not done.is_set():
                    samples.append(rss_mb(proc.pid))
                    time.sleep(0.02)

            def probe() -> None:
                while not done.is_set():
                    t0 = time.monotonic()
                    try:
                        httpx.get(f"{api}/health/", timeout=10)
                        probes.append(time.monotonic() - t0)
                    except httpx.HTTPError:
                        probes.append(float("inf"))
                    time.sleep(0.5)

            barrier = threading.Barrier(args.requests)

            def read(_: int) -> tuple[int, int]:
                with httpx.Client(timeout=300) as client:
                    barrier.wait()
                    r = client.get(path)
                    return r.status_code, len(r.content)

            watchers = [threading.Thread(target=sample, daemon=True), threading.Thread(target=probe, daemon=True)]
            for w in watchers:
                w.start()
            started = time.monotonic()
            try:
                with ThreadPoolExecutor(args.requests) as pool:
                    results = list(pool.map(read, range(args.requests)))
            finally:
                if proc.poll() is not None:
                    done.set()
                    print((Path(tmp) / "api.log").read_text()[-3000:])
            elapsed = time.monotonic() - started
            time.sleep(3.0)
            done.set()
            for w in watchers:
                w.join()
            after = rss_mb(proc.pid)
            statuses = sorted({status for status, _ in results})
            print(f"{args.requests} concurrent reads of {len(first.content) / 1e6:.1f} MB "
                  f"(max_points={args.max_points}, {len(first.json()['histories'])} series of {n_points} samples), "
                  f"database {url.split(':', 1)[0]}: statuses {statuses}, all done in {elapsed:.1f} s")
            print(f"API RSS: before {before:.0f} MB, peak {max(samples):.0f} MB, 3 s after {after:.0f} MB; "
                  f"slowest /health {max(probes) * 1000:.0f} ms of {len(probes)}")
        finally:
            proc.terminate()
            proc.wait(timeout=20)


if __name__ == "__main__":
    main()
