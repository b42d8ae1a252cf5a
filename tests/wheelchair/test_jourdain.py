"""The generic Jourdain engine against independent derivations (Lagrange, virtual work, energy)."""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from wheelchair.jourdain import Body, MultibodyModel, PointForce, Torque

RNG = np.random.default_rng(20220116)


def rotate(angle, body_fixed):
    """A body-fixed vector (x, z) turned by `angle` (positive turns +z towards +x, MODEL.md §2)."""
    x, z = body_fixed
    return sp.Matrix([x * sp.cos(angle) + z * sp.sin(angle), -x * sp.sin(angle) + z * sp.cos(angle)])


def double_pendulum(with_loads: bool):
    """Two rigid links, hinged at the origin and at the tip of the first, with gravity.

    With loads: a force (Fx, Fz) on a material point of link 2 that is off its line
    of centres, and a torque on link 1; both are parameters.
    """
    th1, th2, w1, w2 = sp.symbols("th1 th2 w1 w2")
    m1, m2, J1, J2, L1, c1, c2, px, pz, Fx, Fz, tau, g = sp.symbols("m1 m2 J1 J2 L1 c1 c2 px pz Fx Fz tau g")
    hinge2 = rotate(th1, (0, -L1))
    r1 = rotate(th1, (0, -c1))
    r2 = hinge2 + rotate(th2, (0, -c2))
    point = hinge2 + rotate(th2, (px, -pz))  # a material point of link 2
    bodies = [Body("one", m1, J1, tuple(r1), th1), Body("two", m2, J2, tuple(r2), th2)]
    loads = []
    if with_loads:
        loads = [PointForce("two", (Fx, Fz), tuple(point - r2)), Torque("one", tau)]
    params = (m1, m2, J1, J2, L1, c1, c2, px, pz, Fx, Fz, tau, g)
    model = MultibodyModel([th1, th2], [w1, w2], bodies, loads, params, gravity=g)
    return model, dict(y=(th1, th2), z=(w1, w2), r=(r1, r2), point=point, params=params,
                       masses=(m1, m2), inertias=(J1, J2), angles=(th1, th2), F=(Fx, Fz), tau=tau, g=g)


def lagrange(sym, with_loads):
    """M and q of M z' = q from Lagrange's equations, derived here independently of the engine."""
    y, z = sp.Matrix(sym["y"]), sp.Matrix(sym["z"])
    t = sp.Symbol("t")
    # Kinetic energy from velocities obtained by differentiating positions along y(t).
    funcs = [sp.Function(f"f{i}")(t) for i in range(len(y))]
    to_t = dict(zip(y, funcs))
    back = {sp.diff(f, t): zi for f, zi in zip(funcs, z)} | {f: yi for f, yi in zip(funcs, y)}
    T = 0
    V = 0
    for r, m, J, a in zip(sym["r"], sym["masses"], sym["inertias"], sym["angles"]):
        v = sp.diff(r.subs(to_t), t).subs(back)
        w = sp.diff(a.subs(to_t), t).subs(back)
        T += (m * v.dot(v) + J * w**2) / 2
        V += m * sym["g"] * r[1]
    n = len(y)
    M = sp.Matrix(n, n, lambda i, j: sp.diff(T, z[i], z[j]))
    p = sp.Matrix([sp.diff(T, zi) for zi in z])
    # d/dt dT/dz = M z' + (dp/dy) z; so M z' = dT/dy - dV/dy - (dp/dy) z + Q
    q = sp.Matrix([sp.diff(T, yi) - sp.diff(V, yi) for yi in y]) - p.jacobian(y) * z
    if with_loads:
        J_point = sym["point"].jacobian(y)  # virtual work of the force on its material point
        q += J_point.T * sp.Matrix(sym["F"]) + sp.Matrix([sp.diff(sym["angles"][0], yi) for yi in y]) * sym["tau"]
    args = (list(y), list(z), list(sym["params"]))
    return sp.lambdify(args, M, "numpy"), sp.lambdify(args, q, "numpy")


def random_parameters():
    m1, m2 = RNG.uniform(0.5, 5.0, 2)
    J1, J2 = RNG.uniform(0.01, 0.5, 2)
    L1 = RNG.uniform(0.3, 1.0)
    c1, c2 = L1 * RNG.uniform(0.2, 0.8), RNG.uniform(0.1, 0.6)
    px, pz = RNG.uniform(-0.3, 0.3, 2)
    Fx, Fz, tau = RNG.uniform(-20, 20, 3)
    return np.array([m1, m2, J1, J2, L1, c1, c2, px, pz, Fx, Fz, tau, 9.81])


@pytest.mark.parametrize("with_loads", [False, True])
def test_double_pendulum_equals_lagrange(with_loads):
    model, sym = double_pendulum(with_loads)
    M_lag, q_lag = lagrange(sym, with_loads)
    for _ in range(200):
        p = random_parameters()
        y = RNG.uniform(-np.pi, np.pi, 2)
        z = RNG.uniform(-5, 5, 2)
        M = model.mass_matrix(y, p)
        np.testing.assert_allclose(M, np.array(M_lag(y, z, p), float), rtol=1e-12, atol=1e-14)
        q_ref = np.array(q_lag(y, z, p), float).ravel()
        np.testing.assert_allclose(model.forcing(y, z, [], p), q_ref, rtol=1e-10, atol=1e-10 * np.abs(q_ref).max())


def test_mass_matrix_symmetric_positive_definite():
    model, _ = double_pendulum(True)
    for _ in range(200):
        M = model.mass_matrix(RNG.uniform(-np.pi, np.pi, 2), random_parameters())
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0


def test_kinetic_energy_is_half_z_M_z_and_matches_body_sums():
    model, sym = double_pendulum(False)
    p = random_parameters()
    y, z = RNG.uniform(-1, 1, 2), RNG.uniform(-3, 3, 2)
    # body by body: 1/2 m |v|^2 + 1/2 J w^2, velocities from the symbolic Jacobians
    subs = dict(zip(sym["params"], p)) | dict(zip(sym["y"], y))
    total = 0.0
    for r, m, J, a in zip(sym["r"], sym["masses"], sym["inertias"], sym["angles"]):
        v = np.array(r.jacobian(sp.Matrix(sym["y"])).subs(subs), float) @ z
        w = np.array(sp.Matrix([a]).jacobian(sp.Matrix(sym["y"])).subs(subs), float) @ z
        total += 0.5 * float(m.subs(subs)) * v @ v + 0.5 * float(J.subs(subs)) * float(w[0]) ** 2
    assert model.kinetic_energy(y, z, p) == pytest.approx(total, rel=1e-12)
    assert float(model.energy_kinetic.subs(subs | dict(zip(sym["z"], z)))) == pytest.approx(total, rel=1e-12)


def test_force_at_offset_turns_the_body_the_right_way():
    """A free rigid body: a force +x applied above the centre tips +z towards +x (positive angle)."""
    x, zc, th, vx, vz, w = sp.symbols("x zc th vx vz w")
    m, J, Fx, h = sp.symbols("m J Fx h")
    body = Body("block", m, J, (x, zc), th)
    model = MultibodyModel([x, zc, th], [vx, vz, w], [body], [PointForce("block", (Fx, 0), (0, h))], (m, J, Fx, h))
    acc = model.accelerations([0, 0, 0], [0, 0, 0], [], [2.0, 0.5, 10.0, 0.3])
    np.testing.assert_allclose(acc, [10.0 / 2.0, 0.0, 0.3 * 10.0 / 0.5], rtol=1e-14)
    # the same force below the centre tips the other way
    assert model.accelerations([0, 0, 0], [0, 0, 0], [], [2.0, 0.5, 10.0, -0.3])[2] < 0


def test_remaining_acceleration_gives_centripetal_force():
    """A point mass on a massless rod, spinning with no load: q is m L w^2 along the rod, i.e. zero torque."""
    th, w = sp.symbols("th w")
    m, L = sp.symbols("m L")
    bob = Body("bob", m, sp.Integer(0), tuple(rotate(th, (0, -L))), sp.Integer(0))
    model = MultibodyModel([th], [w], [bob], [], (m, L))
    assert model.mass_matrix([0.7], [2.0, 0.5])[0, 0] == pytest.approx(2.0 * 0.25)
    assert model.forcing([0.7], [3.0], [], [2.0, 0.5])[0] == pytest.approx(0.0, abs=1e-14)
    # the same bob on a cart (x, th): the centripetal term shows in the cart equation
    x, th2, vx, w2 = sp.symbols("x th2 vx w2")
    cart = Body("cart", sp.Integer(1), sp.Integer(0), (x, sp.Integer(0)))
    bob2 = Body("bob", m, sp.Integer(0), tuple(sp.Matrix([x, 0]) + rotate(th2, (0, -L))))
    cart_model = MultibodyModel([x, th2], [vx, w2], [cart, bob2], [], (m, L))
    th_val, w_val, m_val, L_val = 0.4, 3.0, 2.0, 0.5
    q = cart_model.forcing([0.0, th_val], [0.0, w_val], [], [m_val, L_val])
    # bob x = x - L sin(th), x_bob'' = x'' - L cos(th) th'' + L sin(th) w^2: the last term is
    # the remaining acceleration, and it moves to the right-hand side as -m L sin(th) w^2
    assert q[0] == pytest.approx(-m_val * L_val * np.sin(th_val) * w_val**2, rel=1e-13)


def test_rate_is_the_time_derivative():
    model, sym = double_pendulum(False)
    th1, th2 = sym["y"]
    expr = sp.sin(th1) * th2**2
    t = sp.Symbol("t")
    f1, f2 = sp.Function("a")(t), sp.Function("b")(t)
    direct = sp.diff(expr.subs({th1: f1, th2: f2}), t)
    direct = direct.subs({sp.diff(f1, t): sym["z"][0], sp.diff(f2, t): sym["z"][1]}).subs({f1: th1, f2: th2})
    assert sp.simplify(model.rate(expr) - direct) == 0


def test_forcing_evaluates_on_arrays():
    model, _ = double_pendulum(True)
    p = random_parameters()
    Y, Z = RNG.uniform(-1, 1, (2, 50)), RNG.uniform(-1, 1, (2, 50))
    vectorised = model.forcing(Y, Z, [], p).reshape(2, 50)
    one_by_one = np.array([model.forcing(Y[:, i], Z[:, i], [], p) for i in range(50)]).T
    np.testing.assert_allclose(vectorised, one_by_one, rtol=1e-14)


def test_double_pendulum_conserves_energy():
    """Unforced, undamped: kinetic (engine) plus potential energy stays constant along a chaotic motion."""
    model, sym = double_pendulum(False)
    p = random_parameters()
    V = sp.lambdify([list(sym["y"]), list(sym["params"])], sum(m * sym["g"] * r[1] for r, m in zip(sym["r"], sym["masses"])))

    def rhs(t, x):
        return np.concatenate([x[2:], model.accelerations(x[:2], x[2:], [], p)])

    x0 = np.array([2.0, -1.0, 1.5, 3.0])
    sol = solve_ivp(rhs, (0, 5), x0, method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    E = [model.kinetic_energy(x[:2], x[2:], p) + V(x[:2], p) for x in sol.sol(np.linspace(0, 5, 201)).T]
    scale = max(model.kinetic_energy(x0[:2], x0[2:], p), 1.0)
    assert np.ptp(E) / scale < 1e-8
    assert np.ptp(sol.y[0]) > 1.0  # it really moved
