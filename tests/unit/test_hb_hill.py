"""hb.hill: Floquet exponents by Hill's method against the closed form of a linear oscillator and
against shooting's monodromy matrix (an independent computation) along the paper's curves."""
import numpy as np
import pytest

import hb
import shooting
from hb.hill import hill
from systems import make_system


def _sorted(mu):
    mu = np.asarray(mu, dtype=complex)
    return mu[np.lexsort((mu.imag, np.abs(mu)))]


def test_linear_oscillator_exponents_are_exact():
    """``lambda = -zeta w0 +- i w0 sqrt(1 - zeta^2)``: each eigenvector is one exponential, the
    criterion picks the centred copy exactly."""
    s = make_system("duffing", k_nl=0.0)
    r = hill(s, hb.solve_point(s, amplitude=0.5))
    zeta = 0.025
    want = -zeta + 1j * np.sqrt(1 - zeta**2)
    np.testing.assert_allclose(np.sort_complex(r.exponents), [np.conj(want), want], rtol=1e-12)
    assert r.spread == 0.0 and r.stable


# Hill (N_h = 15) against shooting's Floquet multipliers on the Duffing baseline curve: measured
# 2.6e-8, 3.5e-7, 2.3e-6, 9.4e-5 at X1 = 0.5, 1.0, 1.3, 1.5 m (hb's truncation near the
# separatrix); the tolerance is 10x
DUFFING = [(0.5, 3e-7), (1.0, 4e-6), (1.3, 3e-5), (1.5, 1e-3)]


@pytest.mark.parametrize("X, tol", DUFFING)
def test_duffing_multipliers_agree_with_shooting(X, tol):
    system = make_system("duffing")
    h = hb.solve_point(system, amplitude=X)
    sh = shooting.solve_point(system, amplitude=X, guess=h)
    r = hill(system, h)
    assert sh.converged and r.stable is sh.stable is True
    assert np.abs(_sorted(r.multipliers) - _sorted(sh.floquet)).max() < tol


def test_contact_kink_converges_slowly_but_the_verdict_agrees():
    """The contact law's kink gives Hill's matrix slowly decaying Fourier coefficients: at
    X1 = 1 m the multipliers' moduli are 0.8795 (twice) at N_h = 15 against shooting's 0.9083 and
    0.8516, and their product (Liouville: det = exp(-c T / m)) is exact at any N_h."""
    system = make_system("contact")
    h = hb.solve_point(system, amplitude=1.0)
    sh = shooting.solve_point(system, amplitude=1.0, guess=h)
    r = hill(system, h)
    assert r.stable is sh.stable is True
    assert np.prod(r.multipliers) == pytest.approx(np.prod(sh.floquet), rel=1e-6)
    assert np.abs(np.abs(_sorted(r.multipliers)) - np.abs(_sorted(sh.floquet))).max() < 0.05


def test_hysteretic_elements_have_no_hill_stability():
    """A slider's linearization remembers the last slip: for e^{lambda t} perturbations that
    memory carries e^{-lambda (t - t_slip)}, which the periodic AFT tangent does not: Hill's
    method as built is not valid there, and says so by returning None."""
    system = make_system("jenkins")
    assert hill(system, hb.solve_point(system, amplitude=0.01)) is None


def test_rate_dependent_law_enters_through_its_velocity_operator():
    """duffing_quadratic at 1 m: Hill against shooting within 1e-5 (measured 9.1e-7; shooting's
    monodromy of the |v| v kink, not located as an event, is good to ~1e-6). Without ``J_v`` in
    ``D1`` the multipliers miss by 7.7e-2."""
    system = make_system("duffing_quadratic")
    h = hb.solve_point(system, amplitude=1.0)
    sh = shooting.solve_point(system, amplitude=1.0, guess=h)
    r = hill(system, h)
    assert np.abs(_sorted(r.multipliers) - _sorted(sh.floquet)).max() < 1e-5
