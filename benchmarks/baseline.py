"""The pre-issue-12 kernel, kept only so that `make bench` can measure the new one's ratio.

Scalar RK4, one design per thread (prange), six states, the road read from the same
InputTable, and the numpy-vectorised equilibria; it is batch.py as of commit 2e04ed7,
trimmed to the evaluator. Nothing but
the bench uses it: do not improve it, or the ratio stops meaning "against today's".
"""
from __future__ import annotations

import copy

import numba
import numpy as np

from wheelchair import compiled, model
from wheelchair.batch import BatchEvaluator, BatchResult
from wheelchair.metrics import METRICS
from wheelchair.model import L0
from wheelchair.objectives import road_holding, weighted_rms

_response, _wheelbase = compiled.response, compiled.wheelbase


@numba.njit(error_model="numpy")
def _lookup(table, x0, dx, x):
    pos = (x - x0) / dx
    i = min(max(int(np.floor(pos)), 0), len(table) - 2)
    w = pos - i
    return (1.0 - w) * table[i] + w * table[i + 1]


@numba.njit(error_model="numpy")
def _stage(s, t, p, front, rear, x0, dx, speed, follow):
    """Rates of the six states and the four integrands at one RK4 stage."""
    z, gam, phi, zd, gd, pd = s[0], s[1], s[2], s[3], s[4], s[5]
    x_f = speed * t
    u_f = _lookup(front, x0, dx, x_f)
    u_r = _lookup(rear, x0, dx, x_f - follow * _wheelbase(gam, p))
    _, (zdd, gdd, _, pdd), (F_zf, F_zr, _, _), length, _ = _response(z, gam, 0.0, phi, zd, gd, 0.0, pd, u_f, u_r, p)
    deformation = length - p[L0]
    return (zd, gd, pd, zdd, gdd, pdd), (zdd * zdd, F_zf * F_zf, F_zr * F_zr, deformation * deformation)


@numba.njit(parallel=True, nogil=True, error_model="numpy", cache=True)
def _integrate(P, X0, front, rear, x0, dx, speed, follow, dt, n_steps, acc_out):
    """RK4 for every design (row of P, start X0); mean squares and a divergence flag per design."""
    n = P.shape[0]
    result = np.full((n, 4), np.nan)
    store = acc_out.shape[1] > 0
    for i in numba.prange(n):
        p = P[i]
        s = X0[i].copy()
        q = np.zeros(4)
        s2 = np.empty(6)  # the stage state, allocated once per design: this loop is the hot path
        ok = True
        for k in range(n_steps):
            t = k * dt
            r1, g1 = _stage(s, t, p, front, rear, x0, dx, speed, follow)
            if store:
                acc_out[i, k] = r1[3]
            for j in range(6):
                s2[j] = s[j] + 0.5 * dt * r1[j]
            r2, g2 = _stage(s2, t + 0.5 * dt, p, front, rear, x0, dx, speed, follow)
            for j in range(6):
                s2[j] = s[j] + 0.5 * dt * r2[j]
            r3, g3 = _stage(s2, t + 0.5 * dt, p, front, rear, x0, dx, speed, follow)
            for j in range(6):
                s2[j] = s[j] + dt * r3[j]
            r4, g4 = _stage(s2, t + dt, p, front, rear, x0, dx, speed, follow)
            for j in range(6):
                s[j] += dt / 6.0 * (r1[j] + 2.0 * r2[j] + 2.0 * r3[j] + r4[j])
            for j in range(4):
                q[j] += dt / 6.0 * (g1[j] + 2.0 * g2[j] + 2.0 * g3[j] + g4[j])
            if not (abs(s[0]) < 1.0 and abs(s[1]) < 1.5 and np.isfinite(s[3]) and np.isfinite(s[5])):
                ok = False
                break
        if ok:
            for j in range(4):
                result[i, j] = q[j] / (n_steps * dt)
    return result


def _lookup_many(table, x0, dx, x):
    """`_lookup` for a numpy array of positions."""
    pos = (np.asarray(x, dtype=float) - x0) / dx
    i = np.clip(np.floor(pos).astype(int), 0, len(table) - 2)
    w = pos - i
    return (1.0 - w) * table[i] + w * table[i + 1]


def _at_start(table, gam, p):
    """(U_f, U_r) at t = 0 for arm angles gam (numpy, any shape) and parameter vector(s) p."""
    x_r = -table.follow * model.wheelbase(gam, p)
    return _lookup_many(table.front, table.x0, table.dx, 0.0 * x_r), _lookup_many(table.rear, table.x0, table.dx, x_r)


def equilibria(P: np.ndarray, table, relax_slip: bool = False, max_iterations: int = 50,
               tol: float = 1e-10) -> np.ndarray:
    """Static equilibrium (z, gamma, phi) of every design at once: Newton's method, vectorised with numpy."""
    p = P.T
    total = p[model.M_S] + p[model.M_C] + p[model.M_FT] + p[model.M_RT]
    z = _at_start(table, np.zeros(len(P)), p)[0] - total * p[model.G] / (p[model.C_ZF] + p[model.C_ZR])
    gam = np.arcsin(np.clip((p[model.R0_R] - (p[model.B] - p[model.A])) / p[model.D], -1, 1))

    def rear_spin(z, gam):
        return model.relaxed_rear_spin(z, gam, _at_start(table, gam, p)[1], p) if relax_slip else 0.0 * z

    def residual(z, gam):
        u_f, u_r = _at_start(table, gam, p)
        q_z, q_g, _, _ = model.forcing(z, gam, 0.0, rear_spin(z, gam), 0.0, 0.0, 0.0, 0.0, u_f, u_r, p)
        return q_z / total, q_g

    h = 1e-7
    for _ in range(max_iterations):
        r1, r2 = residual(z, gam)
        active = ~(np.maximum(np.abs(r1), np.abs(r2)) < tol)
        if not active.any():
            break
        a1, a2 = residual(z + h, gam)
        b1, b2 = residual(z, gam + h)
        j11, j21, j12, j22 = (a1 - r1) / h, (a2 - r2) / h, (b1 - r1) / h, (b2 - r2) / h
        det = j11 * j22 - j12 * j21
        z = np.where(active, z - (j22 * r1 - j12 * r2) / det, z)
        gam = np.where(active, gam - (j11 * r2 - j21 * r1) / det, gam)
    r1, r2 = residual(z, gam)
    bad = ~((np.abs(r1) < 1e-8) & (np.abs(r2) < 1e-8))
    z[bad], gam[bad] = np.nan, np.nan
    return np.stack([z, gam, rear_spin(z, gam)], axis=1)


class BaselineEvaluator(BatchEvaluator):
    """BatchEvaluator as it was before issue 12: the same input table, the old equilibria and kernel."""

    def evaluate(self, designs, weighted: bool = False) -> BatchResult:
        P = np.ascontiguousarray(designs, dtype=float)
        X0 = np.zeros((len(P), 6))
        if self.start != "zero":
            X0[:, :3] = equilibria(P, self.table, relax_slip=self.start == "rest")
        acc = np.zeros((len(P), self.n_steps if weighted else 0))
        t = self.table
        # A design without an equilibrium starts 10 m up: the kernel drops it at its first step.
        ms = _integrate(P, np.nan_to_num(X0, nan=10.0), t.front, t.rear, t.x0, t.dx, t.speed, t.follow,
                        self.dt, self.n_steps, acc)
        ms[np.isnan(X0[:, 0])] = np.nan
        F = {"f1": np.sqrt(ms[:, 0]), "f2": road_holding(ms[:, 1], ms[:, 2]), "f3": np.sqrt(ms[:, 3])}
        diverged = np.isnan(ms[:, 0])
        if weighted:
            F["f1w"] = np.where(diverged, np.nan, weighted_rms(np.nan_to_num(acc), self.dt, axis=1))
        return BatchResult(F, diverged)


class BaselineCases:
    """The old kernel behind batch.CaseEvaluator's interface, for a study on it (bench's CLI_WITH_KERNEL):
    one BaselineEvaluator per case, called in turn. It gives f1, f2, f3 (and f1w if weighted) and NaN for
    every other metric, so only a study of those (the paper preset) can run on it."""

    def __init__(self, cases, time_steps, max_wheelbase: float, weighted: bool = True, model_name: str = "paper",
                 precision: str = "double"):
        if model_name != "paper" or precision != "double":
            raise ValueError("the pre-issue-12 kernel runs the paper model in double precision only")
        self.evaluators = [BaselineEvaluator(excitation, duration, dt, max_wheelbase=max_wheelbase)
                           for (excitation, duration), dt in zip(cases, time_steps)]
        self.weighted = weighted

    def weighted_too(self) -> "BaselineCases":
        twin = copy.copy(self)
        twin.weighted = True
        return twin

    def evaluate_cases(self, P: np.ndarray) -> dict[str, np.ndarray]:
        out = {name: np.full(P.shape[:2], np.nan) for name in METRICS}
        for c, evaluator in enumerate(self.evaluators):
            for name, values in evaluator.evaluate(P[c], weighted=self.weighted).F.items():
                out[name][c] = values
        return out
