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
- the ISO W_k weighting runs inside the kernel too, on z'' every dt / 2
  (RowResult), so f1w needs no stored history and costs ~10 % more time.
- a row whose state leaves a physical range (|z| > 1 m, |gamma| > 1.5 rad),
  turns non-finite, or starts from a non-finite state is flagged as diverged
  and gets NaN.

numba caches the compiled kernel on disk (`cache=True`), keyed on this file
only: after a change to model.py's closed form, touch this file. `warm_up()`
loads or compiles it (with the equilibria): 4-10 s the first time on the 2-core
machine, depending on its load, and 0.2-0.3 s from the cache (the bench measures both).
"""
from __future__ import annotations

import math
import time
import types
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from llvmlite import ir as llvm_ir
from numba.core import cgutils
from numba.core import types as nb_types
from numba.core.errors import RequireLiteralValue
from numba.extending import intrinsic

from . import compiled, model
from .model import L0, Parameters
from .objectives import _wk_sos, road_holding  # the W_k filter of weighted_rms, for a sample interval
from .parameters import PARAMETER_NAMES
from .road import ActuatorInputs, RoadExcitation
from .simulate import START_OPTIONS

DEFAULT_DT = 5e-3  # s: f_1..f_3 within ~1e-4 of the accurate simulator on the paper road (README)
TABLE_STEP = 5e-4  # m of road (or s of actuator time) between tabulated input values
LANES = 16  # rows per SIMD block: four AVX2 vectors of doubles, measured best of 4, 8, 16 (README)
N_PARAMS = len(PARAMETER_NAMES) + 1  # model.vector: the parameters, then l_0
STATE = ("z", "gamma", "phi", "zd", "gammad", "phid")
# Running integrals of each row; `_integrands` gives their integrands in this order.
# A new metric that is a time average is one more name here and one more value there.
INTEGRALS = ("zdd^2", "F_zf^2", "F_zr^2", "deformation^2")
N_STATE, N_INTEGRALS = len(STATE), len(INTEGRALS)
MAX_SECTIONS = 6  # second-order sections of the sample filter (W_k has 4)
_FILTER_STATES = 2 * MAX_SECTIONS  # a literal for _block_array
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
    """cos or sin as a Taylor polynomial in Horner form: within 4e-16 of libm for |x| <= 2, 6e-14 at 3
    (a row whose |gamma| passes 1.5 is dropped as diverged).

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
    lane_np: Any = types.ModuleType("lane_np")
    lane_np.cos, lane_np.sin = _taylor("cos", False, 13), _taylor("sin", True, 12)
    lane_np.sqrt, lane_np.maximum = np.sqrt, np.maximum
    namespace = dict(vars(model)) | {"np": lane_np}
    for name in compiled._CLOSED_FORM + ("relaxed_rear_spin",):
        source = getattr(model, name)
        python = types.FunctionType(source.__code__, namespace, name, source.__defaults__)
        namespace[name] = numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)(python)
    return namespace


_lane = _lane_model()
_response, _wheelbase, _relaxed_rear_spin = _lane["response"], _lane["wheelbase"], _lane["relaxed_rear_spin"]
_params_of = _lane_params()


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
    # Comparisons, not min/max, and np.int64, not int(): those are calls, which stop the vectoriser.
    pos = pos if pos > 0.0 else 0.0  # also maps NaN to 0
    pos = pos if pos < last else last
    i = np.int64(pos)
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


@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _filter(sos, Z, X):
    """The samples X (one per lane) through the cascade of second-order sections `sos` in place,
    section states in Z: direct form II transposed, as scipy.signal.sosfilt (a0 = 1)."""
    for s in range(sos.shape[0]):
        b0, b1, b2, a1, a2 = sos[s, 0], sos[s, 1], sos[s, 2], sos[s, 4], sos[s, 5]
        for j in range(LANES):
            x = X[0, j]
            y = b0 * x + Z[2 * s, j]
            Z[2 * s, j] = b1 * x - a1 * y + Z[2 * s + 1, j]
            Z[2 * s + 1, j] = b2 * x - a2 * y
            X[0, j] = y


@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _take_sample(index, first, x, live, sos, Z, F, samples):
    """One z'' sample per lane: stored if asked, filtered, and its square added to F where the lane is live."""
    if samples.shape[0] > 0:
        for j in range(LANES):
            samples[index, first + j] = x[0, j]
    if sos.shape[0] > 0:
        _filter(sos, Z, x)
        for j in range(LANES):
            F[0, j] += x[0, j] * x[0, j] if live[0, j] > 0.0 else 0.0


@numba.njit(error_model="numpy", fastmath=FASTMATH, cache=True)
def _block(first, P, X0, row_table, n_steps, values, info, dt, sos, means, filtered, ok, samples):
    """RK4 for the rows first .. first + LANES - 1 (the last block repeats its last row in the spare lanes)."""
    n = P.shape[0]
    Pb, T, S, Y = _block_array(N_PARAMS), _block_array(7), _block_array(N_STATE), _block_array(N_STATE)
    KS, KG, Q = _block_array(N_STATE), _block_array(N_INTEGRALS), _block_array(N_INTEGRALS)
    Z, F = _block_array(_FILTER_STATES), _block_array(1)
    steps, good, live, acc, mid = _block_array(1), _block_array(1), _block_array(1), _block_array(1), _block_array(1)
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
        for i in range(_FILTER_STATES):
            Z[i, j] = 0.0
        F[0, j] = 0.0
        good[0, j] = 1.0 if finite else 0.0
        steps[0, j] = n_steps[r]
        longest = max(longest, n_steps[r])
    for k in range(longest):
        t = k * dt
        for j in range(LANES):
            live[0, j] = 1.0 if k < steps[0, j] else 0.0
        for stage in range(4):
            _stage(stage, t + _RK4_TIME[stage] * dt, dt, S, Y, KS, KG, Pb, T, values, acc)
            if stage == 0:  # z'' at t_k
                _take_sample(2 * k, first, acc, live, sos, Z, F, samples)
            elif stage == 1:
                for j in range(LANES):
                    mid[0, j] = acc[0, j]
            elif stage == 2:  # z'' at t_k + dt / 2: the mean of the two midpoint stages, O(dt^3)
                for j in range(LANES):
                    mid[0, j] = 0.5 * (mid[0, j] + acc[0, j])
                _take_sample(2 * k + 1, first, mid, live, sos, Z, F, samples)
        for j in range(LANES):
            for i in range(N_INTEGRALS):
                Q[i, j] += dt / 6.0 * KG[i, j] if live[0, j] > 0.0 else 0.0
            for i in range(N_STATE):
                S[i, j] += dt / 6.0 * KS[i, j]
            inside = (abs(S[0, j]) < 1.0) & (abs(S[1, j]) < 1.5) & (abs(S[3, j]) < np.inf) & (abs(S[5, j]) < np.inf)
            good[0, j] = good[0, j] if inside or live[0, j] == 0.0 else 0.0
            for i in range(N_STATE):  # a diverged lane restarts from rest, so no NaN reaches a table index
                S[i, j] = S[i, j] if inside else 0.0
                Y[i, j] = S[i, j]
    for j in range(LANES):
        r = first + j
        if r < n:
            ok[r] = good[0, j] > 0.0
            for i in range(N_INTEGRALS):
                means[r, i] = Q[i, j] / (steps[0, j] * dt)
            filtered[r, 0] = F[0, j] / (2.0 * steps[0, j])


@numba.njit(parallel=True, error_model="numpy", fastmath=FASTMATH, cache=True)
def _integrate_rows(P, X0, row_table, n_steps, values, info, dt, sos, means, filtered, ok, samples):
    for b in numba.prange((P.shape[0] + LANES - 1) // LANES):
        _block(b * LANES, P, X0, row_table, n_steps, values, info, dt, sos, means, filtered, ok, samples)


@dataclass
class RowResult:
    """What the kernel returns per row (NaN where the row diverged, `ok` False).

    `means` (n, N_INTEGRALS): the time averages of INTEGRALS over the row's run.
    `filtered` (n, 1): the mean square of z'' sampled every dt / 2 and passed through
    the filter given (the W_k weighting for f1w), NaN without one. At t_k the sample is
    RK4's first stage; at t_k + dt / 2, the mean of its two midpoint stages, which is the
    midpoint value to O(dt^3). Sampled every 5 ms instead, f1w came out 0.5 % low.
    `samples` (2 max steps, n), if asked: those samples, the first 2 n_steps[r] of row r.
    """

    means: np.ndarray
    filtered: np.ndarray
    ok: np.ndarray
    samples: np.ndarray | None = None


def simulate_rows(tables: TableSet, P: np.ndarray, X0: np.ndarray, table, n_steps, dt: float = DEFAULT_DT,
                  sos: np.ndarray | None = None, samples: bool = False) -> RowResult:
    """Run the kernel on rows: parameter vectors P (n, N_PARAMS), start states X0 (n, 6, STATE order),
    the index of each row's table in `tables` and its number of RK4 steps of dt (scalars apply to all).
    `sos`: second-order sections (scipy's layout) for `filtered`, designed for a sample interval dt / 2.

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
    sos = np.zeros((0, 6)) if sos is None else np.ascontiguousarray(sos, dtype=float)
    if sos.ndim != 2 or sos.shape[1] != 6 or len(sos) > MAX_SECTIONS or not np.all(sos[:, 3] == 1.0):
        raise ValueError(f"sos must be at most {MAX_SECTIONS} second-order sections with a0 = 1")
    order = np.argsort(-n_steps, kind="stable")
    trace = np.zeros((2 * int(n_steps.max(initial=0)) if samples else 0, -(-n // LANES) * LANES))
    means, filtered, ok = np.empty((n, N_INTEGRALS)), np.empty((n, 1)), np.zeros(n, dtype=np.bool_)
    if n:
        _integrate_rows(P[order], np.ascontiguousarray(X0, dtype=float)[order], table[order], n_steps[order],
                        tables.values, tables.info, float(dt), sos, means, filtered, ok, trace)
    back = np.argsort(order)
    means, filtered, ok = means[back], filtered[back], ok[back]
    means[~ok], filtered[~ok | (len(sos) == 0)] = np.nan, np.nan
    return RowResult(means, filtered, ok, trace[:, :n][:, back] if samples else None)


def warm_up() -> float:
    """Compile the kernel and the equilibria, or load them from numba's cache, by running them once;
    returns the seconds it took."""
    start = time.perf_counter()
    tables, P = TableSet.pack([InputTable.build(ActuatorInputs(), 0.01)]), model.vector(Parameters())[None]
    simulate_rows(tables, P, start_states(P, tables), 0, 1, samples=True)
    return time.perf_counter() - start


# --------------------------------------------------------------------------- start states; one scenario, many designs
@numba.njit(error_model="numpy", cache=True)
def _equilibria(P, values, info, row_table, relax_slip, max_iterations, tol, out):
    """Newton's method on q_z = q_gamma = 0 for each row, from the design pose; a finite-difference Jacobian."""
    h = 1e-7
    for r in range(P.shape[0]):
        p, T = P[r], info[row_table[r]]
        total = p[model.M_S] + p[model.M_C] + p[model.M_FT] + p[model.M_RT]
        u_f = _lookup(values, np.int64(T[_OFF_F]), T[_LAST], T[_X0], T[_INV_DX], 0.0)
        z = u_f - total * p[model.G] / (p[model.C_ZF] + p[model.C_ZR])
        gam = np.arcsin(min(max((p[model.R0_R] - (p[model.B] - p[model.A])) / p[model.D], -1.0), 1.0))
        for _ in range(max_iterations):
            r1, r2 = _static_residual(z, gam, p, T, values, relax_slip, total)
            if max(abs(r1), abs(r2)) < tol:
                break
            a1, a2 = _static_residual(z + h, gam, p, T, values, relax_slip, total)
            b1, b2 = _static_residual(z, gam + h, p, T, values, relax_slip, total)
            j11, j21, j12, j22 = (a1 - r1) / h, (a2 - r2) / h, (b1 - r1) / h, (b2 - r2) / h
            det = j11 * j22 - j12 * j21
            z, gam = z - (j22 * r1 - j12 * r2) / det, gam - (j11 * r2 - j21 * r1) / det
        r1, r2 = _static_residual(z, gam, p, T, values, relax_slip, total)
        if abs(r1) < 1e-8 and abs(r2) < 1e-8:
            out[r, 0], out[r, 1], out[r, 2] = z, gam, _static_spin(z, gam, p, T, values, relax_slip)
        else:
            out[r, 0], out[r, 1], out[r, 2] = np.nan, np.nan, np.nan


@numba.njit(inline="always", error_model="numpy")
def _static_spin(z, gam, p, T, values, relax_slip):
    """phi at rest: 0 (MODEL.md §5), or with `relax_slip` the slack-slip phi."""
    if not relax_slip:
        return 0.0
    u_r = _lookup(values, np.int64(T[_OFF_R]), T[_LAST], T[_X0], T[_INV_DX], -T[_FOLLOW] * _wheelbase(gam, p))
    return _relaxed_rear_spin(z, gam, u_r, p)


@numba.njit(inline="always", error_model="numpy")
def _static_residual(z, gam, p, T, values, relax_slip, total):
    """(q_z / total mass, q_gamma) at rest at (z, gamma), with the inputs under the tyres at t = 0."""
    u_f = _lookup(values, np.int64(T[_OFF_F]), T[_LAST], T[_X0], T[_INV_DX], 0.0)
    u_r = _lookup(values, np.int64(T[_OFF_R]), T[_LAST], T[_X0], T[_INV_DX], -T[_FOLLOW] * _wheelbase(gam, p))
    phi = _static_spin(z, gam, p, T, values, relax_slip)
    (q_z, q_g, _, _), _, _, _, _ = _response(z, gam, 0.0, phi, 0.0, 0.0, 0.0, 0.0, u_f, u_r, p)
    return q_z / total, q_g


def equilibria(P: np.ndarray, tables: InputTable | TableSet, relax_slip: bool = False, row_table=0,
               max_iterations: int = 50, tol: float = 1e-10) -> np.ndarray:
    """Static equilibrium (z, gamma, phi) of each row on its table at t = 0; NaN rows did not converge.

    The same equations as model.equilibrium (q_z = q_gamma = 0 at rest, beta = 0, phi = 0
    or, with `relax_slip`, the slack-slip phi), solved per row by Newton's method, so a
    row's result does not depend on its batch.
    """
    tables = TableSet.pack([tables]) if isinstance(tables, InputTable) else tables
    P = np.ascontiguousarray(P, dtype=float)
    out = np.empty((len(P), 3))
    _equilibria(P, tables.values, tables.info, np.broadcast_to(row_table, len(P)).astype(np.int64),
                bool(relax_slip), int(max_iterations), float(tol), out)
    return out


def start_states(P: np.ndarray, tables: InputTable | TableSet, start: str = "equilibrium", row_table=0) -> np.ndarray:
    """X0 (n, 6) of each row for a start of START_OPTIONS; NaN rows have no equilibrium."""
    X0 = np.zeros((len(P), N_STATE))
    if start != "zero":
        X0[:, :3] = equilibria(P, tables, start == "rest", row_table)
    return X0


@dataclass
class BatchResult:
    """Objectives of each design (rows); NaN rows diverged or had no equilibrium."""

    F: dict[str, np.ndarray]
    diverged: np.ndarray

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
        run = simulate_rows(self.tables, P, start_states(P, self.tables, self.start), 0, self.n_steps, self.dt,
                            sos=_wk_sos(self.dt / 2) if weighted else None)
        ms = run.means
        F = {"f1": np.sqrt(ms[:, 0]), "f2": road_holding(ms[:, 1], ms[:, 2]), "f3": np.sqrt(ms[:, 3])}
        if weighted:
            F["f1w"] = np.sqrt(run.filtered[:, 0])
        return BatchResult(F, ~run.ok)
