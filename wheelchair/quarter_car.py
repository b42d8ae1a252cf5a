"""The linear quarter car of MODEL.md §10, declared through the generic engine.

It validates the pipeline against theory: the engine (M and q from bodies and
forces), the random road, the integrator and the RMS machinery. Coordinates are
(z_s, z_u) measured from static equilibrium (gravity only shifts it, the model is
linear), the input is the road height U under the tyre, always in contact.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp

from .jourdain import Body, MultibodyModel, PointForce


@dataclass(frozen=True)
class QuarterCar:
    """Sprung mass m_s on spring k and damper c over an unsprung mass m_u on a tyre k_t (SI units)."""

    m_s: float = 400.0
    m_u: float = 40.0
    k: float = 20_000.0
    c: float = 1_500.0
    k_t: float = 200_000.0

    def vector(self) -> np.ndarray:
        return np.array([self.m_s, self.m_u, self.k, self.c, self.k_t])

    def displacement_gains(self, omega) -> tuple[np.ndarray, np.ndarray]:
        """Complex gains from road height U to z_s and z_u at angular frequencies omega (rad/s)."""
        s = 1j * np.asarray(omega, dtype=float)
        m_s, m_u, k, c, k_t = self.vector()
        # [[m_s s^2 + c s + k, -(c s + k)], [-(c s + k), m_u s^2 + c s + k + k_t]] x = [0, k_t] U
        a11 = m_s * s**2 + c * s + k
        a12 = -(c * s + k)
        a22 = m_u * s**2 + c * s + k + k_t
        det = a11 * a22 - a12**2
        return -a12 * k_t / det, a11 * k_t / det

    def frequency_response(self, omega) -> dict[str, np.ndarray]:
        """Complex gains from road height U to z''_s, z_s - z_u and the dynamic tyre load k_t (U - z_u)."""
        s = 1j * np.asarray(omega, dtype=float)
        z_s, z_u = self.displacement_gains(omega)
        return {"acc": s**2 * z_s, "travel": z_s - z_u, "load": self.k_t * (1.0 - z_u)}

    def white_velocity_variances(self, S0: float) -> dict[str, float]:
        """Stationary variances for a road whose velocity has the flat one-sided PSD S0 (MODEL.md §10)."""
        m_s, m_u, k, c, k_t = self.vector()
        M = m_s + m_u
        return {
            "acc": np.pi * S0 / 2 * (k_t * c / m_s**2 + M * k**2 / (c * m_s**2)),
            "travel": np.pi * S0 * M / (2 * c),
            "load": np.pi * S0 / (2 * c * m_s**2) * (c**2 * k_t * M**2 + k**2 * M**3
                                                     - 2 * k * k_t * m_s * m_u * M + k_t**2 * m_s**2 * m_u),
        }


@lru_cache(maxsize=1)
def engine_model() -> MultibodyModel:
    """The quarter car as bodies and forces: parameters (m_s, m_u, k, c, k_t), input U."""
    z_s, z_u, v_s, v_u = sp.symbols("z_s z_u v_s v_u")
    m_s, m_u, k, c, k_t = sp.symbols("m_s m_u k c k_t")
    U = sp.Symbol("U")
    suspension = k * (z_u - z_s) + c * (v_u - v_s)  # pushes the sprung mass up
    bodies = [Body("sprung", m_s, sp.Integer(0), (sp.Integer(0), z_s)),
              Body("unsprung", m_u, sp.Integer(0), (sp.Integer(0), z_u))]
    loads = [PointForce("sprung", (sp.Integer(0), suspension)),
             PointForce("unsprung", (sp.Integer(0), -suspension + k_t * (U - z_u)))]
    return MultibodyModel([z_s, z_u], [v_s, v_u], bodies, loads, (m_s, m_u, k, c, k_t), (U,))


def steady_state(car: QuarterCar, road, speed: float, t: float = 0.0) -> np.ndarray:
    """(z_s, z_u, z_s', z_u') of the periodic steady state under the sum-of-sines road at time t."""
    omega = road.omega * speed
    # U = sum A_i sin(w_i t - psi_i) = Im(sum A_i e^{i(w_i t - psi_i)})
    phasor = road.amplitude * np.exp(1j * (omega * t - road.phase))
    g_s, g_u = car.displacement_gains(omega)
    zs, zu = g_s * phasor, g_u * phasor
    s = 1j * omega
    return np.imag([zs.sum(), zu.sum(), (s * zs).sum(), (s * zu).sum()])


def steady_mean_square(gain: np.ndarray, road, speed: float, duration: float) -> float:
    """Exact time average over [0, duration] of (sum_i |gain_i| A_i sin(w_i t + theta_i))^2, cross terms included."""
    omega = road.omega * speed
    amp = np.abs(gain) * road.amplitude
    theta = np.angle(gain) - road.phase
    diff_w, sum_w = np.subtract.outer(omega, omega), np.add.outer(omega, omega)
    diff_p, sum_p = np.subtract.outer(theta, theta), np.add.outer(theta, theta)

    def mean_cos(w, p):  # (1/T) int_0^T cos(w t + p) dt
        with np.errstate(invalid="ignore", divide="ignore"):
            out = (np.sin(w * duration + p) - np.sin(p)) / (w * duration)
        return np.where(w == 0, np.cos(p), out)

    return float(0.5 * amp @ (mean_cos(diff_w, diff_p) - mean_cos(sum_w, sum_p)) @ amp)
