"""Many simulations at once: the fast path of the optimiser.

The kernel's batch is a set of **rows**, one simulation each: a design in a
scenario. Every row has its own parameter vector (model.vector), start state,
input table and number of steps, so a study can put each design on several
roads, load cases and durations in one call (`simulate_rows`). `BatchEvaluator`
is the one-scenario front end the study uses.

Choices, by measurement (`python -m wheelchair bench`, README "Performance"):
- a **fixed-step classical Runge-Kutta (RK4)** integrator. An adaptive one buys
  nothing here: the chair's fastest mode (the rear tyre's spin on its slip
  spring, ~110 rad/s) sets the step everywhere, lift-off kinks are mild for the
  RMS, and a fixed grid lets the road be tabulated once.
- **data-parallel over rows in SIMD lanes**: rows go in blocks of LANES, each
  block's state lives structure-of-arrays on the stack (`_block_array`), and
  every loop over the lanes is innermost and branch-free, so that LLVM turns it
  into vector instructions (tyre contact by max(0, .), table look-ups by
  clamped gathers, cos and sin by polynomials, see `_lane_model`). The blocks
  are spread over the cores with numba's prange. The stack arrays matter: on the
  heap, LLVM cannot prove that the stores do not alias the road table and keeps
  the loop scalar.
- the **equations are the closed form of model.py, compiled from the same
  source** (as compiled.py does), so the accurate and the fast simulator cannot
  drift apart.
- the **road is tabulated** on a fine uniform grid (0.5 mm of road, or 0.5 ms of
  actuator time) and read by linear interpolation: the rear contact position
  s_f - (d2 + d cos gamma) depends on the design through gamma, so the rear
  input is looked up at every stage.
- the front-tyre spin beta is left out: it appears in no other equation and its
  own is linear and homogeneous (q_beta = -r_sf F_xf with F_xf proportional to
  beta and beta'), so it stays exactly 0 from rest. Six states remain.
- the INTEGRALS are integrated along with the motion with the same RK4 weights,
  so the RMS values are continuous-time ones, as in the accurate simulator.
- a row whose state leaves a physical range (|z| > 1 m, |gamma| > 1.5 rad),
  turns non-finite, or starts from a non-finite state is flagged as diverged
  and gets NaN.

numba caches the compiled kernel on disk (`cache=True`), keyed on this file:
after a change to model.py's closed form, touch this file. `warm_up()` loads
or compiles it (about 20 s the first time on the 2-core machine, well under a
second from the cache).
"""
from __future__ import annotations

import math
import types
from dataclasses import dataclass
from typing import Sequence

import numba
import numpy as np
from llvmlite import ir as llvm_ir
from numba.core import cgutils
from numba.core import types as nb_types
from numba.core.errors import RequireLiteralValue
from numba.extending import intrinsic

from . import compiled, model
from .model import L0, Parameters
from .objectives import road_holding, weighted_rms
from .parameters import PARAMETER_NAMES
from .road import ActuatorInputs, RoadExcitation
from .simulate import START_OPTIONS

DEFAULT_DT = 5e-3  # s: f_1..f_3 within ~1e-4 of the accurate simulator on the paper road (README)
TABLE_STEP = 5e-4  # m of road (or s of actuator time) between tabulated input values
LANES = 8  # rows per SIMD block: two AVX2 vectors of doubles (README, Performance)
N_PARAMS = len(PARAMETER_NAMES) + 1  # model.vector: the parameters, then l_0
STATE = ("z", "gamma", "phi", "zd", "gammad", "phid")
# Running integrals of each row; `_integrands` gives their integrands in this order.
# A new metric that is a time average is one more name here and one more value there.
INTEGRALS = ("zdd^2", "F_zf^2", "F_zr^2", "deformation^2")
N_STATE, N_INTEGRALS = len(STATE), len(INTEGRALS)
# FMA contraction only: it rounds less, not more. No 'nnan'/'ninf' (divergence is detected by NaN and inf),
# and 'arcp' or 'reassoc' measured no faster.
FASTMATH = {"contract"}
# Columns of TableSet.info, one row per table.
_OFF_F, _OFF_R, _LAST, _X0, _INV_DX, _SPEED, _FOLLOW = range(7)
_RK4_WEIGHT = (1.0, 2.0, 2.0, 1.0)
_RK4_TIME = (0.0, 0.5, 0.5, 1.0)  # stage times, in steps after t_k
_RK4_NEXT = _RK4_TIME[1:] + (0.0,)  # the next stage's state is y + _RK4_NEXT[stage] dt k_stage


# --------------------------------------------------------------------------- tables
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


def _lookup_many(table, x0, dx, x):
    """Linear interpolation in a table for a numpy array of positions, clamped at its ends."""
    pos = (np.asarray(x, dtype=float) - x0) / dx
    i = np.clip(np.floor(pos).astype(int), 0, len(table) - 2)
    w = pos - i
    return (1.0 - w) * table[i] + w * table[i + 1]


@dataclass(frozen=True)
class TableSet:
    """Input tables end to end in one array, as the kernel reads them; `info` has a row per table."""

    values: np.ndarray
    info: np.ndarray

    @classmethod
    def pack(cls, tables: Sequence[InputTable]) -> "TableSet":
        values, info, offset = [], np.zeros((len(tables), 7)), 0
        for k, table in enumerate(tables):
            if len(table.front) != len(table.rear):
                raise ValueError("a table's front and rear inputs must have the same length")
            values += [table.front, table.rear]
            # _OFF_F, _OFF_R, _LAST (the last position whose right neighbour is in the table), _X0 .. _FOLLOW
            info[k] = [offset, offset + len(table.front), len(table.front) - 2.0, table.x0, 1.0 / table.dx,
                       table.speed, table.follow]
            offset += 2 * len(table.front)
        return cls(np.concatenate(values).astype(float), info)


# --------------------------------------------------------------------------- the model, for SIMD lanes
def _taylor(name: str, odd: bool, terms: int):
    """cos or sin as a polynomial in Horner form: within 2e-16 of libm for |x| <= 2.

    LLVM vectorises a loop only if every call in it has a vector form; numba's
    cos and sin call libm, which has none (no SVML in pip's llvmlite).
    """
    coefficients = [(-1.0) ** k / math.factorial(2 * k + odd) for k in range(terms)]
    lines = [f"def {name}(x):", "    x2 = x * x", f"    r = {coefficients[-1]!r}"]
    lines += [f"    r = r * x2 + {c!r}" for c in reversed(coefficients[:-1])]
    lines.append("    return x * r" if odd else "    return r")
    namespace: dict = {}
    exec("\n".join(lines), namespace)  # noqa: S102 - generated from the constants above
    return numba.njit(inline="always", fastmath=FASTMATH)(namespace[name])


def _lane_params():
    """(P_block, j) -> the tuple of lane j's parameters: a tuple, not an array view, keeps the loop vectorisable."""
    source = "def lane_params(P, j):\n    return (" + ", ".join(f"P[{i}, j]" for i in range(N_PARAMS)) + ",)\n"
    namespace: dict = {}
    exec(source, namespace)  # noqa: S102 - generated: one load per parameter
    return numba.njit(inline="always")(namespace["lane_params"])


def _lane_model() -> dict:
    """model.py's closed form compiled for the lanes: inlined, numpy's cos and sin replaced by `_taylor`."""
    lane_np = types.ModuleType("lane_np")
    lane_np.cos, lane_np.sin = _taylor("cos", False, 13), _taylor("sin", True, 12)
    lane_np.sqrt, lane_np.maximum = np.sqrt, np.maximum
    namespace = dict(vars(model)) | {"np": lane_np}
    for name in compiled._CLOSED_FORM:
        source = getattr(model, name)
        python = types.FunctionType(source.__code__, namespace, name, source.__defaults__)
        namespace[name] = numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)(python)
    return namespace


_lane = _lane_model()
_response, _wheelbase, _params_of = _lane["response"], _lane["wheelbase"], _lane_params()


@intrinsic
def _stack_pointer(typingctx, rows):
    """Stack memory for `rows` x LANES doubles (rows a literal), in the function's entry block."""
    if not isinstance(rows, nb_types.IntegerLiteral):
        raise RequireLiteralValue(rows)
    size = rows.literal_value * LANES

    def codegen(context, builder, signature, args):
        pointer = cgutils.alloca_once(builder, llvm_ir.ArrayType(llvm_ir.DoubleType(), size))
        return builder.bitcast(pointer, llvm_ir.PointerType(llvm_ir.DoubleType()))
    return nb_types.CPointer(nb_types.float64)(rows), codegen


@numba.njit(inline="always")
def _block_array(rows):
    """A (rows, LANES) array on the stack: LLVM knows it aliases nothing else."""
    return numba.carray(_stack_pointer(rows), (rows, LANES))


# --------------------------------------------------------------------------- the kernel
@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _lookup(values, offset, last, x0, inv_dx, x):
    """Linear interpolation, branch-free: the position is clamped before it becomes an index."""
    pos = (x - x0) * inv_dx
    pos = pos if pos > 0.0 else 0.0  # also maps NaN to 0
    pos = pos if pos < last else last
    i = np.int64(pos)  # np.int64, not int(): int() is a call that stops the vectoriser
    w = pos - i
    return (1.0 - w) * values[offset + i] + w * values[offset + i + 1]


@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _integrands(zdd, F_zf, F_zr, deformation):
    """The integrands of INTEGRALS, in that order."""
    return zdd * zdd, F_zf * F_zf, F_zr * F_zr, deformation * deformation


@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _stage(stage, t, dt, S, Y, KS, KG, P, T, values, A):
    """One RK4 stage of every lane, the SIMD loop: the rates k and integrands g at (t, Y),
    KS += w k and KG += w g with the stage's RK4 weight w, then Y = S + h k for the next stage."""
    w, h, first = _RK4_WEIGHT[stage], _RK4_NEXT[stage] * dt, stage == 0
    for j in range(LANES):
        p = _params_of(P, j)
        z, gam, phi, zd, gd, pd = Y[0, j], Y[1, j], Y[2, j], Y[3, j], Y[4, j], Y[5, j]
        x_f = T[_SPEED, j] * t
        x_r = x_f - T[_FOLLOW, j] * _wheelbase(gam, p)
        u_f = _lookup(values, np.int64(T[_OFF_F, j]), T[_LAST, j], T[_X0, j], T[_INV_DX, j], x_f)
        u_r = _lookup(values, np.int64(T[_OFF_R, j]), T[_LAST, j], T[_X0, j], T[_INV_DX, j], x_r)
        _, (zdd, gdd, _, pdd), (F_zf, F_zr, _, _), length, _ = _response(z, gam, 0.0, phi, zd, gd, 0.0, pd, u_f, u_r, p)
        k = (zd, gd, pd, zdd, gdd, pdd)
        g = _integrands(zdd, F_zf, F_zr, length - p[L0])
        for i in range(N_STATE):
            KS[i, j] = w * k[i] if first else KS[i, j] + w * k[i]
            Y[i, j] = S[i, j] + h * k[i]
        for i in range(N_INTEGRALS):
            KG[i, j] = w * g[i] if first else KG[i, j] + w * g[i]
        A[0, j] = zdd


@numba.njit(error_model="numpy", fastmath=FASTMATH, cache=True)
def _block(first, P, X0, row_table, n_steps, values, info, dt, means, ok, samples):
    """RK4 for the rows first .. first + LANES - 1 (the last block repeats its last row in the spare lanes)."""
    n = P.shape[0]
    Pb, T, S, Y = _block_array(N_PARAMS), _block_array(7), _block_array(N_STATE), _block_array(N_STATE)
    KS, KG, Q = _block_array(N_STATE), _block_array(N_INTEGRALS), _block_array(N_INTEGRALS)
    steps, good, acc = _block_array(1), _block_array(1), _block_array(1)
    longest = 0
    for j in range(LANES):
        r = min(first + j, n - 1)
        for i in range(N_PARAMS):
            Pb[i, j] = P[r, i]
        for i in range(7):
            T[i, j] = info[row_table[r], i]
        finite = True
        for i in range(N_STATE):
            finite = finite and np.isfinite(X0[r, i])
            S[i, j] = X0[r, i] if np.isfinite(X0[r, i]) else 0.0
            Y[i, j] = S[i, j]
        for i in range(N_INTEGRALS):
            Q[i, j] = 0.0
        good[0, j] = 1.0 if finite else 0.0
        steps[0, j] = n_steps[r]
        longest = max(longest, n_steps[r])
    store = samples.shape[0] > 0
    for k in range(longest):
        t = k * dt
        for stage in range(4):
            _stage(stage, t + _RK4_TIME[stage] * dt, dt, S, Y, KS, KG, Pb, T, values, acc)
            if stage == 0 and store:
                for j in range(LANES):
                    samples[k, first + j] = acc[0, j]  # z'' at t_k
        for j in range(LANES):
            live = k < steps[0, j]
            for i in range(N_INTEGRALS):
                Q[i, j] += dt / 6.0 * KG[i, j] if live else 0.0
            for i in range(N_STATE):
                S[i, j] += dt / 6.0 * KS[i, j]
            inside = (abs(S[0, j]) < 1.0) & (abs(S[1, j]) < 1.5) & (abs(S[3, j]) < np.inf) & (abs(S[5, j]) < np.inf)
            good[0, j] = good[0, j] if inside or not live else 0.0
            for i in range(N_STATE):  # a diverged lane restarts from rest, so no NaN reaches a table index
                S[i, j] = S[i, j] if inside else 0.0
                Y[i, j] = S[i, j]
    for j in range(LANES):
        r = first + j
        if r < n:
            ok[r] = good[0, j] > 0.0
            for i in range(N_INTEGRALS):
                means[r, i] = Q[i, j] / (steps[0, j] * dt)


@numba.njit(parallel=True, error_model="numpy", fastmath=FASTMATH, cache=True)
def _integrate_rows(P, X0, row_table, n_steps, values, info, dt, means, ok, samples):
    for b in numba.prange((P.shape[0] + LANES - 1) // LANES):
        _block(b * LANES, P, X0, row_table, n_steps, values, info, dt, means, ok, samples)


@dataclass
class RowResult:
    """What the kernel returns per row: `means` (n, N_INTEGRALS) of INTEGRALS over each row's run
    (NaN where the row diverged, `ok` False), and if asked z'' sampled at every step, (max steps, n)."""

    means: np.ndarray
    ok: np.ndarray
    samples: np.ndarray | None = None


def simulate_rows(tables: TableSet, P: np.ndarray, X0: np.ndarray, table: np.ndarray, n_steps: np.ndarray,
                  dt: float = DEFAULT_DT, samples: bool = False) -> RowResult:
    """Run the kernel on rows: parameter vectors P (n, N_PARAMS), start states X0 (n, 6, STATE order),
    the index of each row's table in `tables` and its number of RK4 steps of dt.

    Rows are sorted by length before they are cut into blocks, so that a block's
    lanes finish together; results come back in the caller's order.
    """
    P = np.ascontiguousarray(P, dtype=float)
    n = len(P)
    if P.shape != (n, N_PARAMS) or np.shape(X0) != (n, N_STATE):
        raise ValueError(f"P must be (n, {N_PARAMS}) and X0 (n, {N_STATE}), got {P.shape} and {np.shape(X0)}")
    table, n_steps = np.broadcast_to(table, n).astype(np.int64), np.broadcast_to(n_steps, n).astype(np.int64)
    if n and not (0 <= table.min() and table.max() < len(tables.info) and n_steps.min() >= 1):
        raise ValueError("every row needs a table of the set and at least one step")
    order = np.argsort(-n_steps, kind="stable")
    padded = -(-n // LANES) * LANES
    trace = np.zeros((int(n_steps.max(initial=0)) if samples else 0, padded))
    means, ok = np.full((n, N_INTEGRALS), np.nan), np.zeros(n, dtype=np.bool_)
    if n:
        _integrate_rows(P[order], np.ascontiguousarray(X0, dtype=float)[order], table[order], n_steps[order],
                        tables.values, tables.info, float(dt), means, ok, trace)
    back = np.argsort(order)
    means, ok = means[back], ok[back]
    means[~ok] = np.nan
    return RowResult(means, ok, trace[:, :n][:, back] if samples else None)


def warm_up() -> float:
    """Compile the kernel, or load it from numba's cache, by running it once; returns the seconds it took."""
    import time

    start = time.perf_counter()
    table = InputTable.build(ActuatorInputs(), 0.01)
    simulate_rows(TableSet.pack([table]), model.vector(Parameters())[None], np.zeros((1, N_STATE)), 0, 1,
                  samples=True)
    return time.perf_counter() - start


# --------------------------------------------------------------------------- one scenario, many designs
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


def start_states(P: np.ndarray, table: InputTable, start: str = "equilibrium") -> np.ndarray:
    """X0 (n, 6) of each design for a start of START_OPTIONS; NaN rows have no equilibrium."""
    X0 = np.zeros((len(P), N_STATE))
    if start != "zero":
        X0[:, :3] = equilibria(P, table, relax_slip=start == "rest")
    return X0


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
        self.tables = TableSet.pack([self.table])

    def evaluate(self, designs: list[Parameters] | np.ndarray, weighted: bool = False) -> BatchResult:
        """f1, f2, f3 (and f1w if `weighted`) for each design: Parameters or rows of model.vector."""
        if not isinstance(designs, np.ndarray):
            designs = np.array([model.vector(d) for d in designs])
        P = np.ascontiguousarray(designs, dtype=float)
        run = simulate_rows(self.tables, P, start_states(P, self.table, self.start), 0, self.n_steps, self.dt,
                            samples=weighted)
        ms = run.means
        F = {"f1": np.sqrt(ms[:, 0]), "f2": road_holding(ms[:, 1], ms[:, 2]), "f3": np.sqrt(ms[:, 3])}
        diverged = ~run.ok
        acc = None
        if weighted:
            acc = run.samples.T
            F["f1w"] = np.where(diverged, np.nan, weighted_rms(np.nan_to_num(acc), self.dt, axis=1))
        return BatchResult(F, diverged, acc)
