"""The pitching chair of MODEL.md §12, declared once through the generic Jourdain engine.

Coordinates y = (z, theta, gamma, beta, phi): heave and pitch of the sprung mass S (theta > 0
turns +z towards +x, nose down), the arm angle in the ground frame, the absolute spins of the
front and rear tyres; speeds v = y'. Inputs (U_f, U_r, U_f', U_r'): the road heights under the
tyres and their rates. Five bodies: the chassis S (m_s, m_s k_s^2), the user seated on it at
(user_x, user_z) (m_u, m_u k_u^2), the arm, and the two tyres.

`declaration()` is the model: bodies and applied forces only; the engine derives M and q. The
simulators do not run sympy: `codegen.py` turns the declaration into plain numpy source,
stored as `pitch_generated.py` (as PyDy generates code from its symbolic equations), which both
simulators compile with numba; a test holds the stored file equal to what the declaration gives
today. The parameter vector is model.vector's (PARAMETER_NAMES, then l_0) followed by x_f0, x_r0,
the tyre centres' x at the run's start equilibrium, from which the slips are measured.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from .jourdain import Body, MultibodyModel, PointForce, unilateral_tyre
from .parameters import PARAMETER_NAMES

COORDINATES = ("z", "theta", "gamma", "beta", "phi")
SPEEDS = ("zd", "thetad", "gammad", "betad", "phid")
INPUTS = ("U_f", "U_r", "Ud_f", "Ud_r")
VECTOR_NAMES = PARAMETER_NAMES + ("l_0", "x_f0", "x_r0")  # the pitch model's parameter vector


def vector_symbols() -> tuple[sp.Symbol, ...]:
    """The parameter symbols, in the order of the vector the equations read."""
    return sp.symbols(" ".join(VECTOR_NAMES))


def rotate(angle, body_fixed) -> sp.Matrix:
    """R(theta)(x, z) = (x cos + z sin, -x sin + z cos): a vector fixed in a body turned by `angle`."""
    x, z = body_fixed
    return sp.Matrix([x * sp.cos(angle) + z * sp.sin(angle), -x * sp.sin(angle) + z * sp.cos(angle)])


@dataclass(frozen=True)
class Declaration:
    """The model and the named quantities the simulators read besides M and q."""

    model: MultibodyModel
    outputs: dict[str, sp.Expr]  # functions of y, v, inputs and parameters
    seat_acceleration: sp.Expr  # of y, v and the accelerations (symbols `accelerations`)
    accelerations: tuple[sp.Symbol, ...]
    kinematics: dict[str, sp.Expr]  # functions of y and parameters only (wheelbase, tyre centres' x)
    rates: dict[str, sp.Expr]  # of y, v and parameters (the wheelbase's rate)
    potential: sp.Expr  # gravity, spring and tyre springs, for the energy check


@lru_cache(maxsize=1)
def declaration() -> Declaration:
    y = sp.symbols(" ".join(COORDINATES))
    v = sp.symbols(" ".join(SPEEDS))
    z, theta, gam, beta, phi = y
    P = vector_symbols()
    s = dict(zip(VECTOR_NAMES, P))
    u_f, u_r, ud_f, ud_r = sp.symbols(" ".join(INPUTS))

    S = sp.Matrix([0, s["b"] + z])

    def on_chassis(x, h):
        return S + rotate(theta, (x, h))
    joint = on_chassis(0, -s["a"])
    arm_dir = sp.Matrix([-sp.cos(gam), sp.sin(gam)])
    user, D, FT = on_chassis(s["user_x"], s["user_z"]), on_chassis(-s["f"], s["h"]), on_chassis(s["d2"], -s["n"])
    C, RT, E = (joint + s[r] * arm_dir for r in ("l", "d", "e"))
    bodies = [
        Body("sprung", s["m_s"], s["m_s"] * s["k_s"] ** 2, tuple(S), theta),
        Body("user", s["m_u"], s["m_u"] * s["k_u"] ** 2, tuple(user), theta),
        Body("arm", s["m_c"], s["theta_c"], tuple(C), gam),
        Body("front_tyre", s["m_ft"], s["theta_ft"], tuple(FT), beta),
        Body("rear_tyre", s["m_rt"], s["theta_rt"], tuple(RT), phi),
    ]
    kinematic = MultibodyModel(y, v, bodies, [], P)  # for rates only

    # Spring-damper between D (chassis) and E (arm), MODEL.md §3.
    r_DE = E - D
    length = sp.sqrt(r_DE.dot(r_DE))
    tension = s["K_s"] * (length - s["l_0"]) + s["N_s"] * kinematic.rate(length)
    u = r_DE / length
    spring = [PointForce("arm", tuple(-tension * u), tuple(E - C)), PointForce("sprung", tuple(tension * u), tuple(D - S))]

    # Tyres: point contact under each centre, forces at the contact point on the tyre as a material point.
    r_sf, r_sr = FT[1] - u_f, RT[1] - u_r
    delta_f, delta_r = s["r0_f"] - r_sf, s["r0_r"] - r_sr
    F_zf = unilateral_tyre(s["c_zf"], s["d_zf"], delta_f, ud_f - kinematic.rate(FT[1]))
    F_zr = unilateral_tyre(s["c_zr"], s["d_zr"], delta_r, ud_r - kinematic.rate(RT[1]))
    slip_f, slip_r = FT[0] - s["x_f0"] - r_sf * beta, RT[0] - s["x_r0"] - r_sr * phi
    F_xf = -s["c_xf"] * slip_f - s["d_xf"] * (kinematic.rate(FT[0]) - r_sf * v[3])
    F_xr = -s["c_xr"] * slip_r - s["d_xr"] * (kinematic.rate(RT[0]) - r_sr * v[4])
    tyres = [PointForce("front_tyre", (F_xf, F_zf), (0, -r_sf)), PointForce("rear_tyre", (F_xr, F_zr), (0, -r_sr))]

    model = MultibodyModel(y, v, bodies, spring + tyres, P, (u_f, u_r, ud_f, ud_r), gravity=s["g"])
    acc = sp.symbols("zdd thetadd gammadd betadd phidd")
    seat = sp.Matrix([user[1]]).jacobian(y)
    seat_acceleration = (seat * sp.Matrix(acc))[0] + (seat * sp.Matrix(v)).jacobian(y).dot(sp.Matrix(v))
    wheelbase = FT[0] - RT[0]
    heights = sum(b.mass * b.position[1] for b in bodies)
    potential = (s["g"] * heights + s["K_s"] * (length - s["l_0"]) ** 2 / 2
                 + s["c_zf"] * sp.Max(0, delta_f) ** 2 / 2 + s["c_zr"] * sp.Max(0, delta_r) ** 2 / 2)
    return Declaration(
        model=model,
        outputs={"F_zf": F_zf, "F_zr": F_zr, "F_xf": F_xf, "F_xr": F_xr, "length": length, "tension": tension},
        seat_acceleration=seat_acceleration, accelerations=acc,
        kinematics={"wheelbase": wheelbase, "x_f": FT[0], "x_r": RT[0], "gap_f": delta_f, "gap_r": delta_r,
                    "length": length, "seat_height": user[1]},
        rates={"wheelbase_rate": kinematic.rate(wheelbase)},
        potential=potential)
