"""The service bench's third part (issue 21): one study over 1, 2, ... evaluation workers.

For each count n (alternately, `repeats` rounds) it starts n evaluation workers of one process and one
thread each on the broker of this environment (REDIS_URL; the embedded SQLite broker without it), runs the
study in this process with each generation sent to them in n chunks (the runner's ChunkedEvaluation), and
stops them. Per run it prints the wall time, the median per generation of the evaluation's wall time,
of the slowest chunk's time in its worker, and of the overhead (dispatch, transfer, gather: the wall
time beyond the slowest chunk); then the speed-up of each n over one worker, measured in the same
rounds, and the time per generation N machines would take, overhead + (one worker's chunk time) / N.
"""

import os
import statistics
import subprocess
import sys
import time
import uuid
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]

from backend.app.core.config import Settings  # noqa: E402
from backend.app.core.queue import create_celery  # noqa: E402
from backend.app.jobs.optimisation.evaluations import ChunkedEvaluation, evaluation_queue  # noqa: E402
from wheelchair.study import StudySpec, run_study  # noqa: E402


def start_evaluators(n: int, settings: Settings, logs: Path) -> list[subprocess.Popen]:
    """n evaluation workers (`-Q evaluations`, one process, one thread), ready to take chunks."""
    env = os.environ | {"QUEUE_PREFIX": settings.QUEUE_PREFIX, "NUMBA_NUM_THREADS": "1",
                        "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")]))}
    queue, procs = evaluation_queue(settings), []
    for i in range(n):
        log = logs / f"evaluator-{n}-{i}-{uuid.uuid4().hex[:4]}.log"
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "celery", "-A", "worker.celery_app", "worker", "-Q", queue, "-n",
             f"{queue}-{i}-{uuid.uuid4().hex[:6]}@%h", "--concurrency", "1", "--without-gossip", "--without-mingle",
             "--loglevel", "INFO"], cwd=REPO, env=env, stdout=log.open("wb"), stderr=subprocess.STDOUT))
        while "kernels warm" not in log.read_text(errors="replace"):  # its pool process can evaluate
            if procs[-1].poll() is not None:
                raise RuntimeError(f"evaluation worker exited:\n{log.read_text()[-3000:]}")
            time.sleep(0.2)
    return procs


def stop(procs: list[subprocess.Popen]) -> None:
    for proc in procs:
        proc.terminate()
    for proc in procs:
        proc.wait(timeout=60)


def one_run(spec: StudySpec, n: int, settings: Settings, logs: Path) -> dict:
    """The study over n evaluation workers in n chunks: wall time and the per-generation medians."""
    procs = start_evaluators(n, settings, logs)
    try:
        chunked = ChunkedEvaluation(create_celery(settings), settings.model_copy(update={"EVALUATION_CHUNKS": n}),
                                    spec.model_dump_json())
        chunked(np.tile(spec.bounds[0], (n, 1)))  # each worker builds its road tables off the clock
        chunked.times.clear()
        started, cpu = time.perf_counter(), time.process_time()
        run_study(spec, evaluate=chunked)
        wall = time.perf_counter() - started
    finally:
        stop(procs)
    times = chunked.times
    return {"n": n, "wall_s": wall, "study_process_cpu_s": time.process_time() - cpu, "generations": len(times),
            "evaluation_s": statistics.median(t.wall for t in times),
            "slowest_chunk_s": statistics.median(max(t.chunks) for t in times),
            "chunk_total_s": statistics.median(sum(t.chunks) for t in times),
            "overhead_s": statistics.median(t.overhead for t in times), "load_1min": os.getloadavg()[0]}


def bench_evaluators(spec: StudySpec, counts: list[int], repeats: int, logs: Path) -> dict:
    settings = Settings(QUEUE_PREFIX=f"bench-{uuid.uuid4().hex[:6]}-")
    if not settings.broker_url.startswith("redis"):
        print("  (embedded broker: chunks are polled from SQLite, the overhead is its polling)", flush=True)
    runs: dict[int, list[dict]] = {n: [] for n in counts}
    for round_ in range(repeats):
        for n in counts:
            r = one_run(spec, n, settings, logs)
            runs[n].append(r)
            print(f"  round {round_ + 1}, {n} evaluation worker(s): {r['wall_s']:.2f} s wall; per generation "
                  f"(median of {r['generations']}) evaluation {1e3 * r['evaluation_s']:.1f} ms, slowest chunk "
                  f"{1e3 * r['slowest_chunk_s']:.1f} ms, all chunks {1e3 * r['chunk_total_s']:.1f} ms, overhead "
                  f"(dispatch, transfer, gather) {1e3 * r['overhead_s']:.1f} ms; load {r['load_1min']:.2f}", flush=True)
    one = statistics.median(r["wall_s"] for r in runs[counts[0]])
    out = {"runs": runs, "speedup": {}}
    for n in counts[1:]:
        out["speedup"][n] = one / statistics.median(r["wall_s"] for r in runs[n])
        print(f"  speed-up of {n} over {counts[0]} evaluation worker(s): {out['speedup'][n]:.2f}x "
              "(medians of the rounds)", flush=True)
    overhead = statistics.median(r["overhead_s"] for rs in runs.values() for r in rs)
    work = statistics.median(r["chunk_total_s"] for r in runs[counts[0]])
    out["per_generation_s"] = {machines: overhead + work / machines for machines in (1, 2, 4, 8, 16, 32)}
    print(f"  per generation on N machines, overhead {1e3 * overhead:.1f} ms + one worker's chunks "
          f"{1e3 * work:.1f} ms / N: " + ", ".join(f"N={m}: {1e3 * t:.1f} ms" for m, t in out["per_generation_s"].items()),
          flush=True)
    return out
