"""The catalogue of metrics (MODEL.md §7 and §11): what every simulation measures.

The paper's f1..f3 (and the ISO-weighted f1w) stay as they are. The engineering
metrics measure the motion about the design's static state on level ground
(superscript 0 in MODEL.md §11): the tyre loads about their static loads, the
spring length about its static length L0, and the time each tyre spends off the
road. Both simulators compute every metric in the same pass as f1..f3 from the
same sufficient statistics (mean squares, lift-off time, peaks, the weighted
acceleration), so the accurate and the batched paths measure the same thing.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import model, pitch_model
from .fields import METRICS as METRICS  # the catalogue, declared with the requests' fields
from .fields import Metric as Metric
from .model import Parameters
from .objectives import road_holding


WEIGHTED = ("f1w", "vdv", "crest")  # need the W_k-weighted acceleration of the run
CREST_LIMIT = 9.0  # ISO 2631-1 §6.2.1: above it the basic (RMS) method may underestimate the effect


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
    eq = model.equilibrium(params)
    p = model.vector(params)
    length = float(model.spring_length(eq.gamma, p)[0])
    return StaticState(eq.F_zf, eq.F_zr, length, length - float(p[model.L0]))


@dataclass(frozen=True)
class WeightedStatistics:
    """The W_k-weighted acceleration a_w of a run, as f1w, VDV and crest need it:
    its mean square and mean fourth power over the run, its largest |a_w|, and the run's duration."""

    ms: Any
    m4: Any
    peak: Any
    duration: Any

    @classmethod
    def of_samples(cls, a_w: np.ndarray, dt: float) -> "WeightedStatistics":
        """From a_w sampled every dt s over the run."""
        a_w = np.asarray(a_w, dtype=float)
        return cls(np.mean(a_w**2), np.mean(a_w**4), np.max(np.abs(a_w)), len(a_w) * dt)


@dataclass(frozen=True)
class RunStatistics:
    """What a run accumulates, from which every metric follows (see `metrics`): floats for one
    run (the accurate simulator), arrays for many (the batched kernel).

    Mean squares are continuous-time averages over the run; `liftoff_*` are the
    fractions of the run time off the road; peaks are of |z''| and |L - L0|;
    `weighted` describes the W_k-weighted acceleration (None: f1w, vdv and crest are not computed).
    """

    ms_acc: Any
    ms_front: Any
    ms_rear: Any
    ms_deformation: Any
    ms_front_dynamic: Any
    ms_rear_dynamic: Any
    ms_travel: Any
    liftoff_f: Any
    liftoff_r: Any
    peak_acc: Any
    travel_peak: Any
    weighted: WeightedStatistics | None
    ms_pitch_acc: Any = 0.0  # the pitch model's; 0 for the paper's
    pitch_peak: Any = 0.0  # max |theta - theta0|


def metrics(stats: RunStatistics, static: StaticState) -> dict[str, Any]:
    """Every metric of METRICS from one run's (or many runs') statistics; f1w, vdv and crest need `weighted`."""
    out = {
        "f1": np.sqrt(stats.ms_acc),
        "f2": road_holding(stats.ms_front, stats.ms_rear),
        "f3": np.sqrt(stats.ms_deformation),
        "dlc_f": np.sqrt(stats.ms_front_dynamic) / static.F_zf,
        "dlc_r": np.sqrt(stats.ms_rear_dynamic) / static.F_zr,
        "f2d": road_holding(stats.ms_front_dynamic, stats.ms_rear_dynamic),
        "liftoff_f": stats.liftoff_f,
        "liftoff_r": stats.liftoff_r,
        "travel_rms": np.sqrt(stats.ms_travel),
        "travel_peak": stats.travel_peak,
        "sag": static.sag,
        "peak_acc": stats.peak_acc,
        "pitch_acc_rms": np.sqrt(stats.ms_pitch_acc),
        "pitch_peak": stats.pitch_peak,
    }
    if stats.weighted is not None:
        out |= weighted_metrics(stats.weighted)
    return {name: _plain(out[name]) for name in METRICS if name in out}


def _plain(value):
    """A float for one run, an array of floats for many."""
    value = np.asarray(value, dtype=float)
    return float(value) if value.ndim == 0 else value


def weighted_metrics(w: WeightedStatistics) -> dict[str, Any]:
    """f1w, VDV and crest factor of a W_k-weighted acceleration."""
    rms = np.sqrt(w.ms)
    with np.errstate(divide="ignore", invalid="ignore"):
        crest = np.where(rms > 0, w.peak / np.where(rms > 0, rms, 1.0), np.nan)
    return {"f1w": rms, "vdv": (w.m4 * w.duration) ** 0.25, "crest": crest}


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
    if how == "mean":
        return np.mean(values, axis=axis)
    if how == "max":
        return np.max(values, axis=axis)
    raise ValueError(f"aggregate must be one of {', '.join(AGGREGATES)}, not {how!r}")
