"""hb against shooting in the experimental-conditions scenario (paper Section 6): the two solvers
implement the shaker independently (coupled harmonic balance vs time integration of the coupled
state), so their agreement checks both. Duffing at N_h = 15 to 1e-8 (omega, F_1, zeta and the
uncontrolled force harmonics, which are not in phase resonance: paper Fig. 11e-f); for contact
and Jenkins the difference shrinks with N_h at the rate the baseline shows in the same test."""
import numpy as np
import pytest

import hb
import shooting
from compare.identifiers import identify
from systems import make_system

AGREE = 1e-8           # acceptance: Duffing, N_h = 15 (hb is spectrally converged there)
PHASE_FLOOR = 1e-6     # harmonics below this fraction of F_1 carry no meaningful phase
PHASE_TOL = 1e-6       # rad, harmonics above the floor
SHRINK = 0.1           # N_h = 7 -> 63: the difference falls by at least a decade (measured: 1.5-4)
BASELINE_FACTOR = 1.0  # EC difference at most the baseline's at every N_h (measured ratio <= 0.8)


@pytest.mark.parametrize("X", [0.3, 1.0, 1.3])
def test_duffing_agrees_at_15_harmonics(X):
    system = make_system("duffing")
    h = hb.solve_point(system, amplitude=X, scenario="ec")
    s = shooting.solve_point(system, amplitude=X, scenario="ec", guess=h)
    assert h.converged and s.converged
    assert s.omega == pytest.approx(h.omega, rel=AGREE)
    assert s.force_amplitude == pytest.approx(h.force_amplitude, rel=AGREE)
    zh, zs = identify(h, system), identify(s, system)
    for key in zh:
        assert zs[key] == pytest.approx(zh[key], rel=AGREE), key
    Fh, Fs = np.hypot(h.f_cos[:, 0], h.f_sin[:, 0]), np.hypot(s.f_cos[:, 0], s.f_sin[:, 0])
    np.testing.assert_allclose(Fs, Fh, rtol=0, atol=AGREE * h.force_amplitude)
    big = Fh > PHASE_FLOOR * h.force_amplitude
    ph, ps = np.arctan2(h.f_sin[big, 0], h.f_cos[big, 0]), np.arctan2(s.f_sin[big, 0], s.f_cos[big, 0])
    np.testing.assert_allclose(np.angle(np.exp(1j * (ps - ph))), 0.0, atol=PHASE_TOL)
    # not in phase resonance: the third force harmonic is neither in phase nor in quadrature
    # with the third displacement harmonic
    lag3 = np.arctan2(h.x_sin[3, 0], h.x_cos[3, 0]) - np.arctan2(h.f_sin[3, 0], h.f_cos[3, 0])
    assert abs(abs(np.angle(np.exp(1j * lag3))) - np.pi / 2) > 1e-3
    for name in ("voltage", "armature", "current"):
        for k in (0, 1):
            np.testing.assert_allclose(s.signals[name][k], h.signals[name][k], rtol=0,
                                       atol=1e-7 * np.abs(h.signals[name][k]).max())


@pytest.mark.parametrize("name,X", [("contact", 1.5), ("jenkins", 0.02)])
def test_nonsmooth_difference_shrinks_with_harmonics_like_the_baseline(name, X):
    """Measured (omega): contact baseline 1.0e-5, 3.8e-7, 1.8e-8, 1.3e-8 at N_h = 7, 15, 31, 63,
    EC 6.1e-7, 2.9e-7, 2.4e-8, 1.3e-8; Jenkins (X = 0.02) baseline 1.2e-3 .. 1.7e-7, EC
    1.1e-6 .. 3.0e-8, not monotone. The shaker clamps the higher displacement harmonics, so the
    EC truncation error is at most the baseline's; both reach the same floor (AFT samples)."""
    system = make_system(name)
    Ns = [7, 15, 31, 63]
    err = {}
    for scenario in ("baseline", "ec"):
        hbs = [hb.solve_point(system, amplitude=X, scenario=scenario, harmonics=N) for N in Ns]
        ref = shooting.solve_point(system, amplitude=X, scenario=scenario, guess=hbs[-1])
        assert ref.converged and all(s.converged for s in hbs)
        err[scenario] = np.array([max(abs(s.omega / ref.omega - 1.0),
                                      abs(s.force_amplitude / ref.force_amplitude - 1.0)) for s in hbs])
    for scenario, e in err.items():
        assert e[-1] < SHRINK * e[0], (scenario, e)
    assert np.all(err["ec"] <= BASELINE_FACTOR * err["baseline"]), err
