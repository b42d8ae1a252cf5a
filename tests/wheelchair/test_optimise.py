"""The NSGA-II runner on pymoo's own test problems, with the real pymoo."""

import base64
import json
import pickle
from pathlib import Path

import numpy as np
import pytest
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.problem import Problem
from pymoo.indicators.hv import HV
from pymoo.optimize import minimize
from pymoo.problems import get_problem
from pymoo.core.individual import Individual
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.termination.default import DefaultMultiObjectiveTermination

from wheelchair.optimise import OptimisationResult, Progress, ScaledProblem, optimise

ZDT1 = get_problem("zdt1")
SMALL = dict(pop_size=40, n_gen=60, seed=1)


def zdt1(X):
    return ZDT1.evaluate(X)


def run_zdt1(**kwargs):
    return optimise(zdt1, ZDT1.xl, ZDT1.xu, 2, **{**SMALL, **kwargs})


def two_parabolas(X):
    """Bi-objective toy with a known front: x on the segment from 0 to 1."""
    return np.column_stack([(X**2).sum(axis=1), ((X - 1) ** 2).sum(axis=1)])


def fragile(X):
    """two_parabolas failing (NaN, inf) where x0 > 0.5 or x1 > 0.5: infeasible designs, CV ties."""
    F = two_parabolas(X)
    F[X[:, 0] > 0.5, 0] = np.nan
    F[X[:, 1] > 0.5, 1] = np.inf
    return F


def coarse(X):
    """two_parabolas on X rounded to 0.1: equal objectives, crowding ties."""
    return two_parabolas(np.round(X, 1))


def test_same_seed_gives_identical_front():
    a, b = run_zdt1(), run_zdt1()
    assert np.array_equal(a.F, b.F) and np.array_equal(a.X, b.X)
    assert a.hypervolume == b.hypervolume
    assert not np.array_equal(a.F, run_zdt1(seed=2).F)


def test_result_counts_generations_and_evaluations():
    result = run_zdt1()
    assert isinstance(result, OptimisationResult)
    assert (result.n_gen, result.n_eval, result.stopped) == (60, 60 * 40, False)
    assert len(result.hypervolume) == 60
    assert result.X.shape[1] == ZDT1.n_var and result.F.shape == (len(result.X), 2)


def test_not_weaker_than_plain_nsga2_on_zdt1():
    ref_point = np.array([1.1, 1.1])
    plain = minimize(ZDT1, NSGA2(pop_size=40), ("n_gen", 60), seed=1)
    ours = run_zdt1(ref_point=ref_point)
    expected = HV(ref_point=ref_point)(plain.F)
    assert ours.hypervolume[-1] == pytest.approx(expected, rel=0.01)
    np.testing.assert_array_equal(ours.ref_point, ref_point)


def pymoos_own(function, xl, xu, n_obj, n_constr=0, *, pop_size, n_gen, seed, termination="n_gen", ftol=1e-4,
               crossover=None, mutation=None):
    """The front of pymoo's own NSGA2 (Individual objects) on the same scaled problem.

    Its `opt`: the feasible first front, or, with no feasible design, the least infeasible one.
    """
    problem = ScaledProblem(function, np.asarray(xl, float), np.asarray(xu, float), n_obj, n_constr)
    algorithm = NSGA2(pop_size=pop_size, crossover=SBX(**crossover or {}), mutation=PM(**mutation or {}))
    criterion = (("n_gen", n_gen) if termination == "n_gen" else
                 DefaultMultiObjectiveTermination(ftol=ftol, n_max_gen=n_gen, n_max_evals=None))
    res = minimize(problem, algorithm, criterion, seed=seed)
    opt = res.algorithm.opt
    front = opt[opt.get("feas")] if opt.get("feas").any() else opt
    X, F, G = front.get("X", "F", "G")
    return problem.to_physical(X), F, G[:, :n_constr], res.algorithm.n_gen - 1


def pymoo_function(problem):
    """A pymoo test problem as `optimise` calls it: X physical -> (F, G)."""
    def evaluate(X):
        out = problem.evaluate(X, return_values_of=["F", "G"], return_as_dictionary=True)
        return out["F"], out["G"]
    return evaluate


BNH, TNK = get_problem("bnh"), get_problem("tnk")


def notched(X):
    """two_parabolas whose front x0 = x1 = t loses 0.4 < t < 0.6: feasible iff |x0 + x1 - 1| >= 0.2."""
    return two_parabolas(X), (0.2 - np.abs(X.sum(axis=1) - 1))[:, None]


def fragile_notched(X):
    """notched failing where x0 > 0.8 (NaN in F) or x1 > 0.8 (NaN in G)."""
    F, G = notched(X)
    F[X[:, 0] > 0.8, 0] = np.nan
    G[X[:, 1] > 0.8, 0] = np.nan
    return F, G


def out_of_reach(X):
    """Nothing feasible in [0, 1]^2: x0 + x1 >= 3 and x0 <= -1; least infeasible at x = (0, 1)."""
    return two_parabolas(X), np.column_stack([3 - X.sum(axis=1), X[:, 0] + 1])


def two_sides(X):
    """Nothing feasible: x0 <= 0.2 and x0 >= 0.8. CV = 0.6 for every 0.2 <= x0 <= 0.8: ties."""
    return two_parabolas(X), np.column_stack([X[:, 0] - 0.2, 0.8 - X[:, 0]])


SAME_AS_PYMOO = {
    "zdt1": (zdt1, ZDT1.xl, ZDT1.xu, 0, dict(pop_size=40, n_gen=60, seed=1), {}, {}),
    "failures": (fragile, [0, 0], [1, 1], 0, dict(pop_size=20, n_gen=30, seed=2), {}, {}),
    "ties and duplicates": (coarse, [0, 0, 0], [1, 1, 1], 0, dict(pop_size=30, n_gen=40, seed=3),
                            dict(prob=0.5), dict(prob=0.2)),
    "odd population, operators": (zdt1, ZDT1.xl, ZDT1.xu, 0, dict(pop_size=25, n_gen=30, seed=7),
                                  dict(prob=0.8, eta=10), dict(prob=0.5, eta=30)),
    "tolerance, failures": (fragile, [0, 0], [1, 1], 0,
                            dict(pop_size=20, n_gen=300, seed=1, termination="tolerance", ftol=0.05), {}, {}),
    "bnh, two constraints": (pymoo_function(BNH), BNH.xl, BNH.xu, 2, dict(pop_size=40, n_gen=50, seed=4), {}, {}),
    "tnk, two constraints": (pymoo_function(TNK), TNK.xl, TNK.xu, 2, dict(pop_size=30, n_gen=60, seed=5),
                             dict(prob=0.8), {}),
    "notched, failures": (fragile_notched, [0, 0], [1, 1], 1, dict(pop_size=20, n_gen=40, seed=6), {}, {}),
    "tolerance, tnk": (pymoo_function(TNK), TNK.xl, TNK.xu, 2,
                       dict(pop_size=20, n_gen=400, seed=2, termination="tolerance", ftol=0.05), {}, {}),
    "nothing feasible": (out_of_reach, [0, 0], [1, 1], 2, dict(pop_size=20, n_gen=30, seed=1), {}, {}),
    "nothing feasible, CV ties": (two_sides, [0, 0], [1, 1], 2, dict(pop_size=20, n_gen=30, seed=1), {}, {}),
    "tolerance, nothing feasible": (out_of_reach, [0, 0], [1, 1], 2,
                                    dict(pop_size=20, n_gen=400, seed=3, termination="tolerance", ftol=0.05),
                                    {}, {}),
}


@pytest.mark.parametrize("case", SAME_AS_PYMOO)
def test_same_front_as_pymoos_own_nsga2(case):
    """ArrayNSGA2 repeats pymoo's NSGA2 bit for bit: same operators, same draws, same survivors."""
    function, xl, xu, n_constr, settings, crossover, mutation = SAME_AS_PYMOO[case]
    X, F, G, n_gen = pymoos_own(function, xl, xu, 2, n_constr, **settings, crossover=crossover, mutation=mutation)
    ours = optimise(function, xl, xu, 2, n_constr, **settings,
                    **{f"crossover_{k}": v for k, v in crossover.items()},
                    **{f"mutation_{k}": v for k, v in mutation.items()})
    assert ours.n_gen == n_gen and len(F) > 0
    if ours.feasible_found:
        assert np.array_equal(ours.F, F) and np.array_equal(ours.X, X) and np.array_equal(ours.G, G)
    else:  # pymoo's opt is one least infeasible design; the front holds those tied with it too
        assert np.array_equal(ours.F[:1], F) and np.array_equal(ours.X[:1], X) and np.array_equal(ours.G[:1], G)
        cv = np.maximum(ours.G, 0).sum(axis=1)
        assert np.all(cv == cv[0]) and (len(cv) > 1 or not case.endswith("ties"))


def test_a_run_creates_no_pymoo_individuals(monkeypatch):
    """The population lives in arrays: no per-design objects whose attributes cost ~10 ms a generation."""
    created = []
    original = Individual.__init__
    monkeypatch.setattr(Individual, "__init__", lambda self, *a, **k: created.append(1) or original(self, *a, **k))
    run_zdt1(n_gen=5, termination="tolerance")
    assert created == []
    pymoos_own(zdt1, ZDT1.xl, ZDT1.xu, 2, pop_size=40, n_gen=5, seed=1)
    assert len(created) >= 5 * 40  # the check sees pymoo's own individuals


@pytest.mark.parametrize("termination", ["n_gen", "tolerance"])
def test_a_run_with_failed_designs_resumes_exactly(termination):
    """Unranked (infeasible) designs and tie draws survive the checkpoint too."""
    states = []
    args = dict(pop_size=20, n_gen=40, seed=2, termination=termination, ftol=0.05)
    whole = optimise(fragile, [0, 0], [1, 1], 2, **args, checkpoint=states.append)
    resumed = optimise(fragile, [0, 0], [1, 1], 2, **args, resume=states[9])
    assert np.array_equal(resumed.F, whole.F) and resumed.hypervolume == whole.hypervolume
    assert (resumed.n_gen, resumed.n_eval) == (whole.n_gen, whole.n_eval)


@pytest.mark.parametrize("termination", ["n_gen", "tolerance"])
def test_resumed_run_ends_like_an_uninterrupted_one(termination):
    states = []
    first = run_zdt1(termination=termination, checkpoint=states.append,
                     should_stop=lambda: len(states) >= 25)
    assert first.stopped and first.n_gen == 25 and len(states) == 25
    reports = []
    resumed = run_zdt1(termination=termination, resume=states[-1], progress=reports.append)
    assert reports[0].generation == 26 and reports[0].elapsed >= 0
    whole = run_zdt1(termination=termination)
    assert np.array_equal(resumed.F, whole.F) and np.array_equal(resumed.X, whole.X)
    assert resumed.hypervolume == whole.hypervolume
    assert (resumed.n_gen, resumed.n_eval) == (whole.n_gen, whole.n_eval)
    np.testing.assert_array_equal(resumed.ref_point, whole.ref_point)


def test_tolerance_run_resumed_inside_its_sliding_window_stops_where_it_would_have():
    """The termination's windows are restored: a resume at any point stops at the same generation."""
    states = []
    args = dict(pop_size=20, n_gen=1000, seed=1, termination="tolerance", ftol=0.1)
    whole = optimise(two_parabolas, [0, 0], [1, 1], 2, **args, checkpoint=states.append)
    assert whole.n_gen < 1000 and len(states) == whole.n_gen
    for k in (1, 30, whole.n_gen - 3):
        resumed = optimise(two_parabolas, [0, 0], [1, 1], 2, **args, resume=states[k - 1])
        assert (resumed.n_gen, resumed.n_eval) == (whole.n_gen, whole.n_eval)
        assert np.array_equal(resumed.F, whole.F) and resumed.hypervolume == whole.hypervolume


@pytest.mark.parametrize("change", [dict(xu=ZDT1.xu + 1), dict(xl=ZDT1.xl[:-1], xu=ZDT1.xu[:-1]),
                                    dict(n_obj=3)])
def test_resume_rejects_a_checkpoint_of_another_problem(change):
    states = []
    run_zdt1(n_gen=2, checkpoint=states.append)
    problem = dict(xl=ZDT1.xl, xu=ZDT1.xu, n_obj=2) | change
    with pytest.raises(ValueError, match="other bounds, objectives or constraints"):
        optimise(zdt1, **problem, **SMALL, resume=states[-1])


def refuse_infinity(name):
    raise AssertionError(f"{name} is not JSON")


def test_checkpoint_is_strict_json_and_holds_the_chosen_operators():
    chosen = dict(crossover_prob=0.8, crossover_eta=10, mutation_prob=0.5, mutation_eta=30)
    states = []
    run_zdt1(n_gen=6, checkpoint=states.append, should_stop=lambda: len(states) >= 3, **chosen)
    assert len(states) == 3 and all(isinstance(s, bytes) for s in states)
    saved = json.loads(states[-1].decode("utf-8"), parse_constant=refuse_infinity)
    assert {k: saved["settings"][k] for k in chosen} == chosen
    # the stored operators win over the arguments of the resumed call
    resumed = run_zdt1(n_gen=6, resume=states[-1])
    assert np.array_equal(resumed.F, run_zdt1(n_gen=6, **chosen).F)
    assert not np.array_equal(resumed.F, run_zdt1(n_gen=6).F)


class Trap:
    """A pickle that creates a file when it is loaded: what a hostile checkpoint row could hold."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return Path.touch, (self.marker,)


def test_a_pickled_checkpoint_is_refused_and_runs_no_code(tmp_path):
    marker = tmp_path / "pickle-ran"
    payload = pickle.dumps(Trap(marker))
    with pytest.raises(ValueError, match="not a checkpoint of this optimiser"):
        run_zdt1(resume=payload)
    assert not marker.exists()
    pickle.loads(payload)  # the trap is live: unpickling it does create the file
    assert marker.exists()


def a_checkpoint():
    states = []
    run_zdt1(n_gen=3, checkpoint=states.append)
    return json.loads(states[-1])


def reshaped(array, rows):
    """An _Array of `rows` rows whose data matches its shape."""
    data = np.frombuffer(base64.b64decode(array["data"]), array["dtype"])
    data = data.reshape(array["shape"])[:rows]
    return array | {"shape": list(data.shape),
                    "data": base64.b64encode(data.tobytes()).decode()}


MALFORMED = {
    "not UTF-8": lambda c: b"\xff\xfe\x00",
    "empty": lambda c: b"",
    "a list": lambda c: b"[]",
    "version 1": lambda c: c | {"version": 1},
    "other format": lambda c: c | {"format": "pickle"},
    "missing field": lambda c: {k: v for k, v in c.items() if k != "random_state"},
    "extra field": lambda c: c | {"code": "__import__('os')"},
    "bad base64": lambda c: c | {"population": c["population"] | {"X": c["population"]["X"] | {"data": "@@"}}},
    "data not its shape": lambda c: c | {"population": c["population"] | {
        "X": c["population"]["X"] | {"shape": [3, 30]}}},
    "object dtype": lambda c: c | {"population": c["population"] | {"X": c["population"]["X"] | {"dtype": "|O"}}},
    "F of fewer rows": lambda c: c | {"population": c["population"] | {"F": reshaped(c["population"]["F"], 5)}},
    "hypervolumes": lambda c: c | {"hypervolume": c["hypervolume"][:1]},
    "other generator": lambda c: c | {"random_state": c["random_state"] | {"bit_generator": "MT19937"}},
    "generator out of range": lambda c: c | {"random_state": c["random_state"] | {"state": {"state": 2**129, "inc": 1}}},
    "other termination": lambda c: c | {"settings": c["settings"] | {"termination": "tolerance"}},
}


@pytest.mark.parametrize("name", MALFORMED)
def test_a_malformed_checkpoint_is_refused_with_a_clear_error(name):
    state = MALFORMED[name](a_checkpoint())
    state = state if isinstance(state, bytes) else json.dumps(state).encode()
    with pytest.raises(ValueError, match="checkpoint") as refused:
        run_zdt1(resume=state)
    assert "\n" not in str(refused.value)  # one line, fit for a CLI or a job's error column


def test_progress_once_per_generation():
    reports = []
    result = run_zdt1(n_gen=10, progress=reports.append)
    assert all(isinstance(p, Progress) for p in reports)
    assert [p.generation for p in reports] == list(range(1, 11))
    assert [p.n_eval for p in reports] == [40 * k for k in range(1, 11)]
    assert all(p.n_gen == 10 for p in reports) and reports[-1].eta == 0
    assert all(b.elapsed >= a.elapsed for a, b in zip(reports, reports[1:]))
    assert [p.hypervolume for p in reports] == result.hypervolume
    assert np.array_equal(reports[-1].F, result.F) and np.array_equal(reports[-1].X, result.X)


def test_should_stop_ends_the_run_with_what_it_has():
    calls = []
    result = run_zdt1(should_stop=lambda: calls.append(1) or len(calls) >= 5)
    assert result.stopped and result.n_gen == 5 and result.n_eval == 5 * 40
    assert len(result.F) > 0 and len(result.hypervolume) == 5


def test_evaluate_sees_the_whole_population_in_physical_units():
    xl, xu = np.array([10.0, -5.0]), np.array([20.0, 5.0])
    seen = []

    def evaluate(X):
        seen.append(X.copy())
        return two_parabolas((X - xl) / (xu - xl))

    result = optimise(evaluate, xl, xu, 2, pop_size=20, n_gen=5, seed=1)
    assert seen[0].shape == (20, 2)
    X = np.vstack(seen)
    assert np.all(X >= xl) and np.all(X <= xu) and np.ptp(X[:, 0]) > 5
    assert np.all((result.X >= xl) & (result.X <= xu))


def test_failed_designs_stay_out_of_the_front():
    result = optimise(fragile, [0, 0], [1, 1], 2, pop_size=20, n_gen=15, seed=1)
    assert len(result.F) > 0 and np.all(np.isfinite(result.F))
    assert np.all(result.X <= 0.5)
    assert np.all(np.isfinite(result.hypervolume))


def test_all_failed_designs_give_an_empty_front():
    result = optimise(lambda X: np.full((len(X), 2), np.nan), [0, 0], [1, 1], 2,
                      pop_size=10, n_gen=3, seed=1)
    assert result.F.shape == (0, 2) and result.X.shape == (0, 2)
    assert result.hypervolume == [0.0, 0.0, 0.0] and result.ref_point is None


def test_reference_point_comes_from_the_first_generation_and_stays():
    evaluated, states = [], []

    def evaluate(X):
        evaluated.append(zdt1(X))
        return evaluated[-1]

    result = optimise(evaluate, ZDT1.xl, ZDT1.xu, 2, **SMALL, checkpoint=states.append)
    expected = 1.1 * evaluated[0].max(axis=0) + 1e-9  # generation 1 = initial sample
    np.testing.assert_allclose(result.ref_point, expected)
    assert json.loads(states[0])["ref_point"] == result.ref_point.tolist()


class TwoParabolas(Problem):
    def __init__(self):
        super().__init__(n_var=2, n_obj=2, xl=0.0, xu=1.0)

    def _evaluate(self, X, out, *args, **kwargs):
        out["F"] = two_parabolas(X)


def test_tolerance_termination_stops_where_plain_pymoo_stops():
    termination = DefaultMultiObjectiveTermination(ftol=0.1, n_max_gen=1000, n_max_evals=None)
    plain = minimize(TwoParabolas(), NSGA2(pop_size=20), termination, seed=1)
    ours = optimise(two_parabolas, [0, 0], [1, 1], 2, pop_size=20, n_gen=1000, seed=1,
                    termination="tolerance", ftol=0.1)
    assert ours.n_gen < 1000 and not ours.stopped
    assert ours.n_gen == plain.algorithm.n_gen - 1  # pymoo counts one past the last
    assert np.array_equal(ours.F, plain.F)


def test_bad_arguments_are_rejected():
    with pytest.raises(ValueError):
        optimise(two_parabolas, [0, 0], [1, 1], 2, pop_size=10, n_gen=2, seed=1,
                 termination="forever")
    with pytest.raises(ValueError):
        optimise(two_parabolas, [0, 1], [1, 1], 2, pop_size=10, n_gen=2, seed=1)


def test_checkpoint_interval_thins_checkpoints_and_resume_stays_exact():
    """With a long interval only the first and the last generation are saved; resuming stays exact."""
    saved = []
    whole = run_zdt1(n_gen=12)
    thin = run_zdt1(n_gen=12, checkpoint=saved.append, checkpoint_interval=1e9)
    assert len(saved) == 2 and np.array_equal(thin.F, whole.F)
    resumed = run_zdt1(n_gen=12, resume=saved[0])
    assert np.array_equal(resumed.F, whole.F) and np.array_equal(resumed.X, whole.X)
