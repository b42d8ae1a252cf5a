"""NSGA-II runner: scaled search space, constraints, failed designs, progress, checkpoints.

`optimise` is generic: it knows nothing about wheelchairs. It drives pymoo's
NSGA-II one generation at a time so that a long study can report progress,
be checkpointed and be stopped or resumed between generations, through pymoo's
own seams: the problem is a pymoo `Problem` (`ScaledProblem`, one function of
the population X), progress and checkpoints are pymoo `Callback`s (`Reporter`,
`Checkpointer`), a cancel is a pymoo `Termination` (`Cancel`), and the GA
settings are one object (`ga.GASettings`), stored in the checkpoint as it is.
Every use of pymoo's private API is in nsga2.py. The NSGA-II is
`nsga2.ArrayNSGA2`: pymoo's NSGA2 with its population held as arrays, which
gives pymoo's result bit for bit at about a fifth of its bookkeeping time
(≈ 2-3 ms instead of 13 ms per generation of 250 designs; `make bench`).

Search space. pymoo searches the unit cube, V̂ = (V − xl)/(xu − xl) ∈ [0, 1]
(MODEL.md Eq. 52), so SBX and PM act alike on a mass in kg and a stiffness in
N/m; `evaluate` always receives the whole population in physical units.

The interface (what a study's problem implements; `study.StudyProblem` returns
F of its objectives and G of its constraints, and `run_study` passes
n_constr = the number of constraints). `ScaledProblem(evaluate, xl, xu, n_obj,
n_constr)`: `evaluate(X)` gets the
population, X of shape (n, n_var) in physical units, and returns F of shape
(n, n_obj), every objective minimised; with `n_constr` > 0 it returns the tuple
(F, G), G of shape (n, n_constr), a design satisfying constraint j when
G[:, j] <= 0 (a tuple with G of 0 columns is accepted when n_constr = 0). The
result (and each Progress) carries the current front: X, F, G (n_front,
n_constr) and `feasible` (n_front,), and says whether any design was feasible.

Constraints. pymoo's NSGA-II handles them, feasibility first: the constraint
violation of a design is CV = sum_j max(0, G_j); a feasible design (CV = 0)
beats an infeasible one in the tournament and in survival, two infeasible ones
are compared by CV alone, and survival fills the places the feasible designs
leave with the least infeasible. The front is the feasible non-dominated set.
When the population holds no feasible design, the result says so
(`feasible_found` False) and its front is the least infeasible designs instead:
pymoo's `opt` (the design of smallest CV) and any that share its CV. G is not
scaled: a constraint in N counts a thousand times one in kN, so the caller
states its constraints in comparable units (relative ones, say) when it has
several.

Failed designs. A row of F or G that is not finite (a simulation that diverged)
makes the design infeasible and its F the finite `FAILED_F`, so NaN never
reaches pymoo's sorting and a failed design never enters a front, not even as
a least infeasible one. Without user constraints the failure is pymoo's one
inequality constraint, G = 1 > 0 (a column the caller never sees); with them
every G_j of a failed design becomes `FAILED_G`, a violation larger than any
real design's.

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
  The default (GASettings.ftol) is therefore 0.05, which stops the
  paper-scale study after about 140 generations.

Hypervolume. Measured every generation on the feasible non-dominated set (0
while there is none), in the units of F (progress shows it; it costs ~0.15 ms
for 250 points in 3-D, so it is not thinned), against one reference point
kept for the whole study (and in the checkpoint) so that the values are
comparable across generations. If `ref_point` is not given it is the worst
feasible value of each objective in the first generation that has a feasible
design, w, moved outwards: w + 0.1 |w| + 1e-9 (that is 1.1 w + ε for positive
objectives).

Checkpoints (checkpoint.py) are plain data, UTF-8 JSON that `load` validates field by field
before it builds anything: the settings, the number of constraints, the
population in the unit cube (X, F, G and the rank and crowding distance that
NSGA-II's tournament reads), the counters, the state of the numpy Generator
(pymoo 0.6.2 draws every random number from `algorithm.random_state`, never
from the global np.random), the sliding windows of the tolerance termination,
and the wrapper's reference point, hypervolumes and clock. A resumed run
therefore repeats the uninterrupted one exactly, and a checkpoint can hold no
code: one that is not JSON of this shape (a pickle, say) is refused with a
ValueError. Arrays are stored as their little-endian bytes in base64: exact,
compact, and strict JSON even for the infinite crowding distance of a front's
extremes.
"""

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from pymoo.core.callback import Callback
from pymoo.core.problem import Problem
from pymoo.core.termination import Termination
from pymoo.indicators.hv import HV
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.termination.default import DefaultMultiObjectiveTermination
from pymoo.termination.max_gen import MaximumGenerationTermination

from .checkpoint import Checkpoint, CheckpointError
from .ga import GASettings
from .nsga2 import ArrayNSGA2

FAILED_F = 1e30
FAILED_G = 1e30


@dataclass(frozen=True)
class Progress:
    """What a running study reports after each generation.

    `elapsed` counts the time of earlier sessions too (it is checkpointed);
    `eta` extrapolates this session's time per generation up to `n_gen`, which
    under tolerance termination is the cap, so there it is an upper bound.
    X (physical), F, G and `feasible` are the current front (see `front`).
    """

    generation: int
    n_gen: int
    n_eval: int
    elapsed: float
    eta: float
    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    feasible: np.ndarray
    hypervolume: float

    @property
    def feasible_found(self) -> bool:
        return bool(self.feasible.any())


@dataclass(frozen=True)
class OptimisationResult:
    """The front found (X physical, F, G, feasible per design) and how it was found.

    The front is the feasible non-dominated set of the final population; if
    that population has no feasible design, `feasible_found` is False and the
    front holds its least infeasible designs (empty if every design failed).
    """

    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    feasible: np.ndarray
    n_gen: int
    n_eval: int
    hypervolume: list[float] = field(default_factory=list)
    ref_point: np.ndarray | None = None
    stopped: bool = False
    # why the run ended: "n_gen" (all generations run), "ftol" (the tolerance termination stopped it
    # before the cap) or "cancelled" (should_stop asked it to stop)
    termination_reason: str = "n_gen"

    @property
    def feasible_found(self) -> bool:
        return bool(self.feasible.any())


class ScaledProblem(Problem):
    """The unit cube pymoo searches; `function` sees physical units.

    pymoo's G has the caller's n_constr columns, or without them the one column
    that marks failed designs.
    """

    def __init__(self, function, xl, xu, n_obj, n_constr=0):
        """`function(X)` of the whole population in physical units returns F, or (F, G) with n_constr > 0."""
        xl, xu = _bounds(xl, xu)
        if not (isinstance(n_constr, (int, np.integer)) and n_constr >= 0):
            raise ValueError(f"n_constr must be a whole number >= 0, not {n_constr!r}")
        n_constr = int(n_constr)
        super().__init__(n_var=len(xl), n_obj=n_obj, n_ieq_constr=max(n_constr, 1), xl=0.0, xu=1.0)
        self.function, self.n_user_constr = function, n_constr  # pymoo's n_constr counts the failure column
        self.lower, self.upper = xl, xu

    def to_physical(self, X):
        return self.lower + X * (self.upper - self.lower)

    def _evaluate(self, X, out, *args, **kwargs):
        F, G = self.split(self.function(self.to_physical(X)), len(X))
        failed = ~(np.isfinite(F).all(axis=1) & np.isfinite(G).all(axis=1))
        out["F"] = np.where(failed[:, None], FAILED_F, F)
        if self.n_user_constr == 0:
            out["G"] = failed[:, None].astype(float)
        else:
            out["G"] = np.where(failed[:, None], FAILED_G, G)

    def split(self, values, n):
        """F (n, n_obj) and G (n, n_constr) of what `function` returned: F, or (F, G)."""
        if isinstance(values, tuple):
            F, G = values
        elif self.n_user_constr == 0:
            F, G = values, np.empty((n, 0))
        else:
            raise TypeError(f"evaluate must return (F, G) for {self.n_user_constr} constraints")
        return (np.asarray(F, dtype=float).reshape(n, self.n_obj),
                np.asarray(G, dtype=float).reshape(n, self.n_user_constr))


def optimise(problem: ScaledProblem, settings: GASettings, callbacks: Sequence[Callback] = (), *,
             stop: Termination | None = None, resume: bytes | None = None, ref_point=None) -> OptimisationResult:
    """Run NSGA-II on `problem` with `settings` and return the front.

    After every generation the callbacks run, in their order, as pymoo calls an algorithm's
    callback (`Reporter` hands on a Progress, `Checkpointer` the run's state). `stop` is a
    termination criterion besides the settings' own (`Cancel`: a caller's request); the result's
    `termination_reason` names the criterion that fired, the settings' winning a tie.

    With `resume` the run continues from that checkpoint; the settings stored in it win over
    `settings`. A checkpoint that is not one of ours, or was made for other bounds, objectives or
    constraints, raises CheckpointError (a ValueError). A run resumed from an older checkpoint repeats the
    generations since then exactly, so nothing but time is lost.
    """
    if resume is None:
        run = _Run(settings, _algorithm(settings, problem), None if ref_point is None else np.asarray(ref_point, float))
    else:
        try:
            run = _Run.load(resume, problem)
        except ValueError as err:  # only the checkpoint's: a study's own errors keep their type
            raise CheckpointError(str(err)) from err
    return run.loop(callbacks, stop)


class Reporter(Callback):
    """Calls `report(Progress)` after every generation."""

    def __init__(self, report: Callable[[Progress], None]):
        super().__init__()
        self.report = report

    def notify(self, algorithm):
        self.report(algorithm.data["run"].progress)


class Checkpointer(Callback):
    """Calls `write(checkpoint)` after every generation or, with `interval` > 0, after the first
    generation that ends at least that many seconds after the previous checkpoint, and always after
    the last one: writing a checkpoint of 250 designs costs about a millisecond, a generation of a
    large study more. The checkpoint is UTF-8 JSON bytes (module docstring)."""

    def __init__(self, write: Callable[[bytes], object], interval: float = 0.0):
        super().__init__()
        self.write, self.interval, self.last = write, interval, -math.inf

    def notify(self, algorithm):
        run = algorithm.data["run"]
        if run.session - self.last >= self.interval or not algorithm.has_next():
            self.write(run.dump())
            self.last = run.session


class Cancel(Termination):
    """Ends the run when `asked()` is true, looked up after every generation but the last, once its
    callbacks have run (a cancel, a lost claim): what they saved and reported is the run's end."""

    def __init__(self, asked: Callable[[], bool]):
        super().__init__()
        self.asked = asked

    def _update(self, algorithm) -> float:
        return 1.0 if self.asked() else 0.0


class _Either(Termination):
    """The settings' criterion, which pymoo updates after every generation, or `stop`, which the run
    updates once the generation's callbacks have run."""

    def __init__(self, settings: Termination, stop: Termination):
        super().__init__()
        self.settings, self.stop = settings, stop

    def _update(self, algorithm) -> float:
        return self.settings.update(algorithm)

    def has_terminated(self) -> bool:
        return super().has_terminated() or self.stop.has_terminated()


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


def _algorithm(settings: GASettings, problem):
    """A fresh NSGA-II set up on `problem`: the same for a new run and a resumed one."""
    s = settings
    algorithm = ArrayNSGA2(pop_size=s.pop_size,
                           crossover=SBX(**_given(prob=s.crossover_prob, eta=s.crossover_eta)),
                           mutation=PM(**_given(prob=s.mutation_prob, eta=s.mutation_eta)))
    algorithm.setup(problem, termination=_termination(s.termination, s.n_gen, s.ftol), seed=s.seed)
    return algorithm


class _Run(Callback):
    """The algorithm plus what the wrapper adds to it: reference point, HV, clock. It is the
    algorithm's callback: after each generation it measures the front, then runs the caller's."""

    def __init__(self, settings: GASettings, algorithm, ref_point, hypervolume=(), elapsed=0.0):
        super().__init__()
        self.settings, self.algorithm, self.n_gen = settings, algorithm, settings.n_gen
        self.termination = algorithm.termination  # the settings' criterion, which the checkpoint holds
        self.ref_point = ref_point
        self.hypervolume = list(hypervolume)
        self.elapsed_before = elapsed
        self.callbacks: Sequence[Callback] = ()
        self.stop: Termination | None = None
        self.session, self.progress = 0.0, None

    @classmethod
    def load(cls, state: bytes, problem):
        """Rebuild a run from `dump` for `problem`, whose function is the user's evaluate."""
        saved = Checkpoint.parse(state)
        if (saved.n_obj != problem.n_obj or saved.n_constr != problem.n_user_constr
                or saved.xl != problem.lower.tolist() or saved.xu != problem.upper.tolist()):
            raise ValueError("checkpoint was made for other bounds, objectives or constraints")
        algorithm = _algorithm(saved.settings, problem)
        saved.restore(algorithm)
        ref_point = None if saved.ref_point is None else np.array(saved.ref_point)
        return cls(saved.settings, algorithm, ref_point, saved.hypervolume, saved.elapsed)

    def dump(self) -> bytes:
        """The run as UTF-8 JSON: everything `load` needs, nothing that runs."""
        return Checkpoint.capture(self, self.elapsed_before + self.session).model_dump_json().encode()

    def loop(self, callbacks: Sequence[Callback], stop: Termination | None) -> OptimisationResult:
        """Advance one generation at a time; after each, `notify` measures and calls the callbacks."""
        algorithm = self.algorithm
        self.callbacks, self.first, self.start = list(callbacks), algorithm.n_iter or 1, time.perf_counter()
        algorithm.data["run"], algorithm.callback, self.stop = self, self, stop
        if stop is not None:
            algorithm.termination = _Either(self.termination, stop)
        while algorithm.has_next():
            algorithm.next()
        n_done = algorithm.n_iter - 1
        stopped = stop is not None and stop.has_terminated() and not self.termination.has_terminated()
        reason = "cancelled" if stopped else "n_gen" if n_done >= self.n_gen else "ftol"
        return OptimisationResult(**vars(self.front()), n_gen=n_done,
                                  n_eval=algorithm.evaluator.n_eval, hypervolume=list(self.hypervolume),
                                  ref_point=self.ref_point, stopped=stopped, termination_reason=reason)

    def notify(self, algorithm):
        """pymoo's callback after generation `algorithm.n_iter` (counted only after it returns)."""
        generation = algorithm.n_iter
        front = self.front()
        self.hypervolume.append(self.measure(front.F[front.feasible]))
        self.session = time.perf_counter() - self.start
        eta = self.session / (generation - self.first + 1) * (self.n_gen - generation)
        self.progress = Progress(generation, self.n_gen, algorithm.evaluator.n_eval, self.elapsed_before + self.session,
                                 eta, **vars(front), hypervolume=self.hypervolume[-1])
        for callback in self.callbacks:
            callback(algorithm)
        if self.stop is not None and algorithm.has_next():  # a run that has just finished is complete
            self.stop.update(algorithm)

    def front(self) -> "_Front":
        """The feasible non-dominated set of the population, else its least infeasible designs.

        The first is pymoo's `opt`. Without a feasible design, pymoo's `opt` is the
        one design of smallest CV; the front adds those that tie with it, and leaves
        out failed designs.
        """
        problem, pop = self.algorithm.problem, self.algorithm.pop
        if pop.feas.any():
            chosen = pop.rank == 0  # _set_optimum's opt
        else:
            real = ~(pop.F == FAILED_F).all(axis=1)  # failed designs carry FAILED_F
            chosen = real & (pop.CV == pop.CV[real].min(initial=np.inf))
        designs = pop.take(chosen)
        return _Front(problem.to_physical(designs.X), designs.F, designs.G[:, :problem.n_user_constr],
                      designs.feas)

    def measure(self, F):
        """Hypervolume of the feasible front F, fixing the reference point at the first chance."""
        if len(F) == 0:
            return 0.0
        if self.ref_point is None:
            pop = self.algorithm.pop
            worst = pop.F[pop.feas].max(axis=0)
            self.ref_point = worst + 0.1 * np.abs(worst) + 1e-9
        return float(HV(ref_point=self.ref_point)(F))


@dataclass
class _Front:
    """A front as the caller sees it: X physical, F, G (n, n_constr), feasible (n,)."""

    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    feasible: np.ndarray
