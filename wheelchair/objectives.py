"""The objectives of MODEL.md §7 and the ISO 2631-1 comfort weighting.

f_1 = RMS(z''_S), f_2 = sqrt(kappa_f^2 RMS(F_zf)^2 + kappa_r^2 RMS(F_zr)^2),
f_3 = RMS(|r_DE| - l_0); RMS is the continuous time average over the run. The
simulators integrate the squares along with the motion, so these functions only
combine mean squares.

The W_k weighting (ISO 2631-1:1997, Annex A, vertical seat acceleration) is the
product of a band limit (2nd-order Butterworth high pass at f1 = 0.4 Hz and low
pass at f2 = 100 Hz), an acceleration-velocity transition (f3 = f4 = 12.5 Hz,
Q4 = 0.63) and an upward step (f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from .model import KAPPA_F, KAPPA_R

OBJECTIVES: dict[str, str] = {
    "f1": "ride comfort: RMS sprung-mass vertical acceleration, m/s^2",
    "f2": "road holding: weighted RMS tyre load sqrt(0.36 RMS(F_zf)^2 + 0.16 RMS(F_zr)^2), N",
    "f3": "suspension travel: RMS spring deformation, m",
    "f1w": "ride comfort, ISO 2631-1 W_k weighted RMS sprung-mass acceleration, m/s^2",
}

_WK = dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, Q4=0.63, f5=2.37, Q5=0.91, f6=3.35, Q6=0.91)

# ISO 2631-1 Annex C: likely reactions to a weighted RMS acceleration (m/s^2). The
# standard's bands overlap; each label here holds up to the upper edge of its band.
COMFORT_LABELS = (
    (0.315, "not uncomfortable"),
    (0.63, "a little uncomfortable"),
    (1.0, "fairly uncomfortable"),
    (1.6, "uncomfortable"),
    (2.5, "very uncomfortable"),
    (np.inf, "extremely uncomfortable"),
)


def road_holding(ms_front, ms_rear, kappa_f=KAPPA_F, kappa_r=KAPPA_R):
    """f_2 from the mean squares of the front and rear tyre loads."""
    return np.sqrt(kappa_f**2 * ms_front + kappa_r**2 * ms_rear)


def wk_sections() -> list[tuple[list[float], list[float]]]:
    """The W_k weighting as its four analogue second-order factors (numerator, denominator in s)."""
    w = {k: 2 * np.pi * v for k, v in _WK.items() if k.startswith("f")}
    q1 = 1 / np.sqrt(2)
    return [
        ([1, 0, 0], [1, w["f1"] / q1, w["f1"] ** 2]),  # high pass
        ([w["f2"] ** 2], [1, w["f2"] / q1, w["f2"] ** 2]),  # low pass
        ([w["f4"] ** 2 / w["f3"], w["f4"] ** 2], [1, w["f4"] / _WK["Q4"], w["f4"] ** 2]),  # a-v transition
        ([1, w["f5"] / _WK["Q5"], w["f5"] ** 2], [1, w["f6"] / _WK["Q6"], w["f6"] ** 2]),  # upward step
    ]


def wk_transfer() -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator (in s) of the W_k weighting."""
    num, den = np.array([1.0]), np.array([1.0])
    for b, a in wk_sections():
        num, den = np.polymul(num, b), np.polymul(den, a)
    return num, den


def wk_magnitude(frequency_hz) -> np.ndarray:
    """|W_k(j 2 pi f)|."""
    num, den = wk_transfer()
    s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
    return np.abs(np.polyval(num, s) / np.polyval(den, s))


# `wk_sos(2.5e-3)` as scipy designed it when the kernel was pinned (tests/wheelchair/test_objectives.py holds it
# to ISO 2631-1's gain and to today's design, not to scipy's last digits): the batched kernel samples z'' every 2.5 ms, and a study that needs no other interval then
# imports neither scipy.signal nor scipy.stats with it (0.5 s): start-up time (docs/performance.md "Start-up").
_KERNEL_INTERVAL = 2.5e-3
_KERNEL_SOS = np.array([
    [0.012430101516746728, 0.08232584340102841, 0.045238368398624496, 1.0, -0.29244794390663087, 0.10845266488095319],
    [1.0, -0.7560759381457024, -0.053945398981152116, 1.0, -1.6992085186744124, 0.7322260966811286],
    [1.0, -1.9585579676232046, 0.9599157592582883, 1.0, -1.941124261338875, 0.9438141412622515],
    [1.0, -2.0000000002277507, 1.0000000002244156, 1.0, -1.9911142904089583, 0.9911535937677147],
])


def wk_sos(dt: float) -> np.ndarray:
    """The W_k weighting as second-order sections (scipy's layout) for samples every dt seconds.

    First-order hold, exact for a piecewise-linear input. The weighting's 8th-order polynomials are
    ill-conditioned (poles from 2.5 to 630 rad/s): going through them lost 10 % of the gain at 0.5 Hz
    for dt = 0.5 ms and put a pole outside the unit circle at 0.25 ms. So the hold is applied to the
    cascade of its factors in state space; the discrete poles are exp(p dt), the zeros the pencil's
    finite eigenvalues, and the gain matches the state-space response at 5 Hz.
    """
    from scipy import linalg, signal  # here, not at the top: start-up time (docs/performance.md "Start-up")

    A, B, C, D = _cascade_state_space()
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B, C, D), dt, method="foh")
    n = len(Ad)
    pencil, weight = np.block([[Ad, Bd], [Cd, Dd]]), np.zeros((n + 1, n + 1))
    weight[:n, :n] = np.eye(n)
    zeros = linalg.eigvals(pencil, weight)
    zeros = zeros[np.isfinite(zeros) & (np.abs(zeros) < 1e6)]
    poles = np.exp(linalg.eigvals(A) * dt)
    z0 = np.exp(2j * np.pi * 5.0 * dt)
    response = (Cd @ np.linalg.solve(z0 * np.eye(n) - Ad, Bd) + Dd)[0, 0]
    gain = (response * np.prod(z0 - poles) / np.prod(z0 - zeros)).real
    return signal.zpk2sos(zeros, poles, gain)


def _cascade_state_space() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A, B, C, D of W_k as its factors in series, each in controllable form (well conditioned)."""
    from scipy import signal

    A, B, C, D = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.eye(1)
    for b, a in wk_sections():
        a2, b2, c2, d2 = signal.tf2ss(b, a)
        n = len(A)
        A = np.block([[A, np.zeros((n, 2))], [b2 @ C, a2]])
        B, C, D = np.vstack([B, b2 @ D]), np.hstack([d2 @ C, c2]), d2 @ D
    return A, B, C, D


@lru_cache(maxsize=16)
def _wk_sos(dt: float) -> np.ndarray:
    """wk_sos(dt), designed once per interval (the kernel's from the table above)."""
    return _KERNEL_SOS if dt == _KERNEL_INTERVAL else wk_sos(dt)


def wk_filter(acceleration, dt: float, axis: int = -1) -> np.ndarray:
    """The W_k-weighted acceleration a_w of one sampled uniformly every dt seconds, from rest."""
    from scipy import signal  # here, not at the top: start-up time (docs/performance.md "Start-up")

    return signal.sosfilt(_wk_sos(float(dt)), np.asarray(acceleration, dtype=float), axis=axis)


def weighted_rms(acceleration, dt: float, axis: int = -1):
    """RMS of the W_k-weighted acceleration sampled uniformly every dt seconds (dt <= 2 ms advised)."""
    return np.sqrt(np.mean(wk_filter(acceleration, dt, axis=axis) ** 2, axis=axis))


def comfort_label(weighted_acceleration: float) -> str:
    """The ISO 2631-1 Annex C comfort reaction to a W_k-weighted RMS acceleration."""
    if not np.isfinite(weighted_acceleration):
        return "unknown"
    for limit, label in COMFORT_LABELS:
        if weighted_acceleration < limit:
            return label
    return COMFORT_LABELS[-1][1]
