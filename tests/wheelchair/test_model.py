"""The NL2D-EWC: generic engine against the closed form, M, l_0 and the static equilibrium (MODEL.md §2-5)."""

import numpy as np
import pytest

from wheelchair import metrics, model
from wheelchair.parameters import INDEX, L0, PARAMETER_NAMES, ParameterError, Parameters

RNG = np.random.default_rng(2022)
N_STATES = 1000


def random_parameter_sets(n, spread=0.3):
    """n valid parameter vectors, every parameter drawn within +-spread of its default (invalid geometry redrawn)."""
    base = Parameters()
    vectors = []
    while len(vectors) < n:
        values = {k: getattr(base, k) * RNG.uniform(1 - spread, 1 + spread) for k in PARAMETER_NAMES}
        values |= {"d_zf": RNG.uniform(0, 500), "d_zr": RNG.uniform(0, 500)}  # the paper's tyres have none
        try:
            vectors.append(model.vector(Parameters(**values)))
        except (ParameterError, ValueError):  # invalid, or no spring length meets the design condition
            continue
    return np.array(vectors).T  # (n_params + 1) x n, the closed form broadcasts over the last axis


@pytest.fixture(scope="module")
def random_states():
    """States and inputs with every rate nonzero, tyres both in contact and off the ground."""
    p = random_parameter_sets(N_STATES)
    n = N_STATES
    z, gam = RNG.uniform(-0.05, 0.05, n), RNG.uniform(-0.6, 0.6, n)
    beta, phi = RNG.uniform(-1, 1, n), RNG.uniform(-1, 1, n)
    zd, gd, bd, pd = RNG.uniform(-3, 3, n), RNG.uniform(-5, 5, n), RNG.uniform(-20, 20, n), RNG.uniform(-20, 20, n)
    # choose the road heights so that r0 - r_s, the tyre compression, is spread over [-2, 3] cm
    comp_f, comp_r = RNG.uniform(-0.02, 0.03, n), RNG.uniform(-0.02, 0.03, n)
    u_f = p[INDEX["b"]] + z - p[INDEX["n"]] - (p[INDEX["r0_f"]] - comp_f)
    u_r = p[INDEX["b"]] + z - p[INDEX["a"]] + p[INDEX["d"]] * np.sin(gam) - (p[INDEX["r0_r"]] - comp_r)
    ud_f, ud_r = RNG.uniform(-1, 1, n), RNG.uniform(-1, 1, n)  # the road's rates, read by the tyre dampers
    return dict(y=np.array([z, gam, beta, phi]), v=np.array([zd, gd, bd, pd]), u=np.array([u_f, u_r, ud_f, ud_r]), p=p,
                compression=np.array([comp_f, comp_r]))


def closed_form_M(gam, p):
    M11, M12, M22, M33, M44 = np.broadcast_arrays(*model.mass_matrix(np.cos(gam), p))
    zero = np.zeros_like(M11)
    return np.moveaxis(np.array([[M11, M12, zero, zero], [M12, M22, zero, zero],
                                 [zero, zero, M33, zero], [zero, zero, zero, M44]]), -1, 0)


def engine_evaluations(s):
    eng = model.engine_model()
    n = s["p"].shape[1]
    M = np.array([eng.mass_matrix(s["y"][:, i], s["p"][:, i]) for i in range(n)])
    q = np.array([eng.forcing(s["y"][:, i], s["v"][:, i], s["u"][:, i], s["p"][:, i]) for i in range(n)]).T
    acc = np.array([eng.accelerations(s["y"][:, i], s["v"][:, i], s["u"][:, i], s["p"][:, i]) for i in range(n)]).T
    return M, q, acc


def test_random_states_cover_both_contact_branches(random_states):
    for compression in random_states["compression"]:
        assert 0.25 < np.mean(compression > 0) < 0.75  # in contact / off the ground, front and rear


def test_engine_and_closed_form_agree(random_states):
    """The generic engine (bodies and forces only) and the hand expansion: same M, q and accelerations."""
    s = random_states
    M_e, q_e, acc_e = engine_evaluations(s)
    M_c = closed_form_M(s["y"][1], s["p"])
    np.testing.assert_allclose(M_e, M_c, rtol=1e-10, atol=0)
    args = (*s["y"], *s["v"], *s["u"][:2], s["p"], *s["u"][2:])
    q_c, acc_c = np.array(model.forcing(*args)), np.array(model.accelerations(*args))
    for j in range(4):
        # relative per state; the atol (1e-12 of the component's largest value) only guards near-zero entries
        np.testing.assert_allclose(q_e[j], q_c[j], rtol=1e-10, atol=1e-12 * np.abs(q_c[j]).max(), err_msg=f"q[{j}]")
        np.testing.assert_allclose(acc_e[j], acc_c[j], rtol=1e-10, atol=1e-12 * np.abs(acc_c[j]).max(),
                                   err_msg=f"acc[{j}]")
    # and the accelerations really solve M a = q
    np.testing.assert_allclose(np.einsum("nij,jn->in", M_c, acc_c), q_c, rtol=1e-9, atol=1e-9 * np.abs(q_c).max())


def test_mass_matrix_symmetric_positive_definite(random_states):
    s = random_states
    gam = RNG.uniform(-np.pi, np.pi, N_STATES)  # any arm angle, not only the working range
    eng = model.engine_model()
    for M in (closed_form_M(gam, s["p"]),
              np.array([eng.mass_matrix([0.0, g, 0.0, 0.0], s["p"][:, i]) for i, g in enumerate(gam)])):
        np.testing.assert_array_equal(M, np.swapaxes(M, 1, 2))
        assert np.linalg.eigvalsh(M).min() > 0


def test_mass_matrix_has_the_corrected_entries():
    """MODEL.md §2 misprints: M11 holds all four masses (m_RT included), M21 = M12 carries cos(gamma)."""
    P = Parameters()
    p = model.vector(P)
    gam = 0.3
    M = model.engine_model().mass_matrix([0.01, gam, 0.2, -0.1], p)
    assert M[0, 0] == pytest.approx(P.m_s + P.m_c + P.m_ft + P.m_rt)
    assert M[0, 1] == M[1, 0] == pytest.approx((P.l * P.m_c + P.d * P.m_rt) * np.cos(gam))
    assert M[1, 1] == pytest.approx(P.theta_c + P.m_c * P.l**2 + P.m_rt * P.d**2)
    assert (M[2, 2], M[3, 3]) == (P.theta_ft, P.theta_rt)  # each tyre's inertia with its own spin


def test_centripetal_term_is_quadratic_in_arm_rate():
    """q_z gains (l m_c + d m_RT) sin(gamma) gammad^2 (not * gammad, the printed Eq. 43 misprint)."""
    P = Parameters(N_s=0.0, d_xr=0.0)
    p = model.vector(P)
    gam = -0.2
    base = model.forcing(-0.003, gam, 0, 0, 0, 0.0, 0, 0, 0, 0, p)[0]
    for gd in (-3.0, 1.0, 2.0):
        q_z = model.forcing(-0.003, gam, 0, 0, 0, gd, 0, 0, 0, 0, p)[0]
        assert q_z - base == pytest.approx((P.l * P.m_c + P.d * P.m_rt) * np.sin(gam) * gd**2, rel=1e-9)


def test_tyres_never_pull_and_spins_are_restoring(random_states):
    """Unilateral vertical loads; the slip springs and dampers oppose a spin (the sign fixed in MODEL.md §3)."""
    s = random_states
    y, v, u, p = s["y"], s["v"], s["u"], s["p"]
    eng = model.engine_model()
    q = model.forcing(*y, *v, *u[:2], p, *u[2:])
    lifted = s["compression"] < 0
    for i in range(200):
        dy = np.zeros(4)
        for coordinate in (2, 3):  # d q_beta / d beta and d q_phi / d phi, both tyres
            h = 1e-6
            dy[:] = 0
            dy[coordinate] = h
            dq = (eng.forcing(y[:, i] + dy, v[:, i], u[:, i], p[:, i])[coordinate]
                  - eng.forcing(y[:, i] - dy, v[:, i], u[:, i], p[:, i])[coordinate]) / (2 * h)
            assert dq < 0
    F_zf, F_zr, _, _ = model.response(*y, *v, *u[:2], p, *u[2:])[2]
    assert np.all(F_zf[lifted[0]] == 0) and np.all(F_zr[lifted[1]] == 0)
    assert np.all(F_zf >= 0) and np.all(F_zr >= 0)
    # in contact, the spring and the damper on the compression (an opening tyre may unload to 0, never below)
    rate_f, rate_r = u[2] - v[0], u[3] - v[0] - p[INDEX["d"]] * np.cos(y[1]) * v[1]
    for F, c, d, comp, rate, off in ((F_zf, "c_zf", "d_zf", s["compression"][0], rate_f, lifted[0]),
                                     (F_zr, "c_zr", "d_zr", s["compression"][1], rate_r, lifted[1])):
        expected = np.maximum(0.0, p[INDEX[c]] * comp + p[INDEX[d]] * rate)
        np.testing.assert_allclose(F[~off], expected[~off], rtol=1e-9, atol=1e-9)
        assert 0.5 < np.mean(F[~off] > 0) < 1  # the dampers do unload some tyres
    assert np.all(np.isfinite(q))


def test_conservative_forces_derive_from_the_potential_energy():
    """With N_s = d_x = c_x = 0, q(y, 0) = -dV/dy for the V of model.mechanical_energy (tyres in contact or not)."""
    P = Parameters(N_s=0.0, d_xf=0.0, d_xr=0.0, c_xf=0.0, c_xr=0.0)
    p = model.vector(P)
    h = 1e-6
    zero = np.zeros(4)
    for _ in range(100):
        y = np.array([RNG.uniform(-0.03, 0.03), RNG.uniform(-0.4, 0.3), RNG.uniform(-1, 1), RNG.uniform(-1, 1)])
        u_f, u_r = RNG.uniform(-0.02, 0.02, 2)
        comp = (p[INDEX["r0_f"]] - model.loaded_radii(y[0], np.sin(y[1]), u_f, u_r, p)[0],
                p[INDEX["r0_r"]] - model.loaded_radii(y[0], np.sin(y[1]), u_f, u_r, p)[1])
        if min(abs(c) for c in comp) < 1e-4:  # the potential has a kink at touch-down
            continue
        grad = [(model.mechanical_energy(y + h * e, zero, u_f, u_r, p)
                 - model.mechanical_energy(y - h * e, zero, u_f, u_r, p)) / (2 * h) for e in np.eye(4)]
        q = model.forcing(*y, *zero, u_f, u_r, p)
        np.testing.assert_allclose(q, -np.array(grad), rtol=1e-6, atol=1e-6)


def test_kinetic_part_of_mechanical_energy_matches_engine(random_states):
    s = random_states
    eng = model.engine_model()
    for i in range(100):
        y, v, u, p = s["y"][:, i], s["v"][:, i], s["u"][:, i], s["p"][:, i]
        kinetic = model.mechanical_energy(y, v, *u[:2], p) - model.mechanical_energy(y, np.zeros(4), *u[:2], p)
        assert kinetic == pytest.approx(eng.kinetic_energy(y, v, p), rel=1e-12)


def test_spring_does_no_work_on_heave():
    """|r_DE| depends on gamma only: moving z at fixed gamma leaves the spring's contribution to q_z zero."""
    P = Parameters()
    p = model.vector(P)
    soft = model.vector(P.replace(K_s=1e-9, N_s=0.0))
    for gam, gd in ((-0.1, 0.0), (0.2, 1.5)):
        assert model.forcing(0.0, gam, 0, 0, 0, gd, 0, 0, 0, 0, p)[0] == pytest.approx(
            model.forcing(0.0, gam, 0, 0, 0, gd, 0, 0, 0, 0, soft)[0], rel=1e-12)


# --------------------------------------------------------------------------- l_0 and the static equilibrium
def test_the_paper_chairs_stored_spring_length_is_the_solved_one():
    """model.PAPER_L0 spares a study scipy.optimize; it must be what brentq finds, to the last digit."""
    assert model.solve_spring_length(Parameters()) == pytest.approx(model.PAPER_L0, abs=1e-12)
    assert model.design_spring_length(Parameters(m_s=70.0, K_s=15_000.0)) == model.PAPER_L0
    assert model.design_spring_length(Parameters(e=0.3)) == model.solve_spring_length(Parameters(e=0.3))


def test_a_spring_no_wheelchair_has_meets_no_design_condition():
    """From the search over random overrides: a 5 m arm on a 5 m wheel holds its arm at gamma_c only with a spring
    of 84 km's natural length (its lever is too short for the load), whose preload made the accurate simulator
    crawl. Refused as every length beyond the 5 m cap, in the vectorised solve of studies too."""
    far = Parameters(d=5.0, r0_r=5.0)
    rows = np.stack([model.vector(far, l0=0.0), model.vector(Parameters(), l0=0.0)])
    asked = model._design_condition(rows)
    assert asked[0] > 1e4 and asked[1] == pytest.approx(model.PAPER_L0, abs=1e-12)
    lengths = model.spring_lengths(rows)
    assert np.isnan(lengths[0]) and lengths[1] == asked[1]
    with pytest.raises(ValueError, match="natural length 8.42e[+]04 m"):
        model.solve_spring_length(far)


def test_a_spring_of_negative_natural_length_meets_no_design_condition():
    """A rear wheel twice the paper's (r0_r 0.3 m): the arm's load at gamma_c needs a tension beyond what a spring
    of positive natural length gives (K_s (L - l_0) > K_s L asks for l_0 < 0). One in ten geometries within 30 % of
    the paper's did; they were accepted and simulated with a spring shorter than nothing."""
    big_wheel = Parameters(r0_r=2 * Parameters().r0_r)
    rows = np.stack([model.vector(big_wheel, l0=0.0), model.vector(Parameters(), l0=0.0)])
    assert model._design_condition(rows)[0] < 0
    lengths = model.spring_lengths(rows)
    assert np.isnan(lengths[0]) and lengths[1] == pytest.approx(model.PAPER_L0, abs=1e-12)
    with pytest.raises(ValueError, match="natural length -0.246 m, and a spring's is positive"):
        model.solve_spring_length(big_wheel)


def test_design_spring_length():
    P = Parameters()
    assert model.design_spring_length(P) == pytest.approx(0.532286, abs=1e-6)
    assert model.spring_length(0.0, model.vector(P))[0] == pytest.approx(0.491273, abs=1e-6)  # |r_DE| at y = 0
    # a geometric constant of the chair: masses and stiffnesses do not change it
    other = P.replace(m_s=130.0, m_rt=12.0, K_s=17_000.0, c_zf=91_000.0, N_s=1_000.0)
    assert model.design_spring_length(other) == model.design_spring_length(P)
    assert model.design_spring_length(P.replace(e=0.3)) != pytest.approx(model.design_spring_length(P), abs=1e-4)
    assert model.vector(P)[L0] == model.design_spring_length(P)


def test_paper_start_leaves_rear_tyre_hanging():
    """At y = 0 (the paper's Tab. 3 start) the rear tyre centre is 18 mm higher than its radius."""
    p = model.vector(Parameters())
    r_sf, r_sr = model.loaded_radii(0.0, 0.0, 0.0, 0.0, p)
    assert r_sr - p[INDEX["r0_r"]] == pytest.approx(0.018, abs=1e-12)
    assert r_sf == pytest.approx(p[INDEX["r0_f"]], abs=1e-12)  # front just touching


# MODEL.md §5: z_eq (m), gamma_eq (rad), F_zf (N), F_zr (N), |r_DE| - l_0 (m)
EQUILIBRIUM_TABLE = {50.0: (-0.0031805, -0.0677209, 313.92, 313.92, -0.023036),
                     130.0: (-0.0104050, -0.0432559, 1026.97, 385.67, -0.029492)}


@pytest.mark.parametrize("m_s", sorted(EQUILIBRIUM_TABLE))
def test_equilibrium_table(m_s):
    z, gamma, F_zf, F_zr, deformation = EQUILIBRIUM_TABLE[m_s]
    P = Parameters(m_s=m_s)
    eq = model.equilibrium(P)
    assert eq.z == pytest.approx(z, abs=1e-6)
    assert eq.gamma == pytest.approx(gamma, abs=1e-6)
    assert eq.F_zf == pytest.approx(F_zf, abs=0.01)
    assert eq.F_zr == pytest.approx(F_zr, abs=0.01)
    assert eq.spring_deformation == pytest.approx(deformation, abs=1e-6)
    # the tyres carry the whole weight, and (z, gamma) balance: q_z = q_gamma = 0 at rest
    assert eq.F_zf + eq.F_zr == pytest.approx(P.total_mass * P.g, rel=1e-10)
    q = model.forcing(eq.z, eq.gamma, 0, 0, 0, 0, 0, 0, 0, 0, model.vector(P))
    assert abs(q[0]) < 1e-8 and abs(q[1]) < 1e-8
    assert eq.phi == 0.0 and eq.as_dict() == {"z": eq.z, "gamma": eq.gamma, "phi": 0.0, "F_zf": eq.F_zf,
                                             "F_zr": eq.F_zr, "spring_deformation": eq.spring_deformation}


def test_unladen_equilibrium_is_the_design_pose():
    """The l_0 design condition: the unladen chair rests at gamma_c with both tyres equally compressed."""
    P = Parameters()
    eq = model.equilibrium(P)
    assert eq.gamma == pytest.approx(np.arcsin((P.r0_r - (P.b - P.a)) / P.d), abs=1e-10)
    assert eq.gamma == pytest.approx(model.nominal_arm_angle(P), abs=1e-10)
    assert eq.F_zf == pytest.approx(eq.F_zr, rel=1e-10)


def test_heavier_chair_sags_and_rear_unloads_relative():
    light, heavy = model.equilibrium(Parameters(m_s=50)), model.equilibrium(Parameters(m_s=130))
    assert heavy.z < light.z  # sags
    assert heavy.spring_deformation < light.spring_deformation < 0  # the spring is compressed more
    assert heavy.F_zf > light.F_zf and heavy.F_zr > light.F_zr


def test_equilibrium_on_a_raised_level_road_is_shifted():
    """Raising both tyres by the same height lifts the chair by that height and changes nothing else."""
    P = Parameters(m_s=90.0)
    flat = model.equilibrium(P)
    raised = model.equilibrium(P, lambda gam: (0.04, 0.04))
    assert raised.z == pytest.approx(flat.z + 0.04, abs=1e-10)
    assert raised.gamma == pytest.approx(flat.gamma, abs=1e-10)
    assert (raised.F_zf, raised.F_zr) == pytest.approx((flat.F_zf, flat.F_zr), rel=1e-8)


def test_a_rest_with_a_tyre_in_the_air_on_level_ground_is_no_chair():
    """A front wheel hung 5 cm higher (n) than the paper's: the heave at rest on level ground leaves the front tyre
    in the air and the rear carries the whole weight, which a chassis that cannot pitch cannot correct. No chair
    at rest (the DLC, measured against the static load, was NaN)."""
    high = Parameters(n=0.44)
    P = np.stack([model.vector(high), model.vector(Parameters())], axis=1)
    heave = model._rest_states(P, model.level_ground, False, 60)
    assert np.all(np.isfinite(heave)) and model.tyres_on_the_road(heave, P, model.level_ground).tolist() == [
        [False, True], [True, True]]
    F_zf, F_zr, _, _ = model.tyre_forces(heave[0, 0], np.cos(heave[1, 0]), np.sin(heave[1, 0]), 0.0, 0.0, 0.0, 0.0,
                                         0.0, 0.0, 0.0, P[:, 0])
    assert F_zf == 0.0 and F_zr == pytest.approx(high.total_mass * high.g, rel=1e-9)
    rest = model.equilibria(P, both_tyres=True)
    assert np.all(np.isnan(rest[:, 0])) and np.array_equal(rest[:, 1], heave[:, 1])
    with pytest.raises(ParameterError, match="at rest the front tyre does not touch the road"):
        model.equilibrium(high, both_tyres=True)
    assert model.equilibrium(high).F_zf == 0.0  # a run may start with a tyre over a dip of its road
    with pytest.raises(ParameterError, match="front tyre does not touch"):
        metrics.static_state(high)  # the DLC's reference


def test_equilibrium_is_stable():
    """Linearised about the rest state (z, gamma, zd, gammad), every eigenvalue decays."""
    P = Parameters()
    p = model.vector(P)
    eq = model.equilibrium(P)
    x0 = np.array([eq.z, eq.gamma, 0.0, 0.0])

    def f(x):
        a = model.accelerations(x[0], x[1], 0.0, 0.0, x[2], x[3], 0.0, 0.0, 0.0, 0.0, p)
        return np.array([x[2], x[3], a[0], a[1]])

    h = 1e-7
    J = np.array([(f(x0 + h * e) - f(x0 - h * e)) / (2 * h) for e in np.eye(4)]).T
    eig = np.linalg.eigvals(J)
    assert np.all(eig.real < 0)
    # the fastest mode is the chair bouncing on its two tyres: sqrt((c_zf + c_zr) / m_tot) ~ 55 rad/s
    assert np.abs(eig.imag).max() == pytest.approx(np.sqrt((P.c_zf + P.c_zr) / P.total_mass), rel=0.05)


def test_model_md_equilibrium_preloads_the_rear_slip_spring():
    """MODEL.md §5 keeps phi = 0: the rear slip spring is stretched by d (1 - cos gamma), a documented reading."""
    P = Parameters()
    p = model.vector(P)
    eq = model.equilibrium(P)
    q_z, q_g, q_b, q_p = model.forcing(eq.z, eq.gamma, 0, 0, 0, 0, 0, 0, 0, 0, p)
    assert abs(q_z) < 1e-8 and abs(q_g) < 1e-8 and q_b == 0
    F_xr = -P.c_xr * P.d * (1 - np.cos(eq.gamma))
    assert q_p == pytest.approx(-(P.b + eq.z - P.a + P.d * np.sin(eq.gamma)) * F_xr)
    assert q_p == pytest.approx(20.7, abs=0.1)  # regression pin: the code's own output, not an independent oracle


def test_rest_start_is_at_rest_in_every_coordinate():
    """relax_slip puts phi where the slip spring is slack: all of q vanishes, where the default start settles to."""
    P = Parameters()
    p = model.vector(P)
    eq = model.equilibrium(P, relax_slip=True)
    acc = model.accelerations(eq.z, eq.gamma, 0, eq.phi, 0, 0, 0, 0, 0, 0, p)
    assert np.max(np.abs(acc)) < 1e-8
    # regression pin: 307.04 and 320.80 N are the code's own output, not an independent oracle
    assert eq.phi > 0 and (eq.F_zf, eq.F_zr) == pytest.approx((307.04, 320.80), abs=0.01)


def test_wheelbase():
    P = Parameters()
    p = model.vector(P)
    for gam in (-0.3, 0.0, 0.2):
        assert model.wheelbase(gam, p) == pytest.approx(P.d2 + P.d * np.cos(gam))
    assert model.wheelbase(0.0, p) == pytest.approx(0.566)  # the wheelbase MODEL.md §2 quotes
