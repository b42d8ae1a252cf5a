"""`python -m wheelchair bench`: the figures behind the README's performance section.

Measures, in one run on this machine: designs per second of the accurate
simulator (solve_ivp, rtol 1e-9) and of the batched evaluator on the paper's
random road, their ratio, the largest relative difference of f_1..f_3 between
them over random designs inside the paper's bounds, and the wall time and final
hypervolume of a study of the paper's scale (population 250, 400 generations).
Figures, not assertions: the machines are shared and noisy.
"""
from __future__ import annotations

import os
import platform
import time

import numba
import numpy as np

from . import batch, model
from .batch import BatchEvaluator
from .parameters import Parameters
from .scenarios import Scenario
from .simulate import simulate
from .study import DESIGN_VARIABLES, StudyProblem, StudySpec, run_study


def random_designs(n: int, seed: int = 0) -> np.ndarray:
    """n rows of the eight design variables, uniform inside the paper's bounds."""
    low, high = np.array([b[1:] for b in DESIGN_VARIABLES.values()]).T
    return np.random.default_rng(seed).uniform(low, high, (n, len(low)))


def compare(n_designs: int) -> dict:
    """Accurate vs batched on the same designs: throughput and largest relative difference."""
    problem = StudyProblem(StudySpec())
    P = problem.parameter_vectors(random_designs(n_designs))
    scenario = problem.spec.scenarios[0]
    start = time.perf_counter()
    accurate = np.array([[simulate(params, scenario.excitation(), scenario.run_time, weighted=False).objectives[k]
                          for k in ("f1", "f2", "f3")] for params in map(Parameters.from_array, P)])
    accurate_rate = n_designs / (time.perf_counter() - start)
    evaluator = BatchEvaluator(scenario.excitation(), scenario.run_time)
    fast = evaluator.evaluate(P).matrix(("f1", "f2", "f3"))  # also compiles, if needed
    population = np.tile(P, (max(1, 1000 // n_designs), 1))
    start = time.perf_counter()
    evaluator.evaluate(population)
    batch_rate = len(population) / (time.perf_counter() - start)
    return {"accurate_rate": accurate_rate, "batch_rate": batch_rate,
            "max_rel_error": np.max(np.abs(fast / accurate - 1), axis=0)}


def numpy_rk4(evaluator: BatchEvaluator, P: np.ndarray) -> np.ndarray:
    """The alternative to the numba kernel: the same RK4, vectorised over designs with numpy.

    Kept only to measure the choice made in batch.py; returns f1, f2, f3 per design.
    """
    table, p, dt = evaluator.table, P.T, evaluator.dt

    def rates(s, t):
        z, gam, phi, zd, gd, pd = s
        x_f = table.speed * t
        u_f = batch._lookup_many(table.front, table.x0, table.dx, np.full_like(z, x_f))
        u_r = batch._lookup_many(table.rear, table.x0, table.dx, x_f - table.follow * model.wheelbase(gam, p))
        _, (zdd, gdd, _, pdd), (F_zf, F_zr, _, _), length, _ = model.response(
            z, gam, 0.0, phi, zd, gd, 0.0, pd, u_f, u_r, p)
        return np.array([zd, gd, pd, zdd, gdd, pdd]), np.array([zdd**2, F_zf**2, F_zr**2, (length - p[model.L0])**2])

    s, q = np.zeros((6, len(P))), np.zeros((4, len(P)))
    s[:3] = batch.equilibria(P, table).T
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
    problem = StudyProblem(StudySpec())
    P = problem.parameter_vectors(random_designs(pop_size))
    scenario = problem.spec.scenarios[0]
    evaluator = BatchEvaluator(scenario.excitation(), scenario.run_time)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        evaluator.evaluate(P[:2])
        start = time.perf_counter()
        fast = evaluator.evaluate(P).matrix(("f1", "f2", "f3"))
        compiled = time.perf_counter() - start
        start = time.perf_counter()
        slow = numpy_rk4(evaluator, P)
        vectorised = time.perf_counter() - start
    finally:
        numba.set_num_threads(threads)
    assert np.allclose(fast, slow, rtol=1e-9), "the two kernels must compute the same thing"
    return compiled, vectorised


def run(n_designs: int = 50, pop_size: int = 250, n_gen: int = 400) -> None:
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}")
    c = compare(n_designs)
    print(f"accurate simulator (solve_ivp DOP853, rtol 1e-9): {c['accurate_rate']:10.2f} designs/s")
    print(f"batched evaluator (RK4, numba, all cores):        {c['batch_rate']:10.1f} designs/s")
    print(f"speed-up: {c['batch_rate'] / c['accurate_rate']:.0f}x")
    compiled, vectorised = kernel_choice(pop_size)
    print(f"one population of {pop_size}, one thread: numba RK4 {compiled * 1e3:.0f} ms, "
          f"numpy-vectorised RK4 {vectorised * 1e3:.0f} ms ({vectorised / compiled:.1f}x slower)")
    print("largest relative difference over {} designs: f1 {:.2e}, f2 {:.2e}, f3 {:.2e}".format(
        n_designs, *c["max_rel_error"]))
    spec = StudySpec(pop_size=pop_size, n_gen=n_gen, seed=1)
    start = time.perf_counter()
    result = run_study(spec)
    wall = time.perf_counter() - start
    front = result.to_dict()
    print(f"study {pop_size} x {n_gen} on {Scenario().kind} road: {wall:.1f} s wall, "
          f"{result.run.n_eval} evaluations, {len(result.run.F)} designs on the front, "
          f"final hypervolume {front['hypervolume'][-1]:.6g} (ref point {front['ref_point']})")
    print("paper: 64 679 s of CPU time; ratio {:.0f}x".format(64679 / wall))
    for row in front["table"]["rows"]:
        x = ", ".join(f"{k} {v:.5g}" for k, v in row["x"].items())
        f = ", ".join(f"{k} {v:.5g}" for k, v in row["f"].items())
        print(f"  {row['label']:>12}: {f} | {x}")
