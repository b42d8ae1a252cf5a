"""numba-compiled copies of the closed-form equations, from the same source.

`model.py` (the paper model) and `pitch_generated.py` (the pitch model, generated from its
declaration) are plain numpy so that they work on arrays; the integrators call these compiled
twins. Each function is re-created with a namespace in which its callees are the compiled
versions, so one source of the equations serves both the accurate and the batched simulator.
Below them, the static solvers' work per column (their residuals and Newton steps).
"""
import types

import numba
import numpy as np

from . import model, pitch_generated
from .parameters import X_F0, X_R0

_CLOSED_FORM = ("positive", "tyre_load", "spring_geometry", "loaded_radii", "tyre_forces", "mass_matrix", "response",
                "wheelbase", "relaxed_rear_spin", "_total_mass")
PITCH_FUNCTIONS = ("positive", "kinematics", "wheelbase_rate", "tyre_gaps", "response")


def compile_module(module, names) -> dict:
    namespace = dict(vars(module))
    for name in names:
        source = getattr(module, name)
        python = types.FunctionType(source.__code__, namespace, name, source.__defaults__)
        namespace[name] = numba.njit(error_model="numpy", cache=True)(python)
    return namespace


_jit = compile_module(model, _CLOSED_FORM)
response, relaxed_rear_spin, _total_mass = _jit["response"], _jit["relaxed_rear_spin"], _jit["_total_mass"]
wheelbase = _jit["wheelbase"]
_pitch = compile_module(pitch_generated, PITCH_FUNCTIONS)
pitch_response, pitch_kinematics = _pitch["response"], _pitch["kinematics"]
pitch_wheelbase_rate, pitch_tyre_gaps = _pitch["wheelbase_rate"], _pitch["tyre_gaps"]


# The static solvers' residuals (model.equilibria, pitch_model.equilibria), column by column: numpy's cost there
# is per operation, and Newton evaluates them a few times per iteration on every row of a population.
@numba.njit(error_model="numpy", cache=True)
def rest_residuals(z, gam, u_f, u_r, P, relax_slip):
    """(2, n): model.forcing's q_z and q_gamma per weight at rest (beta and every rate zero; phi = 0, or with
    `relax_slip` the spin that slackens the rear slip spring) of the columns of P."""
    q = np.empty((2, z.size))
    for j in range(z.size):
        p = P[:, j]
        phi = relaxed_rear_spin(z[j], gam[j], u_r[j], p) if relax_slip else 0.0
        forces = response(z[j], gam[j], 0.0, phi, 0.0, 0.0, 0.0, 0.0, u_f[j], u_r[j], p)[0]
        weight = _total_mass(p) * max(p[model.G], 1.0)
        q[0, j], q[1, j] = forces[0] / weight, forces[1] / weight
    return q


@numba.njit(error_model="numpy", cache=True)
def table_heights(values, x0, inv_dx, x):
    """(n,): an InputTable's linear interpolation of `values` at the points x (n,), the kernel's arithmetic."""
    last = len(values) - 2.0
    heights = np.empty(x.size)
    for j in range(x.size):
        pos = (x[j] - x0) * inv_dx
        pos = pos if pos > 0.0 else 0.0  # also maps NaN to 0
        pos = pos if pos < last else last
        i = np.int64(pos)
        w = pos - i
        heights[j] = (1.0 - w) * values[i] + w * values[i + 1]
    return heights


@numba.njit(error_model="numpy", cache=True)
def pitch_wheelbases(z, theta, gamma, P):
    """(n,): the pitch model's wheelbase FT_x - RT_x (pitch_generated.kinematics) of the columns of P."""
    wheelbase = np.empty(z.size)
    for j in range(z.size):
        wheelbase[j] = pitch_kinematics(z[j], theta[j], gamma[j], P[:, j])[0]
    return wheelbase


@numba.njit(error_model="numpy", cache=True)
def pitch_rest_residuals(z, theta, gamma, u_f, u_r, P, masses):
    """(3, n): the pitch model's q_z, q_theta and q_gamma per weight at rest, its slips measured from the pose
    itself (pitch_model.with_start), of the columns of P (pitch_model.N_VECTOR, n); `masses`: the indices of every
    body's mass in P, in pitch_model.total_mass's order."""
    q, p = np.empty((3, z.size)), np.empty(P.shape[0])  # one buffer for every column's p: no allocation per column
    for j in range(z.size):
        p[:] = P[:, j]
        _, p[X_F0], p[X_R0], _, _ = pitch_kinematics(z[j], theta[j], gamma[j], p)
        forces = pitch_response(z[j], theta[j], gamma[j], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, u_f[j], u_r[j], 0.0,
                                0.0, p)[0]
        mass = 0.0  # pitch_model.total_mass's sum
        for i in masses:
            mass += p[i]
        weight = mass * max(p[model.G], 1.0)  # g has the same index in both models' vectors
        q[0, j], q[1, j], q[2, j] = forces[0] / weight, forces[1] / weight, forces[2] / weight
    return q


@numba.njit(error_model="numpy", cache=True)
def newton_steps(R, h):
    """(k, m): the Newton step -J^-1 r of each column of R (k, 2k + 1, m), model.newton's residuals at x, then at
    x + h e_j, then at x - h e_j: r = R[:, 0] and J's central differences, solved by Gaussian elimination with
    partial pivoting; NaN where J is singular or not finite."""
    k, m = R.shape[0], R.shape[2]
    step = np.full((k, m), np.nan)
    A = np.empty((k, k + 1))
    for c in range(m):
        for i in range(k):
            for j in range(k):
                A[i, j] = (R[i, 1 + j, c] - R[i, 1 + k + j, c]) / (2.0 * h)
            A[i, k] = -R[i, 0, c]
        regular = True
        for col in range(k):
            pivot = col
            for i in range(col + 1, k):
                pivot = i if abs(A[i, col]) > abs(A[pivot, col]) else pivot
            if not (abs(A[pivot, col]) > 0.0 and np.isfinite(A[pivot, col])):
                regular = False
                break
            for j in range(k + 1):
                A[col, j], A[pivot, j] = A[pivot, j], A[col, j]
            for i in range(col + 1, k):
                factor = A[i, col] / A[col, col]
                for j in range(col, k + 1):
                    A[i, j] -= factor * A[col, j]
        if regular:
            for i in range(k - 1, -1, -1):
                total = A[i, k]
                for j in range(i + 1, k):
                    total -= A[i, j] * step[j, c]
                step[i, c] = total / A[i, i]
    return step


@numba.njit(error_model="numpy", cache=True)
def newton_probes(x, going, h):
    """(k, (2k + 1) m): where model.newton evaluates the residuals of the columns `going` (m of them) of x (k, n):
    at x, then at x + h e_j, then at x - h e_j, a block of m columns each."""
    k, m = x.shape[0], going.size
    X = np.empty((k, (2 * k + 1) * m))
    for probe in range(2 * k + 1):
        for i in range(k):
            shift = h if probe == 1 + i else -h if probe == 1 + k + i else 0.0
            for c in range(m):
                X[i, probe * m + c] = x[i, going[c]] + shift
    return X


@numba.njit(error_model="numpy", cache=True)
def newton_advance(x, going, last, r, step, max_step, tolerance):
    """model.newton's move of the columns `going` of x (k, n), in place: each by its `step` (k, m), cut to
    max_step (k,), where its residuals r (k, m) are not all below `tolerance` or its step still shrinks tenfold
    on `last` (n,), the size of its previous one. Returns the columns that moved."""
    k, m = step.shape
    moved = np.zeros(m, dtype=np.bool_)
    for c in range(m):
        j = going[c]
        size = np.abs(step[0, c]) / max_step[0]
        unsettled = np.abs(r[0, c]) >= tolerance
        for i in range(1, k):
            v = np.abs(step[i, c]) / max_step[i]
            size = v if v > size or np.isnan(v) else size
            unsettled = unsettled or np.abs(r[i, c]) >= tolerance
        moved[c] = size > 0.0 and (size < last[j] / 10.0 or unsettled)
        if moved[c]:
            for i in range(k):
                x[i, j] = x[i, j] + step[i, c] / max(size, 1.0)
        last[j] = size
    return going[moved]
