"""Switching events that start and end inside one integrator step (``shooting.engine._rk``: the
slope check at the step ends and the minimum / maximum search on the dense output).

A switching function that dips below zero and comes back inside a step has the same sign at
both ends; without the check the step passes it unseen (a contact closing briefly at a peak, a
slip interval nucleating inside a stick phase: the Jenkins orbit below, whose 0.0085 rad slip
intervals sit inside 0.058 rad steps).
"""
import numpy as np
import pytest

import hb
import shooting
from shooting.engine.integrator import IntegratorOptions
from shooting.plant.model import StructureModel
from shooting.orbit.period import trajectory
from systems import make_system

# One coarse step spans the whole excursion; the reference takes 1e-4 steps (hundreds inside it)
COARSE = 0.3
FINE = IntegratorOptions(fixed_step=1e-4)
# DOP853 with a 0.3 rad step on a 1 rad/s oscillator: error ~1e-13; a 0.15 rad step spans 1.1 rad
# of the stuck Jenkins oscillation (sqrt(51) rad/s): ~3e-9, the same with and without events
# (the near-miss cases). One step must hold one extremum of the switching function only.
CONTACT_AGREEMENT = 1e-11
JENKINS_AGREEMENT = 1e-8


def _coarse_and_fine(name, y0, span):
    model = StructureModel.from_system(make_system(name))
    out = []
    for opts in (IntegratorOptions(fixed_step=span), FINE):
        y, stats = trajectory(model, y0, 1.0, (1,), [0.0], [span], options=opts)
        assert stats.ok
        out.append((y[-1], stats))
    (yc, sc), (yf, sf) = out
    return yc, sc, yf, sf


def _jenkins_start(overshoot):
    """Stuck at ``w = 0``, moving towards the slip force: the spring force peaks at
    ``F_s + k_T overshoot`` (undamped estimate) after ~0.01 rad (stuck stiffness k + k_T)."""
    el = make_system("jenkins").elements[0]
    x_slip = el.slip_force / el.k_T
    x0 = x_slip - 1e-5
    k_stuck = 1.0 + el.k_T
    v0 = np.sqrt(k_stuck * ((x_slip + overshoot) ** 2 - x0 ** 2))
    return [x0, v0, 0.0]


@pytest.mark.parametrize("name, y0, span, tol", [
    # open gap 1e-4 below x_g = 0.5, peak 3e-4 above it: closed for ~0.07 rad
    ("contact", [0.5 - 1e-4, 0.02], COARSE, CONTACT_AGREEMENT),
    # stuck, the spring force passes F_s by k_T 1e-6 for ~3e-3 rad of slip
    ("jenkins", _jenkins_start(1e-6), 0.15, JENKINS_AGREEMENT),
])
def test_brief_excursion_inside_one_step_gets_both_events(name, y0, span, tol):
    yc, sc, yf, sf = _coarse_and_fine(name, y0, span)
    assert sf.events == 2, "the reference must see the excursion"
    assert sc.steps <= 3, "the excursion must lie inside the coarse step"
    assert sc.events == 2
    assert np.abs(yc - yf).max() < tol


@pytest.mark.parametrize("name, y0, span, tol", [
    # the same approaches, turning back 1e-4 (gap) / 1e-6 m (slider) short of the switch
    ("contact", [0.5 - 2e-4, 0.01], COARSE, CONTACT_AGREEMENT),
    ("jenkins", _jenkins_start(-1e-6), 0.15, JENKINS_AGREEMENT),
])
def test_near_miss_inside_one_step_fires_no_event(name, y0, span, tol):
    yc, sc, yf, sf = _coarse_and_fine(name, y0, span)
    assert sf.events == 0 and sc.events == 0
    assert np.abs(yc - yf).max() < tol


# The orbit of the Jenkins baseline curve at X1 = 0.032887 m (omega 0.7416 rad/s, two slip
# intervals of 0.0085 rad inside the stick phases), chosen because Newton once cycled between
# two event patterns there from every hb guess. The measured values (``constants``: the event
# count, omega of shooting and of hb at N_h = 127 / 255) come from ``python
# tests/constants/regenerate.py test_shooting_events``; shooting must stay within 10x of the
# agreement with hb's N_h = 255 orbit measured then (1.1e-7 when written).
JENKINS_X = 0.032887
JENKINS_OMEGA_NEAR = 0.74163
HB_REFERENCE_HARMONICS = 255


def test_jenkins_orbit_with_slip_inside_stick_phases_converges_from_hb_guesses(constants):
    system = make_system("jenkins")
    br = hb.continuation(system, harmonics=31)
    X = np.array([s.amplitude for s in br])
    near = np.abs(X - JENKINS_X) + 10 * np.abs(br.omega - JENKINS_OMEGA_NEAR)
    start = br.solutions[int(np.argmin(near))]
    ref = hb.solve_point(system, amplitude=JENKINS_X, harmonics=HB_REFERENCE_HARMONICS,
                         guess=start)
    assert ref.converged
    assert ref.omega == pytest.approx(constants["hb_omega_255"], rel=1e-9)
    for n_h, events in zip((15, 31, 127), constants["events"]):
        guess = hb.solve_point(system, amplitude=JENKINS_X, harmonics=n_h, guess=start)
        sol = shooting.solve_point(system, amplitude=JENKINS_X, guess=guess)
        assert sol.converged, n_h
        # two long and two brief slip intervals per period, two switches each
        assert events == 8 and sol.settings["events"] == events
        assert sol.omega == pytest.approx(ref.omega, rel=10 * constants["shooting_vs_hb255"])
