"""The pitching chair (MODEL.md §12) at run time: its parameter vector and its static equilibrium.

The equations are `pitch_generated.py`, generated from the declaration in pitch.py; they
read the vector of `vector`: model.vector's (PARAMETER_NAMES, then l_0), then x_f0 and x_r0,
the tyre centres' x at the run's start equilibrium, from which the slips are measured.

`equilibria` is the one static solver of this model, for both simulators: Newton's method
(model.newton, the paper model's) on the z, theta and gamma equations at rest (every velocity,
spin and slip zero), vectorised over rows, on the road heights under the tyres at t = 0 of the
ground it is given (`inputs_at_start`: the excitation itself in the accurate simulator, the road
table the kernel integrates in the kernel).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from . import compiled, model
from . import pitch_generated as equations
from .model import heights_under, level_ground
from .parameters import INDEX, L0, X_F0, X_R0, ParameterError, Parameters

N_VECTOR = X_R0 + 1
MASSES = ("m_s", "m_c", "m_ft", "m_rt", "m_u")
_MAX_STEP = np.array([0.01, 0.02, 0.02])  # m, rad, rad: a Newton step is cut to keep the chair on its wheels


def total_mass(p) -> np.ndarray:
    """Every body's mass, the user's included (p a vector or (N_VECTOR, n) rows)."""
    return sum(p[INDEX[name]] for name in MASSES)


def vector(params: Parameters, start=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The vector the generated equations read, with the slips measured from `start` (z, theta, gamma)."""
    return with_start(np.append(model.vector(params), [0.0, 0.0]), start)


def with_start(p: np.ndarray, start) -> np.ndarray:
    """p with x_f0, x_r0 those of the pose `start` = (z, theta, gamma) (vectors or (N_VECTOR, n) rows)."""
    p = np.array(p, dtype=float)
    z, theta, gamma = start
    _, x_f, x_r, _, _ = equations.kinematics(z, theta, gamma, p)
    p[X_F0], p[X_R0] = x_f, x_r
    return p


def _residual(x: np.ndarray, P: np.ndarray, inputs: Callable) -> np.ndarray:
    """(q_z, q_theta, q_gamma) / weight at rest at the poses x (3, n), slips zero there."""
    z, theta, gamma = x
    u_f, u_r = heights_under(inputs, compiled.pitch_wheelbases(z, theta, gamma, P))
    return compiled.pitch_rest_forces(z, theta, gamma, u_f, u_r, P) / (total_mass(P) * np.maximum(P[INDEX["g"]], 1.0))


def equilibria(P: np.ndarray, inputs: Callable = level_ground, max_iterations: int = 60) -> np.ndarray:
    """(3, n): the rest pose (z, theta, gamma) of each row of P (N_VECTOR, n); NaN where there is none.

    `inputs(wheelbase)` gives the road heights (U_f, U_r) under the tyres at t = 0 (arrays; an excitation's
    `inputs_at_start`); the rear one depends on the pose through the wheelbase FT_x - RT_x.
    """
    P = np.asarray(P, dtype=float).reshape(N_VECTOR, -1)
    gamma_c = model.design_arm_angle(P)
    weight = total_mass(P) * P[INDEX["g"]]
    # From the design pose laid on the road, both tyres on it: heave with the rear's height (the rear centre
    # hangs from the arm's joint under S) and pitch the front to its own, both less the static sag (from a
    # pose with a tyre off the road Newton may find an equilibrium on one tyre).
    u_f0, u_r0 = heights_under(inputs, P[INDEX["d2"]] + P[INDEX["d"]] * np.cos(gamma_c))
    x = np.array([u_r0 - weight / (P[INDEX["c_zf"]] + P[INDEX["c_zr"]]), (u_r0 - u_f0) / P[INDEX["d2"]], gamma_c])
    return model.newton(lambda x, p: _residual(x, p, inputs), x, P, _MAX_STEP, max_iterations)


class Equilibrium:
    """A static rest state of the pitch model: coordinates, tyre loads and spring deformation."""

    def __init__(self, z: float, theta: float, gamma: float, p: np.ndarray, u_f: float, u_r: float):
        self.z, self.theta, self.gamma, self.phi = z, theta, gamma, 0.0
        p = with_start(p, (z, theta, gamma))
        _, _, (F_zf, F_zr, _, _), length, _, _ = equations.response(
            z, theta, gamma, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, u_f, u_r, 0.0, 0.0, p)
        self.F_zf, self.F_zr = float(F_zf), float(F_zr)
        self.length = float(length)
        self.spring_deformation = float(length - p[L0])

    def as_dict(self) -> dict[str, float]:
        return {"z": self.z, "theta": self.theta, "gamma": self.gamma, "phi": self.phi, "F_zf": self.F_zf,
                "F_zr": self.F_zr, "spring_deformation": self.spring_deformation}


def equilibrium(params: Parameters, inputs: Callable = level_ground) -> Equilibrium:
    """The static equilibrium of one design (MODEL.md §12); ParameterError if there is none."""
    p = vector(params)
    pose = equilibria(p[:, None], inputs)[:, 0]
    if not np.all(np.isfinite(pose)):
        raise ParameterError("m_s", "no static equilibrium found for these parameters (pitch model)")
    z, theta, gamma = (float(v) for v in pose)
    u_f, u_r = heights_under(inputs, np.array([equations.kinematics(z, theta, gamma, p)[0]]))
    return Equilibrium(z, theta, gamma, p, float(u_f[0]), float(u_r[0]))
