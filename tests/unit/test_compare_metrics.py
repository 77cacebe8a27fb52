"""compare's bookkeeping: checks, branch matching, rate fits, tolerance factors."""
import numpy as np
import pytest

from compare.cases import Point, branch_matches, subset
from compare.convergence import fit_rates
from compare.metrics import make_check, make_estimate, relative
from compare.tolerances import (REFERENCE_HARMONICS, TRUNCATION_MARGIN, identifier_tolerance, reference_factor,
                                truncation_factor)
from systems import Branch, PeriodicSolution


def _sol(X, omega=1.0):
    z = np.zeros((4, 1))
    xs = z.copy()
    xs[1, 0] = X
    fc = z.copy()
    fc[1, 0] = 0.1 * X
    return PeriodicSolution(system="duffing", solver="hb", scenario="baseline", omega=omega,
                            x_cos=z, x_sin=xs, f_cos=fc, f_sin=z)


def test_check_passes_only_within_every_point_tolerance():
    c = make_check(system="s", scenario="b", kind="k", quantity="q", diffs=[1e-9, 5e-8],
                   tolerances=[1e-8, 1e-7], amplitudes=[0.1, 0.2], rule="r")
    assert c.passed and c.margin == pytest.approx(0.5) and c.worst_amplitude == 0.2
    c = make_check(system="s", scenario="b", kind="k", quantity="q", diffs=[2e-8, 5e-8],
                   tolerances=[1e-8, 1e-7], amplitudes=[0.1, 0.2], rule="r")
    assert not c.passed and c.worst_amplitude == 0.1


def test_check_reports_the_largest_difference_with_the_tolerance_at_that_same_point():
    # the largest difference (5e-8 at 0.2, tolerance 1e-7 there) is not the worst margin (2 at 0.1)
    c = make_check(system="s", scenario="b", kind="k", quantity="q", diffs=[2e-8, 5e-8],
                   tolerances=[1e-8, 1e-7], amplitudes=[0.1, 0.2], rule="r")
    assert (c.value, c.value_tolerance, c.value_amplitude) == (5e-8, 1e-7, 0.2)
    assert (c.margin, c.tolerance, c.worst_amplitude) == (pytest.approx(2.0), 1e-8, 0.1)
    # a point without a difference fails the check; the largest difference is over the others
    c = make_check(system="s", scenario="b", kind="k", quantity="q", diffs=[3e-9, np.nan],
                   tolerances=[1e-8, 1e-7], amplitudes=[0.1, 0.2], rule="r")
    assert c.margin == np.inf and c.worst_amplitude == 0.2 and (c.value, c.value_amplitude) == (3e-9, 0.1)


def test_estimate_reports_the_largest_measured_error_beside_its_estimate():
    e = make_estimate(system="s", scenario="b", quantity="q", measured=[1e-6, 4e-6, np.nan, 1e-12],
                      estimates=[2e-6, 5e-6, 1e-6, 0.0], amplitudes=[0.1, 0.2, 0.3, 0.4], floor=1e-8, rule="r")
    assert (e.measured, e.estimate, e.amplitude, e.n_points) == (4e-6, 5e-6, 0.2, 3)
    assert e.ratio_range == pytest.approx((0.5, 0.8))  # not over the point below the floor
    e = make_estimate(system="s", scenario="b", quantity="q", measured=[1e-12], estimates=[0.0],
                      amplitudes=[0.1], floor=1e-8, rule="r")
    assert e.n_points == 1 and np.isnan(e.ratio_range).all()


def test_nan_difference_and_empty_check_fail():
    c = make_check(system="s", scenario="b", kind="k", quantity="q", diffs=[0.0, np.nan],
                   tolerances=1.0, amplitudes=[0.1, 0.2], rule="r")
    assert not c.passed
    c = make_check(system="s", scenario="b", kind="k", quantity="q", diffs=[], tolerances=1.0,
                   amplitudes=[], rule="r")
    assert not c.passed and c.n_points == 0


def test_branch_matches_find_every_orbit_of_a_winding_curve():
    # amplitudes go up, back down and up again: X = 0.25 is crossed three times
    amps = [0.1, 0.2, 0.3, 0.22, 0.15, 0.28, 0.4]
    br = Branch(solutions=tuple(_sol(a, omega=1.0 + i) for i, a in enumerate(amps)))
    m = [t for t in branch_matches(br, [0.25]) if t[0] == 0.25]
    assert [k for _, k, _ in m] == [0, 1, 2]
    assert [g.omega for _, _, g in m] == [3.0, 4.0, 6.0]  # nearest segment end in log X


def test_branch_matches_beyond_the_curve_start_from_its_nearest_point():
    br = Branch(solutions=tuple(_sol(a) for a in (0.1, 0.2)))
    (X, k, g), = branch_matches(br, [0.5])
    assert (X, k, g.amplitude) == (0.5, 0, 0.2)


def test_subset_keeps_ends_and_only_converged_points():
    pts = [Point(amplitude=a, match=0, solution=_sol(a)) for a in np.linspace(0.1, 1, 10)]
    pts.insert(3, Point(amplitude=0.33, match=0, solution=None, message="failed"))
    chosen = subset(pts, 3)
    assert [p.amplitude for p in chosen] == pytest.approx([0.1, 0.5, 1.0])


@pytest.mark.parametrize("p", [1.0, 2.5])
def test_algebraic_rate_is_recovered(p):
    N = np.array([1, 3, 5, 7, 11, 15, 21, 31])
    model, rate, alg = fit_rates(N, 0.3 * N ** -p)
    assert model == "algebraic" and rate == pytest.approx(p, rel=1e-9) and alg == pytest.approx(p)


def test_exponential_rate_is_recovered_and_floor_points_ignored():
    N = np.array([1, 3, 5, 7, 9, 11, 15])
    e = np.maximum(0.1 * np.exp(-1.7 * N), 1e-16)  # N >= 15 sits at the floor
    model, rate, _ = fit_rates(N, e)
    assert model == "exponential" and rate == pytest.approx(1.7, rel=1e-9)


def test_truncation_factor_bounds_the_exact_error():
    # e(N) = C N^-p: the exact error at 15 is the 15-vs-N_ref difference times 1/(1 - (15/N_ref)^p)
    for p in (1.0, 3.0):
        diff = 15.0 ** -p - float(REFERENCE_HARMONICS) ** -p
        assert truncation_factor(p, 15) * diff == pytest.approx(TRUNCATION_MARGIN * 15.0 ** -p)
    assert truncation_factor(None, 15) == truncation_factor(1.0, 15)


def test_reference_factor_bounds_the_refined_error():
    # e(N) = C N^-p: the refined error e(N_ref) is the 15-vs-N_ref difference / ((N_ref/15)^p - 1)
    for p in (1.0, 3.0):
        diff = 15.0 ** -p - float(REFERENCE_HARMONICS) ** -p
        assert reference_factor(p, 15) * diff == pytest.approx(TRUNCATION_MARGIN * REFERENCE_HARMONICS ** -p)


def test_identifier_tolerance_covers_the_frf_bias():
    # FRF assumes 90 degrees: relative bias 1/sin(pi/2 - e) - 1 for a phase error e
    for e in (0.0, 1e-4, 0.1, 0.4):
        assert 1.0 / np.cos(e) - 1.0 <= identifier_tolerance(e)


def test_relative_uses_the_second_argument_as_reference():
    assert relative(1.1, 1.0) == pytest.approx(0.1)
