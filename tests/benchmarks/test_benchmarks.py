"""`make bench` (`python -m benchmarks`) still imports what it measures: the science's kernel and the baseline's."""
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def bench(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "benchmarks", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)


def test_the_bench_loads_with_its_baseline_kernel():
    done = bench("--help")
    assert done.returncode == 0, done.stderr
    assert "--only {kernel,startup,study}" in done.stdout


def test_a_bad_count_exits_2_naming_the_flag():
    done = bench("--designs", "0")
    assert done.returncode == 2
    assert "--designs: must be >= 1" in done.stderr


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity") or len(os.sched_getaffinity(0)) < 2,
                    reason="needs CPU affinity and two CPUs")
def test_one_thread_pairs_share_one_cpu_and_every_thread_gets_its_cpus_back():
    from benchmarks.bench import _one_cpu

    cpus = os.sched_getaffinity(0)
    started, release = threading.Event(), threading.Event()
    with _one_cpu(True):
        assert os.sched_getaffinity(0) == {min(cpus)}
        worker = threading.Thread(target=lambda: (started.set(), release.wait()))  # as OpenMP's pool, started pinned
        worker.start()
        started.wait()
        assert os.sched_getaffinity(worker.native_id) == {min(cpus)}
    try:
        assert os.sched_getaffinity(0) == cpus and os.sched_getaffinity(worker.native_id) == cpus
    finally:
        release.set()
        worker.join()
    with _one_cpu(False):
        assert os.sched_getaffinity(0) == cpus
