"""An earlier commit's science package, run as it was: the bench's figures against main before issue 21's
kernel work.

The baseline is commit BEFORE's own `wheelchair` package (extracted once by `git archive` into
.bench/COMMIT), in a process of its own, so that nothing made faster since (the kernel, the static solvers,
the start states, the study's bookkeeping) also speeds up the figure it is compared with. Its dependencies
are today's: the lock file has not changed since.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BEFORE = "0f4f332"  # main when issue 21's kernel work began (2026-12-24)

# The evaluator of BEFORE on the paper road (its StudySpec's one scenario), over the designs of argv[1]: each
# request on stdin (JSON) is one timed evaluation, answered on stdout; with "save", its metrics go to that file.
SERVER = """
import json, sys, time
import numba, numpy as np
from wheelchair.batch import BatchEvaluator
from wheelchair.study import StudyProblem, StudySpec

problem = StudyProblem(StudySpec())
scenario = problem.spec.scenarios[0]
evaluator = BatchEvaluator(scenario.excitation(), scenario.run_time)
P = problem.parameter_vectors(np.load(sys.argv[1]))
evaluator.evaluate(P[:2], weighted=True)  # compile, or load from numba's cache
for line in sys.stdin:
    request = json.loads(line)
    numba.set_num_threads(request["threads"])
    wall, cpu = time.perf_counter(), time.process_time()
    result = evaluator.evaluate(P, weighted=request["weighted"])
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    if request.get("save"):
        np.save(request["save"], result.matrix(request["names"]))
    print(json.dumps({"wall": wall, "cpu": cpu}), flush=True)
"""


def tree(commit: str = BEFORE) -> Path:
    """.bench/COMMIT, holding that commit's wheelchair package (extracted on first use)."""
    path = ROOT / ".bench" / commit
    if not (path / "wheelchair").is_dir():
        partial = path.with_name(commit + ".partial")
        shutil.rmtree(partial, ignore_errors=True)
        partial.mkdir(parents=True)
        try:
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit, "wheelchair"], capture_output=True,
                                     check=True).stdout
        except (OSError, subprocess.CalledProcessError) as error:
            raise RuntimeError(f"the bench's baseline needs commit {commit} of this git checkout: {error}") from None
        subprocess.run(["tar", "-x", "-C", str(partial)], input=archive, check=True)
        partial.rename(path)
    return path


def environment(commit: str = BEFORE) -> dict[str, str]:
    """The environment of a process running `commit`'s package: it first on the path, and OpenMP's waiting left
    to the commit (batch.py chose PASSIVE only during issue 21)."""
    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    return env | {"PYTHONPATH": str(tree(commit))}


def command(argv: list[str], commit: str = BEFORE) -> tuple[list[str], dict[str, str], Path]:
    """(argv, env, cwd) of `python -m wheelchair ARGV` as `commit` runs it."""
    return [sys.executable, "-m", "wheelchair", *argv], environment(commit), tree(commit)


class FrozenEvaluator:
    """`commit`'s BatchEvaluator on the paper road over the designs X (n, 8 design variables), in a process of
    its own, alive until `close`: each `timed` call is one evaluation, timed inside that process."""

    def __init__(self, X: np.ndarray, commit: str = BEFORE):
        self._dir = tempfile.TemporaryDirectory(prefix="frozen-")
        designs = Path(self._dir.name) / "designs.npy"
        np.save(designs, X)
        self.commit = commit
        self._process = subprocess.Popen([sys.executable, "-c", SERVER, str(designs)], cwd=tree(commit),
                                         env=environment(commit), stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                         text=True)

    def _ask(self, **request) -> dict:
        assert self._process.stdin and self._process.stdout
        self._process.stdin.write(json.dumps(request) + "\n")
        self._process.stdin.flush()
        answer = self._process.stdout.readline()
        if not answer:
            raise RuntimeError(f"the evaluator of commit {self.commit} stopped (exit {self._process.wait()}); its "
                               "error is above")
        return json.loads(answer)

    def timed(self, weighted: bool, threads: int) -> tuple[float, float]:
        """(wall, CPU) seconds of one evaluation of every design on `threads` threads."""
        answer = self._ask(weighted=weighted, threads=threads)
        return answer["wall"], answer["cpu"]

    def metrics(self, names: tuple[str, ...], threads: int) -> np.ndarray:
        """(n, len(names)): the named metrics of every design, every metric computed."""
        path = Path(self._dir.name) / "metrics.npy"
        self._ask(weighted=True, threads=threads, save=str(path), names=list(names))
        return np.load(path)

    def close(self) -> None:
        if self._process.stdin:
            self._process.stdin.close()
        self._process.wait()
        self._dir.cleanup()

    def __enter__(self) -> FrozenEvaluator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
