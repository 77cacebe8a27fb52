"""The organization of the Jenkins baseline phase-resonance curve (compare.cases.run_curves):
hb's branch from the stuck state and its large-slip branch end at the same orbit, and every
turning point in X1 that shooting's continuation passes is one of hb's."""
import numpy as np
import pytest

from compare.cases import JUNCTION_MATCH, run_curves
from compare.findings import FOLD_MATCH


@pytest.fixture(scope="module")
def curves():
    return run_curves("jenkins")


def test_the_two_hb_branches_join(curves):
    assert curves.junction is not None
    X, w, F = curves.junction
    # measured at N_h = 31 and 63 (docs/findings.md): X1 = 0.05923 / 0.05925 m, omega 0.62482 / 0.62489
    assert X == pytest.approx(0.05924, rel=10 * JUNCTION_MATCH)
    assert w == pytest.approx(0.62485, rel=10 * JUNCTION_MATCH)


def test_large_slip_branch_is_monotone_to_the_top(curves):
    up = curves.hb["large_up"]
    assert up.amplitude[-1] == pytest.approx(0.5) and np.all(np.diff(up.amplitude) > 0)
    sh = curves.shooting["large_up"]
    assert sh[-1].omega == pytest.approx(up[-1].omega, rel=1e-3)   # hb N_h = 31 truncation there: 1e-4


def test_shooting_turning_points_are_hbs(curves):
    hbf = curves.folds[("hb", "stuck")] + curves.folds[("hb", "large_down")]
    shf = curves.folds[("shooting", "stuck")] + curves.folds[("shooting", "large_down")]
    assert len(shf) >= 5
    for Xs, ws in shf:
        assert any(abs(Xs - Xh) <= FOLD_MATCH * Xh and abs(ws - wh) <= FOLD_MATCH * wh for Xh, wh in hbf), (Xs, ws)
