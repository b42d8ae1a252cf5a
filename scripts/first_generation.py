"""How long a new worker's first study generation takes (issue 12, item 4: no cold first generation).

    python scripts/first_generation.py                 # `make run`'s service on a fresh database
    python scripts/first_generation.py --cold-cache    # first remove numba's on-disk cache of this tree

Starts scripts/run.py (the API and a fresh worker per queue, embedded broker) on a throwaway
SQLite database, waits until the study worker says it is ready and then `--settle` s, submits
a small study and prints, from its progress history, how long its first generation took against
its second (the optimiser's own clock), and how long it waited in the queue.
"""

import argparse
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts"))
import local_service  # noqa: E402

STUDY = {"variables": {"K_s": [10000, 20000], "N_s": [1000, 2500]},
         "scenarios": [{"kind": "random", "road_class": "B", "duration": 2}], "pop_size": 40, "n_gen": 5, "seed": 1}


def wait_for(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.2)
    raise RuntimeError(f"timed out waiting for {what}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--settle", type=float, default=20.0, help="s to wait after the worker is ready")
    parser.add_argument("--cold-cache", action="store_true", help="remove wheelchair/__pycache__/*.nbi|*.nbc first")
    args = parser.parse_args()
    if args.cold_cache:
        for path in (REPO / "wheelchair" / "__pycache__").glob("*.nb[ic]"):
            path.unlink()
    with tempfile.TemporaryDirectory() as tmp:
        started = time.monotonic()
        proc, api = local_service.start(Path(tmp), local_service.free_port())
        log = Path(tmp) / "service.log"
        try:
            wait_for(lambda: any("optimisations@" in line and " ready." in line for line in log.read_text().splitlines()),
                     300, "the study worker")
            ready = time.monotonic() - started
            time.sleep(args.settle)
            job = httpx.post(f"{api}/optimisations/", json=STUDY).json()
            done = wait_for(lambda: (r := httpx.get(f"{api}/optimisations/{job['id']}").json())["status"]
                            in ("succeeded", "failed") and r, 300, "the study")
            history = httpx.get(f"{api}/optimisations/{job['id']}/progress").json()["history"]
            first, second = history[0]["elapsed"], history[1]["elapsed"] - history[0]["elapsed"]
            waited = (datetime.fromisoformat(done["started_at"]) - datetime.fromisoformat(done["created_at"])).total_seconds()
            warm = [line for line in log.read_text().splitlines() if "kernels warm in" in line]
            print(f"worker ready {ready:.1f} s after start; {'; '.join(w.split('] ')[-1] for w in warm) or 'no warm-up logged'}")
            print(f"study {STUDY['pop_size']} x {STUDY['n_gen']} ({done['status']}): first generation {first:.2f} s, "
                  f"second {second:.2f} s; queued {waited:.2f} s before it started")
        finally:
            proc.terminate()
            proc.wait(timeout=30)


if __name__ == "__main__":
    main()
