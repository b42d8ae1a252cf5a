"""A small generic engine for planar multibody models by Jourdain's principle.

A model is declared as rigid bodies whose centre-of-mass position (x, z) and
orientation (a rotation about the y axis, positive turning +z towards +x) are
sympy expressions of the generalised coordinates y, and as applied loads: a force
acting on a material point of a body, or a torque. The engine then builds the
equations of motion of MODEL.md §1,

    M(y) z' = q(y, z),     z = y',
    M = sum_i J_T,i^T m_i J_T,i + J_R,i^T Theta_i J_R,i                      (16)
    q = sum_i J_T,i^T (F_i - m_i a_i^R) + J_R,i^T (T_i - Theta_i alpha_i^R)  (17-19)

with J_T = dr/dy, J_R = d(angle)/dy, a^R = (dJ_T/dt) z and alpha^R = (dJ_R/dt) z,
the part of the acceleration that does not contain z'. In plane motion omega is
parallel to Theta omega, so the gyroscopic term omega x Theta omega vanishes.
Constraint forces do no virtual power and never appear.

Why sympy: the Jacobians and remaining accelerations are exact derivatives, so the
generated functions agree with hand-written equations to round-off (a numerical
Jacobian would agree to about 1e-7 at best, and a^R needs second derivatives). The
symbolic work happens once per model, when it is built; the numeric functions are
produced by `sympy.lambdify` and evaluate on plain floats or numpy arrays.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import sympy as sp


@dataclass(frozen=True)
class Body:
    """A rigid body: mass, inertia about y, centre of mass (x, z) and angle as functions of y."""

    name: str
    mass: sp.Expr
    inertia: sp.Expr
    position: tuple[sp.Expr, sp.Expr]
    angle: sp.Expr = sp.Integer(0)


@dataclass(frozen=True)
class PointForce:
    """A force (Fx, Fz) on the material point of `body` at `offset` (world axes) from its centre of mass.

    The point moves with the body, so the force does virtual power through the
    body's translation and, by its moment offset x force, through its rotation.
    """

    body: str
    force: tuple[sp.Expr, sp.Expr]
    offset: tuple[sp.Expr, sp.Expr] = (sp.Integer(0), sp.Integer(0))


@dataclass(frozen=True)
class Torque:
    """A torque about y on `body`."""

    body: str
    torque: sp.Expr


def unilateral_tyre(stiffness, damping, compression, compression_rate) -> sp.Expr:
    """F_z = max(0, c delta + d delta') while delta > 0, else 0 (MODEL.md §12): a tyre only pushes."""
    return sp.Max(0, stiffness * compression + damping * compression_rate * sp.Heaviside(compression, 0))


class MultibodyModel:
    """The equations of motion M(y) z' = q(y, z, u) of a declared planar model.

    coordinates, speeds: sympy symbols y and z (z = y').
    parameters: symbols whose numeric values are passed as one array `p`.
    inputs: symbols for time-varying inputs (road heights), passed as an array `u`.
    gravity: if given, the symbol (or value) of g; the weight of every body is added.
    """

    def __init__(
        self,
        coordinates: Sequence[sp.Symbol],
        speeds: Sequence[sp.Symbol],
        bodies: Sequence[Body],
        loads: Sequence[PointForce | Torque],
        parameters: Sequence[sp.Symbol],
        inputs: Sequence[sp.Symbol] = (),
        gravity: sp.Expr | None = None,
    ):
        self.y = sp.Matrix(coordinates)
        self.z = sp.Matrix(speeds)
        self.bodies = {body.name: body for body in bodies}
        self.parameters = tuple(parameters)
        self.inputs = tuple(inputs)
        loads = list(loads)
        if gravity is not None:
            loads += [PointForce(b.name, (sp.Integer(0), -b.mass * gravity)) for b in bodies]
        self.M = self._mass_matrix()
        self.q = self._forcing(loads)
        self.energy_kinetic = (self.z.T * self.M * self.z)[0, 0] / 2
        args_y = (list(self.y), list(self.parameters))
        args_yz = (list(self.y), list(self.z), list(self.inputs), list(self.parameters))
        self._M = sp.lambdify(args_y, self.M, "numpy")
        self._q = sp.lambdify(args_yz, self.q, "numpy")

    def rate(self, expr: sp.Expr) -> sp.Expr:
        """d(expr)/dt along the motion: sum_j d(expr)/dy_j z_j (for dampers and slip rates)."""
        return sum(sp.diff(expr, yj) * zj for yj, zj in zip(self.y, self.z))

    def _jacobians(self, body: Body) -> tuple[sp.Matrix, sp.Matrix]:
        J_T = sp.Matrix(body.position).jacobian(self.y)
        J_R = sp.Matrix([body.angle]).jacobian(self.y)
        return J_T, J_R

    def _remaining(self, J: sp.Matrix) -> sp.Matrix:
        """(dJ/dt) z: the acceleration terms free of z'."""
        return (J * self.z).jacobian(self.y) * self.z

    def _mass_matrix(self) -> sp.Matrix:
        n = len(self.y)
        M = sp.zeros(n, n)
        for body in self.bodies.values():
            J_T, J_R = self._jacobians(body)
            M += body.mass * J_T.T * J_T + body.inertia * J_R.T * J_R
        return M.applyfunc(sp.simplify)

    def _forcing(self, loads: Sequence[PointForce | Torque]) -> sp.Matrix:
        n = len(self.y)
        q = sp.zeros(n, 1)
        for body in self.bodies.values():
            J_T, J_R = self._jacobians(body)
            q -= body.mass * J_T.T * self._remaining(J_T) + body.inertia * J_R.T * self._remaining(J_R)
        for load in loads:
            J_T, J_R = self._jacobians(self.bodies[load.body])
            if isinstance(load, Torque):
                q += J_R.T * sp.Matrix([load.torque])
                continue
            (fx, fz), (ox, oz) = load.force, load.offset
            moment = oz * fx - ox * fz  # (offset x force)_y for rotations that turn +z towards +x
            q += J_T.T * sp.Matrix([fx, fz]) + J_R.T * sp.Matrix([moment])
        return q

    def mass_matrix(self, y, p) -> np.ndarray:
        """Numeric M(y) for parameter values p (ordered as `parameters`)."""
        return np.array(self._M(list(y), list(p)), dtype=float)

    def forcing(self, y, z, u, p) -> np.ndarray:
        """Numeric q(y, z) for inputs u and parameter values p."""
        return np.array(self._q(list(y), list(z), list(u), list(p)), dtype=float).reshape(-1)

    def accelerations(self, y, z, u, p) -> np.ndarray:
        """z' = M^-1 q."""
        return np.linalg.solve(self.mass_matrix(y, p), self.forcing(y, z, u, p))

    def kinetic_energy(self, y, z, p) -> float:
        return 0.5 * float(np.asarray(z) @ self.mass_matrix(y, p) @ np.asarray(z))
