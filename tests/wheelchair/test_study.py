"""The wheelchair study: specification, evaluation, reproducibility, resume, outputs (issue 3)."""
import json

import numpy as np
import pytest
from pydantic import ValidationError

from wheelchair.parameters import USER_MASS
from wheelchair.scenarios import Scenario
from wheelchair.study import DESIGN_VARIABLES, StudyProblem, StudySpec, run_study

SMALL = dict(variables={"m_s": (46, 80), "K_s": (10_000, 20_000), "N_s": (1_000, 2_500)},
             scenario=Scenario(duration=1.0), pop_size=16, n_gen=6, seed=4)


def test_defaults_are_the_paper_study():
    spec = StudySpec()
    assert spec.pop_size == 250 and spec.n_gen == 400 and spec.objectives == ("f1", "f2", "f3")
    assert spec.variables == {k: (lb, ub) for k, (_, lb, ub) in DESIGN_VARIABLES.items()}
    assert spec.variables["K_s"] == (10_000.0, 20_000.0)


@pytest.mark.parametrize("change, loc", [
    (dict(variables={"K_s": (2e4, 1e4)}), ("variables", "K_s")),
    (dict(variables={"K_s": (0.0, 1e4)}), ("variables", "K_s")),
    (dict(variables={"x": (0, 1)}), ("variables", "x", "[key]")),
    (dict(variables={"K_s": (float("nan"), 1e4)}), ("variables", "K_s", 0)),
    (dict(variables={}), ("variables",)),
    (dict(objectives=("f1",)), ("objectives",)),
    (dict(objectives=("f1", "f1w")), ("objectives",)),
    (dict(objectives=("f1", "f9")), ("objectives", 1)),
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


def test_user_mass_rides_on_the_design_mass():
    X = np.array([[50.0, 15_000.0, 2_000.0]])
    plain = StudyProblem(StudySpec(**SMALL)).parameter_vectors(X)
    laden = StudyProblem(StudySpec(**SMALL, user_mass=True)).parameter_vectors(X)
    assert plain[0, 0] == 50.0 and laden[0, 0] == 50.0 + USER_MASS
    F_plain, F_laden = StudyProblem(StudySpec(**SMALL))(X), StudyProblem(StudySpec(**SMALL, user_mass=True))(X)
    assert F_laden[0, 1] > 2 * F_plain[0, 1]  # tyre loads carry the user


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


def test_resumed_study_ends_with_the_uninterrupted_front():
    spec = StudySpec(**SMALL)
    whole = run_study(spec)
    saved = []
    stopped = run_study(spec, checkpoint=saved.append, should_stop=lambda: len(saved) >= 3)
    assert stopped.run.stopped and stopped.run.n_gen == 3
    resumed = run_study(spec, resume=saved[-1])
    assert np.array_equal(resumed.run.F, whole.run.F) and np.array_equal(resumed.run.X, whole.run.X)
    assert resumed.run.hypervolume == whole.run.hypervolume


def test_progress_reports_every_generation_with_hypervolume():
    reports = []
    run_study(StudySpec(**SMALL), progress=reports.append)
    assert [p.generation for p in reports] == list(range(1, 7))
    assert all(p.n_gen == 6 and p.hypervolume >= 0 for p in reports)
    assert [p.n_eval for p in reports] == [16 * g for g in range(1, 7)]
    hv = [p.hypervolume for p in reports]
    assert hv[-1] >= hv[0]  # elitism never loses ground against a fixed reference point


def test_result_dict_and_csv_describe_the_front():
    result = run_study(StudySpec(**SMALL, objectives=("f1w", "f2")))
    front = result.to_dict()
    n = len(front["F"])
    assert front["variables"] == ["m_s", "K_s", "N_s"] and front["objectives"] == ["f1w", "f2"]
    assert set(front["norms"]) == {"1", "2", "inf", "f1wf2"} and all(len(v) == n for v in front["norms"].values())
    best = front["compromise"]["index"]
    assert front["norms"]["2"][best] == min(front["norms"]["2"])
    assert set(front["best"]) == {"f1w", "f2"}
    assert front["best"]["f2"]["f"]["f2"] == min(f[1] for f in front["F"])
    assert [r["label"] for r in front["table"]["rows"]] == ["compromise", "best f1w", "best f2"]
    lines = result.to_csv().strip().splitlines()
    assert lines[0] == "m_s,K_s,N_s,f1w,f2" and len(lines) == n + 1
    json.dumps(front)  # JSON-ready
