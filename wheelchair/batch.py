"""Many simulations at once: the fast path of the optimiser.

The kernel's batch is a set of **rows**, one simulation each: a design in a
scenario. Every row has its own parameter vector (model.vector), start state,
input table and number of steps, so a study can put each design on several
roads, load cases and durations in one call (`simulate_rows`). `CaseEvaluator`
is the front end a study uses (every metric of metrics.METRICS, every scenario of
every design in one call per RK4 step); `BatchEvaluator` is its one-scenario form.

Choices, by measurement (`make bench`, docs/performance.md):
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
- the mean squares of metrics.MEAN_SQUARES are integrated along with the motion
  with the same RK4 weights, so the RMS values are continuous-time ones, as in the
  accurate simulator; their integrands are compiled from that table (`_integrands`).
- the ISO W_k weighting runs inside the kernel too, on z'' every dt / 2
  (RowResult), so f1w needs no stored history and costs ~10 % more time.
- a row whose state leaves a physical range (|z| > 1 m, |gamma| > 1.5 rad),
  turns non-finite, or starts from a non-finite state is flagged as diverged
  and gets NaN.
- **two precisions** (PRECISIONS): every kernel has a float32 twin compiled from its own source
  (`_single_precision_kernels`), the state, the stages, the samples and the W_k filter in float32, the
  running sums and the results in float64: twice the lanes per AVX-512 vector. The paper preset's numbers
  are double's.
- **the same bits whatever the split**: a row's result depends on that row alone, not on its
  block, its lane, the batch, the thread count, the process or the CPU (`FASTMATH`; tests in
  test_same_bits.py), so a study's evaluations can be spread over workers.

numba caches the compiled kernel on disk (`cache=True`), keyed on this file
only: after a change to model.py's closed form or to metrics.py's MEAN_SQUARES, touch this file. `warm_up()`
loads or compiles it: 4-10 s the first time on the 2-core machine,
depending on its load, and 0.2-0.3 s from the cache (the bench measures both).
"""
from __future__ import annotations

import ast
import copy
import functools
import inspect
import math
import os
import time
import types
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numba
import numpy as np
from llvmlite import ir as llvm_ir
from numba.core import cgutils
from numba.core import types as nb_types
from numba.core.errors import RequireLiteralValue
from numba.extending import intrinsic

from . import compiled, model, pitch_generated, pitch_model
from .metrics import MEAN_SQUARES, METRICS, SAMPLED, WEIGHTED, Instant, StaticState, Statistics, mean_squares, metrics
from .model import L0, Parameters
from .objectives import _wk_sos  # the W_k filter of weighted_rms, for a sample interval
from .parameters import PARAMETER_NAMES
from .road import ActuatorInputs, RoadExcitation
from .fields import PRECISIONS
from .simulate import START_OPTIONS

# numba's prange runs on OpenMP (libgomp), whose idle threads spin by default after each parallel loop: on
# two cores with two threads that burned a third more CPU time per RK4 stage and, between the kernel's calls
# (NSGA-II, the equilibria), a core the study's own thread or another job could use (docs/performance.md).
# Read when libgomp loads, at the first kernel call; a value already set is kept.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

DEFAULT_DT = 5e-3  # s: f_1..f_3 within ~1e-4 of the accurate simulator on the paper road (docs/performance.md)
TABLE_STEP = 5e-4  # m of road (or s of actuator time) between tabulated input values
LANES = 16  # rows per SIMD block: four AVX2 vectors of doubles, measured best of 4, 8, 16 (docs/performance.md)
N_PARAMS = len(PARAMETER_NAMES) + 1  # model.vector: the parameters, then l_0
STATE = ("z", "gamma", "phi", "zd", "gammad", "phid")
# Running integrals of each row: the mean squares of metrics.MEAN_SQUARES, in that order.
INTEGRALS = tuple(m.name for m in mean_squares("paper"))
# What each row gathers from its samples every dt / 2 (`_take_sample`), in this order: metrics.SAMPLED
# but the time the weighted samples span, which is the row's run time.
SAMPLE_STATISTICS = tuple(s for s in SAMPLED[:-1] if s != "pitch_peak")
STATISTICS = INTEGRALS + SAMPLE_STATISTICS  # the columns of RowResult.stats
_OFF_FRONT, _OFF_REAR, _PEAK_ACC, _TRAVEL_PEAK, _AW_SUM2, _AW_SUM4, _AW_PEAK = range(len(SAMPLE_STATISTICS))
# The static state of each row on level ground, the reference of the dynamic metrics (`static_references`).
REFERENCES = ("F0_zf", "F0_zr", "L0")
_F0_F, _F0_R, _L_STATIC = range(len(REFERENCES))
_N_SAMPLED = 4  # channels of a sample: z'', the front and rear tyre gaps r0 - r_s, the travel
# What else a stage passes to its integrands (`_accumulate`): the tyre loads, the spring length, theta''.
_E_F_ZF, _E_F_ZR, _E_LENGTH, _E_THETADD = range(4)
_N_INSTANT = 4
N_STATE, N_INTEGRALS, N_REFERENCES = len(STATE), len(INTEGRALS), len(REFERENCES)
N_SAMPLE_STATISTICS = len(SAMPLE_STATISTICS)
MAX_SECTIONS = 6  # second-order sections of the sample filter (W_k has 4)
_FILTER_STATES = 2 * MAX_SECTIONS  # a literal for _block_array
# No fast-math, not even FMA contraction ('contract'): which a * b + c LLVM fuses depends on how it
# optimised the code around it, and the kernel runs as two machine-code copies, `_block` compiled on its
# own and its copy linked into `_integrate_rows` and optimised again; a process that compiled the kernel
# runs the first, one that loaded it from numba's cache the second. With 'contract' the two differed at
# 1e-14 (issue 21), and so did CPUs with and without FMA. IEEE arithmetic gives every copy, CPU target,
# lane and thread the same bits, for 3 % more CPU time.
FASTMATH = False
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

    def inputs_at_start(self, wheelbase):
        """(U_f, U_r) at t = 0 for an array of wheelbases, as the kernel reads them (`_lookup`'s arithmetic):
        the road the kernel integrates on, so that its start is at rest on it."""
        x_r = -self.follow * np.asarray(wheelbase, dtype=float)
        return self._front_at_start, self._lookup(self.rear, x_r.ravel()).reshape(x_r.shape)

    @functools.cached_property
    def _front_at_start(self) -> float:
        return float(self._lookup(self.front, np.zeros(1))[0])

    def _lookup(self, values: np.ndarray, x: np.ndarray) -> np.ndarray:
        return compiled.table_heights(values, self.x0, 1.0 / self.dx, x)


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

    @functools.cached_property
    def single_values(self) -> np.ndarray:
        """The values in float32, for the single-precision kernels."""
        return self.values.astype(np.float32)


# --------------------------------------------------------------------------- the model, for SIMD lanes
_TRIG_TERMS = (8, 7)  # of cos and sin in the lanes (`_taylor`)
_TRIG_TERMS_SINGLE = (6, 5)  # in float32: within an ulp of float32 for |x| <= 1 rad


def _taylor(name: str, odd: bool, terms: int, single: bool = False):
    """cos or sin as a Taylor polynomial in Horner form.

    LLVM vectorises a loop only if every call in it has a vector form; numba's
    cos and sin call libm, which has none (no SVML in pip's llvmlite). The terms (`_TRIG_TERMS`) are as
    few as keep the polynomial within an ulp of libm for |x| <= 0.5 (the arm's and the chassis's angles
    stay within about 0.1 rad of level); the error grows to 8e-13 at 1 rad and 3e-10 at 1.5, where a
    row is dropped as diverged. 13 and 12 terms (good to 2e-16 at 1.5) cost 16 % more time per stage.
    """
    coefficients = [(-1.0) ** k / math.factorial(2 * k + odd) for k in range(terms)]
    number = "_float32({!r})" if single else "{!r}"
    lines = [f"def {name}(x):", "    x2 = x * x", "    r = " + number.format(coefficients[-1])]
    lines += ["    r = r * x2 + " + number.format(c) for c in reversed(coefficients[:-1])]
    lines.append("    return x * r" if odd else "    return r")
    namespace: dict = {"_float32": np.float32}
    exec("\n".join(lines), namespace)  # noqa: S102 - generated from the constants above
    return numba.njit(inline="always", fastmath=FASTMATH)(namespace[name])


def _lane_params(n_params: int = N_PARAMS):
    """(P_block, j) -> the tuple of lane j's parameters: a tuple, not an array view, keeps the loop vectorisable."""
    source = "def lane_params(P, j):\n    return (" + ", ".join(f"P[{i}, j]" for i in range(n_params)) + ",)\n"
    namespace: dict = {}
    exec(source, namespace)  # noqa: S102 - generated: one load per parameter
    return numba.njit(inline="always")(namespace["lane_params"])


def _undamped_tyre(stiffness, damping, compression, compression_rate):
    """The paper's tyre, c max(0, delta), as model.tyre_load of d = 0, in the paper model's lanes.

    With model.tyre_load itself the kernel's numbers moved by up to 2e-13 (LLVM fuses multiply-adds
    by the code around them), so the paper model's kernel keeps the paper's tyre, bit for bit, and
    refuses tyre dampers (`CaseEvaluator`): its studies with tyre damping run the pitch model.
    """
    return stiffness * np.maximum(0.0, compression)


def _lane_numpy(single: bool = False) -> Any:
    """The numpy the lanes' equations call: cos and sin by `_taylor`."""
    lane_np: Any = types.ModuleType("lane_np")
    lane_np.cos = _taylor("cos", False, _TRIG_TERMS_SINGLE[0] if single else _TRIG_TERMS[0], single)
    lane_np.sin = _taylor("sin", True, _TRIG_TERMS_SINGLE[1] if single else _TRIG_TERMS[1], single)
    lane_np.sqrt, lane_np.maximum = np.sqrt, np.maximum
    return lane_np


def _lane_functions(module, names, namespace: dict, single: bool) -> dict:
    """`module`'s functions `names` compiled for the lanes in `namespace` (inlined), in float32 if `single`."""
    for name in names:
        source = getattr(module, name)
        if single:
            namespace[name] = _in_single_precision(source, namespace, every_number=True)
        else:
            python = types.FunctionType(source.__code__, namespace, name, source.__defaults__)
            namespace[name] = numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)(python)
    return namespace


def _lane_model(single: bool = False) -> dict:
    """model.py's closed form compiled for the lanes: inlined, numpy's cos and sin replaced by `_taylor`,
    the tyre the paper's (`_undamped_tyre`)."""
    namespace = dict(vars(model)) | {"np": _lane_numpy(single), "_float32": np.float32}
    tyre = _undamped_tyre
    namespace["tyre_load"] = (_in_single_precision(tyre, namespace) if single else
                              numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)(tyre))
    return _lane_functions(model, [n for n in compiled._CLOSED_FORM if n != "tyre_load"], namespace, single)


_lane = _lane_model()
_response, _wheelbase = _lane["response"], _lane["wheelbase"]
_loaded_radii, _sin = _lane["loaded_radii"], _lane["np"].sin
_params_of = _lane_params()


def _stack_intrinsic(numba_type, llvm_type):
    """An intrinsic (rows) -> a pointer to stack memory for rows x LANES numbers of this type."""
    @intrinsic
    def stack_pointer(typingctx, rows):
        """Stack memory for `rows` x LANES numbers (rows a literal), in the function's entry block."""
        if not isinstance(rows, nb_types.IntegerLiteral):
            raise RequireLiteralValue(rows)
        size = rows.literal_value * LANES

        def codegen(context, builder, signature, args):
            pointer = cgutils.alloca_once(builder, llvm_ir.ArrayType(llvm_type, size))
            return builder.bitcast(pointer, llvm_ir.PointerType(llvm_type))
        return nb_types.CPointer(numba_type)(rows), codegen
    return stack_pointer


_stack_pointer = _stack_intrinsic(nb_types.float64, llvm_ir.DoubleType())
_stack_pointer_single = _stack_intrinsic(nb_types.float32, llvm_ir.FloatType())
_stack_pointer_index = _stack_intrinsic(nb_types.int32, llvm_ir.IntType(32))


@numba.njit(inline="always")
def _block_array(rows):
    """A (rows, LANES) array of doubles on the stack: LLVM knows it aliases nothing else."""
    return numba.carray(_stack_pointer(rows), (rows, LANES))


@numba.njit(inline="always")
def _single_array(rows):
    """`_block_array` of float32."""
    return numba.carray(_stack_pointer_single(rows), (rows, LANES))


@numba.njit(inline="always")
def _index_array(rows):
    """`_block_array` of int32: in the single-precision twins, a 64-bit load in the stage's loop would halve
    its vectors (LLVM sizes them by the widest type the loop loads). Tables hold fewer than 2**31 values."""
    return numba.carray(_stack_pointer_index(rows), (rows, LANES))


# The kernel's number type and its stack arrays: float64 here, float32 in the single-precision twin
# (`_single_precision_kernels`), whose sums (Q, W) stay `_block_array`s of doubles.
_real, _real_array = np.float64, _block_array


# --------------------------------------------------------------------------- the kernel
@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _describe_table(row, T, OFF, j):
    """Lane j's table: its row of TableSet.info into T, its offsets into OFF (exact: a float32 holds integers to
    2**24 only), its last position rounded down where float32 rounds it up, so the look-ups stay inside."""
    for i in range(7):
        T[i, j] = row[i]
    T[_LAST, j] = T[_LAST, j] if T[_LAST, j] <= row[_LAST] else np.nextafter(T[_LAST, j], _real(0.0))
    OFF[0, j], OFF[1, j] = np.int32(row[_OFF_F]), np.int32(row[_OFF_R])


@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _lookup(values, offset, last, x0, inv_dx, x):
    """Linear interpolation, branch-free: the position is clamped before it becomes an index."""
    pos = (x - x0) * inv_dx
    # Comparisons, not min/max, and np.int64, not int(): those are calls, which stop the vectoriser.
    pos = pos if pos > 0.0 else 0.0  # also maps NaN to 0
    pos = pos if pos < last else last
    # int32, not int64: AVX2 converts four doubles to int32 in one instruction, to int64 one at a time; unsigned
    # indices spare numba's wrap-around of negative ones. Tables hold fewer than 2**31 values.
    i = np.int32(pos)
    w = pos - _real(i)  # int32 - float32 would be a double
    k = np.uint64(offset) + np.uint64(i)
    return (1.0 - w) * values[k] + w * values[k + np.uint64(1)]


def _squares_of(squares: Sequence) -> Any:
    """(Instant) -> the tuple of the squared quantities of `squares` (metrics.MeanSquare), inlined in the lanes."""
    namespace = {f"quantity_{i}": numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)(m.quantity)
                 for i, m in enumerate(squares)}
    lines = ["def integrands(now):"] + [f"    q{i} = quantity_{i}(now)" for i in range(len(squares))]
    lines.append("    return (" + "".join(f"q{i} * q{i}, " for i in range(len(squares))) + ")")
    exec("\n".join(lines), namespace)  # noqa: S102 - generated from the table: one square per quantity
    return numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)(namespace["integrands"])


_integrands = _squares_of(mean_squares("paper"))


@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _stage(stage, t, dt, S, Y, KS, KG, P, R, T, OFF, values, A, E):
    """One RK4 stage of every lane, the SIMD loop: the rates k at (t, Y), KS += w k with the stage's RK4
    weight w, then Y = S + h k for the next stage. A gets the stage's value of each SAMPLED channel, E the
    quantities the integrands read (`_accumulate`)."""
    w, h, first = _RK4_WEIGHT[stage], _RK4_NEXT[stage] * dt, stage == 0
    for j in range(LANES):
        p = _params_of(P, j)
        z, gam, phi, zd, gd, pd = Y[0, j], Y[1, j], Y[2, j], Y[3, j], Y[4, j], Y[5, j]
        x_f = T[_SPEED, j] * t
        x_r = x_f - T[_FOLLOW, j] * _wheelbase(gam, p)
        u_f = _lookup(values, OFF[0, j], T[_LAST, j], T[_X0, j], T[_INV_DX, j], x_f)
        u_r = _lookup(values, OFF[1, j], T[_LAST, j], T[_X0, j], T[_INV_DX, j], x_r)
        _, (zdd, gdd, _, pdd), (F_zf, F_zr, _, _), length, _ = _response(z, gam, 0.0, phi, zd, gd, 0.0, pd, u_f, u_r, p)
        r_sf, r_sr = _loaded_radii(z, _sin(gam), u_f, u_r, p)
        travel = length - R[_L_STATIC, j]
        k = (zd, gd, pd, zdd, gdd, pdd)
        for i in range(N_STATE):
            KS[i, j] = w * k[i] if first else KS[i, j] + w * k[i]
            Y[i, j] = S[i, j] + h * k[i]
        A[0, j], A[1, j], A[2, j], A[3, j] = zdd, p[model.R0_F] - r_sf, p[model.R0_R] - r_sr, travel
        E[_E_F_ZF, j], E[_E_F_ZR, j], E[_E_LENGTH, j] = F_zf, F_zr, length
    for j in range(LANES):
        g = _integrands(Instant(A[0, j], E[_E_F_ZF, j], E[_E_F_ZR, j], E[_E_LENGTH, j], P[L0, j], R[_F0_F, j],
                                R[_F0_R, j], R[_L_STATIC, j], 0.0))
        _accumulate(stage, j, KG, g)


@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _accumulate(stage, j, KG, g):
    """KG += w g, lane j's integrands g with the stage's RK4 weight w.

    In a loop of its own, after the stage's: in the stage's loop, the integrands' seven sums made it 1.23x
    slower (LLVM's vector code runs out of registers; docs/performance.md)."""
    w, first = _RK4_WEIGHT[stage], stage == 0
    for i in range(len(g)):
        KG[i, j] = w * g[i] if first else KG[i, j] + w * g[i]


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
def _time_below_zero(g1, g2):
    """The fraction of an interval in which a quantity linear from g1 to g2 is below zero, branch-free."""
    below = (-g1 if g1 < 0.0 else 0.0) + (-g2 if g2 < 0.0 else 0.0)
    span = abs(g1) + abs(g2)
    return below / span if span > 0.0 else 0.0


@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _take_sample(index, first, X, gaps, live, h, sos, Z, W, aw, samples):
    """One sample of the SAMPLED channels X per lane (every dt / 2), into the sample statistics W of
    the lanes that are live: the peaks, the time off the road since the lane's previous sample
    (the tyre gaps linearly interpolated, so each lift-off and landing is timed to O(h^2)), and with
    a filter the W_k-weighted acceleration's sums. `gaps` holds the previous sample's tyre gaps."""
    if samples.shape[0] > 0:
        for j in range(LANES):
            samples[index, first + j] = X[0, j]
    interval = h if index > 0 else 0.0
    for j in range(LANES):
        on = live[0, j] > 0.0
        acc, travel = abs(X[0, j]), abs(X[3, j])
        W[_PEAK_ACC, j] = acc if on & (acc > W[_PEAK_ACC, j]) else W[_PEAK_ACC, j]
        W[_TRAVEL_PEAK, j] = travel if on & (travel > W[_TRAVEL_PEAK, j]) else W[_TRAVEL_PEAK, j]
        for i in range(2):
            off = interval * _time_below_zero(gaps[i, j], X[1 + i, j])
            W[_OFF_FRONT + i, j] += off if on else 0.0
            gaps[i, j] = X[1 + i, j] if on else gaps[i, j]
        aw[0, j] = X[0, j]
    if sos.shape[0] > 0:
        _filter(sos, Z, aw)
        for j in range(LANES):
            on, x = live[0, j] > 0.0, aw[0, j]
            W[_AW_SUM2, j] += x * x if on else 0.0
            W[_AW_SUM4, j] += x * x * x * x if on else 0.0
            W[_AW_PEAK, j] = abs(x) if on & (abs(x) > W[_AW_PEAK, j]) else W[_AW_PEAK, j]


@numba.njit(error_model="numpy", fastmath=FASTMATH, cache=True)
def _block(first, P, R, X0, row_table, n_steps, values, info, dt, sos, stats, ok, samples):
    """RK4 for the rows first .. first + LANES - 1 (the last block repeats its last row in the spare lanes)."""
    n = P.shape[0]
    Pb, T, Rb = _real_array(N_PARAMS), _real_array(7), _real_array(N_REFERENCES)
    OFF = _index_array(2)
    S, Y, KS = _real_array(N_STATE), _real_array(N_STATE), _real_array(N_STATE)
    KG, Q = _real_array(N_INTEGRALS), _block_array(N_INTEGRALS)
    Z, W, aw = _real_array(_FILTER_STATES), _block_array(N_SAMPLE_STATISTICS), _real_array(1)
    acc, mid, gaps = _real_array(_N_SAMPLED), _real_array(_N_SAMPLED), _real_array(2)
    E = _real_array(_N_INSTANT)
    steps, good, live = _real_array(1), _real_array(1), _real_array(1)
    longest = 0
    for j in range(LANES):
        r = min(first + j, n - 1)
        for i in range(N_PARAMS):
            Pb[i, j] = P[r, i]
        _describe_table(info[row_table[r]], T, OFF, j)
        for i in range(N_REFERENCES):
            Rb[i, j] = R[r, i]
        finite = True
        for i in range(N_STATE):
            finite = finite and np.isfinite(X0[r, i])
            S[i, j] = X0[r, i] if np.isfinite(X0[r, i]) else 0.0
            Y[i, j] = S[i, j]
        for i in range(N_INTEGRALS):
            Q[i, j] = 0.0
        for i in range(_FILTER_STATES):
            Z[i, j] = 0.0
        for i in range(N_SAMPLE_STATISTICS):
            W[i, j] = 0.0
        gaps[0, j], gaps[1, j] = 0.0, 0.0
        good[0, j] = 1.0 if finite else 0.0
        steps[0, j] = n_steps[r]
        longest = max(longest, n_steps[r])
    h = 0.5 * dt
    for k in range(longest):
        t = _real(k) * dt
        for j in range(LANES):
            live[0, j] = 1.0 if k < steps[0, j] else 0.0
        for stage in range(4):
            _stage(stage, t + _RK4_TIME[stage] * dt, dt, S, Y, KS, KG, Pb, Rb, T, OFF, values, acc, E)
            if stage == 0:  # the channels at t_k
                _take_sample(2 * k, first, acc, gaps, live, h, sos, Z, W, aw, samples)
            elif stage == 1:
                for i in range(_N_SAMPLED):
                    for j in range(LANES):
                        mid[i, j] = acc[i, j]
            elif stage == 2:  # at t_k + dt / 2: the mean of the two midpoint stages, O(dt^3)
                for i in range(_N_SAMPLED):
                    for j in range(LANES):
                        mid[i, j] = 0.5 * (mid[i, j] + acc[i, j])
                _take_sample(2 * k + 1, first, mid, gaps, live, h, sos, Z, W, aw, samples)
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
            run_time, n_samples = steps[0, j] * dt, 2.0 * steps[0, j]
            for i in range(N_INTEGRALS):
                stats[r, i] = Q[i, j] / run_time
            for i in range(2):  # the last half step, after the last sample: as that sample
                W[_OFF_FRONT + i, j] += h if gaps[i, j] < 0.0 else 0.0
            for i in range(N_SAMPLE_STATISTICS):
                scale = 1.0 / run_time if i <= _OFF_REAR else 1.0 / n_samples if i in (_AW_SUM2, _AW_SUM4) else 1.0
                stats[r, N_INTEGRALS + i] = W[i, j] * scale


@numba.njit(parallel=True, error_model="numpy", fastmath=FASTMATH, cache=True)
def _integrate_rows(P, R, X0, row_table, n_steps, values, info, dt, sos, stats, ok, samples):
    for b in numba.prange((P.shape[0] + LANES - 1) // LANES):
        _block(b * LANES, P, R, X0, row_table, n_steps, values, info, dt, sos, stats, ok, samples)


PAPER_KERNEL_UNDAMPED = ("the batched kernel runs the paper model with the paper's undamped tyres (d_zf = d_zr = 0): "
                         "choose model pitch for a study with tyre damping (simulate runs either model with it)")


# --------------------------------------------------------------------------- the pitch model's kernel
# The pitch model (MODEL.md §12, pitch_generated.py) in the same SIMD design, in functions of its own: the
# paper model's compiled kernel stays exactly as it was, and so do its numbers, bit for bit (one block for
# both models behind a switch moved them by 1e-15: LLVM's fused multiply-adds depend on the code around).
# Its front spin beta is coupled to the pitch through the slip, so all ten states stay; its tyre dampers
# read the road's rates (the tables' slopes).
N_PARAMS_PITCH = pitch_model.N_VECTOR
PITCH_STATE = ("z", "theta", "gamma", "beta", "phi", "zd", "thetad", "gammad", "betad", "phid")
PITCH_INTEGRALS = tuple(m.name for m in MEAN_SQUARES)
PITCH_SAMPLE_STATISTICS = SAMPLED[:-1]
PITCH_STATISTICS = PITCH_INTEGRALS + PITCH_SAMPLE_STATISTICS  # the columns of a pitch RowResult's stats
(_P_OFF_FRONT, _P_OFF_REAR, _P_PEAK_ACC, _P_TRAVEL_PEAK, _P_PITCH_PEAK, _P_AW_SUM2, _P_AW_SUM4,
 _P_AW_PEAK) = range(len(PITCH_SAMPLE_STATISTICS))
PITCH_REFERENCES = REFERENCES + ("theta0",)
_THETA_STATIC = len(REFERENCES)
_N_SAMPLED_PITCH = 5  # channels of a sample: the seat's z'', the tyre gaps, the travel, theta - theta0
N_STATE_PITCH, N_PITCH_INTEGRALS, N_PITCH_REFERENCES = len(PITCH_STATE), len(PITCH_INTEGRALS), len(PITCH_REFERENCES)
N_PITCH_SAMPLE_STATISTICS = len(PITCH_SAMPLE_STATISTICS)
_N_VELOCITIES_PITCH = N_STATE_PITCH // 2  # the accelerations a stage passes to its RK4 sums


def _pitch_lane_model(single: bool = False) -> dict:
    """pitch_generated's equations compiled for the lanes, as `_lane_model` does model.py's."""
    namespace = dict(vars(pitch_generated)) | {"np": _lane_numpy(single), "_float32": np.float32}
    return _lane_functions(pitch_generated, compiled.PITCH_FUNCTIONS, namespace, single)


_pitch = _pitch_lane_model()
_pitch_response, _pitch_kinematics = _pitch["response"], _pitch["kinematics"]
_pitch_wheelbase_rate, _pitch_tyre_gaps = _pitch["wheelbase_rate"], _pitch["tyre_gaps"]
_pitch_params_of = _lane_params(N_PARAMS_PITCH)
_pitch_integrands = _squares_of(MEAN_SQUARES)


@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _slope(values, offset, last, x0, inv_dx, x):
    """The slope of `_lookup`'s interpolation at x (of its segment; 0 where x is clamped)."""
    pos = (x - x0) * inv_dx
    inside = (pos > 0.0) & (pos < last)
    pos = pos if pos > 0.0 else 0.0
    pos = pos if pos < last else last
    # As `_lookup`'s index: int32 and unsigned. The signed int64 one, with numba's wrap-around of negative
    # indices, kept the single-precision pitch kernel's stage loop scalar (1.7x its time).
    k = np.uint64(offset) + np.uint64(np.int32(pos))
    slope = (values[k + np.uint64(1)] - values[k]) * inv_dx
    return slope if inside else 0.0


@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _inputs(T, OFF, j, values, t, wheelbase, wheelbase_rate):
    """(U_f, U_r, U_f', U_r') of lane j at time t: its table read at the front contact and a wheelbase behind."""
    offset_f, offset_r = OFF[0, j], OFF[1, j]
    last, x0, inv_dx, speed, follow = T[_LAST, j], T[_X0, j], T[_INV_DX, j], T[_SPEED, j], T[_FOLLOW, j]
    x_f = speed * t
    x_r = x_f - follow * wheelbase
    u_f, u_r = _lookup(values, offset_f, last, x0, inv_dx, x_f), _lookup(values, offset_r, last, x0, inv_dx, x_r)
    ud_f = _slope(values, offset_f, last, x0, inv_dx, x_f) * speed
    ud_r = _slope(values, offset_r, last, x0, inv_dx, x_r) * (speed - follow * wheelbase_rate)
    return u_f, u_r, ud_f, ud_r


@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _stage_pitch(stage, t, dt, S, Y, KS, KG, P, R, T, OFF, values, A, E, K):
    """`_stage` for the pitch model: its ten states, z'' of the seat, theta'' integrated, theta sampled; K holds
    the stage's accelerations."""
    w, h, first = _RK4_WEIGHT[stage], _RK4_NEXT[stage] * dt, stage == 0
    for j in range(LANES):
        p = _pitch_params_of(P, j)
        z, th, gam, beta, phi = Y[0, j], Y[1, j], Y[2, j], Y[3, j], Y[4, j]
        zd, thd, gd, bd, pd = Y[5, j], Y[6, j], Y[7, j], Y[8, j], Y[9, j]
        wheelbase = _pitch_kinematics(z, th, gam, p)[0]
        u_f, u_r, ud_f, ud_r = _inputs(T, OFF, j, values, t, wheelbase, _pitch_wheelbase_rate(z, th, gam, zd, thd, gd, p))
        _, acc, (F_zf, F_zr, _, _), length, _, seat = _pitch_response(z, th, gam, beta, phi, zd, thd, gd, bd, pd,
                                                                       u_f, u_r, ud_f, ud_r, p)
        gap_f, gap_r = _pitch_tyre_gaps(z, th, gam, u_f, u_r, p)
        travel = length - R[_L_STATIC, j]
        K[0, j], K[1, j], K[2, j], K[3, j], K[4, j] = acc[0], acc[1], acc[2], acc[3], acc[4]
        A[0, j], A[1, j], A[2, j], A[3, j], A[4, j] = seat, gap_f, gap_r, travel, th - R[_THETA_STATIC, j]
        E[_E_F_ZF, j], E[_E_F_ZR, j], E[_E_LENGTH, j], E[_E_THETADD, j] = F_zf, F_zr, length, acc[1]
    # The RK4 sums in loops of their own too (12 % less time than in the stage's loop; no gain in the paper
    # model's): the rates of the positions are the velocities in Y, those of the velocities the accelerations K.
    for i in range(N_STATE_PITCH):
        for j in range(LANES):
            rate = Y[i + 5, j] if i < 5 else K[i - 5, j]
            KS[i, j] = w * rate if first else KS[i, j] + w * rate
    for i in range(N_STATE_PITCH):  # Y's positions first: they read its velocities
        for j in range(LANES):
            rate = Y[i + 5, j] if i < 5 else K[i - 5, j]
            Y[i, j] = S[i, j] + h * rate
    for j in range(LANES):
        g = _pitch_integrands(Instant(A[0, j], E[_E_F_ZF, j], E[_E_F_ZR, j], E[_E_LENGTH, j], P[L0, j], R[_F0_F, j],
                                      R[_F0_R, j], R[_L_STATIC, j], E[_E_THETADD, j]))
        _accumulate(stage, j, KG, g)


@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _take_pitch_sample(index, first, X, gaps, live, h, sos, Z, W, aw, samples):
    """`_take_sample` of the pitch model, with its pitch peak: one sample of the SAMPLED channels X per lane
    (every dt / 2), into the sample statistics W of
    the lanes that are live: the peaks, the time off the road since the lane's previous sample
    (the tyre gaps linearly interpolated, so each lift-off and landing is timed to O(h^2)), and with
    a filter the W_k-weighted acceleration's sums. `gaps` holds the previous sample's tyre gaps."""
    if samples.shape[0] > 0:
        for j in range(LANES):
            samples[index, first + j] = X[0, j]
    interval = h if index > 0 else 0.0
    for j in range(LANES):
        on = live[0, j] > 0.0
        acc, travel, pitch = abs(X[0, j]), abs(X[3, j]), abs(X[4, j])
        W[_P_PEAK_ACC, j] = acc if on & (acc > W[_P_PEAK_ACC, j]) else W[_P_PEAK_ACC, j]
        W[_P_TRAVEL_PEAK, j] = travel if on & (travel > W[_P_TRAVEL_PEAK, j]) else W[_P_TRAVEL_PEAK, j]
        W[_P_PITCH_PEAK, j] = pitch if on & (pitch > W[_P_PITCH_PEAK, j]) else W[_P_PITCH_PEAK, j]
        for i in range(2):
            off = interval * _time_below_zero(gaps[i, j], X[1 + i, j])
            W[_P_OFF_FRONT + i, j] += off if on else 0.0
            gaps[i, j] = X[1 + i, j] if on else gaps[i, j]
        aw[0, j] = X[0, j]
    if sos.shape[0] > 0:
        _filter(sos, Z, aw)
        for j in range(LANES):
            on, x = live[0, j] > 0.0, aw[0, j]
            W[_P_AW_SUM2, j] += x * x if on else 0.0
            W[_P_AW_SUM4, j] += x * x * x * x if on else 0.0
            W[_P_AW_PEAK, j] = abs(x) if on & (abs(x) > W[_P_AW_PEAK, j]) else W[_P_AW_PEAK, j]


@numba.njit(inline="always", error_model="numpy", fastmath=FASTMATH)
def _inside_pitch(S, j):
    """Whether lane j's state is in the physical range (|z| < 1 m, angles < 1.5 rad) and finite."""
    rates = (abs(S[5, j]) < np.inf) & (abs(S[6, j]) < np.inf) & (abs(S[7, j]) < np.inf) & (abs(S[8, j]) < np.inf)
    angles = (abs(S[1, j]) < 1.5) & (abs(S[2, j]) < 1.5) & (abs(S[3, j]) < np.inf) & (abs(S[4, j]) < np.inf)
    return (abs(S[0, j]) < 1.0) & angles & rates & (abs(S[9, j]) < np.inf)


@numba.njit(error_model="numpy", fastmath=FASTMATH, cache=True)
def _pitch_block(first, P, R, X0, row_table, n_steps, values, info, dt, sos, stats, ok, samples):
    """`_block` of the pitch model: RK4 for the rows first .. first + LANES - 1."""
    n, n_params, n_state = P.shape[0], N_PARAMS_PITCH, N_STATE_PITCH
    Pb, T, Rb = _real_array(N_PARAMS_PITCH), _real_array(7), _real_array(N_PITCH_REFERENCES)
    OFF = _index_array(2)
    S, Y, KS = _real_array(N_STATE_PITCH), _real_array(N_STATE_PITCH), _real_array(N_STATE_PITCH)
    KG, Q = _real_array(N_PITCH_INTEGRALS), _block_array(N_PITCH_INTEGRALS)
    Z, W, aw = _real_array(_FILTER_STATES), _block_array(N_PITCH_SAMPLE_STATISTICS), _real_array(1)
    acc, mid, gaps = _real_array(_N_SAMPLED_PITCH), _real_array(_N_SAMPLED_PITCH), _real_array(2)
    E, K = _real_array(_N_INSTANT), _real_array(_N_VELOCITIES_PITCH)
    steps, good, live = _real_array(1), _real_array(1), _real_array(1)
    longest = 0
    for j in range(LANES):
        r = min(first + j, n - 1)
        for i in range(n_params):
            Pb[i, j] = P[r, i]
        _describe_table(info[row_table[r]], T, OFF, j)
        for i in range(N_PITCH_REFERENCES):
            Rb[i, j] = R[r, i]
        finite = True
        for i in range(n_state):
            finite = finite and np.isfinite(X0[r, i])
            S[i, j] = X0[r, i] if np.isfinite(X0[r, i]) else 0.0
            Y[i, j] = S[i, j]
        for i in range(N_PITCH_INTEGRALS):
            Q[i, j] = 0.0
        for i in range(_FILTER_STATES):
            Z[i, j] = 0.0
        for i in range(N_PITCH_SAMPLE_STATISTICS):
            W[i, j] = 0.0
        gaps[0, j], gaps[1, j] = 0.0, 0.0
        good[0, j] = 1.0 if finite else 0.0
        steps[0, j] = n_steps[r]
        longest = max(longest, n_steps[r])
    h = 0.5 * dt
    for k in range(longest):
        t = _real(k) * dt
        for j in range(LANES):
            live[0, j] = 1.0 if k < steps[0, j] else 0.0
        for stage in range(4):
            _stage_pitch(stage, t + _RK4_TIME[stage] * dt, dt, S, Y, KS, KG, Pb, Rb, T, OFF, values, acc, E, K)
            if stage == 0:  # the channels at t_k
                _take_pitch_sample(2 * k, first, acc, gaps, live, h, sos, Z, W, aw, samples)
            elif stage == 1:
                for i in range(_N_SAMPLED_PITCH):
                    for j in range(LANES):
                        mid[i, j] = acc[i, j]
            elif stage == 2:  # at t_k + dt / 2: the mean of the two midpoint stages, O(dt^3)
                for i in range(_N_SAMPLED_PITCH):
                    for j in range(LANES):
                        mid[i, j] = 0.5 * (mid[i, j] + acc[i, j])
                _take_pitch_sample(2 * k + 1, first, mid, gaps, live, h, sos, Z, W, aw, samples)
        for j in range(LANES):
            for i in range(N_PITCH_INTEGRALS):
                Q[i, j] += dt / 6.0 * KG[i, j] if live[0, j] > 0.0 else 0.0
            for i in range(n_state):
                S[i, j] += dt / 6.0 * KS[i, j]
            inside = _inside_pitch(S, j)
            good[0, j] = good[0, j] if inside or live[0, j] == 0.0 else 0.0
            for i in range(n_state):  # a diverged lane restarts from rest, so no NaN reaches a table index
                S[i, j] = S[i, j] if inside else 0.0
                Y[i, j] = S[i, j]
    for j in range(LANES):
        r = first + j
        if r < n:
            ok[r] = good[0, j] > 0.0
            run_time, n_samples = steps[0, j] * dt, 2.0 * steps[0, j]
            for i in range(N_PITCH_INTEGRALS):
                stats[r, i] = Q[i, j] / run_time
            for i in range(2):  # the last half step, after the last sample: as that sample
                W[_P_OFF_FRONT + i, j] += h if gaps[i, j] < 0.0 else 0.0
            for i in range(N_PITCH_SAMPLE_STATISTICS):
                scale = 1.0 / run_time if i <= _P_OFF_REAR else 1.0 / n_samples if i in (_P_AW_SUM2, _P_AW_SUM4) else 1.0
                stats[r, N_PITCH_INTEGRALS + i] = W[i, j] * scale


@numba.njit(parallel=True, error_model="numpy", fastmath=FASTMATH, cache=True)
def _integrate_pitch_rows(P, R, X0, row_table, n_steps, values, info, dt, sos, stats, ok, samples):
    for b in numba.prange((P.shape[0] + LANES - 1) // LANES):
        _pitch_block(b * LANES, P, R, X0, row_table, n_steps, values, info, dt, sos, stats, ok, samples)


# --------------------------------------------------------------------------- the single-precision twins
# Each kernel above compiled again from its own source with every float literal a float32 (and in the
# models' equations every number), in a namespace where `_real` is np.float32, `_real_array` a float32 stack
# array and the lanes' equations float32: the state, the stages, the samples and the W_k filter in float32,
# 16 lanes to an AVX-512 vector instead of 8, while the running sums Q and W and every result stay float64.
# Within 2e-4 of the double kernel on every metric where the chair keeps its tyres on the road (8e-5
# measured; docs/performance.md). Cached by numba like the double kernels (their source is this file's),
# but for the pitch model's parallel loop (below).
class _SinglePrecision(ast.NodeTransformer):
    """Float literals as _float32(...); with `every_number` (the models' equations, whose integers are all
    arithmetic) integers too, but not indices or exponents (x ** 2 keeps x's type)."""

    def __init__(self, every_number: bool):
        self.every_number = every_number

    def visit_Constant(self, node: ast.Constant) -> ast.AST:
        value = node.value
        if isinstance(value, float) or (self.every_number and type(value) is int):
            call = ast.Call(ast.Name("_float32", ast.Load()), [ast.Constant(float(value))], [])
            return ast.copy_location(call, node)
        return node

    def visit_Subscript(self, node: ast.Subscript) -> ast.AST:
        node.value = self.visit(node.value)
        return node

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        if isinstance(node.op, ast.Pow):
            node.left = self.visit(node.left)
            return node
        return self.generic_visit(node)


def _in_single_precision(function, namespace: dict, every_number: bool = False, name: str | None = None,
                         **options):
    """`function` (Python or numba's) compiled from its source in float32 into `namespace`, as `name`
    (default its own), with its jit options and `options`."""
    python = getattr(function, "py_func", function)
    jit_options = dict(getattr(function, "targetoptions", {"inline": "always", "error_model": "numpy"})) | options
    jit_options.pop("nopython", None)
    lines, first_line = inspect.getsourcelines(python)
    tree = ast.parse("".join(lines))
    definition = tree.body[0]
    assert isinstance(definition, ast.FunctionDef)
    definition.decorator_list, definition.name = [], name or python.__name__
    tree = ast.fix_missing_locations(_SinglePrecision(every_number).visit(tree))
    ast.increment_lineno(tree, first_line - 1)
    exec(compile(tree, inspect.getsourcefile(python) or "<single>", "exec"), namespace)  # noqa: S102 - our own source
    namespace[python.__name__] = numba.njit(**jit_options)(namespace[definition.name])
    return namespace[python.__name__]


@functools.cache
def _single_precision_kernels() -> tuple[Any, Any]:
    """The single-precision twins of `_integrate_rows` and `_integrate_pitch_rows`, built at their first use (0.09 s
    of parsing and transforming that a process of double-precision studies need not pay at import)."""
    lane, pitch = _lane_model(single=True), _pitch_lane_model(single=True)
    namespace = dict(globals()) | {
        "_real": np.float32, "_real_array": _single_array, "_float32": np.float32,
        "_RK4_WEIGHT": tuple(map(np.float32, _RK4_WEIGHT)), "_RK4_TIME": tuple(map(np.float32, _RK4_TIME)),
        "_RK4_NEXT": tuple(map(np.float32, _RK4_NEXT)),
        "_response": lane["response"], "_wheelbase": lane["wheelbase"], "_loaded_radii": lane["loaded_radii"],
        "_sin": lane["np"].sin, "_pitch_response": pitch["response"], "_pitch_kinematics": pitch["kinematics"],
        "_pitch_wheelbase_rate": pitch["wheelbase_rate"], "_pitch_tyre_gaps": pitch["tyre_gaps"]}
    for function in (_describe_table, _lookup, _slope, _inputs, _accumulate, _filter, _time_below_zero, _take_sample,
                     _take_pitch_sample, _inside_pitch, _stage, _stage_pitch):
        _in_single_precision(function, namespace)
    for block in (_block, _pitch_block):
        _in_single_precision(block, namespace, name=block.py_func.__name__ + "_single", cache=True)
    # The pitch model's parallel loop is compiled in each process (1.6 s), not cached: cached, it holds the copy of
    # the block that LLVM optimised again inside it, whose stage loop no longer vectorises in float32 (24 against
    # 14 ms per population on one thread); compiled here, it calls the block's own cached code.
    return (_in_single_precision(_integrate_rows, namespace, name="_integrate_rows_single", cache=True),
            _in_single_precision(_integrate_pitch_rows, namespace, name="_integrate_pitch_rows_single"))


def kernel(model_name: str, precision: str):
    """The batched kernel of a model (MODELS) in a precision (PRECISIONS)."""
    rows = (_integrate_rows, _integrate_pitch_rows) if precision == "double" else _single_precision_kernels()
    return rows[model_name == "pitch"]


@dataclass
class RowResult:
    """What the kernel returns per row (NaN where the row diverged, `ok` False).

    `stats` (n, len(STATISTICS)): per row, the time averages of INTEGRALS over the row's
    run, the fractions of the run each tyre spent off the road, the peaks of |z''| and of
    the travel |L - L0|, and the mean square, mean fourth power and peak of the filtered
    z'' (the W_k weighting for f1w, vdv and crest; NaN without a filter). The channels are
    sampled every dt / 2: at t_k RK4's first stage, at t_k + dt / 2 the mean of its two
    midpoint stages, which is the midpoint value to O(dt^3). Sampled every 5 ms instead,
    f1w came out 0.5 % low.
    `samples` (2 max steps, n), if asked: the z'' samples, the first 2 n_steps[r] of row r.
    """

    stats: np.ndarray
    ok: np.ndarray
    samples: np.ndarray | None = None

    @property
    def means(self) -> np.ndarray:
        """(n, N_INTEGRALS): the time averages of INTEGRALS."""
        return self.stats[:, :N_INTEGRALS]

    @property
    def filtered(self) -> np.ndarray:
        """(n, 1): the mean square of the filtered z''."""
        return self.stats[:, [STATISTICS.index("aw_ms")]]

    columns: tuple[str, ...] = STATISTICS  # the columns of `stats` (PITCH_STATISTICS for the pitch model)

    def statistics(self, duration) -> Statistics:
        """The rows' statistics as metrics.metrics takes them (arrays); `duration` (s) of each row. Those the
        paper model does not gather (theta''^2, the pitch peak) are 0."""
        zero = {name: np.zeros(len(self.stats)) for name in PITCH_STATISTICS if name not in self.columns}
        return zero | dict(zip(self.columns, self.stats.T)) | {"aw_duration": np.asarray(duration, float)}


def simulate_rows(tables: TableSet, P: np.ndarray, X0: np.ndarray, table, n_steps, dt: float = DEFAULT_DT,
                  sos: np.ndarray | None = None, samples: bool = False, references: np.ndarray | None = None,
                  model_name: str = "paper", precision: str = "double") -> RowResult:
    """Run the kernel on rows: parameter vectors P (n, N_PARAMS), start states X0 (n, 6, STATE order),
    (of the pitch model: P (n, N_PARAMS_PITCH) of pitch_model.vector, X0 (n, 10, PITCH_STATE order)),
    the index of each row's table in `tables` and its number of RK4 steps of dt (scalars apply to all).
    `sos`: second-order sections (scipy's layout) for the filtered z'', designed for a sample interval dt / 2.
    `references` (n, N_REFERENCES): each row's static state on level ground (`static_references`, the default).
    `precision`: "double", or "single" for the float32 twins (PRECISIONS).

    Rows are sorted by length before they are cut into blocks, so that a block's
    lanes finish together; results come back in the caller's order.
    """
    P = np.ascontiguousarray(P, dtype=float)
    n, pitch = len(P), model_name == "pitch"
    n_params, n_state = (N_PARAMS_PITCH, N_STATE_PITCH) if pitch else (N_PARAMS, N_STATE)
    if P.shape != (n, n_params) or np.shape(X0) != (n, n_state):
        raise ValueError(f"P must be (n, {n_params}) and X0 (n, {n_state}), got {P.shape} and {np.shape(X0)}")
    table, n_steps = np.broadcast_to(table, n).astype(np.int64), np.broadcast_to(n_steps, n).astype(np.int64)
    if n and not (0 <= table.min() and table.max() < len(tables.info) and n_steps.min() >= 1):
        raise ValueError("every row needs a table of the set and at least one step")
    sos = np.zeros((0, 6)) if sos is None else np.ascontiguousarray(sos, dtype=float)
    if sos.ndim != 2 or sos.shape[1] != 6 or len(sos) > MAX_SECTIONS or not np.all(sos[:, 3] == 1.0):
        raise ValueError(f"sos must be at most {MAX_SECTIONS} second-order sections with a0 = 1")
    if references is None:
        references = pitch_references(P) if pitch else static_references(P)
    R = np.ascontiguousarray(references, dtype=float)
    order = np.argsort(-n_steps, kind="stable")
    trace = np.zeros((2 * int(n_steps.max(initial=0)) if samples else 0, -(-n // LANES) * LANES))
    columns = PITCH_STATISTICS if pitch else STATISTICS
    stats, ok = np.empty((n, len(columns))), np.zeros(n, dtype=np.bool_)
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}, got {precision!r}")
    single = precision == "single"
    if single:  # the W_k filter's sections in float32 too: in float64 they made its loops mixed, 9 % of the kernel
        sos = sos.astype(np.float32)
    if n:
        kernel(model_name, precision)(P[order], R[order], np.ascontiguousarray(X0, dtype=float)[order], table[order],
                                      n_steps[order], tables.single_values if single else tables.values,
                                      tables.info, np.float32(dt) if single else float(dt), sos, stats, ok, trace)
    back = np.argsort(order)
    stats, ok = stats[back], ok[back]
    stats[~ok] = np.nan
    if len(sos) == 0:
        stats[:, columns.index("aw_ms"):] = np.nan
    return RowResult(stats, ok, trace[:, :n][:, back] if samples else None, columns)


def warm_up() -> float:
    """Compile both models' kernels in both precisions and the static solvers, or load them from numba's cache,
    by running each once; returns the seconds it took."""
    start = time.perf_counter()
    table = InputTable.build(ActuatorInputs(), 0.01)
    tables, P = TableSet.pack([table]), model.vector(Parameters())[None]
    rows, X0 = pitch_start(pitch_model.vector(Parameters())[None], [table], 0)
    for precision in PRECISIONS:
        simulate_rows(tables, P, start_states(P, [table]), 0, 1, samples=True, precision=precision)
        simulate_rows(tables, rows, X0, 0, 1, samples=True, model_name="pitch", precision=precision)
    return time.perf_counter() - start


# --------------------------------------------------------------------------- start states; one scenario, many designs
def _at_rest(P: np.ndarray, grounds, row_case, solve) -> np.ndarray:
    """(n, 3): solve(rows, inputs) (model.equilibria or pitch_model.equilibria) of rows P (n, ...), each on its
    case's ground at t = 0: `grounds` has one per case, anything with `inputs_at_start` (an InputTable: the road
    the kernel reads; an excitation: the road itself), and `row_case` the index of each row's."""
    rest = np.full((len(P), 3), np.nan)
    row_case = np.broadcast_to(row_case, len(P))
    for c, ground in enumerate(grounds):
        mine = np.flatnonzero(row_case == c)
        if len(mine):
            rest[mine] = solve(P[mine].T, ground.inputs_at_start).T
    return rest


def start_states(P: np.ndarray, grounds, start: str = "equilibrium", row_case=0) -> np.ndarray:
    """X0 (n, 6) of rows P (n, N_PARAMS) for a start of START_OPTIONS: each row at rest at t = 0 on its case's
    ground (`_at_rest`; the kernel's are its InputTables), by model.equilibria, the accurate simulator's solver;
    NaN rows have no equilibrium."""
    X0 = np.zeros((len(P), N_STATE))
    if start != "zero":
        X0[:, :3] = _at_rest(P, grounds, row_case, lambda p, inputs: model.equilibria(p, inputs, start == "rest"))
    return X0


def static_references(P: np.ndarray) -> np.ndarray:
    """(n, N_REFERENCES) of rows P: each row's static state on level ground (MODEL.md §11), as
    metrics.static_state gives it for one design: the tyres' static loads and the spring's static
    length, from model.equilibria. NaN rows have no equilibrium, or one with a tyre in the air."""
    p = np.asarray(P, dtype=float).T
    z, gam, _ = model.equilibria(p, both_tyres=True)
    cg, sg = np.cos(gam), np.sin(gam)
    F_zf, F_zr, _, _ = model.tyre_forces(z, cg, sg, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, p)
    length, _ = model.spring_geometry(cg, sg, p)
    return np.stack([F_zf, F_zr, length], axis=1)


def pitch_references(P: np.ndarray) -> np.ndarray:
    """`static_references` of pitch-model rows P (n, N_PARAMS_PITCH): the tyres' static loads, the spring's
    static length and the static pitch, from pitch_model.equilibria (the accurate simulator's solver)."""
    P = np.asarray(P, dtype=float).T
    z, theta, gamma = pitch_model.equilibria(P)
    zero = 0.0 * z
    _, _, (F_zf, F_zr, _, _), length, _, _ = pitch_generated.response(
        z, theta, gamma, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero,
        pitch_model.with_start(P, (z, theta, gamma)))
    return np.stack([F_zf, F_zr, length, theta], axis=1)


def pitch_start(P: np.ndarray, grounds, row_case, start: str = "equilibrium") -> tuple[np.ndarray, np.ndarray]:
    """(P, X0) of pitch-model rows P (n, N_PARAMS_PITCH): each row at rest on its case's ground at t = 0
    (`_at_rest`: the pose of pitch_model.equilibria, NaN where there is none; y = 0 for the start "zero"), and its
    slips measured from there. `row_case`: the index of each row's ground."""
    P = np.array(P, dtype=float)
    X0 = np.zeros((len(P), N_STATE_PITCH))
    if start != "zero":
        X0[:, :3] = _at_rest(P, grounds, row_case, pitch_model.equilibria)
    P.T[:] = pitch_model.with_start(P.T, np.nan_to_num(X0[:, :3]).T)
    return P, X0


@dataclass(frozen=True)
class _CaseGroup:
    """The cases of a CaseEvaluator that share an RK4 step: one kernel call."""

    cases: np.ndarray  # their indices in the evaluator's list
    dt: float
    inputs: list[InputTable]  # one per case, as `tables` packs them
    tables: TableSet
    n_steps: np.ndarray

    def run(self, P: np.ndarray, start: str, weighted: bool, model_name: str = "paper", precision: str = "double"
            ) -> tuple[dict[str, Any], np.ndarray]:
        """Every metric of rows P (len(cases), n_designs, N_PARAMS or N_PARAMS_PITCH), flat, and which rows
        ran to the end."""
        rows, case = P.reshape(-1, P.shape[2]), np.repeat(np.arange(len(self.cases)), P.shape[1])
        if model_name == "pitch":
            R = pitch_references(rows)
            rows, X0 = pitch_start(rows, self.inputs, case, start)
        else:
            R, X0 = static_references(rows), start_states(rows, self.inputs, start, case)
        run = simulate_rows(self.tables, rows, X0, case, self.n_steps[case], self.dt,
                            sos=_wk_sos(self.dt / 2) if weighted else None, references=R, model_name=model_name,
                            precision=precision)
        theta = R[:, _THETA_STATIC] if model_name == "pitch" else np.zeros(len(rows))
        static = StaticState(R[:, _F0_F], R[:, _F0_R], R[:, _L_STATIC], R[:, _L_STATIC] - rows[:, L0], theta)
        values = metrics(run.statistics(self.n_steps[case] * self.dt), static)
        return {name: v for name, v in values.items() if weighted or name not in WEIGHTED}, run.ok


def _shared_table(excitation, duration: float, max_wheelbase: float, built: dict) -> InputTable:
    """InputTable.build, a road's heights computed once for all the cases that drive it as far, at any speed
    (a road table is in distance: a robustness matrix runs each road at several speeds and loads)."""
    if not isinstance(excitation, RoadExcitation):
        return InputTable.build(excitation, duration, max_wheelbase)
    key = (excitation.profile, round(excitation.speed * duration, 6))
    if key not in built:
        built[key] = InputTable.build(excitation, duration, max_wheelbase)
    return replace(built[key], speed=excitation.speed)


class CaseEvaluator:
    """Every metric (metrics.METRICS) of many designs in several cases, each an excitation and a
    duration: their input tables are built once, and every design in every case of the same RK4
    step is one row of a single kernel call. With `weighted` False, f1w, vdv and crest are left
    out (NaN), ~10 % faster. `model_name`: the paper model's rows (model.vector) or the pitch model's
    (pitch_model.vector); `precision`: the kernel's (PRECISIONS)."""

    def __init__(self, cases, dt=DEFAULT_DT, start: str = "equilibrium", max_wheelbase: float = 1.0,
                 weighted: bool = True, model_name: str = "paper", precision: str = "double"):
        """`dt`: the RK4 step, s, one for every case or one per case (Scenario.time_step).
        `max_wheelbase` (m) bounds d2 + d of every design: the roads are tabulated that far behind the start."""
        if start not in START_OPTIONS:
            raise ValueError(f"start must be one of {', '.join(START_OPTIONS)}, got {start!r}")
        if precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}, got {precision!r}")
        self.start, self.weighted, self.n_cases = start, bool(weighted), len(cases)
        self.model_name, self.precision = model_name, precision
        self.n_params = N_PARAMS_PITCH if model_name == "pitch" else N_PARAMS
        steps = np.broadcast_to(np.asarray(dt, dtype=float), (len(cases),))
        self.groups: list[_CaseGroup] = []
        built: dict[tuple, InputTable] = {}
        for step in dict.fromkeys(steps.tolist()):  # in the order of the cases
            mine = np.flatnonzero(steps == step)
            durations = np.array([float(cases[c][1]) for c in mine])
            inputs = [_shared_table(cases[c][0], cases[c][1], max_wheelbase, built) for c in mine]
            self.groups.append(_CaseGroup(mine, step, inputs, TableSet.pack(inputs),
                                          np.round(durations / step).astype(np.int64)))

    def weighted_too(self) -> "CaseEvaluator":
        """The same cases, their tables shared, with f1w, vdv and crest too."""
        twin = copy.copy(self)
        twin.weighted = True
        return twin

    def evaluate_cases(self, P: np.ndarray) -> dict[str, np.ndarray]:
        """{metric: (n_cases, n_designs)} for rows P (n_cases, n_designs, N_PARAMS); NaN where a row diverged."""
        return self.run(P)[0]

    def run(self, P: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """evaluate_cases, and which rows ran to the end (n_cases, n_designs)."""
        P = np.asarray(P, dtype=float)
        if P.ndim != 3 or P.shape[0] != self.n_cases or P.shape[2] != self.n_params:
            raise ValueError(f"P must be ({self.n_cases}, n, {self.n_params}), got {P.shape}")
        if self.model_name == "paper" and np.any(P[:, :, [model.D_ZF, model.D_ZR]] != 0.0):
            raise ValueError(PAPER_KERNEL_UNDAMPED)
        out = {name: np.full(P.shape[:2], np.nan) for name in METRICS}
        ok = np.zeros(P.shape[:2], dtype=bool)
        for group in self.groups:
            values, good = group.run(P[group.cases], self.start, self.weighted, self.model_name, self.precision)
            for name, v in values.items():
                out[name][group.cases] = np.reshape(v, (len(group.cases), -1))
            ok[group.cases] = good.reshape(len(group.cases), -1)
        return out, ok


@dataclass
class BatchResult:
    """Every metric of each design (rows); NaN rows diverged or had no equilibrium."""

    F: dict[str, np.ndarray]
    diverged: np.ndarray

    def matrix(self, names) -> np.ndarray:
        return np.stack([self.F[name] for name in names], axis=1)


class BatchEvaluator:
    """Simulates whole populations on one precomputed excitation: CaseEvaluator with one case."""

    def __init__(self, excitation, duration: float, dt: float = DEFAULT_DT, start: str = "equilibrium",
                 max_wheelbase: float = 1.0, model_name: str = "paper", precision: str = "double"):
        self.cases = CaseEvaluator([(excitation, duration)], dt, start, max_wheelbase, weighted=False,
                                   model_name=model_name, precision=precision)
        self.model_name = model_name
        self.duration, self.dt, self.start = float(duration), float(dt), start
        self.n_steps = int(self.cases.groups[0].n_steps[0])
        self.table, self.tables = self.cases.groups[0].inputs[0], self.cases.groups[0].tables

    def evaluate(self, designs: list[Parameters] | np.ndarray, weighted: bool = False) -> BatchResult:
        """Every metric for each design (Parameters or rows of model.vector, of pitch_model.vector for the pitch
        model); f1w, vdv and crest if `weighted`."""
        if not isinstance(designs, np.ndarray):
            vector = pitch_model.vector if self.model_name == "pitch" else model.vector
            designs = np.array([vector(d) for d in designs])
        cases = self.cases.weighted_too() if weighted else self.cases
        values, ok = cases.run(np.asarray(designs, dtype=float)[None])
        return BatchResult({name: v[0] for name, v in values.items()}, ~ok[0])
