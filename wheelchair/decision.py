"""Choosing one design on a Pareto front: level diagrams, compromise, knees.

Level diagrams (MODEL.md §9; Blasco et al. 2008) place every solution at the
height of a norm of its normalised objectives, so the same solution sits at
the same height in every panel; the minimum of the chosen norm is the
suggested compromise. All functions take F of shape (n, n_obj), minimised;
`names` are the objectives of F's columns, in order.
"""

import warnings

import numpy as np
from pymoo.mcdm.high_tradeoff import HighTradeoffPoints

PAIRS = ((0, 1), (1, 2), (0, 2))  # the paper's order: f1f2, f2f3, f1f3


def normalise(F) -> np.ndarray:
    """Min-max scale each objective over the front to [0, 1].

    A constant objective does not discriminate between solutions, so it maps
    to 0 instead of dividing by zero.
    """
    F = np.asarray(F, dtype=float)
    if len(F) == 0:
        return F.copy()
    low, span = F.min(axis=0), np.ptp(F, axis=0)
    return np.divide(F - low, span, out=np.zeros_like(F), where=span > 0)


def level_norms(F, names) -> dict[str, np.ndarray]:
    """The norms the paper offers, one value per solution.

    "1", "2", "inf" run over all objectives; the paper's pair-wise forms
    f̂_i² + f̂_j² (sums of squares, no root, Eq. 60) over the first three
    objectives, only for the pairs that exist, each named by its two
    objectives: "f2f3" on a study of (f2, f3) is f̂_2² + f̂_3².
    """
    N = normalise(F)  # in [0, 1], so no absolute values needed
    names = list(names)
    if N.ndim != 2 or len(names) != N.shape[1]:
        raise ValueError(f"{len(names)} objective names for F of shape {N.shape}")
    norms = {"1": N.sum(axis=1), "2": np.sqrt((N**2).sum(axis=1)), "inf": N.max(axis=1)}
    for i, j in PAIRS:
        if j < N.shape[1]:
            norms[names[i] + names[j]] = N[:, i] ** 2 + N[:, j] ** 2
    return norms


def compromise(F, names, norm: str = "2") -> int:
    """Index of the solution closest to the ideal point in the chosen norm."""
    norms = level_norms(F, names)
    if norm not in norms:
        raise ValueError(f"norm must be one of {sorted(norms)}, not {norm!r}")
    if len(norms[norm]) == 0:
        raise ValueError("an empty front has no compromise")
    return int(np.argmin(norms[norm]))


def knees(F) -> list[int]:
    """Solutions whose trade-off with their neighbours stands out (pymoo).

    HighTradeoffPoints looks for neighbours within a fixed radius, so it runs on
    the normalised front. It needs a few solutions and two objectives; where it
    finds nothing (or cannot work) there is no knee, hence an empty list.
    """
    F = np.asarray(F, dtype=float)
    if F.ndim != 2 or F.shape[1] < 2 or len(F) < 3:
        return []
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        try:
            found = HighTradeoffPoints().do(normalise(F))
        except ValueError:  # every trade-off undefined (e.g. duplicates)
            return []
    return [] if found is None else sorted(int(i) for i in found)


def best_per_objective(F) -> list[int]:
    """Index of the best solution for each objective, in objective order."""
    return [int(i) for i in np.argmin(np.asarray(F, dtype=float), axis=0)]


def tradeoff_table(X, F, var_names, obj_names, norm: str = "2") -> dict:
    """The compromise and the best design per objective, like the paper's Tab. 8.

    JSON-ready: each row names its design, its index in the front, and its
    variables and objectives by name.
    """
    X, F = np.asarray(X, dtype=float), np.asarray(F, dtype=float)

    def row(label, i):
        return {"label": label, "index": i,
                "x": dict(zip(var_names, map(float, X[i]))),
                "f": dict(zip(obj_names, map(float, F[i])))}

    rows = [row("compromise", compromise(F, obj_names, norm))]
    rows += [row(f"best {name}", i) for name, i in zip(obj_names, best_per_objective(F))]
    return {"norm": norm, "variables": list(var_names), "objectives": list(obj_names),
            "rows": rows}
