"""The single-precision kernels (issue 21 item 3: a float32 state with float64 sums): within 0.5 % of the
accurate simulator on every metric where the double kernel is, and close to the double kernel everywhere."""

import numpy as np
import pytest

from wheelchair import model, pitch_model
from wheelchair.batch import CaseEvaluator
from wheelchair.metrics import METRICS
from wheelchair.presets import ENGINEERING
from wheelchair.scenarios import Scenario
from wheelchair.simulate import scenario_parameters, simulate
from wheelchair.study import StudyProblem, StudySpec, kernel_time_step

DAMPED = {"d_zf": 150.0, "d_zr": 150.0}
FRACTIONS = ("liftoff_f", "liftoff_r")  # of the run: compared to 0.5 % of the run
CASES = {  # issue 18's five scenarios, in both models (the paper model has no tyre dampers, no seated user)
    "road 5 s": (Scenario(kind="random", duration=5.0), {}),
    "road 17 s, user on board": (Scenario(kind="random", user_mass_kg=80.0), {"user_x": -0.10, "user_z": 0.25}),
    "curb 5 cm": (Scenario(kind="curb", curb_height=0.05), {}),
    "rig step": (Scenario(kind="step"), {}),
    "bump": (Scenario(kind="bump"), {}),
}


def kernel_metrics(scenario, params, model_name: str, precision: str) -> dict[str, float]:
    vector = pitch_model.vector if model_name == "pitch" else model.vector
    evaluator = CaseEvaluator([(scenario.excitation(), scenario.run_time)], kernel_time_step(scenario, model_name),
                              model_name=model_name, precision=precision)
    return {name: v[0, 0] for name, v in evaluator.evaluate_cases(vector(params)[None, None, :]).items()}


@pytest.mark.parametrize("model_name", ["paper", "pitch"])
@pytest.mark.parametrize("case", list(CASES))
def test_as_close_to_the_accurate_simulator_as_the_double_kernel(case, model_name):
    """Within 0.5 % on every metric, or within 1e-4 of the double kernel's own error where that is larger (the
    paper model's peak_acc on the 5 s road, 0.95 %: a peak between samples)."""
    scenario, pitch_only = CASES[case]
    overrides = DAMPED | pitch_only if model_name == "pitch" else {}
    params = scenario_parameters(scenario, overrides, model_name=model_name)
    accurate = simulate(params, scenario.excitation(), scenario.run_time, model_name=model_name).metrics
    single, double = (kernel_metrics(scenario, params, model_name, p) for p in ("single", "double"))
    for name in METRICS:
        scale = 1.0 if name in FRACTIONS else abs(accurate[name]) or 1.0  # fractions: of the run
        error = abs(single[name] - accurate[name]) / scale
        assert error <= max(5e-3, abs(double[name] - accurate[name]) / scale + 1e-4), name


@pytest.mark.parametrize("spec", [StudySpec(), ENGINEERING], ids=["paper preset", "designer's preset"])
def test_close_to_the_double_kernel_for_random_designs_on_the_road(spec):
    """Every metric in every scenario of both presets, 48 random designs, where the chair keeps its tyres on
    the road (lift-off under 1 % of the run, as a study's constraints ask): within 2e-4 of double (8e-5 when
    measured), the lift-off fractions within 2e-4 of the run. A chair that hops (a third of the run off the
    road on class C at 10 km/h) is chaotic: there both kernels differ from the accurate simulator by up to
    10 %, and from each other as much (docs/performance.md)."""
    low, high = spec.bounds
    X = low + np.random.default_rng(3).random((48, len(low))) * (high - low)
    double = StudyProblem(spec).every_metric(X)
    single = StudyProblem(spec.model_copy(update={"precision": "single"})).every_metric(X)
    on_the_road = (double["liftoff_f"] < 0.01) & (double["liftoff_r"] < 0.01)
    assert on_the_road.mean() > 0.1
    assert not np.array_equal(single["f1"], double["f1"], equal_nan=True)  # the float32 kernel ran
    for name in double:
        assert np.array_equal(np.isnan(single[name]), np.isnan(double[name])), name
        d, s = double[name][on_the_road], single[name][on_the_road]
        scale = 1.0 if name in FRACTIONS else np.abs(d) + 1e-12
        assert np.nanmax(np.abs(s - d) / scale) < 2e-4, name


def test_an_unknown_precision_is_refused():
    with pytest.raises(ValueError, match="precision must be one of double, single"):
        CaseEvaluator([(Scenario().excitation(), 1.0)], precision="half")
