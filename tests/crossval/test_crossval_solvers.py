"""Cross-checks through compare.crosscheck: hb against shooting, PLL against shooting,
identifiers against each other, hb against the analytic approximations.

The default set runs the quick plan on the baseline scenario; the full plan on every scenario is
marked slow. A kind of check that did not run fails with the case's notes (a solver that cannot
be imported raises ImportError from the registry, compare.solvers): nothing is skipped.
"""
import pytest

from compare.convergence import study
from compare.crosscheck import FULL, QUICK, run_caseset

SYSTEMS = ("duffing", "contact", "jenkins")
_CACHE = {}


def _caseset(system, scenario, plan):
    key = (system, scenario, plan)
    if key not in _CACHE:
        rate = study(system, plan.convergence_harmonics).algebraic_rate
        _CACHE[key] = run_caseset(system, scenario, plan, rate=rate)
    return _CACHE[key]


def _checks(cs, kind):
    found = [c for c in cs.checks if c.kind.startswith(kind)]
    assert found, "; ".join(cs.notes) or f"no {kind} checks for {cs.system}/{cs.scenario}"
    return found


def _assert_all(checks):
    bad = [f"{c.kind} {c.quantity}: {c.value:.3g} > tol {c.tolerance:.3g} at X1 = {c.worst_amplitude:.4g} m "
           f"({c.n_points} points)" for c in checks if not c.passed]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("system", SYSTEMS)
def test_identifiers_agree_on_every_hb_point(system):
    _assert_all(_checks(_caseset(system, "baseline", QUICK), "identifiers (hb)"))


@pytest.mark.parametrize("system", SYSTEMS)
def test_first_order_is_exact_to_the_neglected_harmonics(system):
    _assert_all(_checks(_caseset(system, "baseline", QUICK), "first-order"))


def test_duffing_second_order_gains_one_order_of_the_harmonics():
    _assert_all(_checks(_caseset("duffing", "baseline", QUICK), "second-order"))


@pytest.mark.parametrize("system", SYSTEMS)
def test_shooting_against_the_refined_hb(system):
    _assert_all(_checks(_caseset(system, "baseline", QUICK), "shooting-refined-hb"))


def test_pll_against_shooting_duffing():
    _assert_all(_checks(_caseset("duffing", "baseline", QUICK), "pll-shooting"))


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ("baseline", "mppr", "ec"))
@pytest.mark.parametrize("system", SYSTEMS)
def test_full_cross_validation(system, scenario):
    _assert_all(_checks(_caseset(system, scenario, FULL), ""))
