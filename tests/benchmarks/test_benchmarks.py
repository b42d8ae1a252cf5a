"""`make bench` (`python -m benchmarks`) still imports what it measures: the science's kernel and the baseline's."""
import subprocess
import sys
from pathlib import Path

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
