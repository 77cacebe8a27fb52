"""Gain scheduling from the measured plant (shooting.pll.schedule) and how runs report a jump
or a lost resonance (shooting.pll.experiment)."""
import numpy as np
import pytest

import shooting
from shooting.pll.experiment import ExperimentOptions, run_experiment
from shooting.pll.loop import ClosedLoop
from shooting.pll.design import DEFAULT_LP_RATIO, design_gains, linear_plant
from shooting.pll.schedule import (A_MAX, DELTA_INC_FLOOR, MeasuredPlant, linear_design_point,
                                   measure, scheduled_gains)
from systems import InputError, Status, make_system

# Polynomial roots of a placed triple/double pole: round-off of np.roots near a multiple root
# grows like eps^(1/3).
POLE_TOL = 1e-4
# PLL against shooting at the default settling tolerance (issue 5 promises 1e-6 and 1e-5).
OMEGA, X1 = 1e-6, 1e-5


def _poles(gains, delta, delta_inc, omega, phi=1.0):
    """Closed-loop roots (units of omega_lp) of the phase and amplitude loops for an ideal-exciter
    SDOF slow flow (characteristic polynomial of shooting.pll.design)."""
    wl = gains.omega_lp
    d, di = delta / wl, delta_inc / wl
    chi = phi ** 2 / (2.0 * omega * wl)
    phase = np.roots([1.0, d + 1.0, d + gains.kp / wl, gains.ki / wl ** 2])
    amp = np.roots([1.0, di + 1.0, di + chi * gains.kp_amp, chi * gains.ki_amp / wl])
    return np.sort_complex(phase), np.sort_complex(amp)


@pytest.mark.parametrize("delta,delta_inc", [(0.01, 0.01), (2.0, 0.7), (0.25, 0.007)])
def test_scheduled_gains_place_the_poles(delta, delta_inc):
    plant = linear_plant(make_system("jenkins"))
    omega = 1.3
    g = scheduled_gains(plant, MeasuredPlant(omega=omega, delta=delta, delta_inc=delta_inc),
                        "conservative")
    assert g.omega_lp == pytest.approx(DEFAULT_LP_RATIO * omega)
    for rate, roots in zip((delta, delta_inc), _poles(g, delta, delta_inc, omega)):
        dbar = rate / g.omega_lp
        a = min((dbar + 1) / 3, A_MAX)
        want = np.sort_complex(np.array([-a, -a, -(dbar + 1 - 2 * a)], dtype=complex))
        assert np.allclose(roots, want, atol=POLE_TOL * max(1.0, dbar)), (roots, want)


@pytest.mark.parametrize("design", ["optimal", "conservative"])
def test_scheduled_design_at_the_linear_point_is_the_linear_design(design):
    plant = linear_plant(make_system("duffing"))      # dbar = 0.25 <= 1/2
    m = linear_design_point(plant)
    g, ref = scheduled_gains(plant, m, design), design_gains(plant, design=design)
    for k in ("kp", "ki", "kp_amp", "ki_amp", "omega_lp", "lambda_I"):
        assert getattr(g, k) == pytest.approx(getattr(ref, k), rel=1e-12), k


def test_measured_rates():
    plant = linear_plant(make_system("jenkins"))
    omega, F, X = 2.0, 0.2, 0.02
    m = measure(plant, omega, F, X, None)
    assert m.delta == pytest.approx(F / (2 * omega * X)) and m.delta_inc == m.delta
    # incremental rate b dF/dX from the previous level, clipped to [floor delta, delta]
    m = measure(plant, omega, F, X, (0.19, 0.01))
    assert m.delta_inc == pytest.approx(0.01 / 0.01 / (2 * omega))
    assert measure(plant, omega, F, X, (0.25, 0.01)).delta_inc == pytest.approx(DELTA_INC_FLOOR * m.delta)
    assert measure(plant, omega, F, X, (0.0, 0.0)).delta_inc == pytest.approx(m.delta)
    assert measure(plant, omega, 0.0, X, None) is None
    inc = MeasuredPlant(omega=omega, delta=m.delta, delta_inc=1.6 * m.delta_inc)
    assert m.far_from(inc, amplitude_loop=True) and not m.far_from(inc, amplitude_loop=False)
    near = MeasuredPlant(omega=1.2 * omega, delta=m.delta, delta_inc=m.delta_inc)
    assert not m.far_from(near, amplitude_loop=True)


def test_set_gains_needs_held_loops_and_schedule_is_validated():
    cl = ClosedLoop(make_system("duffing"))
    with pytest.raises(InputError, match="set_gains needs held loops"):
        cl.set_gains(cl.gains)
    with pytest.raises(InputError, match="schedule must be True or False"):
        ExperimentOptions(schedule=1)


def test_force_steps_past_the_duffing_force_maximum_lose_the_resonance():
    """Past F1 = 0.0423 N no phase-resonant orbit exists: the PLL keeps lowering Omega while the
    amplitude runs away (the softening spring lets it escape), and the run says so."""
    system = make_system("duffing")
    run = run_experiment(system, [0.03, 0.04, 0.042, 0.044])
    *settled, past = run.levels
    assert all(lv.status is Status.CONVERGED for lv in settled)
    first = settled[-1]
    assert past.status in (Status.NOT_FINITE, Status.OUT_OF_BAND, Status.NOT_SETTLED)
    assert past.solution is None and "lost the resonance" in past.message
    x_end = float(past.message.split("went to X1 = ")[1].split(" m")[0])
    assert x_end > 1.2 * first.solution.amplitude       # ran away, did not settle nearby


@pytest.fixture(scope="module")
def jenkins_force_run():
    return run_experiment(make_system("jenkins"), [0.2, 0.22, 0.23, 0.24, 0.245, 0.25])


def test_jenkins_force_steps_jump_to_the_large_slip_branch(jenkins_force_run):
    """At F1 near the slip saturation 4 F_s / pi = 0.252 N force steps leave the wound part of
    the curve (X1 ~ 0.028 m) for the large-slip branch (X1 ~ 0.17 m): reported as a jump."""
    run = jenkins_force_run
    status = [lv.status for lv in run.levels]
    assert Status.JUMPED in status and run.jumped
    k = status.index(Status.JUMPED)
    assert k >= 4 and all(s is Status.CONVERGED for s in status[:4])
    # a level between may lose the resonance without settling (NOT_SETTLED, said so)
    assert all("lost the resonance" in lv.message for lv in run.levels[4:k])
    before, after = run.levels[3 if k > 4 else k - 1].solution, run.levels[k].solution
    assert after.amplitude > 4 * before.amplitude and after.omega < 0.6 * before.omega
    assert run.levels[k].message.startswith(f"jumped from X1 = {before.amplitude:.6g} m")
    system = make_system("jenkins")
    for lv in run.levels[:4]:
        sol = lv.solution
        ref = shooting.solve_point(system, force=sol.force_amplitude, guess=sol)
        assert ref.converged
        assert sol.omega == pytest.approx(ref.omega, rel=OMEGA)
        assert sol.amplitude == pytest.approx(ref.amplitude, rel=X1)


def test_jenkins_run_is_rescheduled(jenkins_force_run):
    # the stuck-mode design (omega_lp 0.714 rad/s) is replaced by one from the measured plant
    assert jenkins_force_run.gains["design"] == "scheduled"
    assert jenkins_force_run.gains["omega_lp"] < 0.2


@pytest.fixture(scope="module")
def jenkins_past_the_fold():
    """Amplitude steps across the first fold in X1 of the Jenkins curve (0.02812 m). (From
    0.02 m instead the re-acquired orbit falls into the limit cycle near X1 = 0.09 m, Omega =
    0.52 rad/s: docs/findings.md.)"""
    return run_experiment(make_system("jenkins"), [0.0193, 0.0307], mode="amplitude")


def test_lock_supervisor_reacquires_past_a_fold_and_reports_the_jump(jenkins_past_the_fold):
    """Past the fold the orbit leaves its sheet; with the force held the phase loop re-acquires
    resonance elsewhere, the amplitude loop resumes and X1 = 0.0307 m settles on another sheet of
    the wound curve (omega < 1 rad/s, where the stuck-side sheet ended at 1.73 rad/s)."""
    before, past = jenkins_past_the_fold.levels
    assert before.status is Status.CONVERGED
    assert past.status is Status.JUMPED and jenkins_past_the_fold.jumped
    sol = past.solution
    assert sol.amplitude == pytest.approx(0.0307, rel=X1) and sol.omega < 1.0
    assert past.message.startswith(f"jumped from X1 = {before.solution.amplitude:.6g} m")
    assert "force held at" in past.message and "re-acquired at X1 = " in past.message
    # where it re-acquired is an orbit of the curve at that force: check the settled level
    ref = shooting.solve_point(make_system("jenkins"), amplitude=sol.amplitude, guess=sol)
    assert ref.converged and sol.omega == pytest.approx(ref.omega, rel=OMEGA)


def test_without_reacquisitions_the_level_says_it_lost_lock():
    run = run_experiment(make_system("jenkins"), [0.0193, 0.0307], mode="amplitude",
                         options=ExperimentOptions(max_reacquire=0))
    past = run.levels[-1]
    assert past.status is Status.NOT_SETTLED and past.solution is None
    assert past.message.startswith("lost lock 1 times")


@pytest.mark.parametrize("kw,msg", [(dict(unlock_phase=0.0), "unlock_phase must be positive"),
                                    (dict(relock_tol=-1.0), "relock_tol must be positive"),
                                    (dict(max_reacquire=-1), "max_reacquire must be >= 0")])
def test_lock_supervisor_options_are_validated(kw, msg):
    with pytest.raises(InputError, match=msg):
        ExperimentOptions(**kw)
