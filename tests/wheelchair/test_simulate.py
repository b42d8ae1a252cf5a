"""The accurate simulator: energy, spin decay, lift-off, histories and the RMS machinery."""

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson, trapezoid

from wheelchair import model, road
from wheelchair.objectives import weighted_rms
from wheelchair.parameters import Parameters
from wheelchair.scenarios import Scenario
from wheelchair.simulate import STATE_NAMES, SimulationResult, scenario_parameters, simulate, simulate_design

CONSERVATIVE = dict(N_s=0.0, d_xf=0.0, d_xr=0.0, c_xf=0.0, c_xr=0.0)


@pytest.fixture(scope="module")
def runs():
    """The paper's cases (its random road for the 5 s of its study; unset, a road runs one period)."""
    durations = {"random": 5.0}
    return {kind: simulate_design(Scenario(kind=kind, duration=durations.get(kind))) for kind in ("step", "bump", "random")}


def energy(result, p, u_f=0.0, u_r=0.0):
    h = result.histories_
    y = [h["z"], h["gamma"], h["beta"], h["phi"]]
    v = [h["zd"], h["gammad"], h["betad"], h["phid"]]
    return model.mechanical_energy(y, v, u_f, u_r, p)


def disturbed(eq, dy):
    return np.array([eq.z, eq.gamma, 0, 0, 0, 0, 0, 0], float) + np.asarray(dy, float)


# All eight states disturbed. This start keeps the front tyre on the ground but makes the rear one hop: it
# leaves and meets the ground ~37 times in 3 s, so the unilateral max(0, .) law is crossed again and again
# (it is still conservative: the tyre spring stores 1/2 c_z max(0, r0 - r_s)^2).
DISTURBANCE = [0.002, 0.01, 0.1, -0.2, 0.05, -0.1, 3.0, -2.0]


def test_energy_is_conserved_without_dissipation():
    P = Parameters(**CONSERVATIVE)
    p = model.vector(P)
    eq = model.equilibrium(P)
    result = simulate(P, road.ActuatorInputs(), 3.0, initial=disturbed(eq, DISTURBANCE), rtol=1e-11, atol=1e-13)
    assert result.lift_off["front"] == [] and len(result.lift_off["rear"]) > 10
    E = energy(result, p)
    rest = model.mechanical_energy([eq.z, eq.gamma, 0, 0], np.zeros(4), 0.0, 0.0, p)
    excess = E[0] - rest  # the energy of the disturbance, independent of where the potential is zero
    assert excess > 1.0
    assert np.max(np.abs(E - E[0])) < 1e-8 * excess
    assert np.ptp(result.histories_["z"]) > 1e-3  # and it really moved


def test_damper_dissipates_exactly_its_power():
    """Only N_s on: E(0) - E(t) = integral of N_s (dL/dt)^2, and E never increases."""
    P = Parameters(**(CONSERVATIVE | dict(N_s=2150.0)))
    p = model.vector(P)
    eq = model.equilibrium(P)
    result = simulate(P, road.ActuatorInputs(), 1.0, initial=disturbed(eq, DISTURBANCE), rtol=1e-11, atol=1e-13,
                      sample_rate=10_000.0, weighted=False)
    h = result.histories_
    E = energy(result, p)
    dL = model.spring_length(h["gamma"], p)[1] * h["gammad"]
    dissipated = cumulative_simpson(P.N_s * dL**2, x=h["t"], initial=0.0)
    assert E[0] - E[-1] > 0.5
    np.testing.assert_allclose(E[0] - E, dissipated, atol=1e-7 * (E[0] - E[-1]))
    assert np.all(np.diff(E) < 1e-9)


def test_front_spin_is_a_damped_oscillator():
    """beta is decoupled: Theta_FT beta'' = -r_sf^2 (c_xf beta + d_xf beta') at the rest height r_sf.

    The rear slip law is switched off so that the equilibrium start is an exact rest (see the xfail in
    test_model.py); then beta follows the analytic damped oscillation to integration accuracy.
    """
    P = Parameters(c_xr=0.0, d_xr=0.0)
    eq = model.equilibrium(P)
    beta0, betad0 = 0.01, 0.5
    result = simulate(P, road.ActuatorInputs(), 0.5, initial=disturbed(eq, [0, 0, beta0, 0, 0, 0, betad0, 0]),
                      rtol=1e-11, atol=1e-13)
    h = result.histories_
    r = P.b + eq.z - P.n
    wn = r * np.sqrt(P.c_xf / P.theta_ft)
    zeta = P.d_xf * r**2 / (2 * P.theta_ft * wn)
    wd = wn * np.sqrt(1 - zeta**2)
    t = h["t"]
    expected = np.exp(-zeta * wn * t) * (beta0 * np.cos(wd * t) + (betad0 + zeta * wn * beta0) / wd * np.sin(wd * t))
    np.testing.assert_allclose(h["beta"], expected, atol=1e-8 * abs(beta0))
    np.testing.assert_allclose(h["z"], eq.z, atol=1e-12)  # the heave does not feel it


@pytest.mark.parametrize("coordinate", ["beta", "phi"])
def test_disturbed_tyre_spin_decays_with_the_tyre_law_on(coordinate):
    """With c_x and d_x on (the sign of MODEL.md §3, not the paper's Eq. 41), a spin disturbance dies out."""
    P = Parameters()
    eq = model.equilibrium(P)
    i = STATE_NAMES.index(coordinate)
    dy = np.zeros(8)
    dy[i], dy[i + 4] = 0.02, 1.0
    h = simulate(P, road.ActuatorInputs(), 2.0, initial=disturbed(eq, dy)).histories_
    rate = h[coordinate + "d"]
    assert np.abs(rate[-200:]).max() < 1e-3 * np.abs(rate[:200]).max()
    tail = h[coordinate][-200:]
    assert np.ptp(tail) < 1e-4 * 0.02  # settled, not growing
    swings = [np.ptp(rate[a:a + 100]) for a in range(0, 2000, 200)]  # 0.1 s windows every 0.2 s
    assert np.all(np.diff(swings) < 0)  # the swing shrinks window after window


def test_step_lift_off_intervals_match_the_tyre_loads(runs):
    result = runs["step"]
    h = result.histories_
    t = h["t"]
    assert result.lift_off["front"] or result.lift_off["rear"]
    for tyre, load in (("front", h["F_zf"]), ("rear", h["F_zr"])):
        airborne = np.zeros_like(t, dtype=bool)
        for t_off, t_on in result.lift_off[tyre]:
            assert 1.5 <= t_off < t_on <= 3.0  # nothing leaves the ground before the step
            inside = (t > t_off + 2e-3) & (t < t_on - 2e-3)
            assert inside.any() and np.all(load[inside] == 0.0)
            airborne |= (t > t_off - 2e-3) & (t < t_on + 2e-3)
        assert np.all(load[~airborne] > 0.0)
    # before the step both tyres carry the chair (at the equilibrium loads)
    assert result.equilibrium["F_zf"] > 0 and result.equilibrium["F_zr"] > 0
    assert h["F_zf"][0] == pytest.approx(result.equilibrium["F_zf"]) and h["F_zr"][0] == pytest.approx(
        result.equilibrium["F_zr"])


def test_step_settles_towards_the_static_state_on_the_raised_rear(runs):
    """The sprung mass cannot pitch: with the rear 5 cm up the front hangs, the rear carries the whole weight."""
    result = runs["step"]
    P = result.params
    h = result.histories_
    final = model.equilibrium(P, lambda gam: (0.0, 0.05))
    assert final.F_zf == 0.0 and final.F_zr == pytest.approx(P.total_mass * P.g, rel=1e-9)
    assert result.lift_off["front"][-1][1] == 3.0  # still up at the end of the run
    assert h["F_zr"][-1] == pytest.approx(final.F_zr, rel=0.005)
    assert h["z"][-1] == pytest.approx(final.z, abs=5e-4)
    assert h["gamma"][-1] == pytest.approx(final.gamma, abs=2e-3)


def test_zero_start_drops_onto_the_rear_wheel():
    """The paper's y = 0 start: the rear tyre hangs 18 mm up, so the run opens with it in the air."""
    sc = Scenario(kind="step", duration=1.0)
    result = simulate_design(sc, start="zero")
    assert result.equilibrium is None
    assert result.lift_off["rear"][0][0] == 0.0 and 0.0 < result.lift_off["rear"][0][1] < 0.5
    assert result.histories_["zdd"][0] == pytest.approx(
        model.accelerations(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, model.vector(result.params))[0])


@pytest.mark.parametrize("kind", ["step", "bump", "random"])
def test_accelerations_in_histories_are_the_equations_of_motion(runs, kind):
    """zdd is M^-1 q at the sampled states: closed form, generic engine, and the slope of zd all agree."""
    result = runs[kind]
    h = result.histories_
    p = model.vector(result.params)
    states = [h[name] for name in STATE_NAMES]
    np.testing.assert_allclose(h["zdd"], model.accelerations(*states, h["U_f"], h["U_r"], p)[0], rtol=1e-12,
                               atol=1e-12)
    eng = model.engine_model()
    for i in range(0, len(h["t"]), 25):
        y, v = [s[i] for s in states[:4]], [s[i] for s in states[4:]]
        acc = eng.accelerations(y, v, [h["U_f"][i], h["U_r"][i], 0.0, 0.0], p)  # no tyre dampers: no rates
        assert acc[0] == pytest.approx(h["zdd"][i], rel=1e-9, abs=1e-9)
        assert acc[1] == pytest.approx(h["gammadd"][i], rel=1e-9, abs=1e-9)
    slope = np.gradient(h["zd"], h["t"])
    rms = result.objectives["f1"]
    assert np.sqrt(np.mean((slope - h["zdd"]) ** 2)) < 0.01 * rms


@pytest.mark.parametrize("kind", ["step", "bump", "random"])
def test_integrated_objectives_match_the_sampled_histories(runs, kind):
    result = runs[kind]
    h = result.histories_
    T = result.duration

    def rms(x):
        return np.sqrt(trapezoid(x**2, h["t"]) / T)

    o = result.objectives
    assert o["f1"] == pytest.approx(np.sqrt(np.mean(h["zdd"] ** 2)), rel=0.01)  # the plain 1 kHz RMS
    assert o["f1"] == pytest.approx(rms(h["zdd"]), rel=0.005)
    assert o["f2"] == pytest.approx(np.sqrt(0.36 * rms(h["F_zf"]) ** 2 + 0.16 * rms(h["F_zr"]) ** 2), rel=0.005)
    assert o["f3"] == pytest.approx(rms(h["spring_deformation"]), rel=0.005)
    assert o["f1w"] == pytest.approx(weighted_rms(h["zdd"], 1e-3), rel=1e-12)


def test_histories_are_consistent(runs):
    result = runs["random"]
    h = result.histories_
    p = model.vector(result.params)
    sc = result.scenario
    assert len(h["t"]) == 5001 and h["t"][-1] == 5.0
    # the rear input is the road under the rear contact, one momentary wheelbase behind the front
    wheelbase = model.wheelbase(h["gamma"], p)
    np.testing.assert_allclose(h["U_f"], sc.road().height(sc.speed * h["t"]), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(h["U_r"], sc.road().height(sc.speed * h["t"] - wheelbase), rtol=1e-12, atol=1e-15)
    length, _ = model.spring_length(h["gamma"], p)
    np.testing.assert_allclose(h["spring_deformation"], length - p[model.L0], atol=1e-15)
    assert h["F_zf"].min() >= 0 and h["F_zr"].min() >= 0
    thinned = result.histories(max_points=500)
    assert len(thinned["t"]) <= 500 and thinned["t"][1] - thinned["t"][0] == pytest.approx(0.011)
    assert result.peak_acceleration == np.max(np.abs(h["zdd"]))


def test_summary(runs):
    result = runs["bump"]
    s = result.summary()
    assert isinstance(result, SimulationResult)
    assert set(s["objectives"]) == {"f1", "f2", "f3", "f1w"}
    assert s["parameters"]["m_s"] == 130.0  # the paper's laden bump case
    assert s["equilibrium"]["F_zf"] == pytest.approx(1026.97, abs=0.01)
    assert s["l_0"] == pytest.approx(0.532286, abs=1e-6)
    assert s["scenario"]["kind"] == "bump" and s["scenario"]["run_time"] == 2.0
    assert isinstance(s["comfort"], str)


def test_bump_front_then_rear(runs):
    """The 2 cm pulse: the front load jumps as the front actuator rises (0.25-0.35 s), the rear one as the rear rises
    (0.75-0.85 s); nothing leaves the ground before the first pulse, and the chair settles back afterwards."""
    result = runs["bump"]
    h, eq = result.histories_, result.equilibrium
    t = h["t"]
    front_rise, rear_rise, last = (t > 0.25) & (t < 0.35), (t > 0.75) & (t < 0.85), t > 1.8
    assert h["F_zf"][front_rise].max() > 1.5 * eq["F_zf"]
    assert h["F_zr"][rear_rise].max() > 2.0 * eq["F_zr"]
    assert all(t_off > 0.25 for t_off, _ in result.lift_off["front"] + result.lift_off["rear"])
    np.testing.assert_allclose(h["F_zf"][last], eq["F_zf"], rtol=0.05)
    np.testing.assert_allclose(h["F_zr"][last], eq["F_zr"], rtol=0.05)


def test_scenario_parameters():
    assert scenario_parameters(Scenario(kind="bump")).m_s == 130.0
    assert scenario_parameters(Scenario(kind="random"), {"K_s": 12_000.0}, user_mass=True).m_s == 130.0
    assert scenario_parameters(Scenario(kind="random"), {"K_s": 12_000.0}).K_s == 12_000.0
