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
_MASS_INDICES = np.array([INDEX[name] for name in MASSES])
_MAX_STEP = np.array([0.01, 0.02, 0.02])  # m, rad, rad: a Newton step is cut to keep the chair on its wheels
_MAX_ITERATIONS = 60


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
    return compiled.pitch_rest_residuals(z, theta, gamma, u_f, u_r, P, _MASS_INDICES)


def equilibria(P: np.ndarray, inputs: Callable = level_ground, max_iterations: int = _MAX_ITERATIONS) -> np.ndarray:
    """(3, n): the rest pose (z, theta, gamma) of each row of P (N_VECTOR, n) on both tyres; NaN where there
    is none.

    `inputs(wheelbase)` gives the road heights (U_f, U_r) under the tyres at t = 0 (arrays; an excitation's
    `inputs_at_start`); the rear one depends on the pose through the wheelbase FT_x - RT_x.
    """
    P = np.asarray(P, dtype=float).reshape(N_VECTOR, -1)
    pose = _balanced_poses(P, inputs, max_iterations)
    return np.where(on_both_tyres(pose, P, inputs), pose, np.nan)


def _balanced_poses(P: np.ndarray, inputs: Callable, max_iterations: int) -> np.ndarray:
    """(3, n): Newton's pose where the forces at rest balance, on both tyres where it finds one; NaN where none.

    From the design pose first. Where that lifts a tyre (a front wheel hung higher than the paper's, say),
    Newton can end on one tyre, and starts again from the pose that sets both on the road.
    """
    def rest_from(start, columns):
        return model.newton(lambda x, p: _residual(x, p, inputs), start, P[:, columns], _MAX_STEP, max_iterations)

    everything = np.arange(P.shape[1])
    pose = rest_from(_design_pose_on_the_road(P, inputs), everything)
    tipped = np.flatnonzero(np.all(np.isfinite(pose), axis=0) & ~on_both_tyres(pose, P, inputs))
    if tipped.size:
        again = rest_from(_both_tyres_on_the_road(P[:, tipped], inputs), tipped)
        found = np.all(np.isfinite(again), axis=0)
        pose[:, tipped[found]] = again[:, found]
    return pose


def _static_sag(P: np.ndarray) -> np.ndarray:
    return total_mass(P) * P[INDEX["g"]] / (P[INDEX["c_zf"]] + P[INDEX["c_zr"]])


def _design_pose_on_the_road(P: np.ndarray, inputs: Callable) -> np.ndarray:
    """The design pose heaved to the rear's road height and pitched to the front's, both less the static sag
    (the paper's chair then stands on both tyres)."""
    gamma_c = model.design_arm_angle(P)
    u_f0, u_r0 = heights_under(inputs, P[INDEX["d2"]] + P[INDEX["d"]] * np.cos(gamma_c))
    return np.array([u_r0 - _static_sag(P), (u_r0 - u_f0) / P[INDEX["d2"]], gamma_c])


def _both_tyres_on_the_road(P: np.ndarray, inputs: Callable) -> np.ndarray:
    """The pose at the design arm angle whose tyres both sink by the static sag: tyre_gaps' two equations,
    the front's less the rear's, d2 sin(theta) + (n - a) cos(theta) = c, for theta; then z from the rear's."""
    gamma_c = model.design_arm_angle(P)
    u_f0, u_r0 = heights_under(inputs, P[INDEX["d2"]] + P[INDEX["d"]] * np.cos(gamma_c))
    d2, lever = P[INDEX["d2"]], P[INDEX["n"]] - P[INDEX["a"]]
    c = u_r0 - u_f0 - P[INDEX["d"]] * np.sin(gamma_c) - P[INDEX["r0_f"]] + P[INDEX["r0_r"]]
    theta = np.arcsin(np.clip(c / np.hypot(d2, lever), -1.0, 1.0)) - np.arctan2(lever, d2)
    z = u_r0 + P[INDEX["a"]] * np.cos(theta) - P[INDEX["d"]] * np.sin(gamma_c) - P[INDEX["b"]] + P[INDEX["r0_r"]]
    return np.array([z - _static_sag(P), theta, gamma_c])


def on_both_tyres(pose: np.ndarray, P: np.ndarray, inputs: Callable) -> np.ndarray:
    """(n,): whether each pose (3, n) presses both tyres into the road. A rest on one tyre is a balance
    with the centre of mass over that contact, which the least tilt tips over: not a chair at rest."""
    z, theta, gamma = pose
    u_f, u_r = heights_under(inputs, compiled.pitch_wheelbases(z, theta, gamma, P))
    gap_f, gap_r = equations.tyre_gaps(z, theta, gamma, u_f, u_r, P)
    return (gap_f > 0.0) & (gap_r > 0.0)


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
    poses = _balanced_poses(p[:, None], inputs, _MAX_ITERATIONS)
    if not np.all(np.isfinite(poses)):
        raise ParameterError("m_s", "no static equilibrium found for these parameters (pitch model)")
    if not on_both_tyres(poses, p[:, None], inputs)[0]:
        raise ParameterError("m_s", "no static equilibrium on both tyres found (pitch model): the forces balance "
                             f"with one tyre off the road, the chassis pitched {np.degrees(poses[1, 0]):.0f} degrees, "
                             "which the least tilt tips over (with a tyre stiffer than about 1e7 N/m the solver "
                             "misses the rest on both)")
    pose = poses[:, 0]
    z, theta, gamma = (float(v) for v in pose)
    u_f, u_r = heights_under(inputs, np.array([equations.kinematics(z, theta, gamma, p)[0]]))
    return Equilibrium(z, theta, gamma, p, float(u_f[0]), float(u_r[0]))
