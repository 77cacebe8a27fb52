"""compare.branches: a curve against amplitude is cut where it turns back in X1, so no plotted
line joins two orbits of one amplitude."""
import numpy as np

from compare.branches import Segment, fold_indices, segment_of, split_at_folds


def _rows(X, w=None):
    w = np.arange(len(X), dtype=float) if w is None else w
    return [{"X1": float(x), "omega": float(o)} for x, o in zip(X, w)]


def test_fold_indices_are_the_turning_points():
    assert fold_indices([1, 2, 3, 2, 1, 2]) == [2, 4]
    assert fold_indices([1, 2, 3]) == []
    assert fold_indices([3, 2]) == []


def test_split_at_folds_gives_monotonic_pieces_that_meet():
    X = [1.0, 2.0, 3.0, 2.5, 2.0, 2.2, 4.0]
    pieces = split_at_folds(_rows(X))
    assert [[r["X1"] for r in p] for p in pieces] == [[1.0, 2.0, 3.0], [3.0, 2.5, 2.0], [2.0, 2.2, 4.0]]
    for p in pieces:  # single-valued in X1: no line between two orbits of one amplitude
        d = np.diff([r["X1"] for r in p])
        assert np.all(d > 0) or np.all(d < 0)


def test_split_without_folds_is_one_piece():
    rows = _rows([1.0, 2.0, 3.0])
    assert split_at_folds(rows) == [rows]
    assert split_at_folds([]) == []


def test_segment_of_picks_the_branch_nearest_in_omega():
    up = Segment("branch 1", _rows([1.0, 2.0, 3.0], [10.0, 9.0, 8.0]))
    down = Segment("branch 2", _rows([3.0, 2.0, 1.0], [8.0, 5.0, 2.0]))
    assert segment_of([up, down], 2.0, 9.1) == 0
    assert segment_of([up, down], 2.0, 5.2) == 1
    assert segment_of([up, down], 1.5, 3.6) == 1  # interpolated: 3.5 on branch 2, 9.5 on branch 1
