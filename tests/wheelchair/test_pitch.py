"""The pitching chair (MODEL.md §12): its declaration, the generated equations and its static equilibrium."""

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from wheelchair import codegen, model, pitch, pitch_model
from wheelchair import pitch_generated as equations
from wheelchair.parameters import INDEX, PARAMETER_NAMES, ParameterError, Parameters

RNG = np.random.default_rng(1812)
N_STATES = 300


@pytest.fixture(scope="module")
def declared():
    return pitch.declaration()


def test_the_stored_generated_source_is_the_declarations(declared):
    """pitch_generated.py is what codegen makes of today's declaration (regenerate: python -m wheelchair.codegen)."""
    stored = (Path(codegen.__file__).parent / codegen.GENERATED).read_text()
    assert stored == codegen.module_source()


def random_vectors(n, spread=0.3):
    base = Parameters(m_u=80.0, user_x=-0.1, user_z=0.25, d_zf=150.0, d_zr=150.0)
    out = []
    while len(out) < n:
        values = {k: getattr(base, k) * RNG.uniform(1 - spread, 1 + spread) for k in PARAMETER_NAMES}
        try:
            p = model.vector(Parameters(**values))
        except (ParameterError, ValueError):  # invalid, or no spring length meets the design condition
            continue
        out.append(np.append(p, RNG.uniform(-0.3, 0.3, 2)))  # x_f0, x_r0: any start pose
    return np.array(out).T


@pytest.fixture(scope="module")
def states():
    n = N_STATES
    p = random_vectors(n)
    y = np.array([RNG.uniform(-0.05, 0.05, n), RNG.uniform(-0.3, 0.3, n), RNG.uniform(-0.5, 0.5, n),
                  RNG.uniform(-1, 1, n), RNG.uniform(-1, 1, n)])
    v = RNG.uniform(-3, 3, (5, n))
    gaps = RNG.uniform(-0.02, 0.03, (2, n))  # the tyre compressions r0 - r_s, both signs
    zero_f, zero_r = equations.tyre_gaps(y[0], y[1], y[2], 0.0, 0.0, p)
    u = np.array([gaps[0] - zero_f, gaps[1] - zero_r, *RNG.uniform(-1, 1, (2, n))])
    return dict(y=y, v=v, u=u, p=p, gaps=gaps)


def test_generated_equations_are_the_engines(declared, states):
    """M, q and the accelerations of the generated source equal the engine's (lambdified sympy) at random states."""
    eng = declared.model
    s = states
    q_g, acc_g, forces, length, tension, seat = equations.response(*s["y"], *s["v"], *s["u"], s["p"])
    np.testing.assert_allclose(equations.tyre_gaps(*s["y"][:3], *s["u"][:2], s["p"]), s["gaps"], atol=1e-15)
    assert 0.2 < np.mean(np.asarray(forces[0]) > 0) < 0.8  # both contact branches
    for i in range(N_STATES):
        y, v, u, p = s["y"][:, i], s["v"][:, i], s["u"][:, i], s["p"][:, i]
        q = eng.forcing(y, v, u, p)
        acc = eng.accelerations(y, v, u, p)
        np.testing.assert_allclose([c[i] for c in q_g], q, rtol=1e-10, atol=1e-10 * np.abs(q).max())
        np.testing.assert_allclose([c[i] for c in acc_g], acc, rtol=1e-9, atol=1e-10 * np.abs(acc).max())


def test_seat_acceleration_is_the_users(declared, states):
    """The seat point's z'' from the accelerations: the second derivative of its height along the motion."""
    s = states
    y_sym, v_sym = declared.model.y, declared.model.z
    height = declared.kinematics["seat_height"]
    rate = (sp.Matrix([height]).jacobian(y_sym) * v_sym)[0]
    acc_sym = sp.Matrix(declared.accelerations)
    second = (sp.Matrix([rate]).jacobian(y_sym) * v_sym)[0] + (sp.Matrix([rate]).jacobian(v_sym) * acc_sym)[0]
    f = sp.lambdify([list(y_sym), list(v_sym), list(acc_sym), pitch.vector_symbols()], second, "numpy")
    _, acc, _, _, _, seat = equations.response(*s["y"], *s["v"], *s["u"], s["p"])
    np.testing.assert_allclose(seat, f(list(s["y"]), list(s["v"]), list(acc), list(s["p"])), rtol=1e-10, atol=1e-10)


# MODEL.md §12's table: (parameters, z, theta, gamma, F_zf, F_zr, |r_DE| - l_0)
TABLE = [
    (dict(), -0.005180, -0.008146, -0.061975, 268.41, 359.43, -0.026696),
    (dict(m_u=80.0), -0.035900, -0.093984, +0.028147, 551.59, 861.05, -0.074186),
    # |r_DE| - l_0 of this pose is -0.094165 (test_the_table_s_third_spring_length below), the table prints -0.094157
    (dict(m_u=80.0, user_x=-0.10, user_z=0.25), -0.048207, -0.135006, +0.059392, 333.51, 1079.13, None),
]


@pytest.mark.parametrize("overrides, z, theta, gamma, F_zf, F_zr, deformation", TABLE)
def test_equilibrium_table(overrides, z, theta, gamma, F_zf, F_zr, deformation):
    eq = pitch_model.equilibrium(Parameters(**overrides))
    assert round(eq.z, 6) == z and round(eq.theta, 6) == theta and round(eq.gamma, 6) == gamma
    assert round(eq.F_zf, 2) == F_zf and round(eq.F_zr, 2) == F_zr
    if deformation is not None:
        assert round(eq.spring_deformation, 6) == deformation


def test_the_table_s_third_spring_length():
    """The spring length of the third row's pose, computed by hand from MODEL.md §12's kinematics."""
    z, th, ga = -0.048207, -0.135006, 0.059392
    P = Parameters()

    def chassis(x, h):
        return np.array([0.0, P.b + z]) + np.array([x * np.cos(th) + h * np.sin(th), -x * np.sin(th) + h * np.cos(th)])
    E = chassis(0.0, -P.a) + P.e * np.array([-np.cos(ga), np.sin(ga)])
    length = np.linalg.norm(E - chassis(-P.f, P.h))
    assert round(length - model.design_spring_length(P), 6) == -0.094165
    eq = pitch_model.equilibrium(Parameters(m_u=80.0, user_x=-0.10, user_z=0.25))
    assert round(eq.spring_deformation, 6) == -0.094165


CHAIRS = [Parameters(), Parameters(m_u=80.0), Parameters(m_u=80.0, user_x=-0.10, user_z=0.25),
          Parameters(m_s=70.0, m_u=120.0, user_x=-0.2, user_z=0.4, K_s=20_000.0, k_s=0.25)]

# From a search over random overrides. A front wheel hung 5 cm higher (n) than the paper's: from the design pose
# Newton ends on the rear tyre alone, pitched back 37 degrees, and from both tyres on the road at the rest pitched
# forward 8.5 degrees. A front tyre of 180 N/m would sink 1.7 m under its load: no rest on both tyres.
FRONT_HUNG_HIGH = Parameters(n=0.44)
FRONT_TYRE_TOO_SOFT = Parameters(c_zf=180.0)


@pytest.mark.parametrize("chair", [*CHAIRS, FRONT_HUNG_HIGH])
def test_loads_carry_the_weight_and_balance_the_moments(chair):
    """At rest the tyre loads sum to the weight, and the whole chair's moments about the rear contact balance."""
    eq = pitch_model.equilibrium(chair)
    weight = (chair.m_s + chair.m_c + chair.m_ft + chair.m_rt + chair.m_u) * chair.g
    assert eq.F_zf > 0.0 and eq.F_zr > 0.0  # on both tyres: a balance on one holds these moments too
    assert eq.F_zf + eq.F_zr == pytest.approx(weight, rel=1e-9)
    # x of every body's centre at the rest pose, from the declaration's kinematics
    decl = pitch.declaration()
    p = pitch_model.vector(chair, (eq.z, eq.theta, eq.gamma))
    at = dict(zip(decl.model.y, (eq.z, eq.theta, eq.gamma, 0.0, 0.0))) | dict(zip(pitch.vector_symbols(), p))
    x = {name: float(body.position[0].subs(at)) for name, body in decl.model.bodies.items()}
    masses = {"sprung": chair.m_s, "user": chair.m_u, "arm": chair.m_c, "front_tyre": chair.m_ft, "rear_tyre": chair.m_rt}
    x_rear = x["rear_tyre"]
    moment = eq.F_zf * (x["front_tyre"] - x_rear) - sum(m * chair.g * (x[name] - x_rear) for name, m in masses.items())
    assert abs(moment) < 1e-9 * weight * (x["front_tyre"] - x_rear)


def test_the_user_at_s_is_the_papers_lumping():
    """User at S with k_u = k_s: the chair of m_s + m_u with Theta = (m_s + m_u) k_s^2, to 1e-12."""
    seated = pitch_model.equilibrium(Parameters(m_u=80.0))
    lumped = pitch_model.equilibrium(Parameters(m_s=130.0))
    for name in ("z", "theta", "gamma", "F_zf", "F_zr", "spring_deformation"):
        assert getattr(seated, name) == pytest.approx(getattr(lumped, name), rel=1e-12, abs=1e-15), name


def test_a_row_that_does_not_converge_is_nan():
    P = np.stack([pitch_model.vector(c) for c in CHAIRS[:2]], axis=1)
    assert np.all(np.isnan(pitch_model.equilibria(P, max_iterations=2)))
    assert np.all(np.isfinite(pitch_model.equilibria(P)))


def test_a_front_wheel_hung_high_rests_on_both_tyres_pitched_forward():
    p = pitch_model.vector(FRONT_HUNG_HIGH)[:, None]
    start = pitch_model._design_pose_on_the_road(p, model.level_ground)
    balance = model.newton(lambda x, P: pitch_model._residual(x, P, model.level_ground), start, p,
                           pitch_model._MAX_STEP, 60)
    assert not pitch_model.on_both_tyres(balance, p, model.level_ground)[0] and balance[1, 0] < -0.5
    eq = pitch_model.equilibrium(FRONT_HUNG_HIGH)
    assert eq.F_zf > 0.0 and eq.F_zr > 0.0 and 0.1 < eq.theta < 0.2


def test_a_balance_on_one_tyre_is_no_rest():
    """A pose whose forces balance on one tyre alone tips over at the least tilt: no equilibrium."""
    P = np.stack([pitch_model.vector(c) for c in (FRONT_TYRE_TOO_SOFT, CHAIRS[0])], axis=1)
    balance = pitch_model._balanced_poses(P, model.level_ground, 60)
    assert np.all(np.isfinite(balance)) and list(pitch_model.on_both_tyres(balance, P, model.level_ground)) == [False, True]
    rest = pitch_model.equilibria(P)
    assert np.all(np.isnan(rest[:, 0])) and np.array_equal(rest[:, 1], balance[:, 1])
    with pytest.raises(ParameterError, match="no static equilibrium on both tyres"):
        pitch_model.equilibrium(FRONT_TYRE_TOO_SOFT)


def test_equilibria_are_per_row():
    """Rows solved together give each row's own pose (no row depends on its batch)."""
    P = np.stack([pitch_model.vector(c) for c in CHAIRS], axis=1)
    together = pitch_model.equilibria(P)
    for i, chair in enumerate(CHAIRS):
        alone = pitch_model.equilibria(pitch_model.vector(chair)[:, None])[:, 0]
        np.testing.assert_allclose(together[:, i], alone, rtol=1e-12, atol=1e-15)
        assert INDEX["m_u"] < pitch_model.X_F0
