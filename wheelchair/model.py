"""The NL2D-EWC: the planar four-body wheelchair of MODEL.md §2-5.

Coordinates y = (z, gamma, beta, phi): sprung-mass heave, control-arm angle,
front-tyre spin, rear-tyre spin; speeds v = y'. Inputs u = (U_f, U_r): the road
(or actuator) heights under the front and rear tyres.

Two forms of the same equations live here:
- `engine_model()`: the chair declared through the generic Jourdain engine
  (bodies and forces only, M and q derived symbolically);
- the closed form (`mass_matrix`, `forcing`, `accelerations`, ...): M and q
  expanded by hand, for speed. These functions take the parameter vector `p` of
  `vector(params)` and work on floats or numpy arrays alike; `batch.py` compiles
  the very same source with numba. Tests hold the two forms equal to round-off.

Hand expansion (see MODEL.md §2 for the paper's misprints it avoids):
    M = [[m_tot, m_arm cos g, 0, 0], [m_arm cos g, I_arm, 0, 0], [0, 0, Th_ft, 0], [0, 0, 0, Th_rt]]
    m_tot = m_s + m_c + m_ft + m_rt, m_arm = l m_c + d m_rt, I_arm = Th_c + m_c l^2 + m_rt d^2
    q_z   = -g m_tot + F_zf + F_zr + m_arm sin g g'^2
    q_g   = -T dL/dg - g m_arm cos g + F_zr d cos g + F_xr d sin g
    q_b   = -r_sf F_xf,   q_p = -r_sr F_xr
The spring length L = |r_DE| depends on gamma only, so the spring does no work
on z: its generalised force is -T dL/dy.
"""
from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING, Callable

import numpy as np

from .parameters import INDEX, L0, MAGNITUDE, PARAMETER_INFO, PARAMETER_NAMES, USER_MASS, ParameterError, Parameters

__all__ = [
    "Parameters", "ParameterError", "PARAMETER_INFO", "PARAMETER_NAMES", "USER_MASS",
    "vector", "design_spring_length", "equilibria", "equilibrium", "Equilibrium", "engine_model",
]

# Indices into the parameter vector, named as in the paper, for the closed form.
M_S, M_C, M_FT, M_RT = INDEX["m_s"], INDEX["m_c"], INDEX["m_ft"], INDEX["m_rt"]
TH_C, TH_RT, TH_FT = INDEX["theta_c"], INDEX["theta_rt"], INDEX["theta_ft"]
K_S, N_S = INDEX["K_s"], INDEX["N_s"]
C_XR, D_XR, C_ZR = INDEX["c_xr"], INDEX["d_xr"], INDEX["c_zr"]
C_XF, D_XF, C_ZF = INDEX["c_xf"], INDEX["d_xf"], INDEX["c_zf"]
D_ZF, D_ZR = INDEX["d_zf"], INDEX["d_zr"]
R0_R, R0_F = INDEX["r0_r"], INDEX["r0_f"]
LA, D, A, B, N, H, F, D2, E, G = (INDEX[k] for k in ("l", "d", "a", "b", "n", "h", "f", "d2", "e", "g"))

KAPPA_F, KAPPA_R = 0.6, 0.4  # weights of the front and rear tyre loads in f_2 (MODEL.md §7)

if TYPE_CHECKING:
    from .jourdain import MultibodyModel


# --------------------------------------------------------------------------- closed form
# The helpers take cos(gamma) and sin(gamma) rather than gamma, so that `response`
# computes them once per evaluation (this is the inner loop of the optimiser).
def spring_geometry(cg, sg, p):
    """|r_DE| and its derivative with respect to gamma (E on the arm, D on the sprung mass)."""
    dx = p[F] - p[E] * cg
    dz = p[E] * sg - p[A] - p[H]
    length = np.sqrt(dx * dx + dz * dz)
    return length, p[E] * (p[F] * sg - (p[A] + p[H]) * cg) / length


def loaded_radii(z, sg, u_f, u_r, p):
    """Heights r_sf, r_sr of the tyre centres above the road under them (Eqs 38-40)."""
    return p[B] + z - p[N] - u_f, p[B] + z - p[A] + p[D] * sg - u_r


def positive(x):
    """1 where x > 0, else 0 (the Heaviside step, branch-free)."""
    return (x > 0.0) * 1.0


def tyre_load(stiffness, damping, compression, compression_rate):
    """F_z = max(0, c delta + d delta') while delta > 0, else 0 (MODEL.md §12): a tyre only pushes.

    Written so that with d = 0 it is c max(0, delta) to the bit (the paper's tyre), fused multiply-adds or not."""
    spring = stiffness * np.maximum(0.0, compression)
    return np.maximum(0.0, spring + damping * compression_rate * positive(compression))


def tyre_forces(z, cg, sg, beta, phi, gd, bd, pd, u_f, u_r, p, zd=0.0, ud_f=0.0, ud_r=0.0):
    """F_zf, F_zr (unilateral: a tyre never pulls; a spring and a damper d_z on the compression, MODEL.md §12)
    and F_xf, F_xr (slip spring and damper). zd is the heave rate, ud_f and ud_r the road's rates."""
    r_sf, r_sr = loaded_radii(z, sg, u_f, u_r, p)
    F_zf = tyre_load(p[C_ZF], p[D_ZF], p[R0_F] - r_sf, ud_f - zd)
    F_zr = tyre_load(p[C_ZR], p[D_ZR], p[R0_R] - r_sr, ud_r - zd - p[D] * cg * gd)
    F_xf = p[C_XF] * r_sf * beta + p[D_XF] * r_sf * bd  # s_f = -r_sf beta (sign of MODEL.md §3)
    s_r = p[D] * (1.0 - cg) - r_sr * phi
    sd_r = p[D] * sg * gd - r_sr * pd
    F_xr = -p[C_XR] * s_r - p[D_XR] * sd_r
    return F_zf, F_zr, F_xf, F_xr


def mass_matrix(cg, p):
    """The non-zero entries M11, M12 (= M21), M22, M33, M44 of M(y)."""
    m_tot = p[M_S] + p[M_C] + p[M_FT] + p[M_RT]
    m_arm = p[LA] * p[M_C] + p[D] * p[M_RT]
    I_arm = p[TH_C] + p[M_C] * p[LA] ** 2 + p[M_RT] * p[D] ** 2
    return m_tot, m_arm * cg, I_arm, p[TH_FT], p[TH_RT]


def response(z, gam, beta, phi, zd, gd, bd, pd, u_f, u_r, p, ud_f=0.0, ud_r=0.0):
    """Everything the equations of motion give at one state.

    ud_f, ud_r: the rates of the road heights (the tyre dampers d_z read them).
    Returns q (4 components of M v' = q), v' = M^-1 q (the 2x2 (z, gamma) block
    solved by hand, the spins are diagonal), the tyre loads (F_zf, F_zr, F_xf,
    F_xr), the spring length and the spring tension
    T = K_s (L - l_0) + N_s dL/dt (T > 0 pulls E and D together).
    """
    cg, sg = np.cos(gam), np.sin(gam)
    F_zf, F_zr, F_xf, F_xr = tyre_forces(z, cg, sg, beta, phi, gd, bd, pd, u_f, u_r, p, zd, ud_f, ud_r)
    r_sf, r_sr = loaded_radii(z, sg, u_f, u_r, p)
    length, dL = spring_geometry(cg, sg, p)
    T = p[K_S] * (length - p[L0]) + p[N_S] * dL * gd
    M11, M12, M22, M33, M44 = mass_matrix(cg, p)
    m_arm = p[LA] * p[M_C] + p[D] * p[M_RT]
    q_z = -p[G] * M11 + F_zf + F_zr + m_arm * sg * gd * gd
    q_g = -T * dL - p[G] * m_arm * cg + F_zr * p[D] * cg + F_xr * p[D] * sg
    q_b, q_p = -r_sf * F_xf, -r_sr * F_xr
    det = M11 * M22 - M12 * M12
    acc = ((M22 * q_z - M12 * q_g) / det, (M11 * q_g - M12 * q_z) / det, q_b / M33, q_p / M44)
    return (q_z, q_g, q_b, q_p), acc, (F_zf, F_zr, F_xf, F_xr), length, T


def forcing(z, gam, beta, phi, zd, gd, bd, pd, u_f, u_r, p, ud_f=0.0, ud_r=0.0):
    """q(y, v) of M v' = q, component by component."""
    return response(z, gam, beta, phi, zd, gd, bd, pd, u_f, u_r, p, ud_f, ud_r)[0]


def accelerations(z, gam, beta, phi, zd, gd, bd, pd, u_f, u_r, p, ud_f=0.0, ud_r=0.0):
    """v' = M^-1 q."""
    return response(z, gam, beta, phi, zd, gd, bd, pd, u_f, u_r, p, ud_f, ud_r)[1]


def spring_length(gam, p):
    """|r_DE| and d|r_DE|/d(gamma) at arm angle gamma."""
    return spring_geometry(np.cos(gam), np.sin(gam), p)


def wheelbase(gam, p):
    """Distance along the road from the rear to the front contact point, d2 + d cos(gamma)."""
    return p[D2] + p[D] * np.cos(gam)


def mechanical_energy(y, v, u_f, u_r, p):
    """Kinetic plus potential energy (gravity, suspension spring, tyre springs).

    Conserved only with N_s = d_xf = d_xr = 0 and c_xf = c_xr = 0: the slip
    springs use the momentary loaded radius and are not conservative (MODEL.md §3).
    """
    z, gam, beta, phi = y
    zd, gd, bd, pd = v
    M11, M12, M22, M33, M44 = mass_matrix(np.cos(gam), p)
    kinetic = 0.5 * (M11 * zd**2 + 2 * M12 * zd * gd + M22 * gd**2 + M33 * bd**2 + M44 * pd**2)
    r_sf, r_sr = loaded_radii(z, np.sin(gam), u_f, u_r, p)
    length, _ = spring_length(gam, p)
    heights = p[M_S] * z + p[M_C] * (z + p[LA] * np.sin(gam)) + p[M_FT] * z + p[M_RT] * (z + p[D] * np.sin(gam))
    potential = (
        p[G] * heights
        + 0.5 * p[K_S] * (length - p[L0]) ** 2
        + 0.5 * p[C_ZF] * np.maximum(0.0, p[R0_F] - r_sf) ** 2
        + 0.5 * p[C_ZR] * np.maximum(0.0, p[R0_R] - r_sr) ** 2
    )
    return kinetic + potential


# --------------------------------------------------------------------------- l_0 and equilibrium
def nominal_arm_angle(params: Parameters) -> float:
    """gamma_c: the arm angle that puts the rear wheel centre r0_r above the road at z = 0."""
    return float(np.arcsin((params.r0_r - (params.b - params.a)) / params.d))


GEOMETRY = ("r0_r", "r0_f", "l", "d", "a", "b", "n", "h", "f", "d2", "e", "g")  # the parameters l_0 depends on
PAPER_CHAIR = Parameters()
# l_0 of the paper's geometry as `solve_spring_length` finds it (test_model holds them equal to 1e-12,
# not to a root finder's last digit): the paper's chair keeps the l_0 it always had.
PAPER_L0 = 0.5322860112953365


# The longest natural length of a spring that a design may ask for: the cap of every length (parameters.MAGNITUDE).
# A spring whose lever on the arm is a hair's breadth asks for kilometres, and its chair's preload for a
# simulation that crawls (d = r0_r = 5 m asked for 84 km: 0.05 s of the rig step took 2 s).
MAX_SPRING_LENGTH = MAGNITUDE["m"]


@lru_cache(maxsize=256)
def design_spring_length(params: Parameters) -> float:
    """l_0 from the design condition of MODEL.md §3 (0.532286 m for the paper's chair).

    Only the geometry of `params` is used: masses and stiffnesses never change l_0.
    """
    if all(getattr(params, k) == getattr(PAPER_CHAIR, k) for k in GEOMETRY):
        return PAPER_L0
    return solve_spring_length(params)


def solve_spring_length(params: Parameters) -> float:
    """l_0 solved for the geometry of `params` (`_design_condition` of its one row); ValueError with the reason
    where none meets the design condition, or where the one that does is not positive or longer than
    MAX_SPRING_LENGTH."""
    l0 = float(_design_condition(vector(params, l0=0.0)[None])[0])
    if not np.isfinite(l0):
        raise ValueError("no static equilibrium: the unladen chair has no rest height at its design arm angle, so "
                         "no spring length l_0 meets the design condition (MODEL.md §3)")
    if l0 > MAX_SPRING_LENGTH:
        raise ValueError(f"no static equilibrium: the design condition (MODEL.md §3) asks for a spring of natural "
                         f"length {l0:.3g} m, and a wheelchair's is at most {MAX_SPRING_LENGTH:g} m (the spring's "
                         "lever on the arm is too short for the load)")
    if l0 <= 0.0:
        raise ValueError(f"no static equilibrium: the design condition (MODEL.md §3) asks for a spring of natural "
                         f"length {l0:.3g} m, and a spring's is positive (at this geometry the load on the arm needs "
                         "more tension than the spring can give at any natural length)")
    return l0


def spring_lengths(P: np.ndarray) -> np.ndarray:
    """l_0 (n,) of each row of P (n, n_vector), from its geometry alone (`_design_condition`); NaN where none
    meets the design condition, or where the one that does is no spring's (not positive) or no wheelchair's
    (beyond MAX_SPRING_LENGTH).
    Vectorised, so that a study whose variables move the spring's mounts gets each design's own l_0 every
    generation."""
    l0 = _design_condition(P)
    return np.where((l0 > 0.0) & (l0 <= MAX_SPRING_LENGTH), l0, np.nan)


def _design_condition(P: np.ndarray) -> np.ndarray:
    """l_0 (n,) of rows P from the design condition: the unladen nominal chair (Tab. 1 masses and stiffnesses,
    m_s = 50 kg) with that geometry rests on flat ground with the arm at gamma_c. Bisect for the heave z that
    carries its weight at that angle, then find the spring tension that balances the arm, hence l_0 (NaN where
    no heave in [-0.5, 0.5] m carries it)."""
    nominal = np.tile(vector(PAPER_CHAIR, l0=0.0), (len(P), 1))
    geometry = [INDEX[k] for k in GEOMETRY]
    nominal[:, geometry] = np.asarray(P, dtype=float)[:, geometry]
    p = nominal.T  # a view: the closed form reads p[NAME] as a row per parameter
    gam = design_arm_angle(p)
    cg, sg = np.cos(gam), np.sin(gam)
    weight = _total_mass(p) * p[G]
    low, high = np.full(len(P), -0.5), np.full(len(P), 0.5)
    carried = [sum(tyre_forces(z, cg, sg, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, p)[:2]) for z in (low, high)]
    bracketed = (carried[0] >= weight) & (carried[1] < weight)  # else no heave in between carries it: NaN
    for _ in range(64):  # the tyres' load falls as z rises; 64 halvings of 1 m reach the spacing of doubles
        z = 0.5 * (low + high)
        F_zf, F_zr, _, _ = tyre_forces(z, cg, sg, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, p)
        sinks = F_zf + F_zr < weight
        high, low = np.where(sinks, z, high), np.where(sinks, low, z)
    z = 0.5 * (low + high)
    length, dL = spring_geometry(cg, sg, p)
    # With l_0 = length the spring is slack, so q_gamma is all the other loads on
    # the arm; the spring must supply T dL/dgamma equal to it.
    p[L0] = length
    _, q_g_without_spring, _, _ = forcing(z, gam, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, p)
    return np.where(bracketed, length - q_g_without_spring / dL / p[K_S], np.nan)


def vector(params: Parameters, l0: float | None = None) -> np.ndarray:
    """The parameter vector read by the closed form: PARAMETER_NAMES order, then l_0."""
    return np.append(params.array(), design_spring_length(params) if l0 is None else l0)


def relaxed_rear_spin(z, gam, u_r, p):
    """The rear spin phi at which the rear slip spring is slack: s_r = d (1 - cos gamma) - r_sr phi = 0."""
    r_sr = loaded_radii(z, np.sin(gam), 0.0, u_r, p)[1]
    return p[D] * (1.0 - np.cos(gam)) / r_sr


# --------------------------------------------------------------------------- static equilibria, for both simulators
_MAX_STEP = np.array([0.01, 0.02])  # m, rad: a Newton step is cut to keep the chair on its wheels
_MAX_ITERATIONS = 60
_TOLERANCE = 1e-9  # a pose whose residuals (generalised forces / weight) are all below it is at rest


def design_arm_angle(p):
    """gamma_c of a vector or of rows (N_PARAMS, n), where a solver starts (clipped: an arm too short to reach
    r0_r above the road starts vertical)."""
    return np.arcsin(np.clip((p[R0_R] - (p[B] - p[A])) / p[D], -1.0, 1.0))


def level_ground(wheelbase):
    """The inputs (U_f, U_r) of level ground."""
    zero = 0.0 * np.asarray(wheelbase, dtype=float)
    return zero, zero


def newton(residual: Callable, x: np.ndarray, P: np.ndarray, max_step: np.ndarray, max_iterations: int = 60
           ) -> np.ndarray:
    """The roots x (k, n) of residual(x, P) (k, n) for the columns of P (rows of a batch), each by Newton's method
    from its column of x; NaN columns where the residual is not below _TOLERANCE.

    Central-difference Jacobians, each step cut to max_step (k,). A column iterates until its residual is below
    _TOLERANCE and its step stops shrinking, which is round-off: its root to the last bits. A column's root
    depends on that column alone: everything here is per column, and `residual` must be too."""
    from .compiled import newton_advance, newton_probes  # here: compiled.py compiles this module's functions

    x = np.array(x, dtype=float)
    k, n = x.shape
    h = 1e-7
    going, last = np.arange(n), np.full(n, np.inf)
    for _ in range(max_iterations):
        # every probe of every column in one call (numpy's cost here is per call, not per column)
        R = residual(newton_probes(x, going, h), P[:, np.tile(going, 2 * k + 1)]).reshape(k, 2 * k + 1, -1)
        going = newton_advance(x, going, last, R[:, 0], _newton_steps(R, h), max_step, _TOLERANCE)
        if not len(going):
            break
    return np.where(np.all(np.abs(residual(x, P)) < _TOLERANCE, axis=0), x, np.nan)


def _newton_steps(R: np.ndarray, h: float) -> np.ndarray:
    """(k, m): -J^-1 r of each column (compiled.newton_steps), least squares where J is singular (a tyre off the
    road may leave it so), 0 where J is not finite."""
    from .compiled import newton_steps  # here: compiled.py compiles this module's functions

    step = newton_steps(R, h)
    failed = np.flatnonzero(np.isnan(step).any(axis=0))
    if len(failed):
        k = len(R)
        J = ((R[:, 1:k + 1, failed] - R[:, k + 1:, failed]) / (2 * h)).transpose(2, 0, 1)
        finite = np.isfinite(J).all(axis=(1, 2)) & np.isfinite(R[:, 0, failed]).all(axis=0)
        with np.errstate(all="ignore"):
            least = (np.linalg.pinv(J[finite]) @ -R[:, 0, failed[finite]].T[:, :, None])[:, :, 0].T
        step[:, failed] = 0.0
        step[:, failed[finite]] = np.where(np.isfinite(least), least, 0.0)
    return step


def equilibria(P: np.ndarray, inputs: Callable = level_ground, relax_slip: bool = False,
               max_iterations: int = _MAX_ITERATIONS, both_tyres: bool = False) -> np.ndarray:
    """(3, n): the rest state (z, gamma, phi) of each row of P (N_PARAMS, n) (MODEL.md §5); NaN where there is none,
    or with `both_tyres` where a tyre is in the air at rest (`tyres_on_the_road`).

    q_z = q_gamma = 0 at rest with beta = 0, solved by `newton` from the design pose (z from the weight, gamma_c).
    `inputs(wheelbase)` gives the road heights (U_f, U_r) under the tyres at t = 0 (arrays; an excitation's
    `inputs_at_start`); the rear one depends on gamma through the wheelbase. The one static solver of this model,
    for both simulators.

    MODEL.md's reading keeps phi = 0, where the rear slip spring is stretched by d (1 - cos gamma) (Eq. 42
    measures slip from gamma = 0): the rear wheel is then not at rest in phi and the chair settles a little in
    the first 0.3 s. With `relax_slip` phi is chosen so that the slip spring is slack, and every coordinate is at
    rest (q = 0 entirely).
    """
    P = np.asarray(P, dtype=float).reshape(len(PARAMETER_NAMES) + 1, -1)
    state = _rest_states(P, inputs, relax_slip, max_iterations)
    return np.where(tyres_on_the_road(state, P, inputs).all(axis=0), state, np.nan) if both_tyres else state


def _rest_states(P: np.ndarray, inputs: Callable, relax_slip: bool, max_iterations: int) -> np.ndarray:
    """(3, n): `equilibria`'s states before the check that both tyres bear on the road."""
    def rest(x, p):
        """(z, gamma, phi, U_f, U_r) at the poses x (2, n)."""
        z, gam = x
        u_f, u_r = heights_under(inputs, wheelbase(gam, p))
        phi = relaxed_rear_spin(z, gam, u_r, p) if relax_slip else 0.0 * z
        return z, gam, phi, u_f, u_r

    def residual(x, p):
        from . import compiled  # here: compiled.py compiles this module's functions

        z, gam = x
        u_f, u_r = heights_under(inputs, compiled.wheelbase(gam, p))
        return compiled.rest_residuals(z, gam, u_f, u_r, p, relax_slip)

    gamma_c = design_arm_angle(P)
    u_f0, _ = heights_under(inputs, wheelbase(gamma_c, P))
    x = newton(residual, np.array([u_f0 - _total_mass(P) * P[G] / (P[C_ZF] + P[C_ZR]), gamma_c]), P, _MAX_STEP,
               max_iterations)
    return np.array(rest(x, P)[:3])


def tyres_on_the_road(state: np.ndarray, P: np.ndarray, inputs: Callable) -> np.ndarray:
    """(2, n): whether each tyre (front, rear) is pressed into the road in the rest states (3, n).

    On level ground a heave at rest with a tyre in the air carries the chair on the other alone, which a chassis
    that cannot pitch cannot correct: no chair at rest, and no static load to measure the DLC by (the static
    references ask for `both_tyres`). A run may start with a tyre over a dip of its road."""
    z, gam, _ = state
    r_sf, r_sr = loaded_radii(z, np.sin(gam), *heights_under(inputs, wheelbase(gam, P)), P)
    return np.array([P[R0_F] - r_sf > 0.0, P[R0_R] - r_sr > 0.0])


def _total_mass(p):
    return p[M_S] + p[M_C] + p[M_FT] + p[M_RT]


def heights_under(inputs: Callable, wheelbase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """inputs(wheelbase) as arrays of the wheelbase's shape (a road's front height is one number)."""
    u_f, u_r = inputs(wheelbase)
    return (np.broadcast_to(np.asarray(u_f, dtype=float), wheelbase.shape),
            np.broadcast_to(np.asarray(u_r, dtype=float), wheelbase.shape))


class Equilibrium:
    """A static rest state: coordinates, tyre loads and spring deformation."""

    def __init__(self, z: float, gamma: float, phi: float, p: np.ndarray, u_f: float, u_r: float):
        self.z, self.gamma, self.phi = z, gamma, phi
        F_zf, F_zr, _, _ = tyre_forces(z, np.cos(gamma), np.sin(gamma), 0.0, phi, 0.0, 0.0, 0.0, u_f, u_r, p)
        self.F_zf, self.F_zr = float(F_zf), float(F_zr)
        self.spring_deformation = float(spring_length(gamma, p)[0] - p[L0])

    def as_dict(self) -> dict[str, float]:
        return {"z": self.z, "gamma": self.gamma, "phi": self.phi, "F_zf": self.F_zf, "F_zr": self.F_zr,
                "spring_deformation": self.spring_deformation}


def equilibrium(params: Parameters, inputs: Callable = level_ground, relax_slip: bool = False,
                both_tyres: bool = False) -> Equilibrium:
    """The static equilibrium of one design (`equilibria`); ParameterError if there is none."""
    p = vector(params)
    state = _rest_states(p[:, None], inputs, relax_slip, _MAX_ITERATIONS)
    if not np.all(np.isfinite(state)):
        raise ParameterError("m_s", "no static equilibrium found for these parameters")
    on_the_road = tyres_on_the_road(state, p[:, None], inputs)[:, 0]
    if both_tyres and not on_the_road.all():
        tyre = "front" if not on_the_road[0] else "rear"
        raise ParameterError("m_s", f"no static equilibrium on both tyres: at rest the {tyre} tyre does not touch the "
                             "road, and the paper model's chassis cannot pitch onto it")
    z, gam, phi = (float(v) for v in state[:, 0])
    u_f, u_r = heights_under(inputs, np.array([wheelbase(gam, p)]))
    return Equilibrium(z, gam, phi, p, float(u_f[0]), float(u_r[0]))


# --------------------------------------------------------------------------- the same chair through the engine
@lru_cache(maxsize=1)
def engine_model() -> MultibodyModel:
    """The NL2D-EWC declared through the generic Jourdain engine (bodies and forces only).

    Parameters are the symbols PARAMETER_NAMES followed by l_0, inputs (U_f, U_r) and their rates.
    """
    import sympy as sp  # sympy only where the engine model is built: start-up time (docs/performance.md "Start-up")

    from .jourdain import Body, MultibodyModel, PointForce, unilateral_tyre
    z, gam, beta, phi = sp.symbols("z gamma beta phi")
    zd, gd, bd, pd = sp.symbols("zd gammad betad phid")
    P = sp.symbols(" ".join(PARAMETER_NAMES) + " l_0")
    s = dict(zip(PARAMETER_NAMES + ("l_0",), P))
    u_f, u_r, ud_f, ud_r = sp.symbols("U_f U_r Ud_f Ud_r")
    arm_dir = sp.Matrix([-sp.cos(gam), sp.sin(gam)])
    joint = sp.Matrix([0, s["b"] + z - s["a"]])
    sprung_pos = sp.Matrix([0, s["b"] + z])
    arm_pos = joint + s["l"] * arm_dir
    rear_pos = joint + s["d"] * arm_dir
    bodies = [
        Body("sprung", s["m_s"], sp.Integer(0), tuple(sprung_pos)),
        Body("arm", s["m_c"], s["theta_c"], tuple(arm_pos), gam),
        Body("front_tyre", s["m_ft"], s["theta_ft"], (s["d2"], s["b"] + z - s["n"]), beta),
        Body("rear_tyre", s["m_rt"], s["theta_rt"], tuple(rear_pos), phi),
    ]
    model_partial = MultibodyModel([z, gam, beta, phi], [zd, gd, bd, pd], bodies, [], P)

    # Spring-damper between D (sprung mass) and E (arm), along u = r_DE / |r_DE|.
    r_D = sprung_pos + sp.Matrix([-s["f"], s["h"]])
    r_E = joint + s["e"] * arm_dir
    r_DE = r_E - r_D
    length = sp.sqrt(r_DE.dot(r_DE))
    tension = s["K_s"] * (length - s["l_0"]) + s["N_s"] * model_partial.rate(length)
    u = r_DE / length
    spring = [
        PointForce("arm", tuple(-tension * u), tuple(r_E - arm_pos)),
        PointForce("sprung", tuple(tension * u), tuple(r_D - sprung_pos)),
    ]
    # Tyres: forces at the contact point r_s below each centre, on the tyre as a material point.
    r_sf = s["b"] + z - s["n"] - u_f
    r_sr = rear_pos[1] - u_r
    F_zf = unilateral_tyre(s["c_zf"], s["d_zf"], s["r0_f"] - r_sf, ud_f - model_partial.rate(s["b"] + z - s["n"]))
    F_zr = unilateral_tyre(s["c_zr"], s["d_zr"], s["r0_r"] - r_sr, ud_r - model_partial.rate(rear_pos[1]))
    s_f = -r_sf * beta
    s_r = (rear_pos[0] + s["d"]) - r_sr * phi
    sd_f = -r_sf * bd  # contact-point velocity, as the paper: the rate of r_s is left out
    sd_r = sp.diff(rear_pos[0], gam) * gd - r_sr * pd
    F_xf = -s["c_xf"] * s_f - s["d_xf"] * sd_f
    F_xr = -s["c_xr"] * s_r - s["d_xr"] * sd_r
    tyres = [
        PointForce("front_tyre", (F_xf, F_zf), (0, -r_sf)),
        PointForce("rear_tyre", (F_xr, F_zr), (0, -r_sr)),
    ]
    inputs = (u_f, u_r, ud_f, ud_r)
    return MultibodyModel([z, gam, beta, phi], [zd, gd, bd, pd], bodies, spring + tyres, P, inputs, gravity=s["g"])
