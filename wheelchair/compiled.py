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
                "wheelbase")
PITCH_FUNCTIONS = ("positive", "kinematics", "wheelbase_rate", "tyre_gaps", "response")


def compile_module(module, names) -> dict:
    namespace = dict(vars(module))
    for name in names:
        source = getattr(module, name)
        python = types.FunctionType(source.__code__, namespace, name, source.__defaults__)
        namespace[name] = numba.njit(error_model="numpy", cache=True)(python)
    return namespace


_jit = compile_module(model, _CLOSED_FORM)
response = _jit["response"]
wheelbase = _jit["wheelbase"]
_pitch = compile_module(pitch_generated, PITCH_FUNCTIONS)
pitch_response, pitch_kinematics = _pitch["response"], _pitch["kinematics"]
pitch_wheelbase_rate, pitch_tyre_gaps = _pitch["wheelbase_rate"], _pitch["tyre_gaps"]


# The static solvers' residuals (model.equilibria, pitch_model.equilibria), column by column: numpy's cost there
# is per operation, and Newton evaluates them a few times per iteration on every row of a population.
@numba.njit(error_model="numpy", cache=True)
def rest_forces(z, gam, phi, u_f, u_r, P):
    """(2, n): model.forcing's q_z and q_gamma at rest (beta and every rate zero) of the columns of P."""
    q = np.empty((2, z.size))
    for j in range(z.size):
        q_z, q_g, _, _ = response(z[j], gam[j], 0.0, phi[j], 0.0, 0.0, 0.0, 0.0, u_f[j], u_r[j], P[:, j])[0]
        q[0, j], q[1, j] = q_z, q_g
    return q


@numba.njit(error_model="numpy", cache=True)
def pitch_wheelbases(z, theta, gamma, P):
    """(n,): the pitch model's wheelbase FT_x - RT_x (pitch_generated.kinematics) of the columns of P."""
    wheelbase = np.empty(z.size)
    for j in range(z.size):
        wheelbase[j] = pitch_kinematics(z[j], theta[j], gamma[j], P[:, j])[0]
    return wheelbase


@numba.njit(error_model="numpy", cache=True)
def pitch_rest_forces(z, theta, gamma, u_f, u_r, P):
    """(3, n): the pitch model's q_z, q_theta and q_gamma at rest, its slips measured from the pose itself
    (pitch_model.with_start), of the columns of P (pitch_model.N_VECTOR, n)."""
    q, p = np.empty((3, z.size)), np.empty(P.shape[0])  # one buffer for every column's p: no allocation per column
    for j in range(z.size):
        p[:] = P[:, j]
        _, p[X_F0], p[X_R0], _, _ = pitch_kinematics(z[j], theta[j], gamma[j], p)
        forces = pitch_response(z[j], theta[j], gamma[j], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, u_f[j], u_r[j], 0.0,
                                0.0, p)[0]
        q[0, j], q[1, j], q[2, j] = forces[0], forces[1], forces[2]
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
