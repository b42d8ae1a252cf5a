"""The linear quarter car (MODEL.md §10): closed form, spectral integral and a simulation through the engine.

Convention (derived and checked here): the road Phi(Omega) = Phi_0 (Omega / Omega_0)^-2 in m^2/(rad/m),
driven at v, has the one-sided temporal PSD S_U(omega) = Phi(omega / v) / v in m^2/(rad/s), so the road
velocity has the flat PSD omega^2 S_U = Phi_0 Omega_0^2 v = S_0, and for a gain H from the road height

    sigma^2 = int_0^inf |H(omega)|^2 S_U(omega) domega = int_0^inf |H(omega) / omega|^2 S_0 domega.
"""

import numpy as np
import pytest
from scipy.integrate import quad, simpson, solve_ivp

from wheelchair import quarter_car as qc
from wheelchair.metrics import StaticState, metrics
from wheelchair.road import RandomRoad

PHI0, SPEED = 4e-6, 20.0
S0 = PHI0 * 1.0**2 * SPEED
CAR = qc.QuarterCar()  # m_s 400, m_u 40 kg, k 20 kN/m, c 1500 N s/m, k_t 200 kN/m
# 35 s: over 30 road seeds, every run length from ~34 s on puts the finite-time mean squares within 1.7 %
# of the infinite-time sum sum A_i^2/2 |H|^2 (30 s still strays to 2.8 %): cross terms of the sines fade as
# 1 / (dOmega v T) with dOmega v = 3.3 rad/s.
DURATION = 35.0
# the squares are integrated in units of these, so that they are of order one
SCALES = {"acc": 0.57, "travel": 6e-3, "load": 400.0}


def test_closed_form_check_values():
    sigma = {k: np.sqrt(v) for k, v in CAR.white_velocity_variances(S0).items()}
    assert sigma["acc"] == pytest.approx(0.57251, abs=5e-6)
    assert sigma["travel"] * 1e3 == pytest.approx(6.0714, abs=5e-5)
    assert sigma["load"] == pytest.approx(409.889, abs=5e-4)


@pytest.mark.parametrize("gain", ["acc", "travel", "load"])
def test_spectral_integral_equals_closed_form(gain):
    def integrand(w):
        return abs(CAR.frequency_response(w)[gain] / (1j * w)) ** 2 * S0

    edges = [0.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0]  # split around the 1.1 Hz and 12 Hz modes
    value = sum(quad(integrand, a, b, epsabs=0, epsrel=1e-13, limit=200)[0] for a, b in zip(edges, edges[1:]))
    value += quad(integrand, edges[-1], np.inf, epsabs=0, epsrel=1e-13, limit=200)[0]
    assert value == pytest.approx(CAR.white_velocity_variances(S0)[gain], rel=1e-10)


def test_road_velocity_spectrum_is_flat():
    """The sum of sines realises the S_0 of the closed form: (Omega_i v)^2 A_i^2 / 2 per dOmega v is Phi_0 Omega_0^2 v."""
    road = RandomRoad(phi0=PHI0)
    d_omega_t = (road.omega[1] - road.omega[0]) * SPEED
    np.testing.assert_allclose((road.omega * SPEED) ** 2 * road.amplitude**2 / 2 / d_omega_t, S0, rtol=1e-12)


def test_wide_band_discrete_sum_approaches_closed_form():
    road = RandomRoad(phi0=PHI0, n_sines=20_000, omega_min=0.001, omega_max=500.0)
    H = CAR.frequency_response(road.omega * SPEED)
    closed = CAR.white_velocity_variances(S0)
    for gain in closed:
        assert np.sum(road.amplitude**2 / 2 * np.abs(H[gain]) ** 2) == pytest.approx(closed[gain], rel=0.005), gain


def linear_matrices():
    """M, K, C and B of M x'' = -K x - C x' + B U, read off the engine's q by unit perturbations."""
    eng = qc.engine_model()
    p = CAR.vector()
    M = eng.mass_matrix([0, 0], p)
    K = -np.array([eng.forcing(e, [0, 0], [0], p) for e in np.eye(2)]).T
    C = -np.array([eng.forcing([0, 0], e, [0], p) for e in np.eye(2)]).T
    B = eng.forcing([0, 0], [0, 0], [1.0], p)
    return M, K, C, B


def test_engine_model_is_the_quarter_car():
    M, K, C, B = linear_matrices()
    np.testing.assert_allclose(M, np.diag([CAR.m_s, CAR.m_u]))
    np.testing.assert_allclose(K, [[CAR.k, -CAR.k], [-CAR.k, CAR.k + CAR.k_t]])
    np.testing.assert_allclose(C, [[CAR.c, -CAR.c], [-CAR.c, CAR.c]])
    np.testing.assert_allclose(B, [0.0, CAR.k_t])


def test_frequency_response_solves_the_engine_equations():
    M, K, C, B = linear_matrices()
    omega = np.array([0.5, 7.0, 75.0, 400.0])
    H = CAR.frequency_response(omega)
    for i, w in enumerate(omega):
        x = np.linalg.solve(-w**2 * M + 1j * w * C + K, B)
        assert H["acc"][i] == pytest.approx(-w**2 * x[0], rel=1e-12)
        assert H["travel"][i] == pytest.approx(x[0] - x[1], rel=1e-12)
        assert H["load"][i] == pytest.approx(CAR.k_t * (1 - x[1]), rel=1e-12)
    low = CAR.frequency_response(1e-4)  # quasi-static: the car rides the road, nothing dynamic
    assert abs(low["acc"]) < 1e-7 and abs(low["travel"]) < 1e-7 and abs(low["load"]) < 1e-3


def test_steady_mean_square_is_the_time_average():
    road = RandomRoad(phi0=PHI0, seed=3)
    T = 1.3
    t = np.linspace(0, T, 26_001)
    H = CAR.frequency_response(road.omega * SPEED)["travel"]
    signal = np.imag(np.exp(1j * np.multiply.outer(t, road.omega * SPEED)) @ (H * road.amplitude * np.exp(-1j * road.phase)))
    assert qc.steady_mean_square(H, road, SPEED, T) == pytest.approx(simpson(signal**2, x=t) / T, rel=1e-9)


@pytest.fixture(scope="module")
def simulation():
    """The engine's M^-1 q integrated on the random road from the steady state, with the squares as extra states."""
    eng = qc.engine_model()
    road = RandomRoad(phi0=PHI0)
    p = CAR.vector()
    M_inv = np.linalg.inv(eng.mass_matrix([0.0, 0.0], p))

    def rhs(t, x):
        U = road.height(SPEED * t)
        acc = M_inv @ eng.forcing(x[:2], x[2:4], [U], p)
        load = CAR.k_t * (U - x[1])
        return [x[2], x[3], acc[0], acc[1], (acc[0] / SCALES["acc"]) ** 2,
                ((x[0] - x[1]) / SCALES["travel"]) ** 2, (load / SCALES["load"]) ** 2]

    x0 = np.concatenate([qc.steady_state(CAR, road, SPEED, 0.0), np.zeros(3)])
    sol = solve_ivp(rhs, (0.0, DURATION), x0, method="DOP853", rtol=1e-7, atol=1e-11)
    assert sol.success
    mean_squares = {k: sol.y[4 + i, -1] / DURATION * SCALES[k] ** 2 for i, k in enumerate(("acc", "travel", "load"))}
    return road, sol, mean_squares


def test_simulation_stays_on_the_steady_state(simulation):
    road, sol, _ = simulation
    expected = qc.steady_state(CAR, road, SPEED, DURATION)
    np.testing.assert_allclose(sol.y[:4, -1], expected, rtol=0, atol=1e-7 * np.abs(expected).max())


@pytest.mark.parametrize("gain", ["acc", "travel", "load"])
def test_simulated_mean_squares(simulation, gain):
    road, _, mean_squares = simulation
    H = CAR.frequency_response(road.omega * SPEED)[gain]
    # (a) exactly the finite-time average of the steady state, cross terms of the sines included
    assert mean_squares[gain] == pytest.approx(qc.steady_mean_square(H, road, SPEED, DURATION), rel=1e-6)
    # (b) the long-run prediction of the discrete spectrum
    assert mean_squares[gain] == pytest.approx(np.sum(road.amplitude**2 / 2 * np.abs(H) ** 2), rel=0.03)


def test_the_dynamic_metrics_of_the_quarter_car_are_its_closed_form(simulation):
    """The metric catalogue's dynamic tyre load and travel (MODEL.md §11) on the quarter car, whose static
    state is known (tyre load F0 = (m_s + m_u) g, spring at its static length L0): dlc * F0 and travel_rms
    are the RMS of the dynamic tyre load and of the travel, which MODEL.md §10 gives in closed form."""
    road, _, ms = simulation
    g, L0 = 9.81, 0.3
    static = StaticState(F_zf=(CAR.m_s + CAR.m_u) * g, F_zr=(CAR.m_s + CAR.m_u) * g, length=L0, sag=-0.02)
    stats = {"zdd^2": ms["acc"], "F_zf^2": 0.0, "F_zr^2": 0.0, "deformation^2": 0.0, "dF_zf^2": ms["load"],
             "dF_zr^2": ms["load"], "travel^2": ms["travel"], "liftoff_f": 0.0, "liftoff_r": 0.0, "peak_acc": 0.0,
             "travel_peak": 0.0, "thetadd^2": 0.0, "pitch_peak": 0.0}  # a quarter car does not pitch
    values = metrics(stats, static)
    closed = {k: np.sqrt(v) for k, v in CAR.white_velocity_variances(S0).items()}
    # the road's band (0.05..32.83 rad/m at 20 m/s) covers both modes: within the discrete spectrum's 3 %
    # of the flat-spectrum closed form, as the wide-band test above shows
    assert values["dlc_f"] * static.F_zf == pytest.approx(closed["load"], rel=0.05)
    assert values["travel_rms"] == pytest.approx(closed["travel"], rel=0.05)
    assert values["f2d"] == pytest.approx(np.hypot(0.6, 0.4) * closed["load"], rel=0.05)
    assert values["f1"] == pytest.approx(closed["acc"], rel=0.05)
