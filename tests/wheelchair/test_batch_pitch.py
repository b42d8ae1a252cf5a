"""The batched kernel on the pitch model (MODEL.md §12) against the accurate simulator, and the paper model's rows
unchanged by it."""

import numpy as np
import pytest

from wheelchair import pitch_model
from wheelchair.batch import CaseEvaluator, N_PARAMS_PITCH, pitch_references
from wheelchair.metrics import METRICS
from wheelchair.scenarios import Scenario
from wheelchair.simulate import scenario_parameters, simulate
from wheelchair.study import kernel_time_step

DAMPED = {"d_zf": 150.0, "d_zr": 150.0}  # an engineering study of the pitch model sets them (MODEL.md §12)
SEATED = DAMPED | {"user_x": -0.10, "user_z": 0.25}
FRACTIONS = ("liftoff_f", "liftoff_r")  # of the run: compared to 0.5 % of the run

CASES = {  # the five scenarios of issue 18
    "road 5 s": (Scenario(kind="random", duration=5.0), DAMPED),
    "road 17 s, seated user": (Scenario(kind="random", user_mass_kg=80.0), SEATED),
    "curb 5 cm": (Scenario(kind="curb", curb_height=0.05), DAMPED),
    "rig step": (Scenario(kind="step"), DAMPED),
    "bump": (Scenario(kind="bump"), DAMPED),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_kernel_agrees_with_the_accurate_simulator(case):
    scenario, overrides = CASES[case]
    params = scenario_parameters(scenario, overrides, model_name="pitch")
    accurate = simulate(params, scenario.excitation(), scenario.run_time, model_name="pitch").metrics
    step = kernel_time_step(scenario, "pitch")  # as a study of the pitch model runs it
    evaluator = CaseEvaluator([(scenario.excitation(), scenario.run_time)], step, model_name="pitch")
    fast = evaluator.evaluate_cases(pitch_model.vector(params)[None, None, :])
    assert set(fast) == set(METRICS) and accurate["pitch_acc_rms"] > 0.05 and accurate["pitch_peak"] > 1e-3
    for name in METRICS:
        if name in FRACTIONS:
            assert fast[name][0, 0] == pytest.approx(accurate[name], abs=5e-3), name
        else:
            assert fast[name][0, 0] == pytest.approx(accurate[name], rel=5e-3), name


def test_the_references_are_the_accurate_simulators_static_state():
    P = np.stack([pitch_model.vector(scenario_parameters(s, o, model_name="pitch")) for s, o in CASES.values()])
    assert P.shape[1] == N_PARAMS_PITCH
    R = pitch_references(P)
    for row, (scenario, overrides) in zip(R, CASES.values()):
        rest = pitch_model.equilibrium(scenario_parameters(scenario, overrides, model_name="pitch"))
        np.testing.assert_allclose(row, [rest.F_zf, rest.F_zr, rest.length, rest.theta], rtol=1e-12)
