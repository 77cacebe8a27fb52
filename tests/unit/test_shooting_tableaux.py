"""Butcher tableaux are validated data (consistency, order conditions, dense output)."""
import numpy as np
import pytest

from shooting.engine.tableaux import DOP853, DP54, TABLEAUX, ButcherTableau
from systems.errors import InputError

# order conditions hold to rounding of the published literals
ORDER_TOL = 1e-13


@pytest.mark.parametrize("tab", list(TABLEAUX.values()), ids=list(TABLEAUX))
def test_order_conditions_of_tall_and_bushy_trees(tab):
    assert tab.linear_order_defects().max() < ORDER_TOL


def test_dop853_fails_the_ninth_order_condition():
    # a check that cannot fail is no check: the 8th-order method must miss order 9
    s = DOP853.stages
    b, c = DOP853.b, DOP853.c[:s]
    assert abs(b @ c**8 - 1.0 / 9.0) > 1e-8


@pytest.mark.parametrize("tab", list(TABLEAUX.values()), ids=list(TABLEAUX))
def test_dense_output_reproduces_polynomials(tab):
    # u' = t^k integrates exactly by the interpolant up to its order: u(theta h) = (theta h)^(k+1)/(k+1)
    h = 0.7
    for k in range(tab.dense_order):
        K = (tab.c * h) ** k
        for theta in (0.25, 0.5, 0.9):
            weights = tab.dense @ theta ** np.arange(1, tab.dense.shape[1] + 1)
            assert h * weights @ K == pytest.approx((theta * h) ** (k + 1) / (k + 1), rel=1e-12, abs=1e-15)


def _fields(tab):
    return dict(name=tab.name, order=tab.order, error_order=tab.error_order,
                dense_order=tab.dense_order, a=tab.a, c=tab.c, b=tab.b, e=tab.e,
                e_aux=tab.e_aux, dense=tab.dense)


def test_rejects_inconsistent_row_sums():
    f = _fields(DP54)
    c = f["c"].copy()
    c[2] += 1e-6
    with pytest.raises(InputError, match="row sums"):
        ButcherTableau(**{**f, "c": c})


def test_rejects_implicit_tableau():
    f = _fields(DP54)
    a = f["a"].copy()
    a[1, 1] = 0.1
    with pytest.raises(InputError, match="strictly lower triangular"):
        ButcherTableau(**{**f, "a": a})


def test_rejects_bad_weights_and_shapes():
    f = _fields(DP54)
    with pytest.raises(InputError, match="sum b = 1"):
        ButcherTableau(**{**f, "b": f["b"] * 1.01})
    with pytest.raises(InputError, match="e and e_aux"):
        ButcherTableau(**{**f, "e": f["e"][:-1]})
    with pytest.raises(InputError, match="dense must have"):
        ButcherTableau(**{**f, "dense": f["dense"][:-1]})
