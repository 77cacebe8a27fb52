"""Slow: the simulated PLL on the Jenkins phase-resonance curve (docs/findings.md): every locked
point lies on the curve hb and shooting compute, and leaving a branch is reported."""
import numpy as np
import pytest

import hb
import shooting
from compare.identifiers import identify
from shooting.pll.experiment import run_experiment
from systems import Status, make_system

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


@pytest.mark.slow
def test_amplitude_control_reaches_half_a_metre_and_reports_the_jumps(constants):
    """Past the first fold in X1 (0.02812 m when written) the lock supervisor holds the force while the phase
    loop re-acquires resonance on another sheet: that level is JUMPED with where from and to;
    every settled level lies on the computed curve, and X1 = 0.5 m settles."""
    system = make_system("jenkins")
    run = run_experiment(system, AMPLITUDES, mode="amplitude")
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
    system = make_system("jenkins")
    run = run_experiment(system, [0.2, 0.22, 0.23, 0.24, 0.245, 0.25])
    assert run.jumped
    for lv in run.levels:
        if lv.solution is not None:
            _check(system, lv.solution)
