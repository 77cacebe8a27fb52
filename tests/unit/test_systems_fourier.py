"""systems.fourier: the convention (plain mean, cos/sin per harmonic), round trips, derivative
against finite differences, time shift against resampling, and the Eq. 2 converters."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from systems import InputError, eq2_to_mean, mean_to_eq2
from systems.fourier import (amplitude, derivative, from_samples, phase, time_points, time_shift,
                             to_samples)

ROUNDOFF = 1e-12
# Central-difference step as a fraction of the period: large enough that roundoff (~eps / h^2
# for the second difference) stays far below the h^2 truncation error whose rate is measured.
FD_STEP = 1e-3


def random_coeffs(rng, n_h, trailing=(2,)):
    c = rng.standard_normal((n_h + 1,) + trailing)
    s = rng.standard_normal((n_h + 1,) + trailing)
    s[0] = 0.0
    return c, s


def direct_samples(c, s, omega, t):
    n = np.arange(c.shape[0])
    arg = np.multiply.outer(t, n * omega)  # (S, N + 1)
    return np.tensordot(np.cos(arg), c, axes=(1, 0)) + np.tensordot(np.sin(arg), s, axes=(1, 0))


def test_to_samples_is_the_stated_series():
    rng = np.random.default_rng(0)
    c, s = random_coeffs(rng, 5)
    omega, S = 2.3, 17
    t = time_points(omega, S)
    np.testing.assert_allclose(t[1] - t[0], 2 * np.pi / omega / S)
    np.testing.assert_allclose(to_samples(c, s, S), direct_samples(c, s, omega, t), atol=ROUNDOFF * 10)


@settings(max_examples=40, deadline=None)
@given(n_h=st.integers(1, 12), extra=st.integers(0, 20), seed=st.integers(0, 2 ** 16))
def test_round_trip(n_h, extra, seed):
    rng = np.random.default_rng(seed)
    c, s = random_coeffs(rng, n_h, (3,))
    S = 2 * n_h + 1 + extra
    c2, s2 = from_samples(to_samples(c, s, S), n_h)
    np.testing.assert_allclose(c2, c, atol=ROUNDOFF * 10)
    np.testing.assert_allclose(s2, s, atol=ROUNDOFF * 10)


def test_mean_is_the_plain_mean_and_eq2_converters():
    x = 0.7 + np.sin(np.linspace(0, 2 * np.pi, 32, endpoint=False))
    c, s = from_samples(x, 3)
    assert c[0] == pytest.approx(np.mean(x)) and s[0] == 0.0
    assert mean_to_eq2(c[0]) / np.sqrt(2) == pytest.approx(c[0])  # x = X_0c / sqrt 2 + ... (Eq. 2)
    np.testing.assert_allclose(eq2_to_mean(mean_to_eq2([0.3, -1.2])), [0.3, -1.2], rtol=ROUNDOFF)
    assert eq2_to_mean(np.sqrt(2.0)) == pytest.approx(1.0)


def test_derivative_against_finite_differences():
    """Central differences of the sampled signal converge to the derivative coefficients at
    second order: the error falls 4x when h halves, and is below the truncation bound
    (N w h)^2 / 6 (first) or / 12 (second derivative) of the highest harmonic, times 2."""
    rng = np.random.default_rng(1)
    N, omega = 4, 1.7
    c, s = random_coeffs(rng, N)
    T = 2 * np.pi / omega
    t = np.linspace(0, T, 11)
    x = lambda tt: direct_samples(c, s, omega, tt)
    fds = {1: lambda h: (x(t + h) - x(t - h)) / (2 * h),
           2: lambda h: (x(t + h) - 2 * x(t) + x(t - h)) / h ** 2}
    for order, denom in ((1, 6.0), (2, 12.0)):
        dc, ds = derivative(c, s, omega, order)
        exact = direct_samples(dc, ds, omega, t)
        errs = [np.abs(fds[order](h) - exact).max() for h in (FD_STEP * T, 0.5 * FD_STEP * T)]
        assert errs[0] <= 2 * (N * omega * FD_STEP * T) ** 2 / denom * np.abs(exact).max()
        assert np.log2(errs[0] / errs[1]) == pytest.approx(2.0, abs=0.1)
    assert derivative(c, s, omega, 1)[0][0].tolist() == [0.0, 0.0]  # the mean has no rate


def test_time_shift_against_direct_evaluation():
    rng = np.random.default_rng(2)
    c, s = random_coeffs(rng, 6)
    omega, tau = 0.8, 1.234
    t = np.linspace(0, 5, 23)
    c2, s2 = time_shift(c, s, omega, tau)
    np.testing.assert_allclose(direct_samples(c2, s2, omega, t), direct_samples(c, s, omega, t + tau),
                               atol=ROUNDOFF * 10)
    np.testing.assert_allclose(amplitude(c2, s2), amplitude(c, s), rtol=ROUNDOFF)


def test_phase_convention():
    """f = F cos(w t), x = X sin(w t): the displacement lags the force by pi/2 (Eqs. 36-37, 4)."""
    assert phase(1.0, 0.0) == 0.0
    assert phase(0.0, 1.0) == pytest.approx(np.pi / 2)
    assert amplitude(3.0, 4.0) == pytest.approx(5.0)


@pytest.mark.parametrize("call, match", [
    (lambda: to_samples(np.zeros(3), np.zeros(4), 8), "cos and sin must have one shape"),
    (lambda: to_samples(np.zeros(4), np.zeros(4), 6), "n_samples must be >= 7"),
    (lambda: from_samples(np.zeros(6), 3), "n_samples must be >= 7"),
    (lambda: from_samples(np.zeros(6), -1), "n_harmonics must be >= 0"),
    (lambda: from_samples(np.zeros(6), 1.5), "n_harmonics must be an integer"),
])
def test_validation_errors(call, match):
    with pytest.raises(InputError, match=match):
        call()
