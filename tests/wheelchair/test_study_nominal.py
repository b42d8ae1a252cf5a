"""The nominal design a study stores beside its front, and the decision support chosen among feasible designs."""

import numpy as np
import pytest

from wheelchair.front import Front
from wheelchair.optimise import OptimisationResult
from wheelchair.parameters import Parameters
from wheelchair.simulate import simulate_design
from wheelchair.study import StudyResult, StudySpec, nominal_design, run_study

TWO_CASES = StudySpec(variables={"K_s": (10_000, 20_000), "N_s": (1_000, 2_500)}, objectives=["f1", "f2:max"],
                      constraints=["f1:max<=1.9"], pop_size=8, n_gen=2,
                      scenarios=[{"duration": 2.0}, {"duration": 2.0, "user_mass_kg": 80, "name": "laden"}])


def test_the_nominal_design_is_the_papers_chair_measured_as_the_accurate_simulator_does():
    """Oracle: the accurate simulator (scipy) run on each scenario with the paper's chair, no override."""
    nominal = Front.of_study(run_study(TWO_CASES)).model_dump(mode="json")["nominal"]
    chair = Parameters()
    assert nominal["X"] == [chair.K_s, chair.N_s] == nominal_design(TWO_CASES).tolist()
    per_case = {}
    for scenario, name in zip(TWO_CASES.scenarios, TWO_CASES.scenario_names):
        accurate = simulate_design(scenario).metrics
        per_case[name] = accurate
        for metric in ("f1", "f2", "f3", "f1w"):
            assert nominal["metrics"][name][metric] == pytest.approx(accurate[metric], rel=1e-2), (name, metric)
    f1 = [per_case[n]["f1"] for n in TWO_CASES.scenario_names]
    f2 = [per_case[n]["f2"] for n in TWO_CASES.scenario_names]
    assert nominal["F"] == pytest.approx([np.mean(f1), np.max(f2)], rel=1e-2)  # f1 by mean, f2 by max
    assert nominal["G"] == pytest.approx([max(f1) - 1.9], rel=1e-2, abs=1e-3)
    assert nominal["feasible"] is (max(f1) <= 1.9)


def _result(F, feasible):
    F = np.asarray(F, dtype=float)
    G = np.where(np.asarray(feasible)[:, None], -1.0, 1.0)
    run = OptimisationResult(X=np.tile([15_000.0, 1_500.0], (len(F), 1)), F=F, G=G,
                             feasible=np.asarray(feasible), n_gen=1, n_eval=len(F))
    metrics = {name: np.vstack([F[:, j]] * len(TWO_CASES.scenarios)) for j, name in enumerate(("f1", "f2"))}
    return StudyResult(TWO_CASES, run, metrics, G)


def test_compromise_and_best_are_chosen_among_the_feasible_designs():
    """Design 0 is best in both objectives and would be the compromise, but it is infeasible."""
    front = Front.of_study(_result([[1.0, 100.0], [2.0, 300.0], [3.0, 200.0], [2.5, 250.0]], [False, True, True, True])).model_dump(mode="json")
    assert front["compromise"]["index"] in (1, 2, 3) and front["compromise"]["index"] != 0
    assert front["best"]["f1"]["index"] == 1 and front["best"]["f2"]["index"] == 2
    assert [row["index"] for row in front["table"]["rows"]][1:] == [1, 2]
    # with no feasible design, the least infeasible ones the front holds are used, as before
    none = Front.of_study(_result([[1.0, 100.0], [2.0, 300.0]], [False, False])).model_dump(mode="json")
    assert none["best"]["f1"]["index"] == 0 and none["feasible_found"] is False


def test_in_each_scenario_the_nominal_design_is_that_scenarios_own_paper_chair():
    """The actuator bump's paper chair has m_s 130 kg, the step's 50 kg: each is measured as `simulate` runs it."""
    spec = StudySpec(variables={"m_s": (46, 200), "K_s": (10_000, 20_000)}, objectives=["f1", "f2"], pop_size=4,
                     n_gen=1, scenarios=[{"kind": "bump", "duration": 1.0}, {"kind": "step", "duration": 1.0}])
    nominal = Front.of_study(run_study(spec)).model_dump(mode="json")["nominal"]
    assert nominal["X"] == [130.0, Parameters().K_s]
    for scenario, name in zip(spec.scenarios, spec.scenario_names):
        accurate = simulate_design(scenario).metrics
        for metric in ("f1", "f2", "f3"):
            assert nominal["metrics"][name][metric] == pytest.approx(accurate[metric], rel=1e-2), (name, metric)
