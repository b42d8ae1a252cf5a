"""NSGA-II runner: scaled search space, failed designs, progress, checkpoints.

`optimise` is generic: it knows nothing about wheelchairs. It drives pymoo's
NSGA-II one generation at a time so that a long study can report progress,
be checkpointed and be stopped or resumed between generations.

Search space. pymoo searches the unit cube, V̂ = (V − xl)/(xu − xl) ∈ [0, 1]
(MODEL.md Eq. 52), so SBX and PM act alike on a mass in kg and a stiffness in
N/m; `evaluate` always receives the whole population in physical units.

Failed designs. A row of F that is not finite (a simulation that diverged)
becomes infeasible through one inequality constraint, G = 1 > 0, and its F is
replaced by the finite `FAILED_F`, so NaN never reaches pymoo's sorting and a
failed design never enters the front.

Relation to MATLAB gamultiobj, used by the paper (Tab. 7: population 250,
400 generations, crossover fraction 0.8, function tolerance 1e-4). The two
algorithms are not identical, so the mapping is approximate:

- PopulationSize 250 -> `pop_size=250`; MaxGenerations 400 -> `n_gen=400`.
- CrossoverFraction 0.8: in gamultiobj 80 % of the children come from
  crossover (intermediate) and 20 % from mutation alone. In pymoo every
  mating pair is recombined by SBX with probability `crossover_prob` (the
  others are copied) and every child then goes through polynomial mutation
  with probability `mutation_prob`. `crossover_prob=0.8` therefore gives the
  same share of recombined children (pymoo's default is 0.9), but those
  children may be mutated too. The distribution indices `crossover_eta`
  (SBX, default 15) and `mutation_eta` (PM, default 20) have no gamultiobj
  counterpart: larger means children closer to their parents.
- FunctionTolerance 1e-4 -> `termination="tolerance", ftol=1e-4`. gamultiobj
  stops when the relative change of the front's spread, averaged over its
  stall generations, falls below the tolerance; pymoo's
  DefaultMultiObjectiveTermination stops when the movement of the normalised
  front (and of the design space) stays below its tolerances over a sliding
  window. Same intent, different measure; `n_gen` remains the cap. pymoo's
  measure is noisier, so a tolerance as small as 1e-4 seldom stops a run
  before the cap (on ZDT1 with 20 individuals, not even 1e-2 does).

Hypervolume. Measured per generation on the feasible non-dominated set, in
the units of F, against one reference point kept for the whole study (and in
the checkpoint) so that the values are comparable across generations. If
`ref_point` is not given it is the worst feasible value of each objective in
the first generation that has a feasible design, w, moved outwards:
w + 0.1 |w| + 1e-9 (that is 1.1 w + ε for positive objectives).

Checkpoints are pickles of the algorithm itself, its numpy Generator
included (pymoo 0.6.2 draws every random number from `algorithm.random_state`,
never from the global np.random), so a resumed run repeats the uninterrupted
one exactly. The user's `evaluate` is left out (it need not pickle) and
re-attached on resume. A checkpoint is code: load only your own.
"""

import pickle
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.problem import Problem
from pymoo.indicators.hv import HV
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.termination.default import DefaultMultiObjectiveTermination
from pymoo.termination.max_gen import MaximumGenerationTermination

FAILED_F = 1e30
CHECKPOINT_VERSION = 1


@dataclass(frozen=True)
class Progress:
    """What a running study reports after each generation.

    `elapsed` counts the time of earlier sessions too (it is checkpointed);
    `eta` extrapolates this session's time per generation up to `n_gen`, which
    under tolerance termination is the cap, so there it is an upper bound.
    X (physical) and F are the current feasible non-dominated set.
    """

    generation: int
    n_gen: int
    n_eval: int
    elapsed: float
    eta: float
    X: np.ndarray
    F: np.ndarray
    hypervolume: float


@dataclass(frozen=True)
class OptimisationResult:
    """The feasible non-dominated set found (X physical) and how it was found."""

    X: np.ndarray
    F: np.ndarray
    n_gen: int
    n_eval: int
    hypervolume: list[float] = field(default_factory=list)
    ref_point: np.ndarray | None = None
    stopped: bool = False


class ScaledProblem(Problem):
    """The unit cube pymoo searches; `function` sees physical units.

    `function` returns F, or (F, G) with `n_constr` columns of inequality constraints
    (G <= 0 satisfied); a failed design's G is FAILED_F, after its own failure column.
    """

    def __init__(self, function, xl, xu, n_obj, n_constr=0):
        super().__init__(n_var=len(xl), n_obj=n_obj, n_ieq_constr=1 + n_constr, xl=0.0, xu=1.0,
                         exclude_from_serialization=["function"])
        self.function = function
        self.lower, self.upper = xl, xu

    def to_physical(self, X):
        return self.lower + X * (self.upper - self.lower)

    def _evaluate(self, X, out, *args, **kwargs):
        values = self.function(self.to_physical(X))
        F, G = values if isinstance(values, tuple) else (values, np.empty((len(X), 0)))
        F = np.asarray(F, dtype=float).reshape(len(X), self.n_obj)
        G = np.asarray(G, dtype=float).reshape(len(X), self.n_ieq_constr - 1)
        failed = ~(np.isfinite(F).all(axis=1) & np.isfinite(G).all(axis=1))
        out["F"] = np.where(failed[:, None], FAILED_F, F)
        out["G"] = np.column_stack([failed.astype(float), np.where(failed[:, None], FAILED_F, G)])


def optimise(evaluate: Callable[[np.ndarray], np.ndarray | tuple[np.ndarray, np.ndarray]], xl, xu, n_obj: int, *,
             pop_size: int, n_gen: int, seed: int | None, n_constr: int = 0,
             crossover_prob: float | None = None, crossover_eta: float | None = None,
             mutation_prob: float | None = None, mutation_eta: float | None = None,
             termination: str = "n_gen", ftol: float = 1e-4,
             progress: Callable[[Progress], None] | None = None,
             checkpoint: Callable[[bytes], None] | None = None,
             checkpoint_interval: float = 0.0,
             resume: bytes | None = None,
             should_stop: Callable[[], bool] | None = None,
             ref_point=None) -> OptimisationResult:
    """Run NSGA-II on `evaluate` over the box [xl, xu] and return the front.

    `checkpoint` is called after every generation, or, with `checkpoint_interval`
    > 0, after the first generation that ends at least that many seconds after
    the previous checkpoint, and always after the last one: pickling the
    algorithm costs milliseconds, a generation of a large study not much more.
    A run resumed from an older checkpoint repeats the generations since then
    exactly, so nothing but time is lost.

    With `resume` the run continues from that checkpoint; the settings stored
    in it (population, operators, termination, seed) win over the arguments.
    With `n_constr` > 0, `evaluate` returns (F, G) (see ScaledProblem).
    """
    xl, xu = _bounds(xl, xu)
    if resume is None:
        problem = ScaledProblem(evaluate, xl, xu, n_obj, n_constr)
        algorithm = NSGA2(pop_size=pop_size,
                          crossover=SBX(**_given(prob=crossover_prob, eta=crossover_eta)),
                          mutation=PM(**_given(prob=mutation_prob, eta=mutation_eta)))
        algorithm.setup(problem, termination=_termination(termination, n_gen, ftol), seed=seed)
        run = _Run(algorithm, n_gen, None if ref_point is None else np.asarray(ref_point, float))
    else:
        run = _Run.load(resume, evaluate, xl, xu, n_obj)
    return run.loop(progress, checkpoint, should_stop, checkpoint_interval)


def _bounds(xl, xu):
    """Physical bounds as float vectors; an empty box cannot be scaled."""
    xl, xu = np.atleast_1d(np.asarray(xl, float)), np.atleast_1d(np.asarray(xu, float))
    if xl.shape != xu.shape or xl.ndim != 1 or not np.all(xu > xl):
        raise ValueError("need 1-D xl, xu of equal length with xu > xl")
    return xl, xu


def _given(**kwargs):
    """Only the settings the user chose, so pymoo's defaults fill the rest."""
    return {k: v for k, v in kwargs.items() if v is not None}


def _termination(name, n_gen, ftol):
    if name == "n_gen":
        return MaximumGenerationTermination(n_gen)
    if name == "tolerance":
        return DefaultMultiObjectiveTermination(ftol=ftol, n_max_gen=n_gen, n_max_evals=None)
    raise ValueError(f"termination must be 'n_gen' or 'tolerance', not {name!r}")


class _Run:
    """The algorithm plus what the wrapper adds to it: reference point, HV, clock."""

    def __init__(self, algorithm, n_gen, ref_point, hypervolume=(), elapsed=0.0):
        self.algorithm, self.n_gen = algorithm, n_gen
        self.ref_point = ref_point
        self.hypervolume = list(hypervolume)
        self.elapsed_before = elapsed

    @classmethod
    def load(cls, state, evaluate, xl, xu, n_obj):
        """Rebuild a run from `dump`, re-attaching the evaluate callable."""
        saved = pickle.loads(state)
        if saved.get("version") != CHECKPOINT_VERSION:
            raise ValueError("unknown checkpoint version")
        problem = saved["algorithm"].problem
        if (problem.n_obj != n_obj or not np.array_equal(problem.lower, xl)
                or not np.array_equal(problem.upper, xu)):
            raise ValueError("checkpoint was made for other bounds or objectives")
        problem.function = evaluate
        return cls(saved["algorithm"], saved["n_gen"], saved["ref_point"],
                   saved["hypervolume"], saved["elapsed"])

    def dump(self, elapsed):
        """Everything `load` needs; the problem pickles without its function.

        The last offspring (`algorithm.off`) are dropped: the survivors are in `pop`
        and pymoo never reads `off` again, and leaving it out halves the pickling
        time, which is paid once per generation.
        """
        self.algorithm.off = None
        return pickle.dumps({"version": CHECKPOINT_VERSION, "algorithm": self.algorithm,
                             "n_gen": self.n_gen, "ref_point": self.ref_point,
                             "hypervolume": self.hypervolume, "elapsed": elapsed},
                            protocol=pickle.HIGHEST_PROTOCOL)

    def loop(self, progress, checkpoint, should_stop, checkpoint_interval=0.0):
        """Advance one generation at a time, reporting and saving after each."""
        algorithm, start = self.algorithm, time.perf_counter()
        first, stopped = algorithm.n_iter or 1, False
        last_checkpoint = -float("inf")
        while algorithm.has_next():
            algorithm.next()
            generation = algorithm.n_iter - 1
            X, F = self.front()
            self.hypervolume.append(self.measure(F))
            session = time.perf_counter() - start
            if checkpoint is not None and (session - last_checkpoint >= checkpoint_interval
                                           or not algorithm.has_next()):
                checkpoint(self.dump(self.elapsed_before + session))
                last_checkpoint = session
            if progress is not None:
                eta = session / (generation - first + 1) * (self.n_gen - generation)
                progress(Progress(generation, self.n_gen, algorithm.evaluator.n_eval,
                                  self.elapsed_before + session, eta, X, F,
                                  self.hypervolume[-1]))
            # a run that has just finished is complete, not stopped
            if should_stop is not None and algorithm.has_next() and should_stop():
                stopped = True
                break
        X, F = self.front()
        return OptimisationResult(X, F, algorithm.n_iter - 1, algorithm.evaluator.n_eval,
                                  list(self.hypervolume), self.ref_point, stopped)

    def front(self):
        """The feasible non-dominated set of the current population, X physical."""
        problem, opt = self.algorithm.problem, self.algorithm.opt
        opt = opt[opt.get("feas")] if opt is not None else []
        if len(opt) == 0:
            return np.empty((0, problem.n_var)), np.empty((0, problem.n_obj))
        return problem.to_physical(opt.get("X")), opt.get("F")

    def measure(self, F):
        """Hypervolume of F, fixing the reference point at the first chance."""
        if len(F) == 0:
            return 0.0
        if self.ref_point is None:
            feasible = self.algorithm.pop[self.algorithm.pop.get("feas")]
            worst = feasible.get("F").max(axis=0)
            self.ref_point = worst + 0.1 * np.abs(worst) + 1e-9
        return float(HV(ref_point=self.ref_point)(F))
