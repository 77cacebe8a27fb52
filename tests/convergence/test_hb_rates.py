"""Measured convergence rates of hb (diffrax ``test_ode_order`` style: fit the slope).

- Duffing, X -> 0: omega tends to the first-order Eq. 42 and to the linear value; slopes of
  log|difference| against log X.
- Error against N_h at a fixed amplitude: exponential (spectral) for Duffing, the slope of
  log(error) against N; algebraic for contact and Jenkins, the slope against log N. The
  reference is the same problem at a much larger N with the same samples, so that the AFT sample
  error (which is not the subject here) largely cancels.
- Error against the number of AFT samples S at N_h = 15 for the contact gap.
"""
import numpy as np
import pytest

from hb.api import HBOptions, solve_point
from hb.firstorder import first_order
from systems import make_system

# Measured (this file, N_h and S below): Duffing X->0 slope vs Eq. 42 = 4.01 (the first harmonic
# correction to omega is O(X^4)), vs linear = 2.00; Duffing spectral rate 3.27 (X = 1.0) and 2.38
# (X = 1.3) per harmonic (error ~ exp(-b N)); contact X = 2 m: N^-4.43; Jenkins X = 8 mm: N^-3.51;
# contact samples: S^-1.50.
SMALL_X_SLOPE_FIRST_ORDER = 3.8   # measured 4.01
SMALL_X_SLOPE_LINEAR = (1.9, 2.1)  # measured 2.00 (Eq. 42: omega - 1 ~ -3/16 k_nl X^2)
DUFFING_SPECTRAL_RATE = 2.0       # measured 2.38-3.27 per harmonic
CONTACT_ALGEBRAIC = -3.5          # measured -4.43
JENKINS_ALGEBRAIC = -2.5          # measured -3.51
CONTACT_SAMPLE_RATE = -1.0        # measured -1.50 (switches fall between samples)


def _slope(x, y):
    return float(np.polyfit(x, y, 1)[0])


def test_duffing_small_amplitude_limit():
    D = make_system("duffing")
    X = np.array([0.02, 0.04, 0.08, 0.16])
    w = np.array([solve_point(D, amplitude=x).omega for x in X])
    w1 = np.array([first_order(D, x)[1] for x in X])
    s1 = _slope(np.log(X), np.log(np.abs(w - w1)))
    s0 = _slope(np.log(X), np.log(np.abs(w - 1.0)))
    print(f"duffing X->0: |w - w_Eq42| ~ X^{s1:.2f}, |w - 1| ~ X^{s0:.2f}")
    assert s1 > SMALL_X_SLOPE_FIRST_ORDER
    assert SMALL_X_SLOPE_LINEAR[0] < s0 < SMALL_X_SLOPE_LINEAR[1]


@pytest.mark.parametrize("X", [1.0, 1.3])
def test_duffing_spectral_convergence(X):
    D = make_system("duffing")
    ref = solve_point(D, amplitude=X, harmonics=41).omega
    N = np.array([1, 3, 5, 7, 9])
    err = np.array([abs(solve_point(D, amplitude=X, harmonics=int(n)).omega - ref) for n in N])
    rate = -_slope(N, np.log(err))
    print(f"duffing X={X}: error vs N {err}, exp(-{rate:.2f} N)")
    assert rate > DUFFING_SPECTRAL_RATE


@pytest.mark.parametrize("name,X,N,ref_N,bound", [
    ("contact", 2.0, [4, 8, 16, 32], 128, CONTACT_ALGEBRAIC),
    ("jenkins", 0.008, [5, 9, 17, 33], 129, JENKINS_ALGEBRAIC),
])
def test_non_smooth_algebraic_convergence(name, X, N, ref_N, bound):
    system = make_system(name)
    opts = HBOptions(n_samples=4096)
    ref = solve_point(system, amplitude=X, harmonics=ref_N, options=opts)
    assert ref.converged
    err = []
    for n in N:
        s = solve_point(system, amplitude=X, harmonics=n, options=opts)
        assert s.converged
        err.append(abs(s.omega - ref.omega))
    p = _slope(np.log(N), np.log(err))
    print(f"{name} X={X}: error vs N {np.array(err)}, N^{p:.2f}")
    assert p < bound


def test_contact_sample_convergence():
    system = make_system("contact")
    ref = solve_point(system, amplitude=2.0, options=HBOptions(n_samples=16384))
    S = np.array([256, 512, 1024, 2048, 4096])
    err = np.array([abs(solve_point(system, amplitude=2.0, options=HBOptions(n_samples=int(s))).omega
                        - ref.omega) for s in S])
    p = _slope(np.log(S), np.log(err))
    print(f"contact samples: error vs S {err}, S^{p:.2f}")
    assert p < CONTACT_SAMPLE_RATE
