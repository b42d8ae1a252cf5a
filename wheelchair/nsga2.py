"""pymoo's NSGA-II with its population held as arrays.

pymoo 0.6.2 keeps a population as an array of `Individual` objects and reads
and writes every attribute one individual at a time: for 250 designs that is
about 6 000 `Individual.get` calls and 12.7 ms per generation, against about
1 ms of actual work (sorting, crowding, SBX, PM, duplicate distances).

`ArrayNSGA2` is pymoo's `NSGA2` (same constructor, setup, termination,
generator and `_post_advance`) whose generation step works on arrays instead:
it calls pymoo's own operators (FloatRandomSampling, SBX, PM, non-dominated
sorting, crowding distance, randomized argsort, duplicate elimination) in the
order pymoo calls them, drawing the same numbers from the same Generator. The
only rewritten logic is pymoo's control flow around them (Initialization,
InfillCriterion.do, Mating, TournamentSelection with `binary_tournament`,
Crossover.do, Mutation.do, Survival.do with RankAndCrowding, _set_optimum),
vectorised; each method names the pymoo code it stands for. A run therefore
gives pymoo's result bit for bit: tests/wheelchair/test_optimise.py checks it
against pymoo's own NSGA2. It supports what `optimise` builds: real variables,
the default sampling, tournament, survival and duplicate elimination, SBX with
two children, no repair, and inequality constraints G (any number of columns,
feasibility first as in pymoo: see `tournament` and `survive`).

This module is also the only one that uses pymoo's private API (underscored methods, and the
algorithm's and termination criteria's internal state that a checkpoint saves and restores:
`next_generation`, `forced`, `random_state`, `restore`, `criterion_state`, `restore_criterion`).
It was checked against pymoo PYMOO_VERSION, the version requirements.lock pins;
tests/wheelchair/test_optimise.py fails on another, so a pymoo upgrade starts here.
"""

import functools
import math
import time
from dataclasses import dataclass

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.duplicate import DefaultDuplicateElimination
from pymoo.core.variable import get
from pymoo.util.misc import cdist, random_permutations
from pymoo.termination.default import DefaultTermination
from pymoo.termination.delta import DeltaToleranceTermination
from pymoo.termination.robust import RobustTermination
from pymoo.util.randomized_argsort import randomized_argsort

PYMOO_VERSION = "0.6.2"  # the pymoo whose private API this module was checked against


@dataclass
class Individuals:
    """A population, one row per design: what pymoo spreads over Individual objects.

    X is in the problem's (unit) box; G holds the inequality constraints, so that
    CV = sum(max(G, 0)) and a design is feasible when CV <= 0, as in pymoo. `rank`
    and `crowding` are set by survival for feasible designs; -1 and NaN mark the
    infeasible ones, which pymoo never ranks.
    """

    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    rank: np.ndarray
    crowding: np.ndarray

    def __post_init__(self):
        self.CV = np.maximum(0.0, self.G).sum(axis=1) + 0.0  # pymoo's calc_cv with no H
        self.feas = self.CV <= 0.0

    @classmethod
    def unranked(cls, X, F, G):
        n = len(X)
        return cls(X, F, G, np.full(n, -1), np.full(n, np.nan))

    def __len__(self):
        return len(self.X)

    def take(self, index) -> "Individuals":
        return Individuals(self.X[index], self.F[index], self.G[index], self.rank[index],
                           self.crowding[index])

    @staticmethod
    def merge(a, b) -> "Individuals":
        return Individuals(*(np.concatenate([getattr(a, k), getattr(b, k)])
                             for k in ("X", "F", "G", "rank", "crowding")))

    def get(self, *keys):
        """Population.get for the keys pymoo's termination criteria read, with its shapes."""
        columns = {"X": self.X, "F": self.F, "G": self.G, "CV": self.CV[:, None],
                   "feas": self.feas, "FEAS": self.feas[:, None]}
        values = tuple(columns[k] for k in keys)
        return values[0] if len(values) == 1 else values


class UniqueRows(DefaultDuplicateElimination):
    """pymoo's DefaultDuplicateElimination applied to X arrays rather than populations.

    Its comparison of the new rows among themselves keeps the upper-triangle
    indices of the last sizes used instead of building them anew each time
    (about 0.3 ms per generation of 250); the distances compared are the same.
    """

    def __init__(self, epsilon):
        super().__init__(epsilon=epsilon, func=np.asarray)

    def calc_dist(self, pop, other=None):
        if other is not None:
            return super().calc_dist(pop, other)
        D = cdist(pop, pop)
        D[_upper_triangle(len(pop))] = np.inf
        return D


@functools.lru_cache(maxsize=8)
def _upper_triangle(n):
    return np.triu_indices(n)


class ArrayNSGA2(NSGA2):
    """NSGA2 whose `next` steps a generation on arrays (`pop` and `opt` are Individuals)."""

    def _setup(self, problem, **kwargs):
        super()._setup(problem, **kwargs)
        self.unique = UniqueRows(self.eliminate_duplicates.epsilon)

    def next(self):
        """Algorithm.next with infill, evaluation and advance on arrays."""
        if not self.is_initialized:
            self._initialize()
            X = self.unique.do(self.initialization.sampling._do(
                self.problem, self.pop_size, random_state=self.random_state))
            self.pop = self.survive(self.evaluate(X), n_survive=len(X))
            self.is_initialized = True
        else:
            X = self.offspring()
            if len(X) == 0:  # GeneticAlgorithm._infill: mating produced nothing new
                self.termination.force_termination = True
                self.pop = self.survive(self.pop, self.pop_size)
            else:
                merged = Individuals.merge(self.pop, self.evaluate(X))
                self.pop = self.survive(merged, self.pop_size)
        self._post_advance()

    def evaluate(self, X) -> Individuals:
        """Evaluator.eval: every new design is evaluated once and counted."""
        out = self.problem.evaluate(X, return_values_of=["F", "G"], return_as_dictionary=True)
        self.evaluator.n_eval += len(X)
        return Individuals.unranked(X, out["F"], out["G"])

    def offspring(self) -> np.ndarray:
        """InfillCriterion.do: mate until n_offsprings new, unique designs (or 100 tries)."""
        off = np.empty((0, self.problem.n_var))
        for _ in range(self.mating.n_max_iterations):
            n_remaining = self.n_offsprings - len(off)
            new = self.unique.do(self.mate(n_remaining), self.pop.X, off)
            off = np.concatenate([off, new[:n_remaining]])
            if len(off) >= self.n_offsprings:
                break
        return off

    def mate(self, n_offsprings) -> np.ndarray:
        """Mating._do: tournament, then Crossover.do, then Mutation.do."""
        crossover, mutation, rng = self.mating.crossover, self.mating.mutation, self.random_state
        n_matings = math.ceil(n_offsprings / crossover.n_offsprings)
        X = np.swapaxes(self.pop.X[self.tournament(n_matings, crossover.n_parents)], 0, 1)
        children = np.copy(X)  # a pair that is not crossed over passes on unchanged
        cross = rng.random(n_matings) < get(crossover.prob, size=n_matings)
        if np.any(cross):
            children[:, cross] = crossover._do(self.problem, X, random_state=rng)[:, cross]
        children = children.reshape(-1, X.shape[-1])
        mutated = mutation._do(self.problem, children, random_state=rng)
        mutate = rng.random(len(children)) <= get(mutation.prob, size=len(children))
        children[mutate] = mutated[mutate]
        return children

    def tournament(self, n_select, n_parents) -> np.ndarray:
        """TournamentSelection._do with NSGA-II's binary_tournament, vectorised.

        Infeasible in a pair: the smaller CV wins. Both feasible: the dominating
        one, else the larger crowding distance. Ties are drawn with
        `random_state.choice`, in pair order, as pymoo draws them.
        """
        pop, rng = self.pop, self.random_state
        n_random = n_select * n_parents * self.mating.selection.pressure
        P = random_permutations(math.ceil(n_random / len(pop)), len(pop), random_state=rng)
        a, b = P[:n_random].reshape(-1, self.mating.selection.pressure).T
        cv_a, cv_b, F_a, F_b = pop.CV[a], pop.CV[b], pop.F[a], pop.F[b]
        infeasible = (cv_a > 0.0) | (cv_b > 0.0)
        a_better, b_better = (F_a < F_b).any(axis=1), (F_b < F_a).any(axis=1)
        c_a, c_b = pop.crowding[a], pop.crowding[b]
        a_wins = np.where(infeasible, cv_a < cv_b,
                          (a_better & ~b_better) | ((a_better == b_better) & (c_a > c_b)))
        b_wins = np.where(infeasible, cv_b < cv_a,
                          (b_better & ~a_better) | ((a_better == b_better) & (c_b > c_a)))
        winners = np.where(a_wins, a, b)
        for i in np.flatnonzero(~a_wins & ~b_wins):
            winners[i] = rng.choice([a[i], b[i]])
        return winners.reshape(n_select, n_parents)

    def survive(self, pop, n_survive) -> Individuals:
        """Survival.do with RankAndCrowding: the feasible by rank and crowding, then the least infeasible."""
        n_survive = min(n_survive, len(pop))
        feasible, infeasible = np.flatnonzero(pop.feas), np.flatnonzero(~pop.feas)
        infeasible = infeasible[np.argsort(pop.CV[infeasible])]
        survivors = np.empty(0, dtype=int)
        if len(feasible) > 0:
            survivors = feasible[self.rank_and_crowd(pop, feasible, min(len(feasible), n_survive))]
        survivors = np.concatenate([survivors, infeasible[:n_survive - len(survivors)]])
        return pop.take(survivors)

    def rank_and_crowd(self, pop, feasible, n_survive) -> np.ndarray:
        """RankAndCrowding._do on pop[feasible]: sets rank and crowding, returns the survivors' positions."""
        survival, F = self.survival, pop.F[feasible]
        survivors: list[int] = []
        for k, front in enumerate(survival.nds.do(F, n_stop_if_ranked=n_survive)):
            keep = np.arange(len(front))
            n_remove = len(survivors) + len(front) - n_survive
            crowding = survival.crowding_func.do(F[front, :], n_remove=max(n_remove, 0))
            if n_remove > 0:  # the front that does not fit: the most crowded leave
                keep = randomized_argsort(crowding, order="descending", method="numpy",
                                          random_state=self.random_state)[:-n_remove]
            pop.rank[feasible[front]], pop.crowding[feasible[front]] = k, crowding
            survivors.extend(front[keep])
        return np.array(survivors, dtype=int)

    def _set_optimum(self, **kwargs):
        """NSGA2._set_optimum: the first front, or the least infeasible design if none is feasible."""
        pop = self.pop
        self.opt = pop.take(pop.rank == 0) if pop.feas.any() else pop.take([np.argmin(pop.CV)])


# --- the state a checkpoint holds: pymoo's internals, read and written here only ----------------

def next_generation(algorithm) -> int:
    """pymoo's counter n_iter as it stands after the generation that pymoo's callback is called for
    (`_post_advance` counts it only once the callback returns): the number of the next generation."""
    return algorithm.n_iter + 1


def forced(algorithm) -> bool:
    """Whether the algorithm forced its termination (mating found no new design, as pymoo's _infill)."""
    return bool(algorithm.termination.force_termination)


def random_state(algorithm) -> dict:
    """The state of the Generator every random number of pymoo 0.6.2 is drawn from."""
    return algorithm.random_state.bit_generator.state


def restore(algorithm, pop: Individuals, n_iter: int, n_eval: int, rng_state: dict) -> None:
    """Put a saved population, counters and Generator state into a freshly set-up ArrayNSGA2."""
    algorithm.pop = pop
    algorithm.n_iter, algorithm.evaluator.n_eval = n_iter, n_eval
    algorithm.random_state.bit_generator.state = rng_state
    algorithm.is_initialized, algorithm.start_time = True, time.time()
    algorithm._set_optimum()  # opt is a function of pop, as after the last survival


def criterion_state(t) -> dict:
    """The mutable state of a termination criterion and of those it holds, as plain values: `perc`,
    `force`; `criteria` of a DefaultTermination; `history` and `inner` of a RobustTermination (its
    sliding window and criterion); `counter` and `data` of a DeltaToleranceTermination (the previous
    update's: an array, a dict of the previous front, a float or None).

    MultiObjectiveSpaceTermination's delta_* attributes are left out: pymoo only writes them (for its
    verbose display), it never reads them back.
    """
    state: dict = {"perc": float(t.perc), "force": bool(t.force_termination)}
    if isinstance(t, DefaultTermination):
        state["criteria"] = [criterion_state(c) for c in t.criteria]
    if isinstance(t, RobustTermination):
        state["history"], state["inner"] = [float(p) for p in t.history], criterion_state(t.termination)
    if isinstance(t, DeltaToleranceTermination):
        state["counter"], state["data"] = t.counter, t.data
    return state


def restore_criterion(t, state: dict) -> None:
    """Put `criterion_state`'s values back into a criterion freshly built from the same settings."""
    t.perc, t.force_termination = state["perc"], state["force"]
    if isinstance(t, DefaultTermination):
        if state.get("criteria") is None or len(state["criteria"]) != len(t.criteria):
            raise ValueError("checkpoint does not match its termination")
        for saved, criterion in zip(state["criteria"], t.criteria):
            restore_criterion(criterion, saved)
    if isinstance(t, RobustTermination):
        if state.get("history") is None or state.get("inner") is None:
            raise ValueError("checkpoint does not match its termination")
        for perc in state["history"]:
            t.history.append(perc)
        restore_criterion(t.termination, state["inner"])
    if isinstance(t, DeltaToleranceTermination):
        if state.get("counter") is None:
            raise ValueError("checkpoint does not match its termination")
        t.counter, t.data = state["counter"], state["data"]
