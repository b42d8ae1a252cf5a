"""`make bench` (`python -m benchmarks`): the figures behind docs/performance.md.

Measures, in one run on this machine: designs per second of the accurate
simulator (solve_ivp, rtol 1e-9); the batched evaluator's throughput in
design-seconds per second beside the pre-issue-12 kernel's (baseline.py),
their ratio and the nanoseconds per RK4 stage per design on one core, each as
the median and spread of three paired runs; every metric, in both precisions,
against main before issue 21's kernel work (frozen.py: that commit's own code, in
a process of its own), on one and on all threads; the largest relative difference of
both from the accurate simulator over random designs inside the paper's bounds;
the kernel's first-call compile time and its load time from numba's cache; the
command line's start (`optimise --help` and a 4 x 1 study, each a fresh process);
and studies of the paper's scale (population 250, 400 generations) run by the
command line as a user runs them: the paper preset with the SIMD kernel in both
precisions, with the pre-issue-12 one and by main before issue 21 (its own command
line), alternately, and the engineering preset. Figures, not
assertions: the machines are shared and noisy, so each part prints the load
average, and ratios come from runs made side by side.
"""
from __future__ import annotations

import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager, suppress
from pathlib import Path

import numba
import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.indicators.hv import HV
from pymoo.problems import get_problem

from wheelchair import batch, model, pitch_model
from wheelchair.batch import BatchEvaluator
from wheelchair.fields import PRECISIONS
from wheelchair.ga import GASettings
from wheelchair.presets import ENGINEERING, PAPER
from wheelchair.optimise import ScaledProblem, optimise
from wheelchair.parameters import Parameters
from wheelchair.simulate import simulate
from wheelchair.study import DESIGN_VARIABLES, StudyProblem, StudySpec

from . import baseline
from .baseline import BaselineEvaluator
from .frozen import BEFORE, FrozenEvaluator, command

PARTS = ("kernel", "startup", "study")  # --only
ROOT = Path(__file__).resolve().parents[1]  # the fresh processes import `benchmarks` from here

OBJECTIVES = ("f1", "f2", "f3")
REPEATS = 3  # paired runs of old and new kernel; the median and the spread are printed
# s before each timed evaluation of a pair: commit BEFORE's idle OpenMP threads spin for some ms after its
# evaluation (libgomp's default wait), which on two threads took a core from today's next one (10.6 against
# 7.1 ms alone, 6.7-8.2 after 10-100 ms)
SETTLE = 0.05
STARTUP_RUNS = 7  # fresh processes per start-up figure
# `python -m wheelchair ARGV` in a fresh process; with "old" first, its studies run the pre-issue-12
# kernel (the study's evaluator swapped for baseline's), so that both kernels run the same command.
CLI_WITH_OLD_KERNEL = """
import sys
from benchmarks import baseline
from wheelchair import study
from wheelchair.__main__ import main
study.case_evaluator = baseline.BaselineCases
sys.exit(main(sys.argv[1:]))
"""
KERNEL_NAMES = {"old": "pre-issue-12", "before": f"main before issue 21's kernel work ({BEFORE})", "single": "SIMD, single precision",
                "new": "SIMD"}  # new last: its front is printed
KERNEL_FLAGS = {"single": ["--precision", "single"]}  # the CLI's flags of a kernel that is an option of today's


def random_designs(n: int, seed: int = 0) -> np.ndarray:
    """n rows of the eight design variables, uniform inside the paper's bounds."""
    low, high = np.array([b[1:] for b in DESIGN_VARIABLES.values()]).T
    return np.random.default_rng(seed).uniform(low, high, (n, len(low)))


def _paper_population(n: int, seed: int = 0):
    problem = StudyProblem(StudySpec())
    scenario = problem.spec.scenarios[0]
    return problem.parameter_vectors(random_designs(n, seed)), scenario.excitation(), scenario.run_time


def accuracy(n_designs: int) -> dict:
    """Accurate vs both batched kernels on the same designs: throughput and largest relative differences."""
    P, excitation, duration = _paper_population(n_designs)
    start = time.perf_counter()
    runs = [simulate(params, excitation, duration) for params in map(Parameters.from_array, P)]
    accurate_rate = n_designs / (time.perf_counter() - start)
    accurate = np.array([[run.objectives[k] for k in (*OBJECTIVES, "f1w")] for run in runs])
    kernels = {"old": BaselineEvaluator(excitation, duration), "new": BatchEvaluator(excitation, duration),
               "single": BatchEvaluator(excitation, duration, precision="single")}
    fast = {name: k.evaluate(P, weighted=True).matrix((*OBJECTIVES, "f1w")) for name, k in kernels.items()}
    return {"accurate_rate": accurate_rate} | {name: np.max(np.abs(v / accurate - 1), axis=0) for name, v in fast.items()}


def _timed(evaluator, P, weighted: bool) -> tuple[float, float]:
    """(wall, CPU) seconds of one evaluation."""
    wall, cpu = time.perf_counter(), time.process_time()
    evaluator.evaluate(P, weighted=weighted)
    return time.perf_counter() - wall, time.process_time() - cpu


class InProcess:
    """An evaluator of this process over the rows P, timed as a FrozenEvaluator is."""

    def __init__(self, evaluator, P: np.ndarray):
        self.evaluator, self.P = evaluator, P
        evaluator.evaluate(P[:2], weighted=True)  # compile, or load from the cache

    def timed(self, weighted: bool, threads: int) -> tuple[float, float]:
        numba.set_num_threads(threads)
        return _timed(self.evaluator, self.P, weighted)

    def close(self) -> None:
        pass


def throughput(pop_size: int = 250, threads: int | None = None, weighted: bool = False, pairs: int = 5,
               old: str = "baseline", precision: str = "double") -> dict:
    """Seconds per population of both evaluators on `threads` threads (default all): REPEATS runs,
    each the median of `pairs` evaluations alternating old and new, so that both see the same machine.
    `old`: "baseline", the pre-issue-12 kernel in this process, or "before", commit frozen.BEFORE in its own
    (with "before", the result's "difference" is the largest relative one of its metrics from the new kernel's);
    `precision`: the new kernel's."""
    n_threads = threads or numba.get_num_threads()
    with _one_cpu(n_threads == 1):
        return _throughput(pop_size, n_threads, weighted, pairs, old, precision)


@contextmanager
def _one_cpu(pin: bool):
    """With `pin`, this thread and the processes it starts run on one CPU: a one-thread pair's two evaluators
    then share one vCPU. Unpinned, they may run on two whose speeds differ: on a 2-vCPU Zen 5 VM, one run gave
    17.5 against 12.5 ms (1.4×) where pinned runs on either vCPU gave 1.69-2.00×."""
    cpus = os.sched_getaffinity(0) if pin and hasattr(os, "sched_setaffinity") else None
    if cpus:
        os.sched_setaffinity(0, {min(cpus)})
    try:
        yield
    finally:
        if cpus:  # every thread: the OpenMP pool's, if started while pinned, are pinned too
            for task in os.listdir("/proc/self/task"):
                with suppress(ProcessLookupError):  # a thread that ended since
                    os.sched_setaffinity(int(task), cpus)


def _throughput(pop_size: int, n_threads: int, weighted: bool, pairs: int, old: str, precision: str) -> dict:
    X = random_designs(pop_size)
    P, excitation, duration = _paper_population(pop_size)
    new = BatchEvaluator(excitation, duration, precision=precision)
    frozen = FrozenEvaluator(X) if old == "before" else None
    kernels = {"old": frozen or InProcess(BaselineEvaluator(excitation, duration), P), "new": InProcess(new, P)}
    before = numba.get_num_threads()
    result: dict = {"design_seconds": pop_size * duration, "stages": pop_size * new.n_steps * 4}
    try:
        wall: dict[str, list[float]] = {name: [] for name in kernels}
        cpu: dict[str, list[float]] = {name: [] for name in kernels}
        for _ in range(REPEATS):
            runs: dict[str, list[tuple[float, float]]] = {name: [] for name in kernels}
            for _ in range(pairs):
                for name, evaluator in kernels.items():
                    time.sleep(SETTLE)
                    runs[name].append(evaluator.timed(weighted, n_threads))
            for name, times in runs.items():
                wall[name].append(np.median([w for w, _ in times]))
                cpu[name].append(np.median([c for _, c in times]))
        if frozen:
            names = tuple(new.evaluate(P[:1], weighted=True).F)
            theirs, ours = frozen.metrics(names, n_threads), new.evaluate(P, weighted=True).matrix(names)
            with np.errstate(invalid="ignore", divide="ignore"):  # 0 / 0 where a metric is zero in both
                worst = np.nanmax(np.where(theirs == ours, 0.0, np.abs(theirs / ours - 1)), axis=0)
            result["difference"] = (float(worst.max()), names[int(np.argmax(worst))])
    finally:
        numba.set_num_threads(before)
        for evaluator in kernels.values():
            evaluator.close()
    return result | {"wall": {k: np.array(v) for k, v in wall.items()}, "cpu": {k: np.array(v) for k, v in cpu.items()}}


def models_throughput(pop_size: int = 250, pairs: int = 5) -> dict[str, np.ndarray]:
    """Wall seconds per design-second of the SIMD kernel on the paper model and on the pitch model (MODEL.md §12),
    the same designs on the paper road with every metric: REPEATS runs, each the median of `pairs` evaluations
    alternating the two models, so that both see the same machine."""
    P, excitation, duration = _paper_population(pop_size)
    rows = {"paper": P, "pitch": np.array([pitch_model.vector(Parameters.from_array(p)) for p in P])}
    kernels = {name: BatchEvaluator(excitation, duration, model_name=name) for name in rows}
    for name, evaluator in kernels.items():
        evaluator.evaluate(rows[name][:2], weighted=True)  # compile, or load from the cache
    out: dict[str, list[float]] = {name: [] for name in kernels}
    for _ in range(REPEATS):
        runs: dict[str, list[float]] = {name: [] for name in kernels}
        for _ in range(pairs):
            for name, evaluator in kernels.items():
                runs[name].append(_timed(evaluator, rows[name], True)[0] / (pop_size * duration))
        for name, times in runs.items():
            out[name].append(float(np.median(times)))
    return {name: np.array(v) for name, v in out.items()}


def compile_times() -> tuple[float, float]:
    """warm_up() in a fresh process with an empty numba cache (compiles), then again (loads the cache)."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        code = "from wheelchair import batch; print(batch.warm_up())"
        cold, cached = (float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                             check=True).stdout.split()[-1]) for _ in range(2))
        return cold, cached


def numpy_rk4(evaluator: BatchEvaluator, P: np.ndarray) -> np.ndarray:
    """The alternative to the numba kernel: the same RK4, vectorised over designs with numpy.

    Kept only to measure the choice made in batch.py; returns f1, f2, f3 per design.
    """
    table, p, dt = evaluator.table, P.T, evaluator.dt
    lookup = baseline._lookup_many

    def rates(s, t):
        z, gam, phi, zd, gd, pd = s
        x_f = table.speed * t
        u_f = lookup(table.front, table.x0, table.dx, np.full_like(z, x_f))
        u_r = lookup(table.rear, table.x0, table.dx, x_f - table.follow * model.wheelbase(gam, p))
        _, (zdd, gdd, _, pdd), (F_zf, F_zr, _, _), length, _ = model.response(
            z, gam, 0.0, phi, zd, gd, 0.0, pd, u_f, u_r, p)
        return np.array([zd, gd, pd, zdd, gdd, pdd]), np.array([zdd**2, F_zf**2, F_zr**2, (length - p[model.L0])**2])

    s, q = batch.start_states(P, [table]).T, np.zeros((4, len(P)))
    for k in range(evaluator.n_steps):
        t = k * dt
        r1, g1 = rates(s, t)
        r2, g2 = rates(s + 0.5 * dt * r1, t + 0.5 * dt)
        r3, g3 = rates(s + 0.5 * dt * r2, t + 0.5 * dt)
        r4, g4 = rates(s + dt * r3, t + dt)
        s = s + dt / 6 * (r1 + 2 * r2 + 2 * r3 + r4)
        q = q + dt / 6 * (g1 + 2 * g2 + 2 * g3 + g4)
    ms = q / (evaluator.n_steps * dt)
    return np.stack([np.sqrt(ms[0]), np.sqrt(0.36 * ms[1] + 0.16 * ms[2]), np.sqrt(ms[3])], axis=1)


def kernel_choice(pop_size: int = 250) -> tuple[float, float]:
    """Seconds per population for the numba kernel and for numpy_rk4, one thread each."""
    P, excitation, duration = _paper_population(pop_size)
    evaluator = BatchEvaluator(excitation, duration)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        evaluator.evaluate(P[:2])
        start = time.perf_counter()
        fast = evaluator.evaluate(P).matrix(OBJECTIVES)
        compiled = time.perf_counter() - start
        start = time.perf_counter()
        slow = numpy_rk4(evaluator, P)
        vectorised = time.perf_counter() - start
    finally:
        numba.set_num_threads(threads)
    assert np.allclose(fast, slow, rtol=1e-9), "the two kernels must compute the same thing"
    return compiled, vectorised


def equilibrium_step(pop_size: int = 250, repeats: int = 15, model_name: str = "paper"
                     ) -> tuple[np.ndarray, np.ndarray]:
    """CPU seconds, one thread, of a population's static equilibria in the kernel's evaluation (the level-ground
    references and the start on the road table: model.equilibria or pitch_model.equilibria) and of its whole
    evaluation, alternately."""
    P, excitation, duration = _paper_population(pop_size)
    if model_name == "pitch":
        P = np.array([pitch_model.vector(Parameters.from_array(p)) for p in P])
    evaluator = BatchEvaluator(excitation, duration, model_name=model_name)
    table = evaluator.table
    if model_name == "pitch":
        def equilibria():
            return batch.pitch_references(P), batch.pitch_start(P, [table], 0)
    else:
        def equilibria():
            return batch.static_references(P), batch.start_states(P, [table])
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        evaluator.evaluate(P[:2])
        rest, whole = [], []
        for _ in range(repeats):
            start = time.process_time()
            equilibria()
            rest.append(time.process_time() - start)
            start = time.process_time()
            evaluator.evaluate(P)
            whole.append(time.process_time() - start)
    finally:
        numba.set_num_threads(threads)
    return np.array(rest), np.array(whole)


def nsga2_bookkeeping(pop_size: int = 250, n_gen: int = 80, repeats: int = 3) -> str:
    """ms per generation of the optimiser itself, pymoo's stock NSGA2 against optimise's ArrayNSGA2.

    The objective is DTLZ2 (8 variables, 3 objectives, vectorised; its own time is
    measured and subtracted). "Before" steps pymoo's NSGA2 and reads the front and its
    hypervolume each generation, as optimise did until ArrayNSGA2; "after" is optimise.
    The two are interleaved, best of `repeats`, and must give the identical front.
    CPU time of this process (one thread), which other load on a shared machine
    disturbs less than wall time.
    """
    dtlz2 = get_problem("dtlz2", n_var=8, n_obj=3)

    def before():
        algorithm = NSGA2(pop_size=pop_size)
        algorithm.setup(ScaledProblem(dtlz2.evaluate, dtlz2.xl, dtlz2.xu, 3), termination=("n_gen", n_gen), seed=1)
        ref_point = None
        while algorithm.has_next():
            algorithm.next()
            front = algorithm.opt[algorithm.opt.get("feas")]
            front.get("X")  # read as optimise did, for progress
            F = front.get("F")
            ref_point = 1.1 * F.max(axis=0) + 1e-9 if ref_point is None else ref_point
            HV(ref_point=ref_point)(F)
        return F

    def after():
        settings = GASettings(pop_size=pop_size, n_gen=n_gen, seed=1)
        return optimise(ScaledProblem(dtlz2.evaluate, dtlz2.xl, dtlz2.xu, 3), settings).F

    best: dict[str, float] = {}
    fronts: dict[str, np.ndarray] = {}
    for _ in range(repeats):
        for name, run in (("before", before), ("after", after)):
            start = time.process_time()
            fronts[name] = run()
            best[name] = min(best.get(name, np.inf), (time.process_time() - start) / n_gen)
    X = np.random.default_rng(0).random((pop_size, 8))
    start = time.process_time()
    for _ in range(200):
        dtlz2.evaluate(X)
    objective = (time.process_time() - start) / 200
    old, new = best["before"] - objective, best["after"] - objective
    same = np.array_equal(fronts["before"], fronts["after"])
    return (f"NSGA-II bookkeeping per generation of {pop_size} (DTLZ2 objective, {objective * 1e3:.2f} ms, "
            f"subtracted; CPU): pymoo's NSGA2 {old * 1e3:.1f} ms, optimise (ArrayNSGA2) {new * 1e3:.1f} ms "
            f"({old / new:.1f}x less); same front: {same}")


def _spread(values, scale=1.0, digits=0) -> str:
    v = np.asarray(values) * scale
    return f"{np.median(v):,.{digits}f} [{v.min():,.{digits}f}-{v.max():,.{digits}f}]"


def print_throughput(label: str, t: dict, per_stage: bool = False,
                     old: str = "pre-issue-12 kernel (scalar, one design per thread)",
                     new: str = f"SIMD kernel ({batch.LANES} lanes per block)") -> None:
    rate = {name: t["design_seconds"] / t["wall"][name] for name in ("old", "new")}
    print(f"{label}: design-seconds per second, median [min-max] of {REPEATS} runs")
    print(f"  {old}: {_spread(rate['old'])}")
    print(f"  {new}: {_spread(rate['new'])}")
    print(f"  ratio new / old: {_spread(rate['new'] / rate['old'], digits=2)}")
    if per_stage:  # CPU time, which other jobs on the machine do not inflate
        print(f"  CPU ns per RK4 stage per design: old {_spread(t['cpu']['old'] / t['stages'], 1e9, 1)}, "
              f"new {_spread(t['cpu']['new'] / t['stages'], 1e9, 1)}")


def kernel(n_designs: int = 50, pop_size: int = 250) -> None:
    """The kernel's figures: compile and cache load, throughput of both kernels, accuracy, bookkeeping."""
    cold, cached = compile_times()
    print(f"kernel first call (batch.warm_up): {cold:.1f} s compiling, {cached:.2f} s from numba's cache")
    print_throughput(f"one thread, population {pop_size} on the paper road (5 s)", throughput(pop_size, threads=1),
                     per_stage=True)
    threads = numba.get_num_threads()
    print_throughput(f"{threads} threads, population {pop_size}", throughput(pop_size))
    print_throughput(f"{threads} threads, population {pop_size}, with f1w", throughput(pop_size, weighted=True))
    before = f"main before issue 21's kernel work (commit {BEFORE}, its own process)"
    for n_threads in (1, None):
        for precision in PRECISIONS:
            t = throughput(pop_size, n_threads, weighted=True, old="before", precision=precision)
            print_throughput(f"{n_threads or threads} thread(s), population {pop_size}, every metric, against {before}",
                             t, per_stage=True, old="kernel before", new=f"today's kernel, precision {precision}")
            print(f"  largest relative difference of a metric, before from today's: {t['difference'][0]:.1e} "
                  f"({t['difference'][1]})")
    m = models_throughput(pop_size)
    print(f"{threads} threads, population {pop_size}, every metric: microseconds per design-second, median [min-max] "
          f"of {REPEATS} runs: paper model {_spread(m['paper'], 1e6, 1)}, pitch model {_spread(m['pitch'], 1e6, 1)}, "
          f"ratio pitch / paper {_spread(m['pitch'] / m['paper'], digits=2)}")
    a = accuracy(n_designs)
    print(f"accurate simulator (solve_ivp DOP853, rtol 1e-9): {a['accurate_rate']:10.2f} designs/s")
    for name, label in (("new", "SIMD"), ("single", "SIMD single-precision"), ("old", "pre-issue-12")):
        print("largest relative difference from it over {} designs, {} kernel: f1 {:.2e}, f2 {:.2e}, f3 {:.2e}, "
              "f1w {:.2e}".format(n_designs, label, *a[name]))
    compiled, vectorised = kernel_choice(pop_size)
    print(f"one population of {pop_size}, one thread: numba RK4 {compiled * 1e3:.0f} ms, "
          f"numpy-vectorised RK4 {vectorised * 1e3:.0f} ms ({vectorised / compiled:.1f}x slower)")
    for model_name in ("paper", "pitch"):
        rest, whole = equilibrium_step(pop_size, model_name=model_name)
        print(f"static equilibria of a population of {pop_size}, {model_name} model (level ground and the start), one "
              f"thread: {_spread(rest, 1e3, 1)} ms CPU, against {_spread(whole, 1e3, 1)} ms for its whole evaluation")
    print(nsga2_bookkeeping(pop_size))


def load() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.2f} (1 min), {five:.2f} (5 min) on {os.cpu_count()} cores"


def command_times(argv: list[str], runs: int, env: dict[str, str] | None = None, cwd: Path = ROOT
                  ) -> tuple[list[float], list[float], str]:
    """Wall and CPU seconds (user + system) of `argv` in `runs` fresh processes, and the last one's stdout."""
    walls, cpus, out = [], [], ""
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        done = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, check=True)
        walls.append(time.perf_counter() - start)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
        out = done.stdout
    return walls, cpus, out


def startup(runs: int = STARTUP_RUNS) -> None:
    """The command line's start (issue 12 item 3; targets 0.3 s and 1.2 s on the quiet machine)."""
    wheelchair = [sys.executable, "-m", "wheelchair"]
    commands = {"python -c pass": [sys.executable, "-c", "pass"],
                "optimise --help": [*wheelchair, "optimise", "--help"],
                "optimise --pop-size 4 --generations 1": [*wheelchair, "optimise", "--pop-size", "4", "--generations", "1",
                                                          "--no-review"]}
    command_times(commands["optimise --pop-size 4 --generations 1"], 1)  # numba's cache filled, files in the page cache
    print(f"command line start, median [min-max] of {runs} fresh processes, {load()}")
    for label, argv in commands.items():
        wall, cpu, _ = command_times(argv, runs)
        print(f"  {label:<40} {_spread(wall, digits=2)} s wall, {statistics.median(cpu):.2f} s CPU")


def _study_summary(out: str) -> dict:
    front = json.loads(out)
    finite = all(v is not None and np.isfinite(v) for row in front["F"] for v in row)
    return {"hypervolume": front["hypervolume"][-1] if front["hypervolume"] else float("nan"),
            "n_front": len(front["F"]), "finite": finite, "table": front.get("table")}


def cli_study(preset: str, kernel_name: str, pop_size: int | None = None, n_gen: int | None = None
              ) -> tuple[float, float, dict]:
    """(wall, CPU, summary) of `optimise --preset PRESET --json` at this scale (unset: the preset's) in a fresh
    process, on a kernel of KERNEL_NAMES ("before": commit frozen.BEFORE's own command line)."""
    scale = [] if pop_size is None else ["--pop-size", str(pop_size), "--generations", str(n_gen)]
    args = ["optimise", "--preset", preset, *scale, *KERNEL_FLAGS.get(kernel_name, []), "--json"]
    env, cwd = None, ROOT
    if kernel_name == "before":
        argv, env, cwd = command(args)
    elif kernel_name == "old":
        argv = [sys.executable, "-c", CLI_WITH_OLD_KERNEL, *args]
    else:
        argv = [sys.executable, "-m", "wheelchair", *args]
    wall, cpu, out = command_times(argv, 1, env, cwd)
    return wall[0], cpu[0], _study_summary(out)


def studies(pop_size: int = 250, n_gen: int = 400, repeats: int = REPEATS) -> None:
    """Studies of the paper's scale from the command line (issue 12 item 5): the paper preset on the SIMD and
    the pre-issue-12 kernel, alternately, `repeats` pairs; then the engineering preset on the SIMD kernel."""
    print(f"studies {pop_size} x {n_gen} from the command line (optimise --preset P --json, a fresh process each), "
          f"{load()}")
    for name in KERNEL_NAMES:
        cli_study("paper", name, 4, 1)  # numba's cache filled for every kernel
    wall: dict[str, list[float]] = {name: [] for name in KERNEL_NAMES}
    cpu: dict[str, list[float]] = {name: [] for name in KERNEL_NAMES}
    for _ in range(repeats):
        for name in KERNEL_NAMES:
            w, c, summary = cli_study("paper", name, pop_size, n_gen)
            wall[name].append(w)
            cpu[name].append(c)
            print(f"  paper preset, {KERNEL_NAMES[name]} kernel: {w:.1f} s wall, {c:.1f} s "
                  f"CPU, final hypervolume {summary['hypervolume']:.6g}, {summary['n_front']} designs on the front; "
                  f"{load()}", flush=True)
    ratio, cpu_ratio = (np.array(t["old"]) / np.array(t["new"]) for t in (wall, cpu))
    print(f"  paper preset: SIMD {_spread(wall['new'], digits=1)} s, pre-issue-12 {_spread(wall['old'], digits=1)} s "
          f"wall; ratio old / new {_spread(ratio, digits=2)} wall, {_spread(cpu_ratio, digits=2)} CPU "
          "(pairs run side by side)")
    ratio, cpu_ratio = (np.array(t["before"]) / np.array(t["new"]) for t in (wall, cpu))
    print(f"  paper preset: main before issue 21's kernel work {_spread(wall['before'], digits=1)} s wall, "
          f"{_spread(cpu['before'], digits=1)} s CPU; ratio before / new {_spread(ratio, digits=2)} wall, "
          f"{_spread(cpu_ratio, digits=2)} CPU")
    ratio, cpu_ratio = (np.array(t["before"]) / np.array(t["single"]) for t in (wall, cpu))
    print(f"  paper preset, --precision single: {_spread(wall['single'], digits=1)} s wall, "
          f"{_spread(cpu['single'], digits=1)} s CPU; ratio before / single {_spread(ratio, digits=2)} wall, "
          f"{_spread(cpu_ratio, digits=2)} CPU")
    print(f"  paper: 64 679 s of CPU time; ratio {64679 / np.median(wall['new']):.0f}x")
    if summary["table"]:
        for row in summary["table"]["rows"]:
            x = ", ".join(f"{k} {v:.5g}" for k, v in row["x"].items())
            f = ", ".join(f"{k} {v:.5g}" for k, v in row["f"].items())
            print(f"  {row['label']:>12}: {f} | {x}")
    designer_cpu = {}
    for name in ("new", "single"):
        w, c, summary = cli_study("engineering", name)
        designer_cpu[name] = c
        state = "" if summary["finite"] else "; NOT every objective of its front is finite"
        print(f"  engineering preset (the designer's study, pitch model, at its own scale), {KERNEL_NAMES[name]}: "
              f"{w:.1f} s wall, {c:.1f} s CPU, final hypervolume {summary['hypervolume']:.6g}, {summary['n_front']} "
              f"designs on the front{state}; {load()}")
    designer = ENGINEERING.pop_size * ENGINEERING.n_gen * sum(s.run_time for s in ENGINEERING.scenarios)
    paper = pop_size * n_gen * sum(s.run_time for s in PAPER.scenarios)  # design-seconds of road simulated
    print(f"  CPU per design-second of road, engineering / paper preset: "
          f"{(designer_cpu['new'] / designer) / (np.median(cpu['new']) / paper):.2f}x (the pitch model, ten "
          "scenarios, double precision)")


def run(n_designs: int = 50, pop_size: int = 250, n_gen: int = 400, parts=PARTS) -> None:
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numba {numba.__version__}; {load()}")
    if "kernel" in parts:
        kernel(n_designs, pop_size)
    if "startup" in parts:
        startup()
    if "study" in parts:
        studies(pop_size, n_gen)
