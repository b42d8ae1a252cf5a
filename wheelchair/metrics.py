"""The metrics (MODEL.md §7 and §11), declared once: what every simulation measures and how.

Two ordered tables drive both simulators and the catalogue. `MEAN_SQUARES` lists the
quantities whose squares are integrated along with the motion, each a function of an
`Instant` (the accurate simulator calls it per right-hand side, the batched kernel compiles
it into its SIMD lanes), so RMS values are continuous-time ones on both paths. `TABLE`
lists the metrics, in the order every output shows them: name, unit, meaning (labels,
exports, the API's /defaults) and the value from a run's statistics (the mean squares by
name, and the sampled `SAMPLED` ones) and the design's static state.

A new time-averaged metric is one row of MEAN_SQUARES (if its square is not integrated yet)
and one row of TABLE. A quantity that `Instant` lacks is one more field there, which each
simulator fills (simulate._rhs, batch._stage).

The paper's f1..f3 (and the ISO-weighted f1w) stay as they are. The engineering metrics
measure the motion about the design's static state on level ground (superscript 0 in
MODEL.md §11): the tyre loads about their static loads, the spring length about its static
length L0, and the time each tyre spends off the road.
"""
from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from . import model, pitch_model
from .model import Parameters
from .objectives import road_holding

CREST_LIMIT = 9.0  # ISO 2631-1 §6.2.1: above it the basic (RMS) method may underestimate the effect


class Instant(NamedTuple):
    """The quantities of one instant of a run that a mean square may read: floats (the accurate
    simulator's right-hand side, the kernel's lanes) or arrays (sampled histories)."""

    zdd: Any  # z'' of the seat point, m/s^2: the sprung mass's (S's in the paper model, the user's in the pitch model)
    F_zf: Any  # the tyre loads, N
    F_zr: Any
    length: Any  # the spring's length |r_DE|, m
    l_0: Any  # its natural length, the design's (MODEL.md §3)
    F0_zf: Any  # the static state on level ground (StaticState): the tyre loads
    F0_zr: Any
    L0: Any  # and the spring's length
    thetadd: Any  # theta'', the sprung mass's pitch acceleration, rad/s^2 (0 in the paper model)


@dataclass(frozen=True)
class MeanSquare:
    """The time average over the run of a quantity's square, integrated along with the motion."""

    name: str
    quantity: Callable[[Instant], Any]  # plain arithmetic: the kernel compiles it with numba
    scale: float  # its order of magnitude: the accurate simulator integrates (quantity / scale)^2
    models: tuple[str, ...] = ("paper", "pitch")  # the models in which it is not always 0


# "d" is a tyre load less its static load on level ground, "travel" the spring length less its
# static length, "deformation" less its natural length (MODEL.md §11).
MEAN_SQUARES: tuple[MeanSquare, ...] = (
    MeanSquare("zdd^2", lambda now: now.zdd, 1.0),
    MeanSquare("F_zf^2", lambda now: now.F_zf, 1000.0),
    MeanSquare("F_zr^2", lambda now: now.F_zr, 1000.0),
    MeanSquare("deformation^2", lambda now: now.length - now.l_0, 0.01),
    MeanSquare("dF_zf^2", lambda now: now.F_zf - now.F0_zf, 1000.0),
    MeanSquare("dF_zr^2", lambda now: now.F_zr - now.F0_zr, 1000.0),
    MeanSquare("travel^2", lambda now: now.length - now.L0, 0.01),
    MeanSquare("thetadd^2", lambda now: now.thetadd, 1.0, models=("pitch",)),
)


def mean_squares(model_name: str) -> tuple[MeanSquare, ...]:
    """The mean squares the accurate simulator integrates for a model (the others are 0 there; the kernel
    integrates all, so that one kernel serves both models)."""
    return tuple(m for m in MEAN_SQUARES if model_name in m.models)


# What each simulator gathers from its samples besides the mean squares: the fractions of the run
# with each tyre off the road, the peaks of |z''|, of |L - L0| and of |theta - theta0|, and the W_k-weighted
# acceleration a_w's mean square, mean fourth power, peak and the time its samples span (`weighted_statistics`).
SAMPLED = ("liftoff_f", "liftoff_r", "peak_acc", "travel_peak", "pitch_peak", "aw_ms", "aw_m4", "aw_peak",
           "aw_duration")
WEIGHTED_STATISTICS = SAMPLED[5:]
STATISTICS = tuple(m.name for m in MEAN_SQUARES) + SAMPLED
Statistics = Mapping[str, Any]  # a run's (or many runs') statistics by the names of STATISTICS


@dataclass(frozen=True)
class StaticState:
    """The design at rest on level ground: the references of the dynamic metrics."""

    F_zf: Any  # floats for one design, arrays for many (the batched kernel)
    F_zr: Any
    length: Any  # L0, the spring's static length |r_DE|
    sag: Any  # L0 - l_0
    theta: Any = 0.0  # theta0, the static pitch (the pitch model's)


def static_state(params: Parameters, model_name: str = "paper") -> StaticState:
    """Static equilibrium on level ground (U_f = U_r = 0), as the run's start of MODEL.md §5 (§12 for `pitch`)."""
    if model_name == "pitch":
        rest = pitch_model.equilibrium(params)
        return StaticState(rest.F_zf, rest.F_zr, rest.length, rest.spring_deformation, rest.theta)
    eq = model.equilibrium(params, both_tyres=True)
    p = model.vector(params)
    length = float(model.spring_length(eq.gamma, p)[0])
    return StaticState(eq.F_zf, eq.F_zr, length, length - float(p[model.L0]))


@dataclass(frozen=True)
class Metric:
    """A metric of the catalogue: its unit and meaning, and its value from a run's statistics and
    the design's static state (floats for one run, arrays for many)."""

    name: str
    unit: str
    description: str
    value: Callable[[Statistics, StaticState], Any]
    weighted: bool = False  # needs the W_k-weighted acceleration (WEIGHTED_STATISTICS)


def _rms(name: str) -> Callable[[Statistics, StaticState], Any]:
    return lambda s, static: np.sqrt(s[name])


def _crest(s: Statistics, static: StaticState):
    rms = np.sqrt(s["aw_ms"])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(rms > 0, s["aw_peak"] / np.where(rms > 0, rms, 1.0), np.nan)


TABLE: tuple[Metric, ...] = (
    Metric("f1", "m/s^2", "ride comfort: RMS sprung-mass vertical acceleration", _rms("zdd^2")),
    Metric("f2", "N", "road holding (paper): sqrt(0.36 RMS(F_zf)^2 + 0.16 RMS(F_zr)^2), static loads included",
           lambda s, static: road_holding(s["F_zf^2"], s["F_zr^2"])),
    Metric("f3", "m", "suspension travel (paper): RMS spring deformation |r_DE| - l_0, static sag included",
           _rms("deformation^2")),
    Metric("f1w", "m/s^2", "ride comfort, ISO 2631-1 W_k weighted RMS sprung-mass acceleration", _rms("aw_ms"),
           weighted=True),
    Metric("vdv", "m/s^1.75", "vibration dose value (integral of a_w^4 dt)^(1/4), ISO 2631-1 §6.3",
           lambda s, static: (s["aw_m4"] * s["aw_duration"]) ** 0.25, weighted=True),
    Metric("crest", "-", "crest factor max|a_w| / RMS(a_w); above 9 the basic RMS method is not enough", _crest,
           weighted=True),
    Metric("dlc_f", "-", "front dynamic load coefficient RMS(F_zf - F0_zf) / F0_zf",
           lambda s, static: np.sqrt(s["dF_zf^2"]) / static.F_zf),
    Metric("dlc_r", "-", "rear dynamic load coefficient RMS(F_zr - F0_zr) / F0_zr",
           lambda s, static: np.sqrt(s["dF_zr^2"]) / static.F_zr),
    Metric("f2d", "N", "dynamic road holding sqrt(0.36 RMS(F_zf - F0_zf)^2 + 0.16 RMS(F_zr - F0_zr)^2)",
           lambda s, static: road_holding(s["dF_zf^2"], s["dF_zr^2"])),
    Metric("liftoff_f", "-", "fraction of the run with the front tyre off the road (F_zf = 0)",
           lambda s, static: s["liftoff_f"]),
    Metric("liftoff_r", "-", "fraction of the run with the rear tyre off the road (F_zr = 0)",
           lambda s, static: s["liftoff_r"]),
    Metric("travel_rms", "m", "RMS spring deflection about its static length L0 on level ground", _rms("travel^2")),
    Metric("travel_peak", "m", "largest spring deflection |(|r_DE| - L0)| about the static length",
           lambda s, static: s["travel_peak"]),
    Metric("sag", "m", "static spring deformation L0 - l_0 on level ground", lambda s, static: static.sag),
    Metric("peak_acc", "m/s^2", "largest |z''| of the sprung mass", lambda s, static: s["peak_acc"]),
    Metric("pitch_acc_rms", "rad/s^2", "RMS pitch acceleration theta'' of the sprung mass (0 in the paper model)",
           _rms("thetadd^2")),
    Metric("pitch_peak", "rad", "largest pitch |theta - theta0| about the static pitch (0 in the paper model)",
           lambda s, static: s["pitch_peak"]),
    Metric("static_pitch", "rad", "size of the static pitch |theta0| on level ground, with the scenario's "
           "load (0 in the paper model)", lambda s, static: np.abs(static.theta)),
)
METRICS: dict[str, Metric] = {m.name: m for m in TABLE}  # the catalogue, in TABLE's order
WEIGHTED = tuple(m.name for m in TABLE if m.weighted)


def weighted_statistics(a_w: np.ndarray, dt: float) -> dict[str, Any]:
    """WEIGHTED_STATISTICS of a W_k-weighted acceleration a_w sampled every dt s over the run."""
    a_w = np.asarray(a_w, dtype=float)
    return {"aw_ms": np.mean(a_w**2), "aw_m4": np.mean(a_w**4), "aw_peak": np.max(np.abs(a_w)),
            "aw_duration": len(a_w) * dt}


def metrics(stats: Statistics, static: StaticState) -> dict[str, Any]:
    """Every metric of TABLE from one run's (or many runs') statistics; f1w, vdv and crest only if the
    statistics have the weighted acceleration's."""
    weighted = "aw_ms" in stats
    return {m.name: _plain(m.value(stats, static)) for m in TABLE if weighted or not m.weighted}


def weighted_metrics(stats: Statistics) -> dict[str, Any]:
    """f1w, VDV and crest factor from WEIGHTED_STATISTICS alone."""
    return {m.name: _plain(m.value(stats, None)) for m in TABLE if m.weighted}  # type: ignore[arg-type]  # need no static state


def _plain(value):
    """A float for one run, an array of floats for many."""
    value = np.asarray(value, dtype=float)
    return float(value) if value.ndim == 0 else value


def comfort_note(values: dict[str, float]) -> str | None:
    """What ISO 2631-1 says about the RMS method for this run, if anything."""
    crest = values.get("crest")
    if crest is not None and np.isfinite(crest) and crest > CREST_LIMIT:
        return (f"crest factor {crest:.1f} > {CREST_LIMIT:g}: ISO 2631-1's basic RMS method is not enough "
                f"for these shocks; judge by the vibration dose value (VDV {values.get('vdv', np.nan):.3g} m/s^1.75)")
    return None


AGGREGATES = ("mean", "max")


def aggregate(values, how: str, axis: int = 0) -> np.ndarray:
    """Mean or max over scenarios (axis 0 by default); NaN anywhere stays NaN."""
    values = np.asarray(values, dtype=float)
    if how == "mean":  # summed scenario by scenario: numpy's pairwise sum would add a lone design's otherwise
        return functools.reduce(np.add, np.moveaxis(values, axis, 0)) / values.shape[axis]
    if how == "max":
        return np.max(values, axis=axis)
    raise ValueError(f"aggregate must be one of {', '.join(AGGREGATES)}, not {how!r}")
