"""Many designs at once: the fast path of the optimiser.

Choice, by measurement (see `python -m wheelchair bench` and the README):
- a **fixed-step classical Runge-Kutta (RK4)** integrator, **compiled with numba**
  and run in parallel over the designs (`prange`, one design per thread at a time).
  An adaptive integrator buys nothing here: the chair's fastest mode (the rear
  tyre's spin on its slip spring, ~110 rad/s) sets the step everywhere, lift-off
  kinks are mild for the RMS, and a fixed grid lets the road be tabulated once.
  The same RK4 vectorised over designs with numpy (bench.numpy_rk4) is about 9x
  slower on one thread for a population of 250: every stage is some forty small
  array operations whose overhead dominates at a few hundred designs.
- the **equations are the closed form of model.py, compiled from the same source**
  (compiled.py), so the accurate and the fast simulator cannot drift apart.
- the **road is tabulated once per study** on a fine uniform grid (0.5 mm of road,
  or 0.5 ms of actuator time) and read by linear interpolation, shared by all
  designs: the rear contact position s_f - (d2 + d cos gamma) depends on the
  design through gamma, so the rear input is looked up at every stage.
- the front-tyre spin beta is left out: it appears in no other equation and its
  own is linear and homogeneous (q_beta = -r_sf F_xf with F_xf proportional to
  beta and beta'), so it stays exactly 0 from rest. Six states remain.
- f_1..f_3 are integrated as four extra quadrature states with the same RK4
  weights, so they are continuous-time RMS values as in the accurate simulator.
- a design whose state leaves a physical range (|z| > 1 m, |gamma| > 1.5 rad) or
  turns non-finite is flagged as diverged and gets NaN objectives.
"""
from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from . import compiled, model
from .model import L0, Parameters
from .objectives import road_holding, weighted_rms
from .road import ActuatorInputs, RoadExcitation
from .simulate import START_OPTIONS

DEFAULT_DT = 5e-3  # s: f_1..f_3 within ~1e-4 of the accurate simulator on the paper road (README)
TABLE_STEP = 5e-4  # m of road (or s of actuator time) between tabulated input values
_response, _wheelbase = compiled.response, compiled.wheelbase


@dataclass(frozen=True)
class InputTable:
    """Heights under the tyres tabulated on a uniform grid of a coordinate x.

    Front input at x_f = speed t, rear at x_r = speed t - follow * wheelbase(gamma):
    follow = 1 on a road (x is distance), 0 on the actuator rig (x is time, speed 1).
    """

    x0: float
    dx: float
    front: np.ndarray
    rear: np.ndarray
    speed: float
    follow: float

    @classmethod
    def build(cls, excitation, duration: float, max_wheelbase: float = 1.0, step: float = TABLE_STEP) -> "InputTable":
        if isinstance(excitation, RoadExcitation):
            x0 = -max_wheelbase - 0.1
            x = np.arange(x0, excitation.speed * duration + 0.1 + step, step)
            heights = np.asarray(excitation.profile.height(x), dtype=float)
            return cls(x0, step, heights, heights, excitation.speed, 1.0)
        if isinstance(excitation, ActuatorInputs):
            x = np.arange(0.0, duration + 0.1 + step, step)
            front, rear = excitation.inputs(x)
            as_array = lambda v: np.broadcast_to(np.asarray(v, dtype=float), x.shape).copy()  # noqa: E731
            return cls(0.0, step, as_array(front), as_array(rear), 1.0, 0.0)
        raise TypeError(f"cannot tabulate an excitation of type {type(excitation).__name__}")

    def at_start(self, gam, p):
        """(U_f, U_r) at t = 0 for arm angles gam (numpy, any shape) and parameter vector(s) p."""
        x_r = -self.follow * model.wheelbase(gam, p)
        return _lookup_many(self.front, self.x0, self.dx, 0.0 * x_r), _lookup_many(self.rear, self.x0, self.dx, x_r)


@numba.njit(error_model="numpy")
def _lookup(table, x0, dx, x):
    pos = (x - x0) / dx
    i = min(max(int(np.floor(pos)), 0), len(table) - 2)
    w = pos - i
    return (1.0 - w) * table[i] + w * table[i + 1]


def _lookup_many(table, x0, dx, x):
    """`_lookup` for a numpy array of positions."""
    pos = (np.asarray(x, dtype=float) - x0) / dx
    i = np.clip(np.floor(pos).astype(int), 0, len(table) - 2)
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


def equilibria(P: np.ndarray, table: InputTable, relax_slip: bool = False, max_iterations: int = 50,
               tol: float = 1e-10) -> np.ndarray:
    """Static equilibrium (z, gamma, phi) of every design at once: Newton's method, vectorised.

    The same equations as model.equilibrium (q_z = q_gamma = 0 at rest, beta = 0, phi = 0
    or, with `relax_slip`, the slack-slip phi), with a finite-difference Jacobian;
    rows that do not converge are NaN.
    """
    p = P.T
    total = p[model.M_S] + p[model.M_C] + p[model.M_FT] + p[model.M_RT]
    z = table.at_start(np.zeros(len(P)), p)[0] - total * p[model.G] / (p[model.C_ZF] + p[model.C_ZR])
    gam = np.arcsin(np.clip((p[model.R0_R] - (p[model.B] - p[model.A])) / p[model.D], -1, 1))

    def rear_spin(z, gam):
        return model.relaxed_rear_spin(z, gam, table.at_start(gam, p)[1], p) if relax_slip else 0.0 * z

    def residual(z, gam):
        u_f, u_r = table.at_start(gam, p)
        q_z, q_g, _, _ = model.forcing(z, gam, 0.0, rear_spin(z, gam), 0.0, 0.0, 0.0, 0.0, u_f, u_r, p)
        return q_z / total, q_g

    h = 1e-7
    for _ in range(max_iterations):
        r1, r2 = residual(z, gam)
        # Each design stops at its own convergence, so its result does not depend on its batch.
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


@dataclass
class BatchResult:
    """Objectives of each design (rows); NaN rows diverged or had no equilibrium."""

    F: dict[str, np.ndarray]
    diverged: np.ndarray
    acceleration: np.ndarray | None = None

    def matrix(self, names) -> np.ndarray:
        return np.stack([self.F[name] for name in names], axis=1)


class BatchEvaluator:
    """Simulates whole populations on one precomputed excitation (see module docstring)."""

    def __init__(self, excitation, duration: float, dt: float = DEFAULT_DT, start: str = "equilibrium",
                 max_wheelbase: float = 1.0):
        """`max_wheelbase` (m) bounds d2 + d of every design: the road is tabulated that far behind the start."""
        if start not in START_OPTIONS:
            raise ValueError(f"start must be one of {', '.join(START_OPTIONS)}, got {start!r}")
        self.duration, self.dt, self.start = float(duration), float(dt), start
        self.n_steps = int(round(duration / dt))
        self.table = InputTable.build(excitation, duration, max_wheelbase)

    def evaluate(self, designs: list[Parameters] | np.ndarray, weighted: bool = False) -> BatchResult:
        """f1, f2, f3 (and f1w if `weighted`) for each design: Parameters or rows of model.vector."""
        if not isinstance(designs, np.ndarray):
            designs = np.array([model.vector(d) for d in designs])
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
        return BatchResult(F, diverged, acc if weighted else None)
