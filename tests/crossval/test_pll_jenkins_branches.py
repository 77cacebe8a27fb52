"""Slow: the simulated PLL on the Jenkins phase-resonance curve (docs/findings.md): every locked
point lies on the curve hb and shooting compute, and leaving a branch is reported."""
import pytest

import hb
import shooting
from compare.identifiers import identify
from shooting.experiment import run_experiment
from systems import Status, make_system

# Promised by the PLL issue (relative), at the default settling tolerance of 1e-6 rad.
OMEGA, X1, ZETA = 1e-6, 1e-5, 1e-4
# The first fold in X1 of the curve (hb N_h = 31): amplitude control cannot pass it on its branch.
FOLD_X1 = 0.02812
# hb harmonics for a guess close enough that shooting's Newton stays on the orbit's sheet
# (from a 15-harmonic PLL record it can land on another sheet of the wound curve).
HB_GUESS = 63


def _on_curve(system, sol):
    """Shooting's orbit at the PLL's force, from the PLL record or else from hb's orbit there."""
    ref = shooting.solve_point(system, force=sol.force_amplitude, guess=sol)
    if not (ref.converged and abs(ref.omega / sol.omega - 1) < OMEGA):
        near = hb.solve_point(system, force=sol.force_amplitude, guess=sol, harmonics=HB_GUESS)
        ref = shooting.solve_point(system, force=sol.force_amplitude, guess=near)
    return ref


def _check(system, sol):
    ref = _on_curve(system, sol)
    assert ref.converged
    assert sol.omega == pytest.approx(ref.omega, rel=OMEGA)
    assert sol.amplitude == pytest.approx(ref.amplitude, rel=X1)
    z_pll, z_ref = identify(sol, system), identify(ref, system)
    for key in z_ref:
        assert z_pll[key] == pytest.approx(z_ref[key], rel=ZETA), key


@pytest.mark.slow
def test_amplitude_control_follows_the_stuck_side_branch_up_to_its_fold():
    system = make_system("jenkins")
    levels = [0.003, 0.01, 0.02, 0.025, 0.0275, 0.03]
    run = run_experiment(system, levels, mode="amplitude")
    *on, past = run.levels
    assert all(lv.status is Status.CONVERGED for lv in on), [lv.message for lv in on]
    for lv in on:
        _check(system, lv.solution)
    # past the fold the orbit does not exist on this branch: the run says it lost the resonance
    assert levels[-1] > FOLD_X1 > levels[-2]
    assert past.status is not Status.CONVERGED and past.solution is None
    assert "lost the resonance" in past.message


@pytest.mark.slow
def test_force_control_jumps_onto_the_computed_large_slip_branch():
    system = make_system("jenkins")
    run = run_experiment(system, [0.2, 0.22, 0.23, 0.24, 0.245, 0.25])
    assert run.jumped
    for lv in run.levels:
        if lv.solution is not None:
            _check(system, lv.solution)
