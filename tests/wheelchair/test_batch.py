"""The batched RK4 evaluator against the accurate scipy simulator (issue 3) and its rows (issue 12)."""
import subprocess
import sys

import numpy as np
import pytest

from wheelchair import model
from wheelchair.batch import (
    DEFAULT_DT,
    LANES,
    BatchEvaluator,
    InputTable,
    TableSet,
    simulate_rows,
    start_states,
)
from wheelchair.objectives import _wk_sos, weighted_rms
from wheelchair.parameters import Parameters
from wheelchair.scenarios import Scenario
from wheelchair.simulate import initial_state, scenario_parameters, simulate, simulate_design
from wheelchair.study import DESIGN_VARIABLES, StudyProblem, StudySpec

OBJECTIVES = ("f1", "f2", "f3")


def random_designs(n: int, seed: int = 0) -> np.ndarray:
    """n rows of the eight design variables, uniform inside the paper's bounds."""
    low, high = np.array([b[1:] for b in DESIGN_VARIABLES.values()]).T
    return np.random.default_rng(seed).uniform(low, high, (n, len(low)))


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
    assert fast == pytest.approx(accurate, rel=3e-3)  # sampled every 2.5 ms instead of 1 ms


def kernel_start(scenario: Scenario, designs, start: str = "equilibrium") -> np.ndarray:
    """The kernel's start states (n, 6) of designs on a scenario, on the input table BatchEvaluator reads."""
    table = BatchEvaluator(scenario.excitation(), scenario.run_time).cases.groups[0].inputs[0]
    return start_states(np.array([model.vector(d) for d in designs]), [table], start)


def accurate_start(scenario: Scenario, design, start: str = "equilibrium") -> np.ndarray:
    """The accurate simulator's start (z, gamma, phi) of a design on a scenario."""
    return initial_state(design, scenario.excitation(), start)[0][[0, 1, 3]]


DESIGNS = [Parameters(m_s=m, K_s=k) for m, k in [(46, 10_000), (80, 20_000), (130, 12_000)]]


@pytest.mark.parametrize("start", ["equilibrium", "rest"])
def test_both_simulators_start_from_one_solver(start):
    """model.equilibria for both: the same bits where the kernel's table is exact (the rig at t = 0, or the
    road itself given), within the 0.5 mm table's reading of the road otherwise; a row's start its own."""
    bump, road = Scenario(kind="bump"), Scenario()
    rig = kernel_start(bump, DESIGNS, start)
    on_table = kernel_start(road, DESIGNS, start)
    on_road = start_states(np.array([model.vector(d) for d in DESIGNS]), [road.excitation()], start)
    for k, design in enumerate(DESIGNS):
        assert np.array_equal(rig[k, :3], accurate_start(bump, design, start)) and not rig[k, 3:].any()
        assert np.array_equal(on_road[k, :3], accurate_start(road, design, start))
        assert on_table[k, :3] == pytest.approx(on_road[k, :3], abs=1e-7)
        assert np.array_equal(kernel_start(road, [design], start)[0], on_table[k])
    assert (on_table[:, 2] != 0).all() == (start == "rest")


@pytest.mark.parametrize("seed", [0, 9])
def test_the_laden_chair_rests_on_class_d_seeds_0_and_9_in_both_simulators(seed):
    """Issue 19: scipy's hybr, the accurate simulator's solver then, stepped to a pose with both tyres off
    the road, where the residual is flat, and refused these ("no static equilibrium") where the kernel's
    Newton found one. One solver now, its steps cut to keep the chair on its wheels."""
    scenario = Scenario(road_class="D", road_seed=seed, user_mass_kg=80, duration=0.5)
    params = scenario_parameters(scenario)
    accurate = simulate_design(scenario, weighted=False)
    eq = accurate.equilibrium
    assert eq["F_zf"] + eq["F_zr"] == pytest.approx(params.total_mass * params.g, rel=1e-12)
    # the kernel's loads before this change (its Newton on the table), to 0.01 N
    assert (eq["F_zf"], eq["F_zr"]) == pytest.approx({0: (1215.68, 196.96), 9: (1183.09, 229.56)}[seed], abs=0.01)
    # a start state: the 0.5 mm table moves it by 5e-10 m, 1.4e-8 rad here, 5e-5 N
    assert kernel_start(scenario, [params])[0, :3] == pytest.approx([eq["z"], eq["gamma"], eq["phi"]], abs=1e-7)
    fast = BatchEvaluator(scenario.excitation(), scenario.run_time).evaluate([params]).F
    assert fast["f1"][0] == pytest.approx(accurate.objectives["f1"], rel=5e-3)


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


# --------------------------------------------------------------------------- rows: design x scenario pairs in one call
MIXED = [Scenario(duration=5.0), Scenario(kind="step"), Scenario(kind="bump"), Scenario(kind="road_bump"),
         Scenario(duration=2.0), Scenario(road_seed=3, speed_kmh=5.0, duration=5.0)]


def _rows(scenarios, P):
    """Every design on every scenario, scenario-major, as simulate_rows takes them."""
    tables = [InputTable.build(s.excitation(), s.run_time) for s in scenarios]
    table_set = TableSet.pack(tables)
    index = np.repeat(np.arange(len(scenarios)), len(P))
    rows = np.tile(P, (len(scenarios), 1))
    steps = np.array([int(round(s.run_time / DEFAULT_DT)) for s in scenarios])[index]
    return table_set, rows, start_states(rows, tables, row_case=index), index, steps


def test_rows_of_different_roads_rigs_and_durations_in_one_call_equal_separate_calls():
    """18 rows (not a multiple of LANES): blocks mix tables, lengths and lift-off; no row feels its neighbours."""
    P = StudyProblem(StudySpec()).parameter_vectors(random_designs(3, seed=2))
    tables, rows, X0, index, steps = _rows(MIXED, P)
    assert len(rows) % LANES and len(set(steps)) == 3
    run = simulate_rows(tables, rows, X0, index, steps, sos=_wk_sos(DEFAULT_DT / 2), samples=True)
    assert run.ok.all()
    for k, scenario in enumerate(MIXED):
        alone = BatchEvaluator(scenario.excitation(), scenario.run_time).evaluate(P, weighted=True).F
        mine = index == k
        F = run.means[mine]
        assert np.array_equal(np.sqrt(F[:, 0]), alone["f1"]) and np.array_equal(np.sqrt(F[:, 3]), alone["f3"])
        assert np.array_equal(np.sqrt(run.filtered[mine, 0]), alone["f1w"])
        # the filter in the kernel is scipy's, on each row's own samples
        trace = run.samples[:2 * steps[mine][0], mine].T
        np.testing.assert_allclose(run.filtered[mine, 0], weighted_rms(trace, DEFAULT_DT / 2, axis=1) ** 2, rtol=1e-9)


def test_a_row_of_its_own_duration_agrees_with_the_accurate_simulator():
    scenario = Scenario(duration=2.0)
    params = scenario_parameters(scenario)
    tables, rows, X0, index, steps = _rows([Scenario(), scenario], model.vector(params)[None])
    means = simulate_rows(tables, rows, X0, index, steps).means
    accurate = simulate_design(scenario, weighted=False).objectives
    assert np.sqrt(means[1, 0]) == pytest.approx(accurate["f1"], rel=5e-3)
    assert np.sqrt(means[1, 3]) == pytest.approx(accurate["f3"], rel=5e-3)


def test_a_diverging_row_and_a_row_without_a_start_leave_their_block_untouched():
    calm, wild = Scenario(), Scenario(road_class="H")
    P = StudyProblem(StudySpec()).parameter_vectors(random_designs(LANES - 1, seed=4))
    tables, rows, X0, index, steps = _rows([calm, wild], P[:1])
    calm_table = [InputTable.build(calm.excitation(), calm.run_time)]
    rows, X0 = np.vstack([rows, P]), np.vstack([X0, start_states(P, calm_table)])
    index, steps = np.append(index, np.zeros(len(P), int)), np.append(steps, np.full(len(P), steps[0]))
    X0[-1] = np.nan  # no equilibrium found
    run = simulate_rows(tables, rows, X0, index, steps)
    assert list(run.ok) == [True, False] + [True] * (len(P) - 1) + [False]
    assert np.isnan(run.means[~run.ok]).all()
    alone = simulate_rows(tables, P[:-1], start_states(P[:-1], calm_table), 0, steps[0]).means
    assert np.array_equal(run.means[2:-1], alone)


def test_rows_are_checked():
    tables, rows, X0, index, steps = _rows([Scenario()], np.tile(model.vector(Parameters()), (2, 1)))
    with pytest.raises(ValueError, match="table"):
        simulate_rows(tables, rows, X0, 1, steps)
    with pytest.raises(ValueError, match="X0"):
        simulate_rows(tables, rows, X0[:1], index, steps)


WARMED = """
from wheelchair import batch, compiled
kernels = [batch.kernel(model, precision) for model in ("paper", "pitch") for precision in ("double", "single")]
solvers = [getattr(compiled, name) for name in ("rest_residuals", "pitch_rest_residuals", "pitch_wheelbases",
                                                "newton_steps", "newton_probes", "newton_advance", "table_heights")]
assert not any(f.signatures for f in kernels + solvers) and len(kernels) == 4
assert batch.warm_up() > 0
print(all(f.signatures for f in kernels + solvers))
"""


def test_warm_up_leaves_both_models_kernels_and_solvers_compiled():
    """So that a worker's first generation compiles nothing, of a paper or a pitch study in either precision (a
    fresh process)."""
    done = subprocess.run([sys.executable, "-c", WARMED], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0 and done.stdout.strip() == "True", done.stdout + done.stderr
