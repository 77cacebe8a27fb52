"""Slow: the simulated PLL on the Jenkins phase-resonance curve (docs/findings.md): every locked
point lies on the curve hb and shooting compute, and leaving a branch is reported; the closed
loop's Floquet multipliers (shooting.pll.stability) predict every level: each settled one
stable, the one that does not settle a Neimark-Sacker of the closed loop, the jumps folds."""
import math

import numpy as np
import pytest

import hb
import shooting
from compare.identifiers import identify
from shooting.pll.design import PLLGains
from shooting.pll.experiment import ExperimentOptions, run_experiment
from shooting.pll.loop import PLLOptions
from shooting.pll.stability import _PeriodMap, closed_loop_floquet, follow_lock
from systems import Status, make_system

PREDICT = ExperimentOptions(closed_loop=True)

# Promised by the PLL issue (relative), at the default settling tolerance of 1e-6 rad.
OMEGA, X1, ZETA = 1e-6, 1e-5, 1e-4
# Measured values (``constants``) come from ``python tests/constants/regenerate.py
# test_pll_jenkins_branches``: the first fold in X1 of the curve (hb N_h = 31; amplitude control
# cannot pass it on its sheet), how many levels of the run below do not settle, omega at 0.5 m.
# hb harmonics for a guess close enough that shooting's Newton stays on the orbit's sheet
# (from a 15-harmonic PLL record it can land on another sheet of the wound curve).
HB_GUESS = 63


def _on_curve(system, sol, **level):
    """Shooting's orbit at the PLL's force (or ``level``), from the PLL record or else from hb's
    orbit there."""
    level = level or dict(force=sol.force_amplitude)
    ref = shooting.solve_point(system, guess=sol, **level)
    if not (ref.converged and abs(ref.omega / sol.omega - 1) < OMEGA):
        near = hb.solve_point(system, guess=sol, harmonics=HB_GUESS, **level)
        ref = shooting.solve_point(system, guess=near, **level)
    return ref


def _check(system, sol, **level):
    ref = _on_curve(system, sol, **level)
    assert ref.converged
    assert sol.omega == pytest.approx(ref.omega, rel=OMEGA)
    assert sol.amplitude == pytest.approx(ref.amplitude, rel=X1)
    z_pll, z_ref = identify(sol, system), identify(ref, system)
    for key in z_ref:
        assert z_pll[key] == pytest.approx(z_ref[key], rel=ZETA), key


# Amplitude levels of the issue-5 run: the stuck state, the wound sheets, the large-slip branch.
AMPLITUDES = np.geomspace(0.003, 0.5, 12)
# The level of that run that did not settle when written: X1 = 0.0778 m (between the sheet
# 0.029..0.096 m near its fold and the large-slip branch's lower segment the loops fall into a
# limit cycle, F1 0.2202 .. 0.2208 N, Omega 0.51 .. 0.62 rad/s, |eps| < 0.05 rad;
# docs/findings.md); ``constants["unsettled"]``: regenerate when a controller settles there.


@pytest.fixture(scope="module")
def amplitude_run():
    return run_experiment(make_system("jenkins"), AMPLITUDES, mode="amplitude", options=PREDICT)


@pytest.mark.slow
def test_amplitude_control_reaches_half_a_metre_and_reports_the_jumps(constants, amplitude_run):
    """Past the first fold in X1 (0.02812 m when written) the lock supervisor holds the force while the phase
    loop re-acquires resonance on another sheet: that level is JUMPED with where from and to;
    every settled level lies on the computed curve, and X1 = 0.5 m settles."""
    system = make_system("jenkins")
    run = amplitude_run
    assert run.levels[-1].status is Status.CONVERGED
    assert sum(lv.solution is None for lv in run.levels) <= constants["unsettled"], [lv.message for lv in run.levels]
    for lv in run.levels:
        if lv.solution is None:
            assert lv.status is Status.NOT_SETTLED and lv.message
            continue
        sol = lv.solution
        assert sol.amplitude == pytest.approx(lv.level, rel=X1)
        # at the same X1 (the controlled quantity): at the same force the check is ill-posed
        # where the sheet has a force minimum (X1 = 0.0307 m: dF1/dX1 ~ 0)
        _check(system, sol, amplitude=sol.amplitude)
        if lv.status is Status.JUMPED:
            assert lv.message.startswith("jumped from X1 = ")
    first_past = next(lv for lv in run.levels if lv.level > constants["fold_X1"])
    assert first_past.status is Status.JUMPED and "re-acquired at X1 = " in first_past.message
    assert run.levels[-1].solution.omega == pytest.approx(constants["last_omega"], rel=1e-6)
    assert constants["last_omega"] == pytest.approx(constants["last_omega_hb31"], abs=1e-3)


@pytest.mark.slow
def test_force_control_jumps_onto_the_computed_large_slip_branch():
    """... and the closed loop predicts it: the settled levels stable, 0.245 N (not settled)
    the lock followed from 0.24 N unstable (X1 = 0.0280 m past the first fold in X1, a real
    multiplier 1.017), and the jump at 0.25 N the fold of the force at 0.2488 N."""
    system = make_system("jenkins")
    run = run_experiment(system, [0.2, 0.22, 0.23, 0.24, 0.245, 0.25], options=PREDICT)
    assert run.jumped
    for lv in run.levels:
        if lv.solution is not None:
            _check(system, lv.solution)
            assert lv.solution.pll_stable is True
    unsettled, jumped = run.levels[4], run.levels[5]
    assert unsettled.status is Status.NOT_SETTLED and unsettled.followed.stable is False
    assert 1.005 < unsettled.followed.spectral_radius < 1.05
    assert jumped.status is Status.JUMPED and jumped.followed.stable is None
    assert "fold" in jumped.followed.message and 0.245 < jumped.followed.level < 0.25


# The closed loop at the unsettled level X1 = 0.0778 m (measured when written, at the gains the
# run scheduled at 0.0489 m): the lock followed from 0.0489 m has the pair 1.248 exp(+-1.63 i)
# (a period of 3.9 excitation periods; the run's history at that level shows the oscillation of
# the period-mean Omega growing by 1.24 a period with a period of 4 periods before it saturates
# into a limit cycle of about 10 periods, F1 0.2202 .. 0.2208 N); on that sheet the pair leaves
# the unit circle between X1 = 0.0574 (0.955) and 0.0634 m (1.020). The other orbits at that X1:
# the segment back from the fold at 0.0964 m (omega 0.556) 1.117, unstable; the large-slip
# segment (omega 0.613) 0.955, stable but not reached.
NS_RADIUS = (1.2, 1.3)
NS_ANGLE = (0.4 * math.pi, 0.6 * math.pi)


@pytest.mark.slow
def test_every_level_is_predicted_by_the_closed_loop(amplitude_run):
    """Settled levels stable; the jumps (0.0307, 0.1972 m) end the followed lock at the folds
    in X1 (0.0281, 0.1877 m); the unsettled level 0.0778 m is a Neimark-Sacker of the loop."""
    for lv in amplitude_run.levels:
        if lv.solution is not None:
            assert lv.solution.pll_stable is True, lv.level
        if lv.status is Status.JUMPED:
            assert lv.followed.stable is None and "fold" in lv.followed.message
    folds = [lv.followed.level for lv in amplitude_run.levels if lv.status is Status.JUMPED]
    assert folds == pytest.approx([0.02809, 0.18772], rel=2e-3)
    lv = next(lv for lv in amplitude_run.levels if lv.solution is None)
    mu = lv.followed.multipliers[0]
    assert lv.followed.stable is False and NS_RADIUS[0] < abs(mu) < NS_RADIUS[1]
    assert NS_ANGLE[0] < abs(np.angle(mu)) < NS_ANGLE[1]
    assert lv.followed.amplitude == pytest.approx(lv.level, rel=1e-6)


@pytest.mark.slow
def test_the_unsettled_level_grows_as_predicted_and_its_stable_orbit_is_not_reached(amplitude_run):
    """From the predicted lock at 0.0778 m (plus 1e-11 relative) the loop simulated
    (``ClosedLoop``) grows by the pair's modulus a period; on the sheet the lock is still
    stable at 0.0574 m and unstable at 0.0634 m; the large-slip orbit at 0.0778 m is stable
    closed loop at the same gains (the loop falls into its limit cycle before reaching it)."""
    system = make_system("jenkins")
    i = next(i for i, lv in enumerate(amplitude_run.levels) if lv.solution is None)
    lv, prev = amplitude_run.levels[i], amplitude_run.levels[i - 1].solution
    f = lv.followed
    cl = _PeriodMap(system, f.gains, "amplitude", f.level, PLLOptions()).cl
    cl.u = f.state * (1.0 + 1e-11 * np.random.default_rng(0).standard_normal(cl.n_u))
    cl.u[cl.i_t] = 0.0
    cl.u[:cl.model.n_y], cl.modes = cl.model.consistent_state(cl.u[:cl.model.n_y])  # slip/stick
    dev = []
    for _ in range(48):
        cl.advance(1, 8)
        dev.append(np.abs(cl.u[:2] - f.state[:2]).max() / f.amplitude)
    grow = (max(dev[40:48]) / max(dev[16:24])) ** (1.0 / 24)
    assert grow == pytest.approx(abs(f.multipliers[0]), rel=2e-2) and max(dev) < 1e-4
    for X, stable in ((0.0574, True), (0.0634, False)):
        assert follow_lock(system, prev, X, mode="amplitude", gains=f.gains).stable is stable
    # the large-slip segment, from the settled 0.1239 m down past its fold at 0.1353 m
    start = amplitude_run.levels[i + 1].solution
    br = shooting.continuation(system, start_amplitude=start.amplitude, stop_amplitude=0.05, guess=start)
    near = min((s for s in br if s.omega > 0.6 and s.amplitude < 0.1),
               key=lambda s: abs(s.amplitude - lv.level))
    other = shooting.solve_point(system, amplitude=lv.level, guess=near)
    assert other.converged and other.omega == pytest.approx(0.613, abs=3e-3)
    r = closed_loop_floquet(system, other, mode="amplitude", gains=f.gains)
    assert r.stable is True and r.spectral_radius < 0.97
