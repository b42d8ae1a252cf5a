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

from wheelchair.checkpoint import CheckpointError
from wheelchair.ga import GASettings
from wheelchair.nsga2 import PYMOO_VERSION
from wheelchair.optimise import Cancel, Checkpointer, OptimisationResult, Progress, Reporter, ScaledProblem, optimise

ZDT1 = get_problem("zdt1")
SMALL = dict(pop_size=40, n_gen=60, seed=1)


def run_optimise(function, xl, xu, n_obj, n_constr=0, *, progress=None, checkpoint=None, checkpoint_interval=0.0,
                 should_stop=None, resume=None, ref_point=None, ftol=1e-4, **settings):
    """optimise on `function` over [xl, xu], with pymoo's seams: the problem, the settings (ftol 1e-4 unless
    given, as these tests were written for), a Checkpointer, then a Reporter, and a Cancel."""
    callbacks = ([Checkpointer(checkpoint, checkpoint_interval)] if checkpoint else []) + (
        [Reporter(progress)] if progress else [])
    return optimise(ScaledProblem(function, xl, xu, n_obj, n_constr), GASettings(**settings, ftol=ftol), callbacks,
                    stop=Cancel(should_stop) if should_stop else None, resume=resume, ref_point=ref_point)


def zdt1(X):
    return ZDT1.evaluate(X)


def run_zdt1(**kwargs):
    return run_optimise(zdt1, ZDT1.xl, ZDT1.xu, 2, **{**SMALL, **kwargs})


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
    """Nothing feasible in [0, 1]^2: x0 + x1 >= 3 and x0 <= -0.5; CV = 4 + x0 - x1, least at x = (0, 1)."""
    return two_parabolas(X), np.column_stack([3 - X.sum(axis=1), 2 * X[:, 0] + 1])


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
    ours = run_optimise(function, xl, xu, 2, n_constr, **settings,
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
    whole = run_optimise(fragile, [0, 0], [1, 1], 2, **args, checkpoint=states.append)
    resumed = run_optimise(fragile, [0, 0], [1, 1], 2, **args, resume=states[9])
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
    whole = run_optimise(two_parabolas, [0, 0], [1, 1], 2, **args, checkpoint=states.append)
    assert whole.n_gen < 1000 and len(states) == whole.n_gen
    for k in (1, 30, whole.n_gen - 3):
        resumed = run_optimise(two_parabolas, [0, 0], [1, 1], 2, **args, resume=states[k - 1])
        assert (resumed.n_gen, resumed.n_eval) == (whole.n_gen, whole.n_eval)
        assert np.array_equal(resumed.F, whole.F) and resumed.hypervolume == whole.hypervolume


@pytest.mark.parametrize("change", [dict(xu=ZDT1.xu + 1), dict(xl=ZDT1.xl[:-1], xu=ZDT1.xu[:-1]),
                                    dict(n_obj=3)])
def test_resume_rejects_a_checkpoint_of_another_problem(change):
    states = []
    run_zdt1(n_gen=2, checkpoint=states.append)
    problem = dict(xl=ZDT1.xl, xu=ZDT1.xu, n_obj=2) | change
    with pytest.raises(ValueError, match="other bounds, objectives or constraints"):
        run_optimise(zdt1, **problem, **SMALL, resume=states[-1])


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
    with pytest.raises(CheckpointError, match="not a checkpoint of this optimiser"):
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
    "G of other constraints": lambda c: c | {"n_constr": 2},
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

    result = run_optimise(evaluate, xl, xu, 2, pop_size=20, n_gen=5, seed=1)
    assert seen[0].shape == (20, 2)
    X = np.vstack(seen)
    assert np.all(X >= xl) and np.all(X <= xu) and np.ptp(X[:, 0]) > 5
    assert np.all((result.X >= xl) & (result.X <= xu))


def test_failed_designs_stay_out_of_the_front():
    result = run_optimise(fragile, [0, 0], [1, 1], 2, pop_size=20, n_gen=15, seed=1)
    assert len(result.F) > 0 and np.all(np.isfinite(result.F))
    assert np.all(result.X <= 0.5)
    assert np.all(np.isfinite(result.hypervolume))


def test_all_failed_designs_give_an_empty_front():
    result = run_optimise(lambda X: np.full((len(X), 2), np.nan), [0, 0], [1, 1], 2,
                      pop_size=10, n_gen=3, seed=1)
    assert result.F.shape == (0, 2) and result.X.shape == (0, 2)
    assert result.hypervolume == [0.0, 0.0, 0.0] and result.ref_point is None


def test_reference_point_comes_from_the_first_generation_and_stays():
    evaluated, states = [], []

    def evaluate(X):
        evaluated.append(zdt1(X))
        return evaluated[-1]

    result = run_optimise(evaluate, ZDT1.xl, ZDT1.xu, 2, **SMALL, checkpoint=states.append)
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
    ours = run_optimise(two_parabolas, [0, 0], [1, 1], 2, pop_size=20, n_gen=1000, seed=1,
                    termination="tolerance", ftol=0.1)
    assert ours.n_gen < 1000 and not ours.stopped
    assert ours.n_gen == plain.algorithm.n_gen - 1  # pymoo counts one past the last
    assert np.array_equal(ours.F, plain.F)


def test_bad_arguments_are_rejected():
    with pytest.raises(ValueError):
        run_optimise(two_parabolas, [0, 0], [1, 1], 2, pop_size=10, n_gen=2, seed=1,
                 termination="forever")
    with pytest.raises(ValueError):
        run_optimise(two_parabolas, [0, 1], [1, 1], 2, pop_size=10, n_gen=2, seed=1)


def test_checkpoint_interval_thins_checkpoints_and_resume_stays_exact():
    """With a long interval only the first and the last generation are saved; resuming stays exact."""
    saved = []
    whole = run_zdt1(n_gen=12)
    thin = run_zdt1(n_gen=12, checkpoint=saved.append, checkpoint_interval=1e9)
    assert len(saved) == 2 and np.array_equal(thin.F, whole.F)
    resumed = run_zdt1(n_gen=12, resume=saved[0])
    assert np.array_equal(resumed.F, whole.F) and np.array_equal(resumed.X, whole.X)


# --- constraints -------------------------------------------------------------------------------

def test_an_unconstrained_front_is_feasible_with_no_constraint_columns():
    result = run_zdt1(n_gen=5)
    assert result.G.shape == (len(result.F), 0) and result.feasible.all() and result.feasible_found
    # (F, G) with G of no column is the same as F alone
    tupled = run_optimise(lambda X: (zdt1(X), np.empty((len(X), 0))), ZDT1.xl, ZDT1.xu, 2, **SMALL | dict(n_gen=5))
    assert np.array_equal(tupled.F, result.F) and np.array_equal(tupled.X, result.X)


def distance_to(F, curve, scale):
    """Each row of F's distance to the nearest point of `curve`, objectives divided by `scale`."""
    return np.sqrt((((F[:, None, :] - curve[None]) / scale) ** 2).sum(axis=-1)).min(axis=1)


def bnh_front():
    """BNH's analytic Pareto front (Deb 2001): x1 = x2 = t in [0, 3], then x2 = 3, x1 = s in [3, 5]."""
    t, s = np.linspace(0, 3, 20_001), np.linspace(3, 5, 20_001)
    return np.vstack([np.column_stack([8 * t**2, 2 * (t - 5) ** 2]), np.column_stack([4 * s**2 + 36, (s - 5) ** 2 + 4])])


def test_bnh_front_is_feasible_and_approaches_the_analytic_front():
    result = run_optimise(pymoo_function(BNH), BNH.xl, BNH.xu, 2, 2, pop_size=60, n_gen=150, seed=1)
    x1, x2 = result.X.T
    # the constraints as published, not pymoo's scaled G
    assert np.all((x1 - 5) ** 2 + x2**2 <= 25) and np.all((x1 - 8) ** 2 + (x2 + 3) ** 2 >= 7.7)
    assert result.feasible.all() and np.all(result.G <= 0) and len(result.F) == 60
    f1, f2 = result.F.T
    t, s = np.sqrt(np.minimum(f1, 72) / 8), np.sqrt(np.maximum(f1 - 36, 36) / 4)
    assert np.all(f2 >= np.where(f1 <= 72, 2 * (t - 5) ** 2, (s - 5) ** 2 + 4) - 1e-9)  # nothing beats it
    assert distance_to(result.F, bnh_front(), [136, 50]).max() < 0.02  # 0.007 measured
    assert f1.min() < 0.5 and f1.max() > 130  # the front's whole length (f1 0 .. 136)


def tnk_c1(X):
    return X[:, 0] ** 2 + X[:, 1] ** 2 - 1 - 0.1 * np.cos(16 * np.arctan(X[:, 0] / X[:, 1]))


def test_tnk_front_is_feasible_and_lies_on_its_constraint_boundary():
    """TNK's front is the part of the boundary c1 = 0 that is not dominated (Tanaka 1995)."""
    result = run_optimise(pymoo_function(TNK), TNK.xl, TNK.xu, 2, 2, pop_size=60, n_gen=150, seed=1)
    X = result.X
    assert np.all(tnk_c1(X) >= 0) and np.all((X[:, 0] - 0.5) ** 2 + (X[:, 1] - 0.5) ** 2 <= 0.5)
    assert result.feasible.all() and np.all(result.G <= 0)
    assert np.median(tnk_c1(X)) < 0.005 and tnk_c1(X).max() < 0.03  # 0.017 measured
    assert X[:, 0].min() < 0.1 and X[:, 1].min() < 0.1  # from one end of the front to the other


def test_notched_front_keeps_both_branches_up_to_the_constraint():
    """Feasible iff |x0 + x1 - 1| >= 0.2: the front is f = (2 t^2, 2 (1 - t)^2), t in [0, 0.4] or [0.6, 1]."""
    result = run_optimise(notched, [0, 0], [1, 1], 2, 1, pop_size=40, n_gen=100, seed=1)
    assert np.all(np.abs(result.X.sum(axis=1) - 1) >= 0.2) and np.all(result.G <= 0) and result.feasible.all()
    t = np.r_[np.linspace(0, 0.4, 20_001), np.linspace(0.6, 1, 20_001)]
    assert distance_to(result.F, np.column_stack([2 * t**2, 2 * (1 - t) ** 2]), [2, 2]).max() < 0.03
    f1 = result.F[:, 0]
    near, far = f1[f1 < 0.5], f1[f1 > 0.5]  # both branches, up to the constraint (f1 0.32 and 0.72)
    assert near.min() < 1e-3 and near.max() > 0.30 and far.min() < 0.74 and far.max() > 1.99


def recording(function, seen):
    def evaluate(X):
        F, G = function(X)
        seen.append(G)
        return F, G
    return evaluate


@pytest.mark.parametrize("function", [out_of_reach, two_sides])
def test_nothing_feasible_returns_the_least_infeasible_designs(function):
    seen, reports = [], []
    result = run_optimise(recording(function, seen), [0, 0], [1, 1], 2, 2, pop_size=20, n_gen=30, seed=1,
                      progress=reports.append)
    assert not result.feasible_found and not result.feasible.any() and len(result.F) >= 1
    assert np.all(result.G.max(axis=1) > 0)
    cv = np.maximum(result.G, 0).sum(axis=1)
    assert np.all(cv == np.maximum(np.vstack(seen), 0).sum(axis=1).min())  # the least of all evaluated
    assert result.hypervolume == [0.0] * 30 and result.ref_point is None
    assert not any(p.feasible_found for p in reports)
    if function is out_of_reach:
        np.testing.assert_allclose(result.X, [[0, 1]] * len(result.X), atol=0.02)


def test_failed_designs_never_enter_a_constrained_front():
    result = run_optimise(fragile_notched, [0, 0], [1, 1], 2, 1, pop_size=20, n_gen=30, seed=1)
    assert result.feasible.all() and np.all(result.G <= 0) and np.all(result.X <= 0.8)
    assert np.all(np.isfinite(result.F)) and np.all(np.isfinite(result.hypervolume))


def test_all_failed_constrained_designs_give_an_empty_front():
    result = run_optimise(lambda X: (two_parabolas(X), np.full((len(X), 3), np.nan)), [0, 0], [1, 1], 2, 3,
                      pop_size=10, n_gen=3, seed=1)
    assert result.X.shape == (0, 2) and result.F.shape == (0, 2) and result.G.shape == (0, 3)
    assert not result.feasible_found and result.hypervolume == [0.0] * 3


def test_a_failed_design_ranks_behind_every_real_infeasible_one():
    """x0 > 0.5 fails; every real design is infeasible (G = 5 - x0 - x1 > 0): the front is real, near x0 = 0.5."""
    def evaluate(X):
        F, G = two_parabolas(X), 5 - X.sum(axis=1, keepdims=True)
        F[X[:, 0] > 0.5] = np.nan
        return F, G
    result = run_optimise(evaluate, [0, 0], [1, 1], 2, 1, pop_size=20, n_gen=30, seed=1)
    assert not result.feasible_found and len(result.F) >= 1 and np.all(np.isfinite(result.F))
    assert np.all(result.X[:, 0] <= 0.5) and np.all(result.X[:, 0] > 0.45) and np.all(result.X[:, 1] > 0.95)


def test_progress_reports_the_front_as_feasibility_is_reached():
    """Feasible iff x0 + x1 >= 1.9 (0.5 % of the box): the first generations have no feasible design."""
    def evaluate(X):
        return two_parabolas(X), 1.9 - X.sum(axis=1, keepdims=True)
    reports = []
    result = run_optimise(evaluate, [0, 0], [1, 1], 2, 1, pop_size=20, n_gen=20, seed=1, progress=reports.append)
    found = [p.feasible_found for p in reports]
    first = found.index(True)
    assert 0 < first and all(found[first:])  # feasibility, once reached, is kept (survival is elitist)
    for p in reports:
        assert len(p.X) == len(p.F) == len(p.G) == len(p.feasible) > 0 and p.G.shape[1] == 1
        assert np.all(p.feasible == p.feasible_found) and np.all((p.G[:, 0] <= 0) == p.feasible)
        assert (p.hypervolume > 0) == p.feasible_found
    assert np.array_equal(reports[-1].G, result.G) and np.array_equal(reports[-1].feasible, result.feasible)
    assert np.all(result.X.sum(axis=1) >= 1.9)


def test_constrained_evaluate_must_return_g():
    with pytest.raises(TypeError, match=r"\(F, G\)"):
        run_optimise(two_parabolas, [0, 0], [1, 1], 2, 1, pop_size=10, n_gen=2, seed=1)
    with pytest.raises(ValueError, match="n_constr"):
        run_optimise(two_parabolas, [0, 0], [1, 1], 2, -1, pop_size=10, n_gen=2, seed=1)


RESUMABLE = {
    "notched, failures": (fragile_notched, [0, 0], [1, 1], 1),
    "tnk": (pymoo_function(TNK), TNK.xl, TNK.xu, 2),
    "nothing feasible": (out_of_reach, [0, 0], [1, 1], 2),
}


@pytest.mark.parametrize("termination", ["n_gen", "tolerance"])
@pytest.mark.parametrize("case", RESUMABLE)
def test_a_constrained_run_resumes_exactly(case, termination):
    function, xl, xu, n_constr = RESUMABLE[case]
    states = []
    args = dict(pop_size=20, n_gen=60, seed=3, termination=termination, ftol=0.05)
    whole = run_optimise(function, xl, xu, 2, n_constr, **args, checkpoint=states.append)
    assert json.loads(states[0])["n_constr"] == n_constr
    for k in (1, 10, 25):
        resumed = run_optimise(function, xl, xu, 2, n_constr, **args, resume=states[k - 1])
        for name in ("X", "F", "G", "feasible"):
            assert np.array_equal(getattr(resumed, name), getattr(whole, name))
        assert resumed.hypervolume == whole.hypervolume
        assert (resumed.n_gen, resumed.n_eval) == (whole.n_gen, whole.n_eval)


def test_resume_rejects_a_checkpoint_of_other_constraints():
    states = []
    run_optimise(notched, [0, 0], [1, 1], 2, 1, pop_size=10, n_gen=2, seed=1, checkpoint=states.append)
    with pytest.raises(ValueError, match="other bounds, objectives or constraints"):
        run_optimise(two_parabolas, [0, 0], [1, 1], 2, pop_size=10, n_gen=2, seed=1, resume=states[-1])
    with pytest.raises(ValueError, match="other bounds, objectives or constraints"):
        run_optimise(lambda X: (two_parabolas(X), np.zeros((len(X), 2))), [0, 0], [1, 1], 2, 2,
                 pop_size=10, n_gen=2, seed=1, resume=states[-1])


def test_a_version_2_checkpoint_resumes_as_unconstrained():
    """Checkpoints written before constraints (version 2, no n_constr) still resume, exactly."""
    states = []
    whole = run_zdt1(n_gen=12, checkpoint=states.append)
    old = {k: v for k, v in json.loads(states[4]).items() if k != "n_constr"} | {"version": 2}
    resumed = run_zdt1(n_gen=12, resume=json.dumps(old).encode())
    assert np.array_equal(resumed.F, whole.F) and resumed.hypervolume == whole.hypervolume


def test_the_private_api_was_checked_against_the_pinned_pymoo():
    """nsga2.py, the one module that uses pymoo's private API, names the pymoo it was checked against:
    the installed one, which requirements.lock pins. A pymoo upgrade fails here first."""
    import pymoo

    lock = (Path(__file__).resolve().parents[2] / "requirements.lock").read_text()
    assert f"pymoo=={PYMOO_VERSION}\n" in lock
    assert pymoo.__version__ == PYMOO_VERSION


def test_the_seams_are_pymoos_and_the_reason_is_the_criterion_that_fired():
    """Reporter and Checkpointer are pymoo Callbacks run in their order after each generation, Cancel a
    pymoo Termination; the stop reason names the criterion that fired (the settings' own winning a tie)."""
    from pymoo.core.callback import Callback
    from pymoo.core.termination import Termination

    order, states = [], []
    callbacks = [Checkpointer(lambda state: order.append("checkpoint") or states.append(state)),
                 Reporter(lambda p: order.append(f"progress {p.generation}"))]
    assert all(isinstance(c, Callback) for c in callbacks) and isinstance(Cancel(lambda: False), Termination)
    problem = ScaledProblem(zdt1, ZDT1.xl, ZDT1.xu, 2)
    cancelled = optimise(problem, GASettings(pop_size=20, n_gen=10, seed=1), callbacks,
                         stop=Cancel(lambda: len(states) >= 3))
    assert order == ["checkpoint", "progress 1", "checkpoint", "progress 2", "checkpoint", "progress 3"]
    assert (cancelled.termination_reason, cancelled.stopped, cancelled.n_gen) == ("cancelled", True, 3)
    asked = []
    done = optimise(problem, GASettings(pop_size=20, n_gen=3, seed=1), stop=Cancel(lambda: asked.append(1) or False))
    assert (done.termination_reason, done.stopped, len(asked)) == ("n_gen", False, 2)  # never asked after the last
    converged = optimise(ScaledProblem(two_parabolas, [0, 0], [1, 1], 2),
                         GASettings(pop_size=20, n_gen=1000, seed=1, termination="tolerance", ftol=0.1))
    assert converged.termination_reason == "ftol" and converged.n_gen < 1000
    saved = json.loads(states[-1])["settings"]
    assert saved == GASettings(pop_size=20, n_gen=10, seed=1).model_dump()  # the settings object as it is
