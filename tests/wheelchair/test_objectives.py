"""Objectives and the ISO 2631-1 W_k weighting."""

import numpy as np
import pytest

from wheelchair.batch import DEFAULT_DT
from wheelchair.objectives import (
    COMFORT_LABELS,
    _wk_sos,
    comfort_label,
    road_holding,
    weighted_rms,
    wk_magnitude,
    wk_sos,
    wk_transfer,
)


@pytest.mark.parametrize("frequency, expected", [(0.5, 0.418), (2.0, 0.531), (5.0, 1.039), (16.0, 0.769)])
def test_wk_magnitude_matches_iso_2631(frequency, expected):
    assert wk_magnitude(frequency) == pytest.approx(expected, abs=0.002)


def test_wk_is_band_limited():
    assert wk_magnitude(0.01) < 1e-3  # high pass at 0.4 Hz
    assert wk_magnitude(1000.0) < 0.01  # low pass at 100 Hz
    num, den = wk_transfer()
    assert np.all(np.real(np.roots(den)) < 0)  # a stable filter
    assert wk_magnitude(np.array([1.0, 2.0])).shape == (2,)


def test_the_kernels_stored_filter_is_the_iso_weighting():
    """The kernel samples every DEFAULT_DT / 2 with stored sections (start-up time): they must weight as W_k does.

    Within 1 % of ISO 2631-1's gain over 0.5-20 Hz (the band of the chair's modes and of the roads), and
    the same design as scipy's today to 1e-6: a new scipy release may move the last digits, not the filter.
    """
    from scipy import signal

    dt = DEFAULT_DT / 2
    frequency = np.geomspace(0.5, 20.0, 200)
    _, response = signal.sosfreqz(_wk_sos(dt), worN=frequency, fs=1 / dt)
    np.testing.assert_allclose(np.abs(response), wk_magnitude(frequency), rtol=0.01)
    np.testing.assert_allclose(_wk_sos(dt), wk_sos(dt), rtol=0, atol=1e-6)
    np.testing.assert_array_equal(_wk_sos(1e-3), wk_sos(1e-3))  # any other interval is designed


@pytest.mark.parametrize("dt", [5e-3, 2.5e-3, 1e-3, 5e-4, 2.5e-4, 1e-4])
def test_the_designed_filter_is_the_iso_weighting_at_any_interval(dt):
    """Issue 19: at 0.5 ms the gain at 0.5 Hz was 10.5 % low, at 0.25 ms a pole lay outside the unit circle."""
    from scipy import signal

    sos = wk_sos(dt)
    frequency = np.geomspace(0.5, min(20.0, 0.05 / dt), 200)  # to a tenth of the Nyquist frequency
    _, response = signal.sosfreqz(sos, worN=frequency, fs=1 / dt)
    tolerance = 0.01 if dt > 1e-3 else 0.002  # the hold's error falls with the interval
    np.testing.assert_allclose(np.abs(response), wk_magnitude(frequency), rtol=tolerance)
    assert max(np.abs(np.roots([1, *section[4:]])).max() for section in sos) < 1


def test_a_weighted_rms_at_a_fine_interval_is_finite():
    dt = 2.5e-4
    t = np.arange(0, 60, dt)
    assert weighted_rms(np.sin(2 * np.pi * 0.5 * t), dt) == pytest.approx(wk_magnitude(0.5) / np.sqrt(2), rel=0.01)


@pytest.mark.parametrize("frequency", [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 31.5])
def test_weighted_rms_of_a_sine(frequency):
    dt = 1e-3
    t = np.arange(0, 60, dt)
    x = 1.7 * np.sin(2 * np.pi * frequency * t + 0.3)
    assert weighted_rms(x, dt) == pytest.approx(wk_magnitude(frequency) * 1.7 / np.sqrt(2), rel=0.01)


def test_weighted_rms_along_an_axis():
    dt = 1e-3
    t = np.arange(0, 20, dt)
    X = np.array([np.sin(2 * np.pi * 2 * t), 2 * np.sin(2 * np.pi * 8 * t)])
    both = weighted_rms(X, dt, axis=1)
    assert both == pytest.approx([weighted_rms(X[0], dt), weighted_rms(X[1], dt)], rel=1e-12)
    assert both[1] / both[0] == pytest.approx(2 * wk_magnitude(8) / wk_magnitude(2), rel=0.01)


def test_comfort_labels_at_the_thresholds():
    """ISO 2631-1 Annex C bands; a value on an edge belongs to the band above (as "0.315 to 0.63")."""
    labels = [label for _, label in COMFORT_LABELS]
    assert labels == ["not uncomfortable", "a little uncomfortable", "fairly uncomfortable", "uncomfortable",
                      "very uncomfortable", "extremely uncomfortable"]
    edges = [0.315, 0.63, 1.0, 1.6, 2.5]
    assert comfort_label(0.0) == labels[0]
    for i, edge in enumerate(edges):
        assert comfort_label(edge * 0.999) == labels[i]
        assert comfort_label(edge) == labels[i + 1]
        assert comfort_label(edge * 1.001) == labels[i + 1]
    assert comfort_label(50.0) == labels[-1]


def test_road_holding_weights():
    """f_2 = sqrt(0.36 RMS(F_zf)^2 + 0.16 RMS(F_zr)^2), static load included."""
    assert road_holding(313.92**2, 313.92**2) == pytest.approx(313.92 * np.sqrt(0.52))
    assert road_holding(100.0**2, 0.0) == pytest.approx(60.0)
    assert road_holding(0.0, 100.0**2) == pytest.approx(40.0)
    np.testing.assert_allclose(road_holding(np.array([1.0, 4.0]), np.array([0.0, 0.0])), [0.6, 1.2])
