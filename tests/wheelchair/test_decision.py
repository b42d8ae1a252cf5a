"""Decision making on small fronts whose answers can be worked out by hand."""

import numpy as np
import pytest

from wheelchair.decision import (
    best_per_objective,
    compromise,
    knees,
    level_norms,
    normalise,
    tradeoff_table,
)

# f1 + f2 = 4: a straight front, symmetric about its middle point
LINE = np.array([[0, 4], [1, 3], [2, 2], [3, 1], [4, 0]], dtype=float)

# three objectives with ranges 10, 2 and (column 3) 4
CUBE = np.array([[0, 2, 4], [5, 0, 0], [10, 1, 2]], dtype=float)
PAPER = ["f1", "f2", "f3"]


def test_normalise_scales_each_objective_to_unit_range():
    N = normalise(np.array([[1.0, 10.0], [3.0, 30.0], [2.0, 20.0]]))
    np.testing.assert_allclose(N, [[0, 0], [1, 1], [0.5, 0.5]])


def test_normalise_maps_a_constant_objective_to_zero():
    N = normalise(np.array([[1.0, 7.0], [3.0, 7.0]]))
    np.testing.assert_array_equal(N, [[0, 0], [1, 0]])


def test_linear_front_norms():
    norms = level_norms(LINE, PAPER[:2])
    np.testing.assert_allclose(norms["1"], 1.0)
    np.testing.assert_allclose(norms["2"], np.sqrt([1, 0.625, 0.5, 0.625, 1]))
    np.testing.assert_allclose(norms["inf"], [1, 0.75, 0.5, 0.75, 1])
    np.testing.assert_allclose(norms["f1f2"], [1, 0.625, 0.5, 0.625, 1])


def test_two_norm_compromise_of_linear_front_is_its_middle():
    assert compromise(LINE, PAPER[:2]) == 2
    assert compromise(LINE, PAPER[:2], norm="inf") == 2


def test_infinity_norm_is_the_largest_normalised_objective():
    # normalised: [0, 1, 1], [0.5, 0, 0], [1, 0.5, 0.5]
    np.testing.assert_allclose(level_norms(CUBE, PAPER)["inf"], [1, 0.5, 1])
    np.testing.assert_allclose(level_norms(CUBE, PAPER)["1"], [2, 0.5, 2])
    assert compromise(CUBE, PAPER, norm="inf") == 1


def test_pairwise_forms_are_sums_of_squares():
    norms = level_norms(CUBE, PAPER)
    np.testing.assert_allclose(norms["f1f2"], [1, 0.25, 1.25])
    np.testing.assert_allclose(norms["f2f3"], [2, 0, 0.5])
    np.testing.assert_allclose(norms["f1f3"], [1, 0.25, 1.25])
    assert compromise(CUBE, PAPER, norm="f2f3") == 1


def test_pairwise_forms_exist_only_for_present_objectives():
    assert set(level_norms(LINE, PAPER[:2])) == {"1", "2", "inf", "f1f2"}
    assert set(level_norms(CUBE, PAPER)) == {"1", "2", "inf", "f1f2", "f2f3", "f1f3"}
    assert set(level_norms(LINE[:, :1], PAPER[:1])) == {"1", "2", "inf"}


def test_pairwise_forms_are_named_by_their_objectives():
    # a study of (f2, f3): its one pair is f2² + f3², not "f1f2"
    assert set(level_norms(LINE, ["f2", "f3"])) == {"1", "2", "inf", "f2f3"}
    # columns f1w, f2, f3 of CUBE: the same sums as test_pairwise_forms_are_sums_of_squares, under their names
    norms = level_norms(CUBE, ["f1w", "f2", "f3"])
    assert set(norms) == {"1", "2", "inf", "f1wf2", "f2f3", "f1wf3"}
    np.testing.assert_allclose(norms["f1wf2"], [1, 0.25, 1.25])
    np.testing.assert_allclose(norms["f2f3"], [2, 0, 0.5])
    assert compromise(LINE, ["f2", "f3"], norm="f2f3") == 2
    with pytest.raises(ValueError):
        level_norms(CUBE, ["f2", "f3"])  # one name per column


def test_compromise_rejects_unknown_norm_and_empty_front():
    with pytest.raises(ValueError):
        compromise(LINE, PAPER[:2], norm="f2f3")
    with pytest.raises(ValueError):
        compromise(np.empty((0, 2)), PAPER[:2])


def test_knee_of_a_sharp_corner():
    F = np.array([[0, 1], [0.1, 0.1], [1, 0]])
    assert knees(F) == [1]


def test_knees_of_degenerate_fronts_are_empty():
    assert knees(np.empty((0, 2))) == []
    assert knees(LINE[:2]) == []
    assert knees(np.ones((5, 2))) == []
    assert knees(LINE[:, :1]) == []


def test_knee_of_two_straight_pieces_is_their_corner():
    # Pieces of slopes -9 and -1/9 meeting at (0.1, 0.1), 20 steps each. From any other point a
    # neighbour is one unit better in one objective for 1/9 unit worse in the other; from the corner
    # every neighbour costs 9 units per unit won. So the corner alone stands out, in any units.
    s = np.linspace(0, 1, 21)
    F = np.vstack([np.column_stack([0.1 * s, 1 - 0.9 * s]), np.column_stack([0.1 + 0.9 * s[1:], 0.1 - 0.1 * s[1:]])])
    assert F[20].tolist() == pytest.approx([0.1, 0.1])
    assert knees(F) == [20]
    assert knees(F * [3.0, 50.0] + [1.0, 7.0]) == [20]


def test_best_per_objective():
    assert best_per_objective(LINE) == [0, 4]
    assert best_per_objective(CUBE) == [0, 1, 1]


def test_tradeoff_table_has_compromise_and_best_rows():
    X = np.array([[10.0, 1.0], [20.0, 2.0], [30.0, 3.0], [40.0, 4.0], [50.0, 5.0]])
    table = tradeoff_table(X, LINE, ["m_s", "K_s"], ["f1", "f2"])
    assert [r["label"] for r in table["rows"]] == ["compromise", "best f1", "best f2"]
    assert [r["index"] for r in table["rows"]] == [2, 0, 4]
    assert table["rows"][0]["x"] == {"m_s": 30.0, "K_s": 3.0}
    assert table["rows"][0]["f"] == {"f1": 2.0, "f2": 2.0}
    assert table["rows"][2]["f"] == {"f1": 4.0, "f2": 0.0}
    assert table["norm"] == "2" and table["objectives"] == ["f1", "f2"]
    pairs = tradeoff_table(X, LINE, ["m_s", "K_s"], ["f2", "f3"], norm="f2f3")  # a study of (f2, f3)
    assert pairs["rows"][0]["index"] == 2 and pairs["norm"] == "f2f3"
