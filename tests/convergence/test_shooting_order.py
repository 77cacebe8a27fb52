"""Measured order of the integrator: slope of log error against log step (fixed steps).

With event location the contact and Jenkins systems keep DOP853's order 8 across the switches;
with the modes re-derived from the state inside steps (no event location) the order collapses.
"""
import numpy as np
import pytest

from shooting.engine.integrator import IntegratorOptions
from shooting.plant.model import StructureModel
from shooting.orbit.period import trajectory
from systems import make_system

# acceptance: the measured slope within 0.3 of the nominal order
ORDER_SLACK = 0.3
# Jenkins: the slope fitted over 10 to 25 step counts in 12..64 is 8.60-8.74 (the errors fall
# faster than h^8 before the asymptotic range; every one of them below those of the code before
# the slider that sticks started inside its slip limit, whose slopes were 6.94-8.49 over the
# same sets): above the nominal order it may exceed it by this much
JENKINS_ABOVE = 1.0
# without event location the error is at best O(h^2) (a kink or a jump inside a step)
COLLAPSED = 3.0
T = 2 * np.pi
REFERENCE = IntegratorOptions(rtol=1e-15, atol=1e-15)

CASES = {  # initial state, omega, force, steps per period (errors well above rounding)
    "duffing": ([0.0, 0.3], 0.95, 0.02, [12, 16, 20, 24, 32]),
    "contact": ([0.0, 1.2], 1.2, 0.1, [12, 17, 24, 34, 48]),
    "jenkins": ([0.0, 0.1, 0.0], 3.0, 0.2, list(np.unique(np.geomspace(12, 64, 10).astype(int)))),
}


def _slope(name, tableau, locate, steps):
    y0, om, F, _ = CASES[name]
    model = StructureModel.from_system(make_system(name))
    ref, _ = trajectory(model, y0, om, (1,), [F], [T], options=REFERENCE)
    errs = []
    for n in steps:
        y, _ = trajectory(model, y0, om, (1,), [F], [T],
                          options=IntegratorOptions(fixed_step=T / n, tableau=tableau,
                                                    locate_events=locate))
        errs.append(np.abs(y - ref).max())
    return -np.polyfit(np.log(steps), np.log(errs), 1)[0]


@pytest.mark.parametrize("name", list(CASES))
def test_dop853_order_with_events(name):
    slope = _slope(name, "DOP853", True, CASES[name][3])
    above = JENKINS_ABOVE if name == "jenkins" else ORDER_SLACK
    assert 8.0 - ORDER_SLACK < slope < 8.0 + above, f"{name}: measured order {slope:.2f}"


def test_dp54_order_smooth():
    slope = _slope("duffing", "DP54", True, [40, 56, 80, 112, 160])
    assert abs(slope - 5.0) < ORDER_SLACK, f"measured order {slope:.2f}"


@pytest.mark.parametrize("name", ["contact", "jenkins"])
def test_order_collapses_without_event_location(name):
    slope = _slope(name, "DOP853", False, CASES[name][3])
    assert slope < COLLAPSED, f"{name}: order {slope:.2f} without event location"
