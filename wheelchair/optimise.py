"""NSGA-II runner: scaled search space, constraints, failed designs, progress, checkpoints.

`optimise` is generic: it knows nothing about wheelchairs. It drives pymoo's
NSGA-II one generation at a time so that a long study can report progress,
be checkpointed and be stopped or resumed between generations. The NSGA-II is
`nsga2.ArrayNSGA2`: pymoo's NSGA2 with its population held as arrays, which
gives pymoo's result bit for bit at about a fifth of its bookkeeping time
(≈ 2-3 ms instead of 13 ms per generation of 250 designs; `make bench`).

Search space. pymoo searches the unit cube, V̂ = (V − xl)/(xu − xl) ∈ [0, 1]
(MODEL.md Eq. 52), so SBX and PM act alike on a mass in kg and a stiffness in
N/m; `evaluate` always receives the whole population in physical units.

The interface (what a study's problem implements; `study.StudyProblem` returns
F of its objectives and G of its constraints, and `run_study` passes
n_constr = the number of constraints). `evaluate(X)` gets the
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
  A study's default (StudySpec.ftol) is therefore 0.05, which stops the
  paper-scale study after about 140 generations; this function keeps 1e-4.

Hypervolume. Measured every generation on the feasible non-dominated set (0
while there is none), in the units of F (progress shows it; it costs ~0.15 ms
for 250 points in 3-D, so it is not thinned), against one reference point
kept for the whole study (and in the checkpoint) so that the values are
comparable across generations. If `ref_point` is not given it is the worst
feasible value of each objective in the first generation that has a feasible
design, w, moved outwards: w + 0.1 |w| + 1e-9 (that is 1.1 w + ε for positive
objectives).

Checkpoints are plain data, UTF-8 JSON that `load` validates field by field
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

import base64
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    NonNegativeFloat,
    NonNegativeInt,
    PositiveFloat,
    PositiveInt,
    PrivateAttr,
    ValidationError,
    model_validator,
)
from pymoo.core.problem import Problem
from pymoo.indicators.hv import HV
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.termination.default import (
    DefaultMultiObjectiveTermination,
    DefaultTermination,
)
from pymoo.termination.delta import DeltaToleranceTermination
from pymoo.termination.max_gen import MaximumGenerationTermination
from pymoo.termination.robust import RobustTermination

from .nsga2 import ArrayNSGA2, Individuals

FAILED_F = 1e30
FAILED_G = 1e30
CHECKPOINT_FORMAT: Literal["wheelchair.optimise"] = "wheelchair.optimise"
CHECKPOINT_VERSION: Literal[3] = 3  # 3 added n_constr; a version 2 checkpoint reads as n_constr = 0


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


def optimise(evaluate: Callable[[np.ndarray], np.ndarray | tuple[np.ndarray, np.ndarray]], xl, xu,
             n_obj: int, n_constr: int = 0, *,
             pop_size: int, n_gen: int, seed: int | None,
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

    `evaluate(X)` returns F, or (F, G) when `n_constr` > 0 (module docstring).

    `checkpoint` is called after every generation, or, with `checkpoint_interval`
    > 0, after the first generation that ends at least that many seconds after
    the previous checkpoint, and always after the last one: writing a checkpoint
    of 250 designs costs about a millisecond, a generation of a large study more.
    A run resumed from an older checkpoint repeats the generations since then
    exactly, so nothing but time is lost.

    With `resume` the run continues from that checkpoint; the settings stored
    in it (population, operators, termination, seed) win over the arguments.
    A checkpoint that is not one of ours, or was made for other bounds,
    objectives or constraints, raises ValueError.
    """
    xl, xu = _bounds(xl, xu)
    if not (isinstance(n_constr, (int, np.integer)) and n_constr >= 0):
        raise ValueError(f"n_constr must be a whole number >= 0, not {n_constr!r}")
    problem = ScaledProblem(evaluate, xl, xu, n_obj, int(n_constr))
    if resume is None:
        settings = _Settings(pop_size=pop_size, n_gen=n_gen, seed=seed,
                             crossover_prob=crossover_prob, crossover_eta=crossover_eta,
                             mutation_prob=mutation_prob, mutation_eta=mutation_eta,
                             termination=termination, ftol=ftol)
        run = _Run(settings, _algorithm(settings, problem),
                   None if ref_point is None else np.asarray(ref_point, float))
    else:
        run = _Run.load(resume, problem)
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


def _algorithm(settings, problem):
    """A fresh NSGA-II set up on `problem`: the same for a new run and a resumed one."""
    s = settings
    algorithm = ArrayNSGA2(pop_size=s.pop_size,
                           crossover=SBX(**_given(prob=s.crossover_prob, eta=s.crossover_eta)),
                           mutation=PM(**_given(prob=s.mutation_prob, eta=s.mutation_eta)))
    algorithm.setup(problem, termination=_termination(s.termination, s.n_gen, s.ftol), seed=s.seed)
    return algorithm


class _Run:
    """The algorithm plus what the wrapper adds to it: reference point, HV, clock."""

    def __init__(self, settings, algorithm, ref_point, hypervolume=(), elapsed=0.0):
        self.settings, self.algorithm, self.n_gen = settings, algorithm, settings.n_gen
        self.ref_point = ref_point
        self.hypervolume = list(hypervolume)
        self.elapsed_before = elapsed

    @classmethod
    def load(cls, state: bytes, problem):
        """Rebuild a run from `dump` for `problem`, whose function is the user's evaluate."""
        saved = _Checkpoint.parse(state)
        if (saved.n_obj != problem.n_obj or saved.n_constr != problem.n_user_constr
                or saved.xl != problem.lower.tolist() or saved.xu != problem.upper.tolist()):
            raise ValueError("checkpoint was made for other bounds, objectives or constraints")
        algorithm = _algorithm(saved.settings, problem)
        saved.restore(algorithm)
        ref_point = None if saved.ref_point is None else np.array(saved.ref_point)
        return cls(saved.settings, algorithm, ref_point, saved.hypervolume, saved.elapsed)

    def dump(self, elapsed) -> bytes:
        """The run as UTF-8 JSON: everything `load` needs, nothing that runs."""
        return _Checkpoint.capture(self, elapsed).model_dump_json().encode()

    def loop(self, progress, checkpoint, should_stop, checkpoint_interval=0.0):
        """Advance one generation at a time, reporting and saving after each."""
        algorithm, start = self.algorithm, time.perf_counter()
        first, stopped = algorithm.n_iter or 1, False
        last_checkpoint = -float("inf")
        while algorithm.has_next():
            algorithm.next()
            generation = algorithm.n_iter - 1
            front = self.front()
            self.hypervolume.append(self.measure(front.F[front.feasible]))
            session = time.perf_counter() - start
            if checkpoint is not None and (session - last_checkpoint >= checkpoint_interval
                                           or not algorithm.has_next()):
                checkpoint(self.dump(self.elapsed_before + session))
                last_checkpoint = session
            if progress is not None:
                eta = session / (generation - first + 1) * (self.n_gen - generation)
                progress(Progress(generation, self.n_gen, algorithm.evaluator.n_eval,
                                  self.elapsed_before + session, eta, **vars(front),
                                  hypervolume=self.hypervolume[-1]))
            # a run that has just finished is complete, not stopped
            if should_stop is not None and algorithm.has_next() and should_stop():
                stopped = True
                break
        n_done = algorithm.n_iter - 1
        reason = "cancelled" if stopped else "n_gen" if n_done >= self.n_gen else "ftol"
        return OptimisationResult(**vars(self.front()), n_gen=n_done,
                                  n_eval=algorithm.evaluator.n_eval, hypervolume=list(self.hypervolume),
                                  ref_point=self.ref_point, stopped=stopped, termination_reason=reason)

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


# --- checkpoints: the run as plain data ---------------------------------------------------------

class _Plain(BaseModel):
    """Strict plain data: unknown fields are refused, infinities written as strings."""

    model_config = ConfigDict(extra="forbid", ser_json_inf_nan="strings")


_Dtype = Literal["<f8", "<i8", "|b1"]
_DTYPES: dict[str, _Dtype] = {"f": "<f8", "i": "<i8", "b": "|b1"}


class _Array(_Plain):
    """A numpy array: dtype, shape and its little-endian bytes in base64."""

    dtype: _Dtype
    shape: list[NonNegativeInt]
    data: str
    _value: np.ndarray = PrivateAttr()

    @classmethod
    def of(cls, array) -> "_Array":
        array = np.asarray(array)
        dtype = _DTYPES[array.dtype.kind]
        return cls(dtype=dtype, shape=list(array.shape),
                   data=base64.b64encode(array.astype(dtype).tobytes()).decode("ascii"))

    @model_validator(mode="after")
    def _decode(self):
        raw = base64.b64decode(self.data, validate=True)
        if len(raw) != math.prod(self.shape) * np.dtype(self.dtype).itemsize:
            raise ValueError("array data does not match its shape")
        self._value = np.frombuffer(raw, self.dtype).reshape(self.shape).astype(self.dtype[1:])
        return self

    @property
    def value(self) -> np.ndarray:
        return self._value.copy()


def _array(value):
    return None if value is None else _Array.of(value)


def _value(array):
    return None if array is None else array.value


class _SpaceData(_Plain):
    """What MultiObjectiveSpaceTermination keeps of the previous front."""

    ideal: _Array | None
    nadir: _Array | None
    F: _Array
    feas: bool


class _Criterion(_Plain):
    """The mutable state of one pymoo termination criterion; its structure comes from the settings.

    MultiObjectiveSpaceTermination's delta_* attributes are left out: pymoo only
    writes them (for its verbose display), it never reads them back.
    """

    perc: float
    force: bool
    counter: NonNegativeInt | None = None  # DeltaToleranceTermination: data of the previous update
    data: _Array | _SpaceData | float | None = None
    history: list[float] | None = None  # RobustTermination: its sliding window, and the criterion
    inner: "_Criterion | None" = None
    criteria: list["_Criterion"] | None = None  # DefaultTermination's criteria

    @classmethod
    def capture(cls, t) -> "_Criterion":
        state = cls(perc=float(t.perc), force=t.force_termination)
        if isinstance(t, DefaultTermination):
            state.criteria = [cls.capture(c) for c in t.criteria]
        if isinstance(t, RobustTermination):
            state.history, state.inner = [float(p) for p in t.history], cls.capture(t.termination)
        if isinstance(t, DeltaToleranceTermination):
            state.counter, state.data = t.counter, cls._plain(t.data)
        return state

    @staticmethod
    def _plain(data):
        if isinstance(data, dict):
            return _SpaceData(ideal=_array(data["ideal"]), nadir=_array(data["nadir"]),
                              F=_Array.of(data["F"]), feas=bool(data["feas"]))
        return _array(data) if isinstance(data, np.ndarray) else data

    def restore(self, t) -> None:
        t.perc, t.force_termination = self.perc, self.force
        if isinstance(t, DefaultTermination):
            if self.criteria is None or len(self.criteria) != len(t.criteria):
                raise ValueError("checkpoint does not match its termination")
            for state, criterion in zip(self.criteria, t.criteria):
                state.restore(criterion)
        if isinstance(t, RobustTermination):
            if self.history is None or self.inner is None:
                raise ValueError("checkpoint does not match its termination")
            for perc in self.history:
                t.history.append(perc)
            self.inner.restore(t.termination)
        if isinstance(t, DeltaToleranceTermination):
            if self.counter is None:
                raise ValueError("checkpoint does not match its termination")
            t.counter, t.data = self.counter, self._live(self.data)

    @staticmethod
    def _live(data):
        if isinstance(data, _SpaceData):
            return dict(ideal=_value(data.ideal), nadir=_value(data.nadir), F=data.F.value, feas=data.feas)
        if isinstance(data, _Array):
            return data.value
        return None if data is None else np.float64(data)  # what pymoo's CV.min() returns


class _PCG64(_Plain):
    """numpy's `Generator.bit_generator.state` for PCG64, the default_rng that pymoo uses."""

    bit_generator: Literal["PCG64"]
    state: dict[Literal["state", "inc"], int] = Field(min_length=2)
    has_uint32: Literal[0, 1]
    uinteger: int = Field(ge=0, lt=2**32)

    @model_validator(mode="after")
    def _in_range(self):
        if not all(0 <= v < 2**128 for v in self.state.values()):
            raise ValueError("PCG64 state out of range")
        return self


class _Settings(_Plain):
    """The run's settings: a resumed run is built from these, not from its arguments."""

    pop_size: PositiveInt
    n_gen: PositiveInt
    seed: int | None
    crossover_prob: float | None
    crossover_eta: float | None
    mutation_prob: float | None
    mutation_eta: float | None
    termination: str  # checked where the termination is built
    ftol: PositiveFloat


class _Population(_Plain):
    """NSGA-II's survivors in the unit cube; rank -1 marks an unranked (infeasible) one.

    G has pymoo's columns: the n_constr constraints, or the failure column without them.
    """

    X: _Array
    F: _Array
    G: _Array
    rank: _Array
    crowding: _Array

    def shapes(self, n_var, n_obj, n_constr):
        n = self.X.shape[0] if self.X.shape else 0
        expected = dict(X=("<f8", [n, n_var]), F=("<f8", [n, n_obj]), G=("<f8", [n, max(n_constr, 1)]),
                        rank=("<i8", [n]), crowding=("<f8", [n]))
        for name, (dtype, shape) in expected.items():
            array = getattr(self, name)
            if n == 0 or (array.dtype, array.shape) != (dtype, shape):
                raise ValueError(f"population {name}: expected {dtype} of shape {shape}")


class _Checkpoint(_Plain):
    """Everything a resumed run needs, as plain data."""

    format: Literal["wheelchair.optimise"]  # = CHECKPOINT_FORMAT
    version: Literal[2, 3]  # CHECKPOINT_VERSION, or 2: the same without n_constr
    xl: list[float]
    xu: list[float]
    n_obj: PositiveInt
    n_constr: NonNegativeInt = 0
    settings: _Settings
    n_iter: PositiveInt  # pymoo's counter: the number of the next generation
    n_eval: NonNegativeInt
    random_state: _PCG64
    population: _Population
    termination: _Criterion
    ref_point: list[float] | None
    hypervolume: list[float]
    elapsed: NonNegativeFloat

    @model_validator(mode="after")
    def _consistent(self):
        self.population.shapes(len(self.xl), self.n_obj, self.n_constr)
        if len(self.xu) != len(self.xl) or len(self.hypervolume) != self.n_iter - 1:
            raise ValueError("bounds or hypervolumes do not match the population")
        if self.ref_point is not None and len(self.ref_point) != self.n_obj:
            raise ValueError("reference point does not match the objectives")
        return self

    @classmethod
    def parse(cls, state: bytes) -> "_Checkpoint":
        """Validate `state` as JSON of this shape; nothing in it is executed."""
        try:
            return cls.model_validate_json(state)
        except ValidationError as err:
            first = err.errors()[0]
            where = ".".join(str(part) for part in first["loc"])
            raise ValueError(f"not a checkpoint of this optimiser (version {CHECKPOINT_VERSION}): "
                             f"{where + ': ' if where else ''}{first['msg']}") from None

    @classmethod
    def capture(cls, run, elapsed) -> "_Checkpoint":
        algorithm, problem = run.algorithm, run.algorithm.problem
        pop = algorithm.pop
        population = _Population(X=_Array.of(pop.X), F=_Array.of(pop.F), G=_Array.of(pop.G),
                                 rank=_Array.of(pop.rank), crowding=_Array.of(pop.crowding))
        return cls(format=CHECKPOINT_FORMAT, version=CHECKPOINT_VERSION,
                   xl=problem.lower.tolist(), xu=problem.upper.tolist(), n_obj=problem.n_obj,
                   n_constr=problem.n_user_constr, settings=run.settings, n_iter=algorithm.n_iter,
                   n_eval=algorithm.evaluator.n_eval,
                   random_state=algorithm.random_state.bit_generator.state, population=population,
                   termination=_Criterion.capture(algorithm.termination),
                   ref_point=None if run.ref_point is None else run.ref_point.tolist(),
                   hypervolume=run.hypervolume, elapsed=elapsed)

    def restore(self, algorithm) -> None:
        """Put the saved state into `algorithm`, freshly built from the same settings."""
        p = self.population
        algorithm.pop = Individuals(p.X.value, p.F.value, p.G.value, p.rank.value, p.crowding.value)
        algorithm.n_iter, algorithm.evaluator.n_eval = self.n_iter, self.n_eval
        algorithm.random_state.bit_generator.state = self.random_state.model_dump()
        algorithm.is_initialized, algorithm.start_time = True, time.time()
        algorithm._set_optimum()  # opt is a function of pop, as after the last survival
        self.termination.restore(algorithm.termination)
