"""The metric catalogue (MODEL.md §11) against closed forms, MODEL.md's check values and the physics."""
import numpy as np
import pytest

from wheelchair.metrics import METRICS, aggregate, comfort_note, static_state, weighted_metrics, weighted_statistics
from wheelchair.model import Parameters
from wheelchair.road import ActuatorInputs, cubic_step
from wheelchair.scenarios import Scenario
from wheelchair.simulate import simulate, simulate_design


@pytest.mark.parametrize("m_s, F_zf, F_zr, sag", [(50.0, 313.92, 313.92, -0.023036), (130.0, 1026.97, 385.67, -0.029492)])
def test_static_state_is_model_md_equilibrium(m_s, F_zf, F_zr, sag):
    """MODEL.md §5's table: the static loads and the spring deformation on level ground."""
    static = static_state(Parameters(m_s=m_s))
    assert static.F_zf == pytest.approx(F_zf, abs=0.01)
    assert static.F_zr == pytest.approx(F_zr, abs=0.01)
    assert static.sag == pytest.approx(sag, abs=1e-6)


def test_vdv_and_crest_of_a_pure_sine():
    """a = A sin(w t) over whole periods: RMS A/sqrt(2), VDV A (3T/8)^(1/4), crest sqrt(2)."""
    A, f, T, dt = 1.7, 3.0, 4.0, 1e-4
    t = np.arange(0.0, T, dt)
    values = weighted_metrics(weighted_statistics(A * np.sin(2 * np.pi * f * t), dt))
    assert values["f1w"] == pytest.approx(A / np.sqrt(2), rel=1e-9)
    assert values["vdv"] == pytest.approx(A * (3 * T / 8) ** 0.25, rel=1e-9)
    assert values["crest"] == pytest.approx(np.sqrt(2), rel=1e-6)


def test_crest_factor_above_nine_points_to_vdv():
    assert comfort_note({"crest": 4.0, "vdv": 1.0}) is None
    note = comfort_note({"crest": 12.0, "vdv": 3.2})
    assert "RMS method is not enough" in note and "VDV" in note


def test_mean_and_max_aggregate_over_scenarios():
    values = [[1.0, 5.0], [3.0, 2.0]]  # two scenarios x two designs
    np.testing.assert_array_equal(aggregate(values, "mean"), [2.0, 3.5])
    np.testing.assert_array_equal(aggregate(values, "max"), [3.0, 5.0])
    with pytest.raises(ValueError, match="aggregate"):
        aggregate(values, "median")


@pytest.fixture(scope="module")
def compromise_run():
    """The paper-scale compromise of the issue: a chair whose front tyre leaves the road often."""
    design = dict(m_s=46, m_c=0.9, m_ft=2.5, m_rt=5, K_s=19993, N_s=1000, c_zf=90068, c_zr=90005)
    return simulate_design(Scenario(), overrides=design)


def test_every_metric_is_reported(compromise_run):
    assert set(compromise_run.summary()["metrics"]) == set(METRICS)


def test_liftoff_fraction_agrees_with_the_sampled_loads(compromise_run):
    """Event-located lift-off time against the share of 1 kHz samples with no tyre load."""
    m, h = compromise_run.metrics, compromise_run.histories_
    assert m["liftoff_f"] > 0.1  # the finding: about 1.1 s of 5 s in the air
    assert m["liftoff_f"] == pytest.approx(np.mean(h["F_zf"] <= 0.0), abs=2e-3)
    assert m["liftoff_r"] == pytest.approx(np.mean(h["F_zr"] <= 0.0), abs=2e-3)


def test_dynamic_metrics_from_the_sampled_histories(compromise_run):
    """RMS about the static values, recomputed from the samples (an independent quadrature)."""
    m, h = compromise_run.metrics, compromise_run.histories_
    static = static_state(compromise_run.params)
    rms = lambda v: np.sqrt(np.mean(v**2))  # noqa: E731
    assert m["dlc_f"] == pytest.approx(rms(h["F_zf"] - static.F_zf) / static.F_zf, rel=5e-3)
    assert m["dlc_r"] == pytest.approx(rms(h["F_zr"] - static.F_zr) / static.F_zr, rel=5e-3)
    assert m["travel_rms"] == pytest.approx(rms(h["spring_length"] - static.length), rel=5e-3)
    assert m["f2d"] == pytest.approx(np.hypot(0.6 * m["dlc_f"] * static.F_zf, 0.4 * m["dlc_r"] * static.F_zr))
    # the paper's f2 is mostly static load, f2d is not
    assert m["f2d"] < 0.5 * m["f2"]


def test_free_fall_lifts_both_tyres():
    """The rig's floor drops 0.3 m in 5 ms at t = 0.5 s: both tyres leave it at once and the chair
    falls freely, its centre of mass by g t^2 / 2, so it cannot land before the floor is 0.3 m
    minus its internal slack (< 0.05 m) away: at least sqrt(2 (0.3 - 0.05) / g) = 0.226 s off."""
    drop = lambda t: cubic_step(t, 0.5, 0.0, 0.505, -0.3)  # noqa: E731
    run = simulate(Parameters(), ActuatorInputs(front=drop, rear=drop), 1.2)
    for tyre, share in (("front", run.metrics["liftoff_f"]), ("rear", run.metrics["liftoff_r"])):
        first = run.lift_off[tyre][0]
        assert first[0] == pytest.approx(0.5, abs=0.01)
        assert first[1] - first[0] > np.sqrt(2 * 0.25 / 9.81)
        assert share * 1.2 >= first[1] - first[0]
