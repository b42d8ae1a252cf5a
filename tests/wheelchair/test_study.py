"""The wheelchair study: specification, evaluation, reproducibility, resume, outputs (issues 3 and 10)."""
import json

import numpy as np
import pytest
from pydantic import ValidationError

from wheelchair.front import Front, front_csv
from wheelchair.optimise import Cancel, Checkpointer, Reporter
from wheelchair.metrics import METRICS
from wheelchair import model
from wheelchair.parameters import INDEX, L0, USER_MASS, Parameters
from wheelchair.presets import DESIGNER_CHAIR, ENGINEERING, PAPER, PRESETS, RATTLE_SPACE
from wheelchair.scenarios import Scenario
from wheelchair.simulate import simulate_design
from wheelchair.study import DESIGN_VARIABLES, Constraint, Objective, StudyProblem, StudySpec, run_study, worst_scenarios

def front_of(result) -> dict:
    """The front's record as JSON data."""
    return Front.of_study(result).model_dump(mode="json")


SMALL = dict(variables={"m_s": (46, 80), "K_s": (10_000, 20_000), "N_s": (1_000, 2_500)},
             scenarios=[Scenario(duration=1.0)], pop_size=16, n_gen=6, seed=4)


def test_defaults_are_the_paper_study():
    spec = StudySpec()
    assert spec.pop_size == 250 and spec.n_gen == 400 and spec.seed == 1 and spec.objective_names == ["f1", "f2", "f3"]
    assert [o.aggregate for o in spec.objectives] == ["mean"] * 3 and spec.constraints == []
    assert spec.scenarios == [Scenario(kind="random", duration=5.0)] and not spec.user_mass
    assert spec.variables == {k: (lb, ub) for k, (_, lb, ub) in DESIGN_VARIABLES.items()}
    assert spec.variables["K_s"] == (10_000.0, 20_000.0)
    assert PRESETS["paper"] == PAPER == spec


@pytest.mark.parametrize("change, loc", [
    (dict(variables={"K_s": (2e4, 1e4)}), ("variables", "K_s")),
    (dict(variables={"K_s": (0.0, 1e4)}), ("variables", "K_s")),
    (dict(variables={"x": (0, 1)}), ("variables", "x", "[key]")),
    (dict(variables={"K_s": (float("nan"), 1e4)}), ("variables", "K_s", 0)),
    (dict(variables={}), ("variables",)),
    (dict(objectives=("f1",)), ("objectives",)),
    (dict(objectives=("f1", "f1w")), ("objectives",)),
    (dict(objectives=("f1", "f9")), ("objectives", 1)),  # a text form is refused at its place
    (dict(objectives=("f1", "f2:median")), ("objectives", 1)),
    (dict(objectives=("f1", {"metric": "f9"})), ("objectives", 1, "metric")),  # an object at its field
    (dict(objectives=("f2d:max", "f2d:mean")), ("objectives",)),
    (dict(constraints=["liftoff_f<0.02"]), ("constraints", 0)),
    (dict(constraints=["liftoff_f:max<=inf"]), ("constraints", 0, "limit")),
    (dict(constraints=[{"metric": "lift", "limit": 1}]), ("constraints", 0, "metric")),
    (dict(constraints=[{"metric": "sag", "op": "==", "limit": 1}]), ("constraints", 0, "op")),
    (dict(scenarios=[]), ("scenarios",)),
    (dict(scenarios=[{"name": "a"}, {"name": "b"}, {"name": "a"}]), ("scenarios", 2, "name")),
    (dict(scenarios=[{"name": ""}]), ("scenarios", 0, "name")),
    (dict(scenarios=[{"speed_kmh": 61}]), ("scenarios", 0, "speed_kmh")),
    (dict(scenario={"speed_kmh": 61}), ("scenario",)),  # the single scenario of before scenario sets (migration 0007)
    (dict(user_mass=True, scenarios=[{}, {"user_mass_kg": 70}]), ("user_mass",)),
    (dict(pop_size=2), ("pop_size",)),
    (dict(n_gen=0), ("n_gen",)),
    (dict(crossover_prob=1.5), ("crossover_prob",)),
    (dict(mutation_eta=-1.0), ("mutation_eta",)),
    (dict(termination="forever"), ("termination",)),
    (dict(ftol=float("inf")), ("ftol",)),
    (dict(ftol=1.0), ("ftol",)),  # the API's bound, now the science's (issue 9)
])
def test_invalid_specs_name_the_field(change, loc):
    with pytest.raises(ValidationError) as err:
        StudySpec(**change)
    assert err.value.errors()[0]["loc"] == loc


def test_spec_round_trips_through_json():
    spec = StudySpec(**SMALL, user_mass=True, crossover_prob=0.8)
    again = StudySpec.from_dict(json.loads(json.dumps(spec.to_dict())))
    assert again == spec
    for preset in PRESETS.values():
        assert StudySpec.from_dict(json.loads(json.dumps(preset.to_dict()))) == preset


def test_a_random_road_without_a_duration_runs_one_period():
    assert StudySpec.model_validate({"scenarios": [{"kind": "random"}]}).scenarios[0].run_time == pytest.approx(17.1647,
                                                                                                                 abs=1e-4)


def test_objectives_and_constraints_read_their_text_forms():
    assert Objective.model_validate("f2d:max") == Objective(metric="f2d", aggregate="max")
    assert str(Objective.model_validate("f1")) == "f1:mean"
    c = Constraint.model_validate(" liftoff_f : max <= 0.02 ")
    assert c == Constraint(metric="liftoff_f", aggregate="max", op="<=", limit=0.02) and str(c) == "liftoff_f:max<=0.02"
    assert Constraint.model_validate("sag>=-0.03") == Constraint(metric="sag", op=">=", limit=-0.03)  # max by default
    # G <= 0 is satisfied: aggregate - limit for <=, limit - aggregate for >=
    assert c.value(0.05) == pytest.approx(0.03) and c.value(0.01) == pytest.approx(-0.01)
    at_least = Constraint(metric="f1", op=">=", limit=1.0)
    assert at_least.value(0.5) == 0.5 and at_least.value(2.0) == -1.0


def test_scenario_names_are_their_own_or_made_from_kind_and_load():
    spec = StudySpec(scenarios=[{}, {"user_mass_kg": 95.5}, {"kind": "curb", "curb_height": 0.1}, {"road_seed": 3},
                                {"name": "paper road #2", "road_seed": 4}, {"road_class": "C"}, {"road_class": "D"}])
    assert spec.scenario_names == ["paper road", "paper road, 95.5 kg", "curb 10 cm", "paper road #3", "paper road #2",
                                   "class C road", "class D road"]
    assert StudySpec(user_mass=True, scenarios=[{}, {"kind": "step"}]).scenario_names == ["paper road, 80 kg",
                                                                                          "step, 80 kg"]
    assert ENGINEERING.scenario_names[:5] == ["class B, 4 km/h", "class C, 4 km/h", "class B, 10 km/h",
                                              "class C, 10 km/h", "curb 5 cm"]


def test_a_repeated_name_is_refused_naming_the_first_scenario_as_the_form_counts():
    with pytest.raises(ValidationError) as err:
        StudySpec(scenarios=[{"name": "a"}, {"name": "b"}, {"name": "a"}])
    assert err.value.errors()[0]["loc"] == ("scenarios", 2, "name")
    assert err.value.errors()[0]["msg"] == "scenario 1 has this name already: names must be unique"


def test_user_mass_rides_on_the_design_mass():
    X = np.array([[50.0, 15_000.0, 2_000.0], [60.0, 15_000.0, 2_000.0]])
    plain = StudyProblem(StudySpec(**SMALL)).parameter_rows(X)
    laden = StudyProblem(StudySpec(**SMALL, user_mass=True)).parameter_rows(X)
    assert plain.shape[:2] == (1, 2) and plain[0, 0, 0] == 50.0 and laden[0, 0, 0] == 50.0 + USER_MASS
    two = StudyProblem(StudySpec(**(SMALL | {"scenarios": [{"duration": 1.0}, {"duration": 1.0, "user_mass_kg": 95.5}]})))
    rows = two.parameter_rows(X)
    assert rows[:, :, INDEX["m_s"]].tolist() == [[50.0, 60.0], [145.5, 155.5]]
    assert np.array_equal(rows[0, :, INDEX["K_s"]], X[:, 1]) and np.array_equal(rows[1, :, INDEX["N_s"]], X[:, 2])
    assert np.array_equal(two.parameter_vectors(X), rows[0])  # a one-scenario study's rows
    F_plain, F_laden = StudyProblem(StudySpec(**SMALL))(X), StudyProblem(StudySpec(**SMALL, user_mass=True))(X)
    assert F_laden[0, 1] > 2 * F_plain[0, 1]  # tyre loads carry the user


def test_objectives_aggregate_the_scenarios_by_mean_and_max():
    """The oracle: each scenario evaluated on its own, as a one-scenario study."""
    X = np.array([[50.0, 15_000.0, 2_000.0], [70.0, 11_000.0, 1_200.0], [46.0, 19_000.0, 2_400.0]])
    cases = [{"duration": 1.0}, {"duration": 1.0, "user_mass_kg": 80.0}, {"duration": 1.0, "road_seed": 7}]
    alone = [StudyProblem(StudySpec(**(SMALL | {"scenarios": [case]})))(X) for case in cases]
    spec = StudySpec(**(SMALL | {"scenarios": cases, "objectives": ["f1:mean", "f2:max", "f3:mean"],
                                 "constraints": ["f1:max<=1.5", "f3:mean>=0.02"]}))
    F, G = StudyProblem(spec).evaluate(X)
    f1, f2, f3 = (np.array([a[:, j] for a in alone]) for j in range(3))
    assert np.allclose(F[:, 0], f1.mean(axis=0), rtol=1e-14) and np.array_equal(F[:, 1], f2.max(axis=0))
    assert np.allclose(F[:, 2], f3.mean(axis=0), rtol=1e-14)
    assert np.allclose(G[:, 0], f1.max(axis=0) - 1.5, rtol=1e-14)
    assert np.allclose(G[:, 1], 0.02 - f3.mean(axis=0), rtol=1e-14)
    assert f2.argmax(axis=0).tolist() == [1, 1, 1]  # the laden case carries the tyre loads


# The paper's compromise of issue 10, whose front tyre is off the road a fifth of the time on the paper road.
LIFTING = {"m_s": 46.0, "m_c": 0.90, "m_ft": 2.50, "m_rt": 5.00, "K_s": 19_993.0, "N_s": 1_000.0,
           "c_zf": 90_068.0, "c_zr": 90_005.0}


@pytest.mark.parametrize("scenarios, names, X", [
    ([{"duration": 5.0}, {"duration": 3.0, "user_mass_kg": 80, "road_seed": 3, "road_class": "D"},
      {"kind": "curb", "curb_height": 0.10}, {"kind": "step"}, {"kind": "bump"}],
     ["K_s", "N_s", "m_s"], [[10_000.0, 2_150.0, 60.0], [16_000.0, 1_200.0, 46.0]]),
    ([{"duration": 5.0}], list(LIFTING), [list(LIFTING.values())]),
])
def test_a_study_measures_each_design_in_each_scenario_as_the_accurate_simulator_does(scenarios, names, X):
    """Rows (scenario, design) with each scenario's load and road: every metric of the batched path (RK4 at
    Scenario.time_step) within 0.5 % of the accurate simulator run on that scenario alone (issue 10), f1..f3
    within 0.2 %. A lift-off fraction is also allowed 1e-4 of the run (0.5 ms on a 5 s road), since a small
    one can be far under 0.5 % of the run: the road's lightest design is off 0.6 % of a run, timed 0.7 % short."""
    spec = StudySpec(variables={name: DESIGN_VARIABLES[name][1:] for name in names}, scenarios=scenarios)
    X = np.array(X)
    values = StudyProblem(spec).every_metric(X)
    given = {name for name, v in values.items() if np.isfinite(v).all()}
    assert given == set(METRICS)
    for c, scenario in enumerate(spec.scenarios):
        for i, x in enumerate(X):
            accurate = simulate_design(scenario, overrides=dict(zip(spec.names, x))).metrics
            for name in given:
                rel = 2e-3 if name in ("f1", "f2", "f3") else 5e-3
                assert values[name][c, i] == pytest.approx(accurate[name], rel=rel, abs=1e-4 * (
                    name.startswith("liftoff"))), (scenario.label(), i, name)


# The paper preset at pop 20 x 5 generations gave these before scenario sets (issue 10): the same to 1e-12.
PAPER_SMALL_F = [[1.8474750954692667, 296.27258302616508, 0.021546993649627807],
                 [1.9837345927997834, 250.21670331137568, 0.022813780071474155],
                 [1.7651010777125382, 292.67189529976366, 0.021963992943971819]]


def test_the_paper_preset_gives_the_numbers_it_gave_before_scenario_sets():
    result = run_study(PAPER.model_copy(update={"pop_size": 20, "n_gen": 5}))
    assert result.run.F.shape == (15, 3)
    assert result.run.F[:3] == pytest.approx(np.array(PAPER_SMALL_F), rel=1e-12)


def test_the_engineering_preset_is_a_designers_study_of_the_pitch_model():
    spec = ENGINEERING
    assert spec.model == "pitch" and spec.parameters == DESIGNER_CHAIR
    assert set(spec.variables) == {"K_s", "N_s", "c_zf", "c_zr", "e", "f", "h"}  # no mass: ballast is no design
    low, high = spec.variables["c_zr"]
    assert high >= 2 * low and spec.variables["c_zf"] == spec.variables["c_zr"]  # solid to pneumatic tyres
    assert spec.objective_names == ["f1w", "f2d", "travel_rms"] and [o.aggregate for o in spec.objectives] == [
        "mean", "max", "max"]
    # the load-case matrix: empty and laden x walking pace and top speed x classes B and C, and a curb
    roads = [s for s in spec.scenarios if s.kind == "random"]
    assert sorted((s.user_mass_kg, s.speed_kmh, s.road_class) for s in roads) == sorted(
        (m, v, c) for m in (0.0, 80.0) for v in (4.0, 10.0) for c in "BC")
    assert [(s.curb_height, s.user_mass_kg) for s in spec.scenarios if s.kind == "curb"] == [(0.05, 0.0), (0.05, 80.0)]
    for road in roads:  # the band follows the speed: 0.5-20 Hz at 4 and at 10 km/h
        low_hz, high_hz = (omega * road.speed / (2 * np.pi) for omega in road.omega_band)
        assert (low_hz, high_hz) == pytest.approx((0.5, 20.0))
    assert [str(c).split("@")[0] for c in spec.constraints] == [
        "liftoff_f:max<=0.02", "liftoff_r:max<=0.02", f"travel_peak:max<={RATTLE_SPACE:g}", "static_pitch:max<=0.035"]
    assert spec.constraints[1].scenarios == [s.name for s in roads] and spec.constraints[2].scenarios is None
    assert "class C, 10 km/h" not in spec.constraints[0].scenarios  # the caster leaves it whatever the suspension
    assert StudySpec.from_dict(spec.to_dict()) == spec


def test_a_small_engineering_study_measures_every_metric_and_keeps_its_constraints():
    """The engineering preset on 5 s roads: a front of finite designs that keep each constraint where it
    applies."""
    scenarios = [s.model_copy(update={"duration": 5.0}) for s in ENGINEERING.scenarios]
    front = front_of(run_study(ENGINEERING.model_copy(update={"pop_size": 12, "n_gen": 3, "scenarios": scenarios})))
    assert len(front["F"]) > 0 and np.isfinite(front["F"]).all()
    for scenario in front["metrics"].values():
        assert set(scenario) == set(METRICS)
    feasible = np.array(front["feasible"])
    assert feasible.any()
    for c in ENGINEERING.constraints:
        names = c.scenarios or ENGINEERING.scenario_names
        worst = np.max([front["metrics"][name][c.metric] for name in names], axis=0)
        assert np.all(worst[feasible] <= c.limit), c


def test_constraints_are_honoured_by_the_feasible_designs():
    base = SMALL | {"pop_size": 20, "n_gen": 8, "objectives": ["f1", "f2"]}
    free = run_study(StudySpec(**base))
    limit = float(np.median(free.metrics["f3"][0]))  # a limit that half of the free front breaks
    assert (free.metrics["f3"][0] > limit).any()
    bound = run_study(StudySpec(**(base | {"constraints": [f"f3:max<={limit!r}", "f1:mean>=0.5"]})))
    front = front_of(bound)
    assert front["feasible_found"] and len(front["F"]) > 0 and all(front["feasible"])
    f3 = np.array(front["metrics"]["paper road"]["f3"])
    assert np.all(f3 <= limit) and np.allclose(np.array(front["G"])[:, 0], f3 - limit, rtol=1e-12)
    assert np.all(np.array(front["metrics"]["paper road"]["f1"]) >= 0.5)


def test_a_study_without_a_feasible_design_says_so():
    result = run_study(StudySpec(**(SMALL | {"constraints": ["f1<=0.001"]})))
    front = front_of(result)
    assert front["feasible_found"] is False and not any(front["feasible"])
    assert all(g[0] > 0 for g in front["G"])  # whatever the front returns is infeasible


def test_same_seed_same_front_and_the_front_is_non_dominated_inside_the_bounds():
    first, second = run_study(StudySpec(**SMALL)), run_study(StudySpec(**SMALL))
    assert np.array_equal(first.run.F, second.run.F) and np.array_equal(first.run.X, second.run.X)
    F, X = first.run.F, first.run.X
    lb, ub = StudySpec(**SMALL).bounds
    assert np.all((X >= lb) & (X <= ub))
    for i in range(len(F)):
        dominated = np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1)
        assert not dominated.any()
    other = run_study(StudySpec(**(SMALL | {"seed": 5})))
    assert not np.array_equal(other.run.F, F)


@pytest.mark.parametrize("constraints", [[], ["f3:max<=0.022"]])
def test_resumed_study_ends_with_the_uninterrupted_front(constraints):
    spec = StudySpec(**SMALL, constraints=constraints)
    whole = run_study(spec)
    saved = []
    stopped = run_study(spec, [Checkpointer(saved.append)], stop=Cancel(lambda: len(saved) >= 3))
    assert stopped.run.stopped and stopped.run.n_gen == 3
    resumed = run_study(spec, resume=saved[-1])
    assert np.array_equal(resumed.run.F, whole.run.F) and np.array_equal(resumed.run.X, whole.run.X)
    assert resumed.run.hypervolume == whole.run.hypervolume


def test_progress_reports_every_generation_with_hypervolume():
    reports = []
    run_study(StudySpec(**SMALL), [Reporter(reports.append)])
    assert [p.generation for p in reports] == list(range(1, 7))
    assert all(p.n_gen == 6 and p.hypervolume >= 0 for p in reports)
    assert [p.n_eval for p in reports] == [16 * g for g in range(1, 7)]
    hv = [p.hypervolume for p in reports]
    assert hv[-1] >= hv[0]  # elitism never loses ground against a fixed reference point


def test_result_dict_and_csv_describe_the_front():
    result = run_study(StudySpec(**SMALL, objectives=("f1w", "f2")))
    front = front_of(result)
    n = len(front["F"])
    assert front["variables"] == ["m_s", "K_s", "N_s"] and front["objectives"] == ["f1w", "f2"]
    assert front["aggregates"] == ["mean", "mean"] and front["constraints"] == [] and front["G"] == [[]] * n
    assert front["feasible"] == [True] * n and front["feasible_found"]
    assert [s["name"] for s in front["scenarios"]] == ["paper road"] and front["scenarios"][0]["run_time"] == 1.0
    assert set(front["metrics"]) == {"paper road"} and set(front["metrics"]["paper road"]) == set(METRICS)
    assert front["metrics"]["paper road"]["f1w"] == [f[0] for f in front["F"]]  # the front's own values
    assert front["metrics"]["paper road"]["f2"] == [f[1] for f in front["F"]]
    assert set(front["norms"]) == {"1", "2", "inf", "f1wf2"} and all(len(v) == n for v in front["norms"].values())
    best = front["compromise"]["index"]
    assert front["norms"]["2"][best] == min(front["norms"]["2"])
    assert set(front["best"]) == {"f1w", "f2"}
    assert front["best"]["f2"]["f"]["f2"] == min(f[1] for f in front["F"])
    assert [r["label"] for r in front["table"]["rows"]] == ["compromise", "best f1w", "best f2"]
    lines = front_csv(Front.of_study(result)).strip().splitlines()
    assert lines[0].startswith("index,m_s [kg],K_s [N/m],N_s [N s/m],f1w [m/s^2],f2 [N],feasible,")
    assert len(lines) == n + 2 and lines[-1].startswith("nominal,")  # the designs, then the nominal design
    json.dumps(front, allow_nan=False)  # JSON-ready, a metric not computed is null


def test_result_of_a_scenario_set_with_constraints():
    spec = StudySpec(**(SMALL | {"scenarios": [{"duration": 1.0}, {"duration": 1.0, "user_mass_kg": 80, "name": "laden"}],
                                 "objectives": ["f1:max", "f2:mean"], "constraints": ["f3:max<=0.05"]}))
    result = run_study(spec)
    front = front_of(result)
    n = len(front["F"])
    assert [s["name"] for s in front["scenarios"]] == ["paper road", "laden"]
    assert [s["mass_on_board_kg"] for s in front["scenarios"]] == [0.0, 80.0]
    assert front["constraints"] == [{"metric": "f3", "aggregate": "max", "op": "<=", "limit": 0.05}]
    per = {name: np.array(front["metrics"][name]["f1"]) for name in ("paper road", "laden")}
    assert np.allclose([f[0] for f in front["F"]], np.maximum(per["paper road"], per["laden"]), rtol=1e-14)
    assert len(front["G"]) == n and all(len(g) == 1 for g in front["G"])
    header = front_csv(Front.of_study(result)).splitlines()[0]
    assert header.startswith("index,m_s [kg],K_s [N/m],N_s [N s/m],f1 [m/s^2],f2 [N],G f3:max<=0.05 [m],feasible,")


# --------------------------------------------------------------------------- per-scenario constraints (issue 19)
def test_a_constraint_holds_only_in_the_scenarios_it_names():
    road, curb = {"kind": "random", "duration": 2.0, "name": "road"}, {"kind": "curb", "curb_height": 0.1, "name": "curb"}
    everywhere = StudySpec(scenarios=[road, curb], objectives=["f1w", "f2d"], pop_size=4, n_gen=1,
                           constraints=["travel_peak<=0.001"])
    only_road = everywhere.model_copy(update={"constraints": [Constraint.model_validate("travel_peak<=0.001@road")]})
    assert only_road.constraints[0].scenarios == ["road"] and str(only_road.constraints[0]) == "travel_peak:max<=0.001@road"
    X = np.array([[60.0, 2.0, 3.0, 8.0, 15_000.0, 2_000.0, 95_000.0, 95_000.0]])
    problem = StudyProblem(everywhere)
    values = problem.every_metric(X)
    _, G_all = StudyProblem(everywhere).evaluate(X)
    _, G_road = StudyProblem(only_road).evaluate(X)
    assert G_all[0, 0] == pytest.approx(values["travel_peak"][:, 0].max() - 0.001)
    assert G_road[0, 0] == pytest.approx(values["travel_peak"][0, 0] - 0.001)
    assert values["travel_peak"][1, 0] > values["travel_peak"][0, 0]  # the curb is the worse case...
    assert worst_scenarios(everywhere, values) == [["curb"]]  # ...and named as the violating one
    assert worst_scenarios(only_road, values) == [["road"]]


def test_a_constraint_naming_an_unknown_scenario_is_refused_at_its_field():
    with pytest.raises(ValidationError) as info:
        StudySpec(scenarios=[{"kind": "random", "name": "road"}], constraints=["liftoff_f<=0.02@rod"])
    error = info.value.errors()[0]
    assert error["loc"] == ("constraints", 0, "scenarios") and "'rod'" in error["msg"] and "'road'" in error["msg"]


def test_a_scenarios_overrides_set_its_rows_in_a_study_and_are_refused_at_their_field():
    X = np.array([[50.0, 15_000.0, 2_000.0]])
    stiff = {"duration": 1.0, "name": "stiff tyre", "overrides": {"c_zr": 2e5, "K_s": 1.0}}
    rows = StudyProblem(StudySpec(**(SMALL | {"scenarios": [{"duration": 1.0}, stiff]}))).parameter_rows(X)
    assert rows[1, 0, INDEX["c_zr"]] == 2e5 and rows[0, 0, INDEX["c_zr"]] != 2e5
    assert rows[1, 0, INDEX["K_s"]] == 15_000.0  # a design variable takes precedence over the scenario's value
    with pytest.raises(ValidationError) as err:
        StudySpec(**(SMALL | {"scenarios": [{"duration": 1.0}, {"duration": 1.0, "overrides": {"c_zr": 0.0}}]}))
    assert err.value.errors()[0]["loc"] == ("scenarios", 1, "overrides", "c_zr")


def test_a_studys_fixed_parameters_set_every_scenario_below_its_overrides_and_the_variables():
    X = np.array([[50.0, 15_000.0, 2_000.0]])
    scenarios = [{"duration": 1.0}, {"duration": 1.0, "name": "soft", "overrides": {"c_zf": 80_000.0}}]
    spec = StudySpec(**(SMALL | {"scenarios": scenarios, "parameters": {"c_zf": 150_000.0, "theta_c": 0.013}}))
    rows = StudyProblem(spec).parameter_rows(X)
    assert rows[:, 0, INDEX["theta_c"]].tolist() == [0.013, 0.013]
    assert rows[:, 0, INDEX["c_zf"]].tolist() == [150_000.0, 80_000.0]  # the scenario's override wins
    assert StudySpec.from_dict(spec.to_dict()) == spec and "parameters" not in StudySpec(**SMALL).to_dict()


@pytest.mark.parametrize("change, loc", [
    ({"parameters": {"K_s": 12_000.0}}, ("parameters", "K_s")),  # also a design variable
    ({"parameters": {"c_zf": -1.0}}, ("parameters", "c_zf")),
    ({"parameters": {"k_s": 0.3}}, ("parameters", "k_s")),  # the paper model has no pitch inertia
    ({"parameters": {"d_zr": 100.0}}, ("parameters", "d_zr")),  # nor tyre damping in its kernel
    ({"parameters": {"no_such": 1.0}}, ("parameters", "no_such", "[key]")),
])
def test_bad_fixed_parameters_are_refused_at_their_field(change, loc):
    with pytest.raises(ValidationError) as err:
        StudySpec(**(SMALL | change))
    assert err.value.errors()[0]["loc"] == loc


@pytest.mark.parametrize("model_name", ["paper", "pitch"])
def test_moving_the_springs_mounts_gives_each_design_its_own_l0_as_the_accurate_simulator_does(model_name):
    """e, f and h set the motion ratio, and l_0 follows them (MODEL.md §3): the study's rows carry each design's
    own l_0, and its metrics agree with the accurate simulator run on that design (the agreement test's 0.5 %)."""
    scenario = {"duration": 2.0, "user_mass_kg": 80.0}
    spec = StudySpec(variables={"e": (0.15, 0.3), "f": (0.05, 0.25), "h": (0.0, 0.15)}, scenarios=[scenario],
                     model=model_name, objectives=["f1w", "travel_rms"], parameters={"K_s": 20_000.0})
    X = np.array([[0.18, 0.2, 0.03], [0.29, 0.06, 0.14]])
    problem = StudyProblem(spec)
    rows = problem.parameter_rows(X)
    for i, x in enumerate(X):
        chair = Parameters(K_s=20_000.0, **dict(zip(spec.names, x)))
        assert rows[0, i, L0] == model.design_spring_length(chair) != model.PAPER_L0
    values = problem.every_metric(X)
    for i, x in enumerate(X):
        accurate = simulate_design(spec.scenarios[0], {"K_s": 20_000.0, **dict(zip(spec.names, x))},
                                   model_name=model_name).metrics
        for name in ("f1w", "travel_rms", "sag", "f2d"):
            assert values[name][0, i] == pytest.approx(accurate[name], rel=5e-3), (i, name)
