"""The batched RK4 evaluator against the accurate scipy simulator (issue 3)."""
import numpy as np
import pytest

from wheelchair import model
from wheelchair.batch import BatchEvaluator, equilibria
from wheelchair.bench import random_designs
from wheelchair.parameters import Parameters
from wheelchair.scenarios import Scenario
from wheelchair.simulate import scenario_parameters, simulate, simulate_design
from wheelchair.study import StudyProblem, StudySpec

OBJECTIVES = ("f1", "f2", "f3")


def test_fifty_random_designs_agree_with_the_accurate_simulator_within_half_a_percent():
    problem = StudyProblem(StudySpec())  # the paper's random road, Tab. 5 bounds
    P = problem.parameter_vectors(random_designs(50, seed=7))
    scenario = problem.spec.scenarios[0]  # issue 10: a list of scenarios
    fast = BatchEvaluator(scenario.excitation(), scenario.run_time).evaluate(P).matrix(OBJECTIVES)
    accurate = np.array([
        [simulate(Parameters.from_array(row), scenario.excitation(), scenario.run_time, rtol=1e-9,
                  weighted=False).objectives[k] for k in OBJECTIVES]
        for row in P])
    assert np.all(np.isfinite(fast))
    np.testing.assert_allclose(fast, accurate, rtol=5e-3)


@pytest.mark.parametrize("kind", ["step", "bump", "road_bump"])
def test_actuator_and_bump_cases_agree_too(kind):
    scenario = Scenario(kind=kind)
    params = scenario_parameters(scenario)
    accurate = simulate_design(scenario, weighted=False).objectives
    fast = BatchEvaluator(scenario.excitation(), scenario.run_time).evaluate([params]).F
    for k in OBJECTIVES:
        assert fast[k][0] == pytest.approx(accurate[k], rel=5e-3)


def test_weighted_f1_is_close_to_the_accurate_one():
    scenario = Scenario()
    params = scenario_parameters(scenario)
    accurate = simulate_design(scenario).objectives["f1w"]
    fast = BatchEvaluator(scenario.excitation(), scenario.run_time).evaluate([params], weighted=True).F["f1w"][0]
    assert fast == pytest.approx(accurate, rel=1e-2)  # sampled every 5 ms instead of 1 ms


@pytest.mark.parametrize("relax_slip", [False, True])
def test_vectorised_equilibria_match_the_root_finder(relax_slip):
    scenario = Scenario()
    evaluator = BatchEvaluator(scenario.excitation(), scenario.run_time)
    designs = [Parameters(m_s=m, K_s=k) for m, k in [(46, 10_000), (80, 20_000), (130, 12_000)]]
    found = equilibria(np.array([model.vector(d) for d in designs]), evaluator.table, relax_slip)
    p0 = model.vector(designs[0])
    for design, (z, gam, phi) in zip(designs, found):
        eq = model.equilibrium(design, lambda g: scenario.excitation().inputs(0.0, model.wheelbase(g, p0)), relax_slip)
        # the road is read from a 0.5 mm table
        assert (z, gam, phi) == pytest.approx((eq.z, eq.gamma, eq.phi), abs=1e-7)


@pytest.mark.parametrize("start", ["rest", "zero"])
def test_other_starts_agree_with_the_accurate_simulator(start):
    scenario = Scenario()
    params = scenario_parameters(scenario)
    accurate = simulate_design(scenario, weighted=False, start=start).objectives
    fast = BatchEvaluator(scenario.excitation(), scenario.run_time, start=start).evaluate([params]).F
    for k in OBJECTIVES:
        assert fast[k][0] == pytest.approx(accurate[k], rel=5e-3)


def test_lift_off_is_handled_on_the_step():
    """On the 5 cm step the front tyre leaves the ground: the fast path still agrees."""
    scenario = Scenario(kind="step")
    result = simulate_design(scenario, weighted=False)
    assert result.lift_off["front"] and result.lift_off["rear"]
    fast = BatchEvaluator(scenario.excitation(), scenario.run_time).evaluate([scenario_parameters(scenario)]).F
    assert fast["f1"][0] == pytest.approx(result.objectives["f1"], rel=5e-3)


def test_a_diverging_design_is_flagged_not_returned_as_numbers():
    """On an absurdly rough road (ISO class H, sigma ~ 1 m) the chair is thrown off: NaN and a flag."""
    wild = Scenario(road_class="H")
    calm = Scenario()
    params = scenario_parameters(calm)
    result = BatchEvaluator(wild.excitation(), wild.run_time).evaluate([params])
    assert result.diverged[0] and np.isnan(result.F["f1"][0])
    assert not BatchEvaluator(calm.excitation(), calm.run_time).evaluate([params]).diverged[0]


def test_results_do_not_depend_on_the_batch_they_are_in():
    scenario = Scenario()
    evaluator = BatchEvaluator(scenario.excitation(), scenario.run_time)
    P = StudyProblem(StudySpec()).parameter_vectors(random_designs(6))
    alone = np.concatenate([evaluator.evaluate(P[i:i + 1]).matrix(OBJECTIVES) for i in range(6)])
    together = evaluator.evaluate(P).matrix(OBJECTIVES)
    assert np.array_equal(alone, together)
