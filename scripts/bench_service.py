"""Benchmark the service (not a test): submission latency and API-vs-direct study wall time.

    python scripts/bench_service.py --spawn                      # own API + worker (embedded default)
    python scripts/bench_service.py --url http://127.0.0.1:8000  # a running service
    python scripts/bench_service.py --spawn --pop 24 --gen 10    # a quick study instead of 250 x 400
    python scripts/bench_service.py --spawn --preset engineering --skip-submissions

1. Submission latency: `--clients` threads (default 20) each POST `--submissions` small
   optimisations; each job is cancelled while still queued (the worker then skips it) and deleted.
   Prints p50 / p99 / max in ms and the throughput.
2. Study wall time: one study (default the paper's, 250 x 400, all eight variables; `--preset`
   for another) submitted through the API and followed to the end, then the same StudySpec run in
   this process with wheelchair.study.run_study, `--repeats` times alternately, so that both
   paths see the same machine. Prints each pair, the median overhead and where the API's time
   went by the service's own clock: queued (created -> started), the optimiser's time, the
   rest of started -> finished (reading the spec, building the road tables, the front's
   metrics, storing the result), and the client's wait after finished_at (the polling interval). A tiny study through both paths first keeps numba compilation and road
   tabulation out of the timings.
3. With `--evaluators 1,2`: the study over 1, then 2 evaluation workers of one thread each, each
   generation in as many chunks (scripts/bench_evaluators.py): the per-generation overhead
   (dispatch, transfer, gather), the speed-up against one worker, and the figure for N machines.

    REDIS_URL=redis://127.0.0.1:6379/0 python scripts/bench_service.py --skip-submissions --skip-study \
        --evaluators 1,2 --preset engineering --pop 250 --gen 20
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from datetime import datetime
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from wheelchair.presets import PRESETS  # noqa: E402
from wheelchair.study import StudySpec, run_study  # noqa: E402

import local_service  # noqa: E402  (scripts/, beside this file)
from bench_evaluators import bench_evaluators  # noqa: E402


def percentile(values: list[float], q: float) -> float:
    """Nearest-rank percentile."""
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, round(q / 100 * len(ordered)) - 1))]


def bench_submissions(api: str, clients: int, per_client: int) -> dict:
    """POST optimisations from `clients` threads; cancel and delete each afterwards."""
    body = {"name": "bench-submit", "pop_size": 8, "n_gen": 1, "variables": {"K_s": [10000, 20000]}}
    latencies: list[float] = []
    ids: list[str] = []
    lock = threading.Lock()
    errors: list[str] = []
    start_gate = threading.Barrier(clients)

    def client() -> None:
        with httpx.Client(base_url=api, timeout=60) as http:
            start_gate.wait()
            for _ in range(per_client):
                t0 = time.perf_counter()
                r = http.post("/optimisations/", json=body)
                dt = time.perf_counter() - t0
                with lock:
                    if r.status_code == 202:
                        latencies.append(dt)
                        ids.append(r.json()["id"])
                    else:
                        errors.append(f"{r.status_code} {r.text[:200]}")
                if r.status_code == 202:
                    http.post(f"/optimisations/{r.json()['id']}/cancel")

    threads = [threading.Thread(target=client) for _ in range(clients)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.perf_counter() - t0
    with httpx.Client(base_url=api, timeout=60) as http:
        for job_id in ids:
            http.delete(f"/optimisations/{job_id}")
    ms = [v * 1000 for v in latencies]
    return {
        "clients": clients,
        "submissions": len(latencies),
        "errors": len(errors),
        "p50_ms": statistics.median(ms) if ms else None,
        "p99_ms": percentile(ms, 99) if ms else None,
        "max_ms": max(ms) if ms else None,
        "throughput_per_s": len(latencies) / wall if wall else None,
    }


def warm_up(api: str, spec_body: dict) -> None:
    """One tiny study through the API and one here, so neither timing includes JIT compilation."""
    tiny = spec_body | {"name": "bench-warm-up", "pop_size": 4, "n_gen": 1}
    with httpx.Client(base_url=api, timeout=60) as http:
        job = http.post("/optimisations/", json=tiny).json()
        while http.get(f"/optimisations/{job['id']}").json()["status"] not in {"succeeded", "failed", "cancelled"}:
            time.sleep(0.2)
        run_study(StudySpec.from_dict(http.get(f"/optimisations/{job['id']}").json()["spec"]))
        http.delete(f"/optimisations/{job['id']}")


# s between the client's status reads, as the dashboard's event stream reads (SSE_POLL_INTERVAL): the client's
# wall time includes up to this much waiting after the end; the service's own time (created -> finished) does not.
POLL = 0.5


def _seconds(later: str, earlier: str) -> float:
    return (datetime.fromisoformat(later) - datetime.fromisoformat(earlier)).total_seconds()


def api_study(api: str, spec_body: dict, timeout: float) -> dict:
    """Wall time of one study through the API (submit -> succeeded seen), and its parts by the service's clock."""
    with httpx.Client(base_url=api, timeout=60) as http:
        t0 = time.perf_counter()
        job = http.post("/optimisations/", json=spec_body)
        job.raise_for_status()
        job = job.json()
        while True:
            state = http.get(f"/optimisations/{job['id']}").json()
            if state["status"] in {"succeeded", "failed", "cancelled"}:
                break
            if time.perf_counter() - t0 > timeout:
                http.post(f"/optimisations/{job['id']}/cancel")
                raise TimeoutError(f"study not done after {timeout} s")
            time.sleep(POLL)
        wall = time.perf_counter() - t0
        http.delete(f"/optimisations/{job['id']}")
    if state["status"] != "succeeded":
        raise RuntimeError(f"study {state['status']}: {state['error']}")
    in_worker = _seconds(state["finished_at"], state["started_at"])
    return {"wall_s": wall, "service_s": _seconds(state["finished_at"], state["created_at"]),
            "queued_s": _seconds(state["started_at"], state["created_at"]),
            "optimiser_s": state["elapsed"], "setup_and_result_s": in_worker - state["elapsed"],
            "client_s": wall - _seconds(state["finished_at"], state["created_at"]), "n_eval": state["n_eval"],
            "spec": state["spec"]}


def direct_study(spec: StudySpec) -> dict:
    """Wall time of the same study run in this process."""
    t0 = time.perf_counter()
    result = run_study(spec)
    return {"wall_s": time.perf_counter() - t0, "n_eval": result.run.n_eval}


def bench_study(api: str, spec_body: dict, timeout: float, repeats: int) -> dict:
    """`repeats` pairs of the study through the API and directly, alternately; each pair's overhead and the median."""
    pairs = []
    for i in range(repeats):
        via_api = api_study(api, spec_body, timeout)
        direct = direct_study(StudySpec.from_dict(via_api.pop("spec")))
        overhead = 100 * (via_api["wall_s"] - direct["wall_s"]) / direct["wall_s"]
        service = 100 * (via_api["service_s"] - direct["wall_s"]) / direct["wall_s"]
        pairs.append({"api": via_api, "direct": direct, "overhead_pct": overhead, "service_overhead_pct": service,
                      "load_1min": os.getloadavg()[0]})
        print(f"  pair {i + 1}: API {via_api['wall_s']:.2f} s, the service's own {via_api['service_s']:.2f} s (queued {via_api['queued_s']:.2f}, optimiser "
              f"{via_api['optimiser_s']:.2f}, set-up and result {via_api['setup_and_result_s']:.2f}, client wait "
              f"{via_api['client_s']:.2f}), "
              f"direct {direct['wall_s']:.2f} s: {overhead:+.1f} % ({service:+.1f} % by the service's clock), "
              f"load {pairs[-1]['load_1min']:.2f}", flush=True)
    return {"pop_size": spec_body["pop_size"], "n_gen": spec_body["n_gen"], "pairs": pairs,
            "median_overhead_pct": statistics.median(p["overhead_pct"] for p in pairs),
            "median_service_overhead_pct": statistics.median(p["service_overhead_pct"] for p in pairs),
            "median_api_wall_s": statistics.median(p["api"]["wall_s"] for p in pairs),
            "median_direct_wall_s": statistics.median(p["direct"]["wall_s"] for p in pairs),
            # the least disturbed run of each path: on a shared machine a pair can straddle another job's burst
            "best_api_wall_s": min(p["api"]["wall_s"] for p in pairs),
            "best_service_s": min(p["api"]["service_s"] for p in pairs),
            "best_direct_wall_s": min(p["direct"]["wall_s"] for p in pairs)}


def study_body(args) -> dict:
    """The study of --preset (default the paper's) at --pop x --gen, its scenarios --duration long if given."""
    base = PRESETS[args.preset].to_dict() if args.preset else {}
    body = base | {"name": "bench-study", "pop_size": args.pop, "n_gen": args.gen, "seed": 1}
    if args.duration is not None:
        scenarios = base.get("scenarios") or [{"kind": "random"}]
        body["scenarios"] = [s | {"duration": args.duration} for s in scenarios]
    return body


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--url", default="http://127.0.0.1:8000", help="service root (ignored with --spawn)")
    parser.add_argument("--spawn", action="store_true", help="start an API + worker for the benchmark")
    parser.add_argument("--port", type=int, default=0, help="port for --spawn (default: a free one)")
    parser.add_argument("--clients", type=int, default=20)
    parser.add_argument("--submissions", type=int, default=10, help="per client")
    parser.add_argument("--pop", type=int, default=250)
    parser.add_argument("--gen", type=int, default=400)
    parser.add_argument("--duration", type=float, default=None, help="scenario duration, s (default: scenario's)")
    parser.add_argument("--preset", choices=list(PRESETS), help="study of this preset (default: the paper's study, "
                        "its random road 5 s unless --duration) at --pop x --gen")
    parser.add_argument("--repeats", type=int, default=3, help="pairs of API and direct runs (default 3)")
    parser.add_argument("--skip-study", action="store_true")
    parser.add_argument("--skip-submissions", action="store_true")
    parser.add_argument("--timeout", type=float, default=7 * 24 * 3600)
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument("--evaluators", type=lambda text: [int(n) for n in text.split(",")], default=None,
                        metavar="1,2", help="also the study over this many evaluation workers (the first is the reference)")
    args = parser.parse_args()

    procs: list[subprocess.Popen] = []
    tmp = Path(tempfile.mkdtemp(prefix="bench-service-"))
    api = f"{args.url.rstrip('/')}/api/v1"
    if args.spawn:
        # the latency test queues clients x submissions studies at once: lift the per-key cap for it
        proc, api = local_service.start(tmp, args.port or local_service.free_port(),
                                        MAX_ACTIVE_STUDIES_PER_KEY="100000")
        procs = [proc]
    figures: dict = {"api": api}
    try:
        print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} (1 min)", flush=True)
        if not args.skip_submissions:
            print(f"submission latency: {args.clients} clients x {args.submissions} submissions", flush=True)
            sub = figures["submission"] = bench_submissions(api, args.clients, args.submissions)
            print(f"  p50 {sub['p50_ms']:.1f} ms, p99 {sub['p99_ms']:.1f} ms, max {sub['max_ms']:.1f} ms, "
                  f"{sub['throughput_per_s']:.1f} submissions/s, {sub['errors']} errors", flush=True)
        if not args.skip_study:
            body = study_body(args)
            print(f"study {args.preset or 'paper'} {args.pop} x {args.gen}: {args.repeats} pairs through the API, then "
                  "directly (after a warm-up)", flush=True)
            warm_up(api, body)
            st = figures["study"] = bench_study(api, body, args.timeout, args.repeats)
            print(f"  median: API {st['median_api_wall_s']:.2f} s, direct {st['median_direct_wall_s']:.2f} s, "
                  f"overhead {st['median_overhead_pct']:+.1f} %, by the service's clock {st['median_service_overhead_pct']:+.1f} % "
                  "(medians of the pairs')", flush=True)
            print(f"  best of each: API {st['best_api_wall_s']:.2f} s (the service's own {st['best_service_s']:.2f} s), "
                  f"direct {st['best_direct_wall_s']:.2f} s: "
                  f"{100 * (st['best_api_wall_s'] / st['best_direct_wall_s'] - 1):+.1f} % "
                  f"({100 * (st['best_service_s'] / st['best_direct_wall_s'] - 1):+.1f} % by the service's clock)",
                  flush=True)
        if args.evaluators:
            body = {k: v for k, v in study_body(args).items() if k != "name"}
            print(f"study {args.preset or 'paper'} {args.pop} x {args.gen} over {args.evaluators} evaluation workers, "
                  f"{args.repeats} rounds", flush=True)
            figures["evaluators"] = bench_evaluators(StudySpec.from_dict(body), args.evaluators, args.repeats, tmp)
    finally:
        for proc in procs:
            proc.terminate()
            proc.wait(timeout=30)
    print(json.dumps(figures, indent=1))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(figures, indent=1))


if __name__ == "__main__":
    main()
