"""Excitations (MODEL.md §6): actuator inputs in time and road profiles in distance.

Every excitation answers `inputs(t, wheelbase) -> (U_f, U_r)`, the heights under
the front and rear tyres, and `rates(t, wheelbase, wheelbase_rate) -> (U_f', U_r')`, their
rates (the tyre dampers of MODEL.md §12 read them). Actuator inputs (the paper's test rig) ignore the
wheelbase. On a road the front contact is at s_f = v t and the rear follows at
s_r = s_f - wheelbase, wheelbase = d2 + d cos(gamma), so the rear input depends on
the arm angle (the paper's time delay, exactly).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from typing import Callable, Protocol

import numpy as np

from .fields import ROAD_CLASSES as ROAD_CLASSES  # ISO 8608 class means, declared with the requests' fields

# distances x sines that RandomRoad.height evaluates at once (one 128 MB array), whatever the table's length. A
# table within it is one matrix product, as before; a longer one is sliced, whose heights may then differ from
# one product in the last bit (OpenBLAS sums a row by a path that depends on where its thread's share of the
# rows ends). The presets' tables (4.9 and 15.3 million terms) are within it, so their fronts stay bit for bit.
ROAD_CHUNK_TERMS = 1 << 24


def _sum_of_sines(s, omega, phase, amplitude):
    total = 0.0
    for i in range(len(omega)):
        total += amplitude[i] * np.sin(omega[i] * s - phase[i])
    return total


def _sum_of_cosines(s, omega, phase, amplitude):
    total = 0.0
    for i in range(len(omega)):
        total += amplitude[i] * np.cos(omega[i] * s - phase[i])
    return total


@cache
def _compiled_sum_of_sines():
    """`_sum_of_sines` compiled by numba (cached on disk), on first use: numba only where it runs (start-up time)."""
    import numba

    return numba.njit(cache=True)(_sum_of_sines)


@cache
def _compiled_sum_of_cosines():
    """`_sum_of_cosines` compiled by numba, as `_compiled_sum_of_sines`."""
    import numba

    return numba.njit(cache=True)(_sum_of_cosines)


class Excitation(Protocol):
    def inputs(self, t, wheelbase) -> tuple: ...

    def inputs_at_start(self, wheelbase) -> tuple: ...

    def rates(self, t, wheelbase, wheelbase_rate) -> tuple: ...


def cubic_step(x, x0, h0, x1, h1):
    """STEP(x, x0, h0, x1, h1) of ADAMS and RecurDyn: a cubic from h0 to h1, clamped outside [x0, x1]."""
    delta = np.clip((np.asarray(x, dtype=float) - x0) / (x1 - x0), 0.0, 1.0)
    return h0 + (h1 - h0) * delta**2 * (3.0 - 2.0 * delta)


def cubic_step_rate(x, x0, h0, x1, h1):
    """d STEP / dx: 6 (h1 - h0) delta (1 - delta) / (x1 - x0) inside [x0, x1], 0 outside."""
    delta = np.clip((np.asarray(x, dtype=float) - x0) / (x1 - x0), 0.0, 1.0)
    return 6.0 * (h1 - h0) * delta * (1.0 - delta) / (x1 - x0)


def pulse(t, t0, height=0.02, rise=0.1, hold=0.3):
    """The paper's bump input: up in `rise`, held for `hold`, down in `rise` (MODEL.md §6)."""
    up = cubic_step(t, t0, 0.0, t0 + rise, height)
    down = cubic_step(t, t0 + rise + hold, 0.0, t0 + 2 * rise + hold, height)
    return up - down


def pulse_rate(t, t0, height=0.02, rise=0.1, hold=0.3):
    """d pulse / dt."""
    up = cubic_step_rate(t, t0, 0.0, t0 + rise, height)
    down = cubic_step_rate(t, t0 + rise + hold, 0.0, t0 + 2 * rise + hold, height)
    return up - down


def _zero(t):
    return 0.0 * np.asarray(t, dtype=float)


@dataclass(frozen=True)
class ActuatorInputs:
    """Heights imposed directly in time under each tyre (the test rig of Fig. 5b)."""

    front: Callable = _zero
    rear: Callable = _zero
    front_rate: Callable = _zero  # d front / dt
    rear_rate: Callable = _zero

    def inputs(self, t, wheelbase=None):
        return self.front(t), self.rear(t)

    def inputs_at_start(self, wheelbase=None):
        """inputs(0, wheelbase): the heights the static equilibria of MODEL.md §5 stand on."""
        return self.inputs(0.0)

    def rates(self, t, wheelbase=None, wheelbase_rate=None):
        return self.front_rate(t), self.rear_rate(t)


def step_inputs(t_step=1.5, rise=0.01, height=0.05) -> ActuatorInputs:
    """The paper's step case: the rear actuator rises 5 cm in 10 ms at t = 1.5 s."""
    return ActuatorInputs(rear=lambda t: cubic_step(t, t_step, 0.0, t_step + rise, height),
                          rear_rate=lambda t: cubic_step_rate(t, t_step, 0.0, t_step + rise, height))


def bump_inputs(t_front=0.25, t_rear=0.75, height=0.02) -> ActuatorInputs:
    """The paper's bump case: a 2 cm pulse under the front at 0.25 s and under the rear at 0.75 s."""
    return ActuatorInputs(front=lambda t: pulse(t, t_front, height), rear=lambda t: pulse(t, t_rear, height),
                          front_rate=lambda t: pulse_rate(t, t_front, height),
                          rear_rate=lambda t: pulse_rate(t, t_rear, height))


@dataclass(frozen=True)
class RandomRoad:
    """A random road as a sum of sines with an ISO 8608 spectrum (Eqs 53-58).

    Phi(Omega) = phi0 (Omega / omega0)^-w on N frequencies linspace(omega_min,
    omega_max, N), both ends included; A_i = sqrt(2 Phi(Omega_i) dOmega) and
    phases psi_i uniform on [0, 2 pi) from numpy's default_rng(seed).
    """

    phi0: float = 5e-6
    n_sines: int = 200
    omega_min: float = 0.05
    omega_max: float = 32.83
    omega0: float = 1.0
    w: float = 2.0
    seed: int = 0
    omega: np.ndarray = field(init=False, repr=False, compare=False)
    amplitude: np.ndarray = field(init=False, repr=False, compare=False)
    phase: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        omega = np.linspace(self.omega_min, self.omega_max, self.n_sines)
        d_omega = (self.omega_max - self.omega_min) / (self.n_sines - 1)
        object.__setattr__(self, "omega", omega)
        object.__setattr__(self, "amplitude", np.sqrt(2.0 * self.psd(omega) * d_omega))
        object.__setattr__(self, "phase", np.random.default_rng(self.seed).uniform(0.0, 2.0 * np.pi, self.n_sines))

    def psd(self, omega):
        """Phi(Omega), m^2/(rad/m)."""
        return self.phi0 * (np.asarray(omega) / self.omega0) ** (-self.w)

    def period(self) -> float:
        """The distance after which the sum of sines repeats, 2 pi / dOmega (m): one full road."""
        return 2.0 * np.pi * (self.n_sines - 1) / (self.omega_max - self.omega_min)

    def variance(self) -> float:
        """The discrete variance sum(A_i^2 / 2) = sum Phi(Omega_i) dOmega that the road realises."""
        return float(np.sum(self.amplitude**2) / 2.0)

    def height(self, s):
        """U(s) = sum_i A_i sin(Omega_i s - psi_i), for a scalar or an array of distances."""
        s = np.asarray(s, dtype=float)
        if s.ndim == 0:  # the accurate integrator's call, thousands of times per run
            return _compiled_sum_of_sines()(float(s), self.omega, self.phase, self.amplitude)
        rows = max(1, ROAD_CHUNK_TERMS // self.n_sines)
        if s.size <= rows:  # every table of the presets: one product, as before (the pinned fronts)
            return self._sum_of_sines(s)
        flat = s.reshape(-1)  # a longer table in slices of `rows` distances: 128 MB at a time, not 30 GiB
        return np.concatenate([self._sum_of_sines(flat[i:i + rows]) for i in range(0, flat.size, rows)]).reshape(s.shape)

    def height_each(self, s):
        """`height` at each distance of an array on its own: its bits do not depend on the other distances, as
        they do in `height`'s matrix product (which sums a row by a path that depends on where it sits)."""
        terms = np.sin(np.multiply.outer(np.asarray(s, dtype=float), self.omega) - self.phase)
        return np.sum(terms * self.amplitude, axis=-1)

    def _sum_of_sines(self, s):
        """sum_i A_i sin(Omega_i s - psi_i) as one matrix product, in one array of s.size x n_sines."""
        terms = np.multiply.outer(s, self.omega)
        terms -= self.phase
        np.sin(terms, out=terms)
        return terms @ self.amplitude

    def slope(self, s):
        """dU/ds = sum_i A_i Omega_i cos(Omega_i s - psi_i)."""
        s = np.asarray(s, dtype=float)
        if s.ndim == 0:
            return _compiled_sum_of_cosines()(float(s), self.omega, self.phase, self.amplitude * self.omega)
        return np.cos(np.multiply.outer(s, self.omega) - self.phase) @ (self.amplitude * self.omega)


@dataclass(frozen=True)
class RoadBump:
    """A cosine bump of `length` (m) rising to `peak` (m), starting at distance `start`; flat elsewhere."""

    start: float = 2.0
    length: float = 0.5
    peak: float = 0.02

    def height(self, s):
        x = (np.asarray(s, dtype=float) - self.start) / self.length
        inside = (x >= 0.0) & (x <= 1.0)
        return np.where(inside, 0.5 * self.peak * (1.0 - np.cos(2.0 * np.pi * x)), 0.0)

    height_each = height  # elementwise already: each distance on its own

    def slope(self, s):
        x = (np.asarray(s, dtype=float) - self.start) / self.length
        inside = (x >= 0.0) & (x <= 1.0)
        return np.where(inside, np.pi * self.peak / self.length * np.sin(2.0 * np.pi * x), 0.0)


@dataclass(frozen=True)
class RoadCurb:
    """A kerb of height `drop` (m) to roll off at distance `start`: the road falls from 0 to -drop
    along the cubic STEP of MODEL.md §6 over `ramp` (m), short enough that a tyre at walking
    speed leaves the road instead of following it down (MODEL.md §11)."""

    start: float = 1.0
    drop: float = 0.05
    ramp: float = 0.005

    def height(self, s):
        return cubic_step(s, self.start, 0.0, self.start + self.ramp, -self.drop)

    height_each = height  # elementwise already: each distance on its own

    def slope(self, s):
        return cubic_step_rate(s, self.start, 0.0, self.start + self.ramp, -self.drop)


@dataclass(frozen=True)
class RoadExcitation:
    """A road profile driven over at constant speed (m/s); the rear tyre follows by the wheelbase."""

    profile: RandomRoad | RoadBump | RoadCurb
    speed: float

    def inputs(self, t, wheelbase):
        s_front = self.speed * np.asarray(t, dtype=float)
        return self.profile.height(s_front), self.profile.height(s_front - wheelbase)

    def inputs_at_start(self, wheelbase):
        """inputs(0, wheelbase) for an array of wheelbases (a batch's rows), each row's by itself: the heights
        the static equilibria of MODEL.md §5 stand on, so that a row's rest does not depend on its batch."""
        return self.profile.height(0.0), self.profile.height_each(-np.asarray(wheelbase, dtype=float))

    def rates(self, t, wheelbase, wheelbase_rate):
        """dU/dt under each tyre: the slope there times the contact's speed (the rear's less the wheelbase's rate)."""
        s_front = self.speed * np.asarray(t, dtype=float)
        return (self.profile.slope(s_front) * self.speed,
                self.profile.slope(s_front - wheelbase) * (self.speed - np.asarray(wheelbase_rate, dtype=float)))
