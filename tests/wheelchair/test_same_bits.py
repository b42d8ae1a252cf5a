"""A design's metrics are the same bits whatever the split (issue 21 item 1): whatever batch it is
evaluated in (its place, the other lanes of its block, the batch's size), on any number of threads,
in any process: one that compiled the kernel, one that loaded it from numba's cache, one that
compiled it for another CPU. A study's evaluations can then be spread over workers. In either precision of
the kernel (the single-precision twins are compiled and cached alike)."""
import json
import os
import subprocess
import sys

import numba
import numpy as np
import pytest

from wheelchair.batch import LANES
from wheelchair.study import StudyProblem, StudySpec

# Ten short scenarios (a mean over ten or more is where numpy's pairwise sum would have rounded a lone
# design differently), roads and shocks, two RK4 steps, a road rough enough for some designs to diverge.
SPEC = StudySpec.model_validate({
    "scenarios": [{"kind": "random", "duration": 0.6, "road_seed": seed} for seed in range(5)]
    + [{"kind": "random", "duration": 0.8, "road_class": "G"}, {"kind": "step", "duration": 0.5},
       {"kind": "bump", "duration": 0.5, "user_mass_kg": 80}, {"kind": "road_bump", "duration": 0.5},
       {"kind": "curb", "duration": 0.5}],
    "objectives": ["f1w:mean", "f2d:max", "travel_rms:mean"],
    "constraints": ["liftoff_f:mean<=0.02", "travel_peak<=0.025"]})
N_DESIGNS = 2 * LANES + 5  # two whole blocks and a partial one
SPECS = {"double": SPEC, "single": SPEC.model_copy(update={"precision": "single"})}


def designs(n: int = N_DESIGNS, seed: int = 0) -> np.ndarray:
    low, high = SPEC.bounds
    return low + np.random.default_rng(seed).random((n, len(low))) * (high - low)


def every_value(problem: StudyProblem, X: np.ndarray) -> np.ndarray:
    """(n, every metric in every scenario, then F and G): all a study reads of each design."""
    metrics = problem.every_metric(X)
    F, G = problem.evaluate(X)
    return np.hstack([np.vstack([metrics[name] for name in sorted(metrics)]).T, F, G])


@pytest.fixture(scope="module", params=list(SPECS))
def precision(request):
    return request.param


@pytest.fixture(scope="module")
def problem(precision):
    return StudyProblem(SPECS[precision])


@pytest.fixture(scope="module")
def together(problem):
    values = every_value(problem, designs())
    assert 0 < np.isnan(values).mean() < 0.1  # a few designs diverged on the rough road
    return values


def same_bits(a, b) -> bool:
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def test_a_design_alone_is_the_same_as_in_its_batch(problem, together):
    X = designs()
    alone = np.vstack([every_value(problem, X[i:i + 1]) for i in range(len(X))])
    assert same_bits(alone, together)


def test_nor_do_its_place_its_block_s_other_lanes_or_the_batch_s_size_matter(problem, together):
    X, order = designs(), np.random.default_rng(1).permutation(N_DESIGNS)
    shuffled = np.empty_like(together)
    shuffled[order] = every_value(problem, X[order])  # every design in another lane, most in another block
    assert same_bits(shuffled, together)
    for size in (5, LANES, LANES + 1):  # chunks: each a partial block, a whole one, a whole one and one lane
        chunks = np.vstack([every_value(problem, X[i:i + size]) for i in range(0, N_DESIGNS, size)])
        assert same_bits(chunks, together)
    others = designs(3 * LANES, seed=2)  # each design among strangers, in the last lane of a full block
    mixed = every_value(problem, np.vstack([others[:LANES - 1], X[:1], others[LANES:]]))
    assert same_bits(mixed[LANES - 1], together[0])


def test_nor_does_the_thread_count(problem, together):
    threads = numba.get_num_threads()
    if threads < 2:
        pytest.skip("one thread only: nothing to compare one thread with")
    try:
        numba.set_num_threads(1)
        one = every_value(problem, designs())
    finally:
        numba.set_num_threads(threads)
    assert same_bits(one, together)


CHILD = """
import json, sys
import numba
from wheelchair.study import StudyProblem, StudySpec
sys.path.insert(0, {tests!r})
from test_same_bits import SPECS, designs, every_value
values = every_value(StudyProblem(SPECS[{precision!r}]), designs())
json.dump({{"threads": numba.get_num_threads(), "values": values.tobytes().hex()}}, sys.stdout)
"""


def start_process(cache, precision, **env) -> tuple[subprocess.Popen, dict]:
    """A new Python process computing every_value of designs() in `precision`, numba's cache at `cache`, `env`
    added."""
    child = CHILD.format(tests=os.path.dirname(__file__), precision=precision)
    environment = os.environ | {"NUMBA_CACHE_DIR": str(cache)} | env
    return subprocess.Popen([sys.executable, "-c", child], env=environment, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True), env


def values_of(started: tuple[subprocess.Popen, dict]) -> np.ndarray:
    process, env = started
    out, err = process.communicate(timeout=900)
    assert process.returncode == 0, err[-3000:]
    result = json.loads(out)
    assert result["threads"] == int(env.get("NUMBA_NUM_THREADS", numba.config.NUMBA_NUM_THREADS))
    return np.frombuffer(bytes.fromhex(result["values"])).reshape(N_DESIGNS, -1)


def test_nor_does_the_process_compiled_loaded_from_the_cache_or_for_another_cpu(tmp_path, precision, together):
    """Before issue 21 a process that loaded the kernel from numba's cache ran another machine-code copy of
    it than one that compiled it, and they differed at 1e-14 (batch.FASTMATH)."""
    # two compilations at once: for this CPU on one thread (it writes the cache), for x86-64 without AVX or FMA
    compiling = start_process(tmp_path / "cache", precision, NUMBA_NUM_THREADS="1")
    generic = start_process(tmp_path / "generic", precision, NUMBA_CPU_NAME="generic")
    compiled = values_of(compiling)
    kernel = "_integrate_rows_single" if precision == "single" else "_integrate_rows"
    assert list((tmp_path / "cache").rglob(f"*{kernel}-*.nbc"))
    cached = values_of(start_process(tmp_path / "cache", precision, NUMBA_NUM_THREADS="2"))
    for values in (compiled, cached, values_of(generic)):
        assert same_bits(values, together)
