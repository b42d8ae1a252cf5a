"""Excitations of MODEL.md §6: the random road's statistics, the cubic STEP, the paper's inputs, the wheelbase delay."""

import tracemalloc

import numpy as np
import pytest
from scipy import signal

from wheelchair.road import (ROAD_CHUNK_TERMS, ROAD_CLASSES, ActuatorInputs, RandomRoad, RoadBump, RoadCurb,
                             RoadExcitation, bump_inputs,
                             cubic_step, pulse, step_inputs)

LENGTH, SPACING = 10_000.0, 0.06  # m: 160 periods of the longest wave, Nyquist 52 rad/m > Omega_max = 32.83


@pytest.fixture(scope="module")
def paper_road():
    return RandomRoad()  # Tab. 6: Phi_0 = 5e-6, N = 200, Omega in [0.05, 32.83], w = 2


@pytest.fixture(scope="module")
def long_sample(paper_road):
    s = np.arange(0.0, LENGTH, SPACING)
    return s, np.concatenate([paper_road.height(chunk) for chunk in np.array_split(s, 20)])


def test_paper_setting_and_discrete_variance(paper_road):
    r = paper_road
    assert (r.phi0, r.n_sines, r.omega_min, r.omega_max, r.omega0, r.w) == (5e-6, 200, 0.05, 32.83, 1.0, 2.0)
    assert r.omega[0] == 0.05 and r.omega[-1] == pytest.approx(32.83, abs=1e-12) and len(r.omega) == 200
    d_omega = (32.83 - 0.05) / 199
    np.testing.assert_allclose(np.diff(r.omega), d_omega, rtol=1e-9)
    np.testing.assert_allclose(r.psd(r.omega), 5e-6 * r.omega**-2.0, rtol=1e-14)
    np.testing.assert_allclose(r.amplitude, np.sqrt(2 * r.psd(r.omega) * d_omega), rtol=1e-14)
    assert r.variance() == pytest.approx(np.sum(r.psd(r.omega) * d_omega), rel=1e-12)
    assert np.sqrt(r.variance()) == pytest.approx(0.0191, abs=0.00005)
    # the continuous integral is about half: the first bin dominates (MODEL.md §6 note)
    assert np.sqrt(5e-6 * (1 / 0.05 - 1 / 32.83)) == pytest.approx(0.0100, abs=0.00005)


def test_psd_follows_the_waviness_exponent():
    r = RandomRoad(phi0=1e-6, w=2.5, omega0=2.0)
    assert r.psd(2.0) == pytest.approx(1e-6)
    assert r.psd(4.0) == pytest.approx(1e-6 * 2.0**-2.5)


def test_phases_are_uniform_from_the_seed():
    r = RandomRoad(seed=7)
    np.testing.assert_array_equal(r.phase, np.random.default_rng(7).uniform(0, 2 * np.pi, 200))
    assert not np.array_equal(r.phase, RandomRoad(seed=8).phase)
    assert np.array_equal(r.height([0.0, 1.3]), RandomRoad(seed=7).height([0.0, 1.3]))  # reproducible


def test_height_is_the_sum_of_sines(paper_road):
    r = paper_road
    for s in (0.0, 1.234, 57.0, 3210.5):
        expected = sum(A * np.sin(w * s - psi) for A, w, psi in zip(r.amplitude, r.omega, r.phase))
        assert r.height(s) == pytest.approx(expected, rel=1e-12, abs=1e-15)
    assert np.ndim(r.height(1.0)) == 0 and r.height(np.zeros((3, 4))).shape == (3, 4)


def test_sampled_variance_equals_the_discrete_sum(paper_road, long_sample):
    _, U = long_sample
    assert np.mean(U**2) == pytest.approx(paper_road.variance(), rel=0.02)
    assert abs(np.mean(U)) < 0.02 * np.sqrt(paper_road.variance())


def test_periodogram_follows_phi(paper_road, long_sample):
    """Band by band (one band of width dOmega around each Omega_i), the measured PSD averages to Phi(Omega_i)."""
    r = paper_road
    _, U = long_sample
    f, P = signal.periodogram(U, fs=1 / SPACING, window="hann", scaling="density", detrend=False)
    omega, psd = 2 * np.pi * f, P / (2 * np.pi)  # per cycle/m -> per rad/m, one-sided
    d_omega = omega[1] - omega[0]
    width = r.omega[1] - r.omega[0]
    measured = np.array([psd[(omega >= w - width / 2) & (omega < w + width / 2)].sum() * d_omega / width
                         for w in r.omega])
    np.testing.assert_allclose(measured, r.psd(r.omega), rtol=0.02)
    # nothing between the top band and Nyquist
    assert psd[omega > r.omega_max + width].sum() * d_omega < 1e-6 * r.variance()


def test_iso_8608_class_means():
    assert ROAD_CLASSES == pytest.approx({"A": 1e-6, "B": 4e-6, "C": 16e-6, "D": 64e-6, "E": 256e-6,
                                          "F": 1024e-6, "G": 4096e-6, "H": 16384e-6}, rel=1e-12)


def test_cubic_step():
    x0, h0, x1, h1 = 1.0, 0.2, 3.0, -0.6
    assert cubic_step([-5.0, 0.999, 1.0], x0, h0, x1, h1) == pytest.approx([h0, h0, h0])  # clamped below
    assert cubic_step([3.0, 3.001, 40.0], x0, h0, x1, h1) == pytest.approx([h1, h1, h1])  # and above
    assert cubic_step(2.0, x0, h0, x1, h1) == pytest.approx((h0 + h1) / 2)
    assert cubic_step(1.5, x0, h0, x1, h1) == pytest.approx(h0 + (h1 - h0) * 0.25**2 * (3 - 0.5))
    x = np.linspace(x0, x1, 1001)
    y = cubic_step(x, x0, h0, x1, h1)
    assert np.all(np.diff(y) <= 0)  # monotone between the end values
    slope = np.gradient(y, x)
    assert abs(slope[0]) < 1e-2 and abs(slope[-1]) < 1e-2  # smooth: zero slope at both ends
    assert slope.min() == pytest.approx(1.5 * (h1 - h0) / (x1 - x0), rel=1e-4)  # steepest at the middle


def test_paper_pulse_shape():
    t0 = 0.25
    t = np.array([0.0, t0, t0 + 0.05, t0 + 0.1, t0 + 0.2, t0 + 0.4, t0 + 0.45, t0 + 0.5, 2.0])
    np.testing.assert_allclose(pulse(t, t0), [0, 0, 0.01, 0.02, 0.02, 0.02, 0.01, 0, 0], atol=1e-15)
    held = np.linspace(t0 + 0.1, t0 + 0.4, 50)
    np.testing.assert_allclose(pulse(held, t0), 0.02, rtol=1e-14)
    outside = np.concatenate([np.linspace(-1, t0, 20), np.linspace(t0 + 0.5, 5, 20)])
    np.testing.assert_allclose(pulse(outside, t0), 0.0, atol=1e-15)


def test_paper_actuator_cases():
    step = step_inputs()
    front, rear = step.inputs(np.array([0.0, 1.5, 1.505, 1.51, 3.0]))
    np.testing.assert_allclose(front, 0.0)
    np.testing.assert_allclose(rear, [0, 0, 0.025, 0.05, 0.05], atol=1e-15)
    bump = bump_inputs()
    t = np.array([0.3, 0.5, 0.8, 1.0, 1.2])
    front, rear = bump.inputs(t, wheelbase=0.5)  # actuators ignore the wheelbase
    np.testing.assert_allclose(front, pulse(t, 0.25), atol=1e-15)
    np.testing.assert_allclose(rear, pulse(t, 0.75), atol=1e-15)
    np.testing.assert_allclose(ActuatorInputs().inputs(np.linspace(0, 3, 7)), 0.0)


def test_road_bump_shape():
    bump = RoadBump(start=2.0, length=0.5, peak=0.03)
    assert bump.height(2.25) == pytest.approx(0.03)
    np.testing.assert_allclose(bump.height([0.0, 1.99, 2.0, 2.5, 2.51, 9.0]), 0.0, atol=1e-15)
    assert bump.height(2.125) == pytest.approx(0.015)


def test_rear_input_follows_the_front_by_the_wheelbase(paper_road):
    speed, wheelbase = 8 / 3.6, 0.566
    road = RoadExcitation(paper_road, speed)
    t = np.linspace(0, 5, 101)
    front, rear = road.inputs(t, wheelbase)
    np.testing.assert_allclose(front, paper_road.height(speed * t), rtol=1e-14)
    np.testing.assert_allclose(rear, paper_road.height(speed * t - wheelbase), rtol=1e-14)
    # on a bump: the rear meets it wheelbase / speed later
    bump = RoadExcitation(RoadBump(start=1.0, length=0.4, peak=0.02), speed)
    t_front_peak = 1.2 / speed
    assert bump.inputs(t_front_peak, wheelbase)[0] == pytest.approx(0.02)
    assert bump.inputs(t_front_peak + wheelbase / speed, wheelbase)[1] == pytest.approx(0.02)
    # the delay follows the momentary wheelbase (an array of them, one per time)
    wb = np.full_like(t, 0.5)
    np.testing.assert_allclose(road.inputs(t, wb)[1], paper_road.height(speed * t - 0.5), rtol=1e-14)


@pytest.mark.parametrize("excitation", [
    RoadExcitation(RandomRoad(seed=3), 2.2), RoadExcitation(RoadBump(0.5, 0.4, 0.03), 1.5),
    RoadExcitation(RoadCurb(0.5, 0.05, 0.02), 1.1), step_inputs(t_step=0.2, rise=0.1), bump_inputs(0.1, 0.3)])
def test_rates_are_the_inputs_derivatives(excitation):
    """U' (read by the tyre dampers) against central differences of U along a motion whose wheelbase changes."""
    t = np.linspace(0.05, 0.95, 181)

    def wheelbase(t):
        return 0.5 + 0.01 * np.sin(7 * t)
    h = 1e-6
    ahead, behind = excitation.inputs(t + h, wheelbase(t + h)), excitation.inputs(t - h, wheelbase(t - h))
    rates = excitation.rates(t, wheelbase(t), 0.07 * np.cos(7 * t))
    for k in range(2):
        numeric = (np.asarray(ahead[k]) - np.asarray(behind[k])) / (2 * h)
        np.testing.assert_allclose(np.broadcast_to(rates[k], t.shape), numeric, rtol=1e-5, atol=1e-5)
    assert np.abs(np.asarray(rates[0]) + np.asarray(rates[1])).max() > 0  # something moves
    scalar = excitation.rates(0.3, wheelbase(0.3), 0.07 * np.cos(2.1))  # the accurate simulator's call
    assert float(scalar[1]) == pytest.approx(float(np.asarray(excitation.rates(np.array([0.3]), wheelbase(0.3), 0.07 * np.cos(2.1))[1]).ravel()[0]), rel=1e-12)


def test_a_long_road_table_is_built_in_bounded_memory():
    """Issue 22: 2000 sines over 2e6 points took 30 GiB in one array; in slices of ROAD_CHUNK_TERMS it takes
    one slice's memory, and its heights are those of the one product (to rounding)."""
    road = RandomRoad(n_sines=2000, seed=5)
    rows = ROAD_CHUNK_TERMS // road.n_sines
    s = np.arange(2 * rows + 123) * 5e-4  # two slices and a bit: 1.3 GiB in one array
    tracemalloc.start()
    heights = road.height(s)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 1.5 * ROAD_CHUNK_TERMS * 8, f"{peak / 2**20:.0f} MiB for a table of {s.size} points"
    for part in (slice(0, 50), slice(rows - 25, rows + 25), slice(-50, None)):  # the slices' joints included
        whole = np.sin(np.multiply.outer(s[part], road.omega) - road.phase) @ road.amplitude
        np.testing.assert_allclose(heights[part], whole, rtol=0, atol=1e-15)


def test_a_table_within_one_slice_is_the_one_product_bit_for_bit():
    """The presets' road tables are within ROAD_CHUNK_TERMS: the same product as before, so the pinned fronts stay."""
    road = RandomRoad(n_sines=200)
    s = np.arange(-1.1, 12.5, 5e-4)  # the paper's table: 5 s at 8 km/h
    assert np.array_equal(road.height(s), np.sin(np.multiply.outer(s, road.omega) - road.phase) @ road.amplitude)
