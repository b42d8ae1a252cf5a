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

import numpy as np

from . import model
from .fields import METRICS as METRICS  # the catalogue, declared with the requests' fields
from .fields import Metric as Metric
from .model import Parameters
from .objectives import road_holding


CREST_LIMIT = 9.0  # ISO 2631-1 §6.2.1: above it the basic (RMS) method may underestimate the effect


@dataclass(frozen=True)
class StaticState:
    """The design at rest on level ground: the references of the dynamic metrics."""

    F_zf: float
    F_zr: float
    length: float  # L0, the spring's static length |r_DE|
    sag: float  # L0 - l_0


def static_state(params: Parameters) -> StaticState:
    """Static equilibrium on level ground (U_f = U_r = 0), as the run's start of MODEL.md §5."""
    eq = model.equilibrium(params)
    p = model.vector(params)
    length = float(model.spring_length(eq.gamma, p)[0])
    return StaticState(eq.F_zf, eq.F_zr, length, length - float(p[model.L0]))


@dataclass(frozen=True)
class RunStatistics:
    """What a run accumulates, from which every metric follows (see `metrics`).

    Mean squares are continuous-time averages over the run; `liftoff_*` are the
    fractions of the run time off the road; peaks are of |z''| and |L - L0|;
    `weighted` is the W_k-weighted acceleration sampled every `dt` s.
    """

    ms_acc: float
    ms_front: float
    ms_rear: float
    ms_deformation: float
    ms_front_dynamic: float
    ms_rear_dynamic: float
    ms_travel: float
    liftoff_f: float
    liftoff_r: float
    peak_acc: float
    travel_peak: float
    weighted: np.ndarray | None
    dt: float


def metrics(stats: RunStatistics, static: StaticState) -> dict[str, float]:
    """Every metric of METRICS from one run's statistics (f1w, vdv and crest need `weighted`)."""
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
    }
    if stats.weighted is not None:
        out |= weighted_metrics(stats.weighted, stats.dt)
    return {name: float(out[name]) for name in METRICS if name in out}


def weighted_metrics(a_w: np.ndarray, dt: float) -> dict[str, float]:
    """f1w, VDV and crest factor of a W_k-weighted acceleration sampled every dt s."""
    a_w = np.asarray(a_w, dtype=float)
    duration = len(a_w) * dt
    rms = np.sqrt(np.sum(a_w**2) * dt / duration)
    return {"f1w": rms, "vdv": (np.sum(a_w**4) * dt) ** 0.25,
            "crest": np.max(np.abs(a_w)) / rms if rms > 0 else np.nan}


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
