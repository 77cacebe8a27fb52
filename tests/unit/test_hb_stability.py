"""hb's stability (issue 13, item 4) against shooting's Floquet multipliers, two independent
computations: Hill's method (hb.hill) along the Duffing curve past its force maximum, the
monodromy of hb's time flow (hb.monodromy) along the Jenkins curve (stuck, microslip, the
winding parts, the large-slip branch), the Iwan joint, the three-mass chain and the contact law.

Tolerances are on the multipliers (sets compared after sorting; zero multipliers of a slider's
erased memory, which depend on where the period starts, left out) and are stated per group with
what was measured at N_h = 15; the verdict ``stable`` must agree on every orbit. Where they
disagree, and why:

- the Jenkins winding parts: hb's orbit is up to 8e-3 off in omega (its truncation), its
  multipliers up to 1.9e-2 (up to 0.2 next to folds and where two real multipliers meet and turn
  complex, X1 = 0.0149 and 0.0132 m); at N_h = 63 within 1e-3 (test below);
- the Jenkins slip onset X1 = 0.00396 m: hb's flow stays stuck (the neutral slider left out,
  multipliers 0.9956 twice) where shooting's orbit slips by a hair (0.9956, 0.9232 and 0): the
  same spectral radius to 1e-4, the same verdict;
- the unstable Duffing orbits X1 = 1.6358-1.6366 m, where a real multiplier has crossed +1: Hill
  at N_h = 15 is 2e-2 off (near the separatrix hb's orbit is resolved to ~5e-5 and the
  multipliers change by 1.5 per 1e-3 m there); the time-flow monodromy from hb's N_h = 15 orbit
  calls them stable (0.90) and agrees at N_h = 31. Duffing uses Hill's method.
"""
import numpy as np
import pytest

import hb
import shooting
from hb.hill import STABLE_TOL, hill, verdict
from hb.monodromy import embedding, monodromy
from shooting.orbit.api import ShootingOptions
from shooting.orbit.floquet import is_stable
from systems import make_system

ZERO = 1e-6


def _nonzero(mu):
    mu = np.asarray(mu, dtype=complex)
    mu = mu[np.abs(mu) > ZERO]
    return mu[np.lexsort((mu.imag, np.abs(mu)))]


def _gap(a, b) -> float:
    a, b = _nonzero(a), _nonzero(b)
    assert a.shape == b.shape, (a, b)
    return float(np.abs(a - b).max(initial=0.0))


def _against_shooting(system, h, tol, guess=None):
    """shooting from hb's orbit ``h`` (or ``guess``): the same orbit (omega within 2 %), the same
    verdict, the multipliers within ``tol``; returns the gap."""
    X = h.x_sin[1, system.drive_dof]
    sh = shooting.solve_point(system, amplitude=X, guess=h if guess is None else guess)
    assert sh.converged and abs(sh.omega - h.omega) < 2e-2 * sh.omega
    assert h.stable is sh.stable, (X, h.floquet, sh.floquet)
    gap = _gap(h.floquet, sh.floquet)
    assert gap < tol, (X, gap, h.floquet, sh.floquet)
    return gap


# --- the rule ---------------------------------------------------------------------------------

@pytest.mark.parametrize("mu", [[1.0 + 1e-7], [1.0 + 1e-5], [0.5, -0.99], [], [1.0, 0.3j], [-1.0 - 2e-6]])
def test_verdict_is_shootings_rule(mu):
    """``|mu| <= 1 + 1e-6`` in both solvers: a multiplier on the unit circle within the tolerance
    (a neutral direction) counts as stable; hb's rule is its own code, with shooting's default."""
    assert STABLE_TOL == ShootingOptions().stability_tol
    assert verdict(mu) is is_stable(np.asarray(mu, dtype=complex), STABLE_TOL)


# --- Duffing: Hill's method past the force maximum --------------------------------------------

@pytest.fixture(scope="module")
def duffing():
    return make_system("duffing")


def test_duffing_force_maximum(duffing):
    """The softening curve's force maximum: F1 = 0.042286 N at X1 = 1.2393 m (omega 0.6695), a
    stable orbit (|mu| = 0.791), as every orbit past it up to X1 = 1.6357 m."""
    from scipy.optimize import minimize_scalar

    g = hb.solve_point(duffing, amplitude=1.2)
    r = minimize_scalar(lambda X: -hb.solve_point(duffing, amplitude=X, guess=g).f_cos[1, 0],
                        bounds=(1.1, 1.4), method="bounded", options=dict(xatol=1e-5))
    assert r.x == pytest.approx(1.2393, abs=2e-3) and -r.fun == pytest.approx(0.042286, rel=1e-4)
    top = hb.solve_point(duffing, amplitude=r.x, guess=g)
    assert top.stable and top.settings["stability"] == "Hill's method"
    assert np.abs(top.floquet) == pytest.approx(0.7909, abs=1e-3)


# Past the maximum, stable: measured 2.3e-6, 7.2e-5, 2.1e-4, 5.8e-6 (the pair is complex, |mu|
# = exp(-c T / 2)); the tolerances 5x or more. Shooting starts from hb's orbit at N_h = 31 (from the
# N_h = 15 one it does not converge at 1.6 m, the flow there too sensitive)
PAST_MAXIMUM = [(1.3, 3e-5), (1.45, 1e-3), (1.55, 1e-3), (1.6, 1e-4)]


@pytest.mark.parametrize("X, tol", PAST_MAXIMUM)
def test_duffing_past_the_force_maximum_hill_agrees(duffing, X, tol):
    h = hb.solve_point(duffing, amplitude=X)
    assert h.stable is True and h.settings["stability"] == "Hill's method"
    _against_shooting(duffing, h, tol, guess=hb.solve_point(duffing, amplitude=X, harmonics=31, guess=h))


def test_duffing_unstable_orbits_near_the_separatrix(duffing):
    """Between X1 = 1.6357 and the fold at 1.63662 m the pair of multipliers has turned real and
    one has crossed +1 (shooting: 1.100 at 1.6358, 1.509 at 1.6366): unstable at fixed frequency.
    Hill at N_h = 15 says so too, its multipliers within 3e-2 (measured 2.0e-2, 1.9e-2, 1.8e-2);
    at N_h = 63 within 5e-4 (measured 3e-9, 6.7e-5, 8e-7); the time-flow monodromy at N_h = 31 within 1e-3 (measured 1.5e-5 ..
    6e-5). Shooting converges from hb's N_h = 63 orbit there, not from its N_h = 31 one."""
    g = hb.solve_point(duffing, amplitude=1.6)
    for X in (1.63, 1.635):
        g = hb.solve_point(duffing, amplitude=X, guess=g)
    for X in (1.6358, 1.6362, 1.6366):
        g = hb.solve_point(duffing, amplitude=X, guess=g)
        assert g.converged and g.settings["stability"] == "Hill's method" and g.stable is False
        fine = hb.solve_point(duffing, amplitude=X, harmonics=63, guess=g)    # shooting's guess
        _against_shooting(duffing, g, 3e-2, guess=fine)
        _against_shooting(duffing, fine, 5e-4)                          # Hill at N_h = 63
        m = monodromy(duffing, hb.solve_point(duffing, amplitude=X, harmonics=31, guess=g))
        sh = shooting.solve_point(duffing, amplitude=X, guess=fine)
        assert m.stable is sh.stable is False and _gap(m.multipliers, sh.floquet) < 1e-3


# --- Jenkins: the time-flow monodromy along the curve ----------------------------------------

@pytest.fixture(scope="module")
def jenkins():
    return make_system("jenkins")


@pytest.fixture(scope="module")
def jenkins_curve(jenkins):
    """hb's continuation from the stuck limit through the winding parts (164 points to X1 =
    0.0396 m, omega 0.679), stability on every point."""
    return hb.continuation(jenkins).solutions


def test_jenkins_stuck_orbit_leaves_the_neutral_slider_out(jenkins):
    """Stuck all period, the slider's ``w`` is a neutral direction (multiplier exactly 1, the
    mean-offset family); both solvers leave it out and agree on the structure's pair to 1e-9."""
    h = hb.solve_point(jenkins, amplitude=0.002)
    assert h.settings["stability"].startswith("monodromy") and h.settings["monodromy"]["neutral_sliders"] == [0]
    assert len(h.floquet) == 2
    _against_shooting(jenkins, h, 1e-9)


# measured 1.3e-5 (0.005: stuck at tau = 0, slipping at hb's start sample: shooting's extra 0
# left out), 1.7e-4, 2.6e-4; large slip 4.6e-4, 1.6e-4, 9.6e-5, 4.0e-5
JENKINS_LEVELS = [(0.005, 1e-3), (0.01, 1e-3), (0.02, 2e-3), (0.2, 2e-3), (0.3, 2e-3), (0.36, 1e-3), (0.5, 1e-3)]


@pytest.mark.parametrize("X, tol", JENKINS_LEVELS)
def test_jenkins_levels_agree_with_shooting(jenkins, X, tol):
    h = hb.solve_point(jenkins, amplitude=X)
    assert h.converged and h.stable is True
    _against_shooting(jenkins, h, tol)


# Winding-part orbits of hb's curve, by omega (rad/s): measured 1.2e-4 .. 1.6e-2 (0.990, where hb's
# omega is 8e-3 off); every verdict stable
WINDING_OMEGA = [1.632, 1.549, 1.504, 1.429, 1.318, 1.148, 1.030, 0.990, 0.953, 0.927, 0.898, 0.874, 0.781, 0.728]
WINDING_TOL = 3e-2


def test_jenkins_winding_parts_agree_with_shooting(jenkins, jenkins_curve):
    omega = np.array([s.omega for s in jenkins_curve])
    gaps = []
    for w in WINDING_OMEGA:
        h = jenkins_curve[int(np.argmin(np.abs(omega - w)))]
        assert 0.004 < h.x_sin[1, 0] < 0.06
        gaps.append(_against_shooting(jenkins, h, WINDING_TOL))
    assert max(gaps) > 1e-3       # hb's truncation shows (the tolerance is not vacuous)


def test_jenkins_every_curve_point_has_a_verdict(jenkins_curve):
    assert all(s.stable is True and s.floquet is not None for s in jenkins_curve)
    assert all(s.settings["stability"] == "monodromy of hb's time flow (switching element jenkins)"
               for s in jenkins_curve)


@pytest.mark.parametrize("w, tol", [(1.4895, 2e-3), (0.9184, 2e-3)])
def test_jenkins_winding_disagreement_is_hbs_truncation(jenkins, jenkins_curve, w, tol):
    """The worst orbits at N_h = 15 (X1 = 0.0132 m: 0.677 / 0.495 against 0.693 / 0.551; X1 =
    0.0149 m: 0.069 / -0.026 against -0.102 +- 0.102 i) agree at N_h = 63 (measured 9e-4, 4e-4)."""
    omega = np.array([s.omega for s in jenkins_curve])
    h = jenkins_curve[int(np.argmin(np.abs(omega - w)))]
    X = h.x_sin[1, 0]
    sh = shooting.solve_point(jenkins, amplitude=X, guess=h)
    fine = hb.solve_point(jenkins, amplitude=X, harmonics=63, guess=sh)
    assert fine.converged and fine.stable is sh.stable is True
    assert _gap(fine.floquet, sh.floquet) < tol


@pytest.mark.parametrize("w", [0.8735, 0.9529, 1.318])
def test_jenkins_period_map_is_smooth_through_its_switches(jenkins, jenkins_curve, w):
    """The differences need the flow's one-period map smooth in its start: 13 starts within
    3e-6 X1 of hb's state lie on a straight line to 1e-10 (measured 4e-14). Before hb.timeflow's
    event location returned the trial that hit the switching function exactly, it returned the
    far end of the bracket (the slider then slipped with its force past F_s by 1.6e-7 N): at
    omega = 0.8735 rad/s the line was missed by 7.5e-6, the monodromy by O(1)."""
    from hb.monodromy import RTOL, _model
    from hb.timecheck import ATOL_FRACTION, BLOWUP

    omega = np.array([s.omega for s in jenkins_curve])
    h = jenkins_curve[int(np.argmin(np.abs(omega - w)))]
    model, Y, scale, _ = _model(jenkins, h)
    E, _ = embedding(model, model.mode_at(Y[0]))
    T = 2.0 * np.pi / h.omega
    d = np.linspace(-3e-6, 3e-6, 13) * scale[0]
    ends = np.array([model.integrate(0.0, T, Y[0] + di * E[:, 0], scale, rtol=RTOL, atol=ATOL_FRACTION * RTOL * scale,
                                     blowup=BLOWUP, max_step=T / 16)[0] for di in d])
    A = np.vstack([np.ones_like(d), d]).T
    fit = A @ np.linalg.lstsq(A, ends, rcond=None)[0]
    assert np.max(np.abs(ends - fit) / scale) < 1e-10


def test_jenkins_slip_onset(jenkins, jenkins_curve):
    """At X1 = 0.00396 m (k_T X1 = F_s) hb's flow stays stuck where shooting's orbit slips by a
    hair: different multiplier sets (module docstring), the same spectral radius to 1e-4 and the
    same verdict."""
    h = next(s for s in jenkins_curve if s.omega < 7.14143 - 1e-6)        # the first slipping point
    sh = shooting.solve_point(jenkins, amplitude=h.x_sin[1, 0], guess=h)
    assert h.stable is sh.stable is True
    assert np.abs(h.floquet).max() == pytest.approx(np.abs(sh.floquet).max(), abs=1e-4)


# --- more switching elements ------------------------------------------------------------------

# measured: Iwan 1.2e-5, 3.2e-7, 4.2e-6, 1.7e-4; chain3_joint 6.8e-5, 3.4e-6; contact (the
# monodromy; Hill's method is 3-5e-2 off there, its matrix smearing the kink) 5.8e-4, 7.1e-4,
# 6.4e-4, 1.6e-4
OTHERS = [("iwan", 0.001, 1e-4), ("iwan", 0.005, 1e-4), ("iwan", 0.01, 1e-4), ("iwan", 0.03, 1e-3),
          ("chain3_joint", 0.2, 5e-4), ("chain3_joint", 0.5, 5e-4),
          ("contact", 0.6, 3e-3), ("contact", 1.0, 3e-3), ("contact", 2.0, 3e-3), ("contact", 3.0, 3e-3)]


@pytest.mark.parametrize("name, X, tol", OTHERS)
def test_switching_elements_agree_with_shooting(name, X, tol):
    system = make_system(name)
    h = hb.solve_point(system, amplitude=X)
    assert h.converged and h.settings["stability"].startswith("monodromy of hb's time flow")
    _against_shooting(system, h, tol)


# MPPR (the force holds every resonant harmonic): measured 4.2e-4, 5.7e-4, 4.7e-5
@pytest.mark.parametrize("name, X, tol", [("jenkins", 0.02, 3e-3), ("jenkins", 0.36, 3e-3), ("contact", 1.0, 1e-3)])
def test_mppr_orbits_agree_with_shooting(name, X, tol):
    system = make_system(name)
    h = hb.solve_point(system, amplitude=X, scenario="mppr")
    assert h.converged and h.settings["stability"].startswith("monodromy of hb's time flow")
    sh = shooting.solve_point(system, amplitude=X, scenario="mppr", guess=h)
    assert sh.converged and h.stable is sh.stable is True
    assert _gap(h.floquet, sh.floquet) < tol


def test_iwan_sliders_that_never_slip_are_left_out():
    """At X1 = 1 mm six of the twenty sliders never slip: left out (multiplier 1 each), as
    shooting leaves them out."""
    system = make_system("iwan")
    h = hb.solve_point(system, amplitude=0.001)
    assert h.settings["monodromy"]["neutral_sliders"] == [14, 15, 16, 17, 18, 19]
    assert np.all(np.abs(h.floquet) < 0.9)


def test_contact_monodromy_beats_hill_at_the_kink():
    """X1 = 1 m: shooting 0.9083 / 0.8516, the monodromy 0.9076 / 0.8523, Hill 0.8795 twice."""
    system = make_system("contact")
    h = hb.solve_point(system, amplitude=1.0)
    sh = shooting.solve_point(system, amplitude=1.0, guess=h)
    assert _gap(hill(system, h).multipliers, sh.floquet) > 10 * _gap(h.floquet, sh.floquet)
