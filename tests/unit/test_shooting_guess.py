"""The initial state shooting builds from a guess record: each Jenkins slider where the orbit's
own history leaves it at tau = 0 (``StructureModel.state_from_harmonics``), closed forms for a
sine, and the winding-curve Jenkins orbit that a slider left at w = 0 sent to another orbit."""
from dataclasses import replace

import numpy as np
import pytest

import hb
import shooting
from shooting.plant.model import StructureModel
from systems import make_system
from systems.errors import InputError

JENKINS = make_system("jenkins")
MODEL = StructureModel.from_system(JENKINS)
K_T, F_S = MODEL.element_parameters(0)
DELTA = F_S / K_T  # half-width of the stick band, 3.96 mm
# the closed forms below are exact on the sample grid (the sine's extrema are samples): round-off
ROUND_OFF = 1e-12
# A Jenkins orbit on the winding part of the baseline curve (docs/findings.md): at this X1 hb
# finds seven orbits; this one (omega 0.79212 rad/s) slips at tau = 0, and a start with w(0) = 0
# (stuck at 85 % of the slip force, the wrong way) integrated one period 0.029 m away from it
# and Newton converged to the neighbouring orbit at 0.94255 rad/s (the defect this tests).
# hb's own convergence in N_h there, omega(95) against omega(127), is measured by ``python
# tests/constants/regenerate.py test_shooting_guess`` (``constants``; 7.6e-7 when written).
WINDING_X1 = 0.026333617835
# two shooting solutions of one orbit: each within a few newton_tol (1e-10) updates of it
SAME_ORBIT = 1e-8


def _sine(X, phase=0.0):
    """Coefficients (2, 1) of ``x = X sin(tau + phase)``."""
    return np.array([[0.0], [X * np.sin(phase)]]), np.array([[0.0], [X * np.cos(phase)]])


@pytest.mark.parametrize("X, w0, mode", [
    (0.5 * DELTA, 0.0, 0),            # never slips: the stuck orbit about the rest position
    (1.5 * DELTA, -0.5 * DELTA, 0),   # slipped down at the minimum, stuck again at x = 0
    (3.0 * DELTA, -DELTA, 1),         # sticks for 2 delta after the minimum, slipping at x = 0
])
def test_slider_of_a_sine(X, w0, mode):
    omega = 0.8
    y = MODEL.state_from_harmonics(omega, *_sine(X))
    assert y[0] == 0.0 and y[1] == pytest.approx(omega * X)
    assert y[2] == pytest.approx(w0, abs=ROUND_OFF * DELTA)
    _, modes = MODEL.consistent_state(y)
    assert modes[0] == mode


def test_slipping_slider_follows_x_off_the_grid():
    # slipping at tau = 0 puts w(0) = x(0) - delta however coarse the grid near the extrema
    X, phase = 4.0 * DELTA, 0.3
    y = MODEL.state_from_harmonics(1.0, *_sine(X, phase))
    assert y[2] == pytest.approx(X * np.sin(phase) - DELTA, abs=ROUND_OFF * DELTA)
    assert MODEL.consistent_state(y)[1][0] == 1


@pytest.fixture(scope="module")
def winding_orbits():
    """hb's orbit on the last segment of its N_h = 15 curve crossing WINDING_X1, at 15, 31, 127."""
    br = hb.continuation(JENKINS, harmonics=15)
    i = np.flatnonzero(np.diff(np.sign(br.amplitude - WINDING_X1)))[-1]
    a = hb.solve_point(JENKINS, amplitude=WINDING_X1, harmonics=15, guess=br[i])
    c = hb.solve_point(JENKINS, amplitude=WINDING_X1, harmonics=31, guess=a)
    ref = hb.solve_point(JENKINS, amplitude=WINDING_X1, harmonics=127, guess=c)
    assert a.converged and c.converged and ref.converged
    return a, c, ref


@pytest.mark.parametrize("which", [0, 1])
def test_winding_orbit_reached_from_coarse_hb_guess(winding_orbits, which, constants):
    guess, ref = winding_orbits[which], winding_orbits[2]
    assert ref.omega == pytest.approx(constants["hb_omega_127"], rel=1e-9)
    sh = shooting.solve_point(JENKINS, amplitude=WINDING_X1, harmonics=15, guess=guess)
    assert sh.converged
    # within hb's own convergence (x 1.5), the neighbouring orbit is 19 % away
    assert abs(sh.omega - ref.omega) <= 1.5 * constants["hb_95_vs_127"] * ref.omega


def test_own_record_is_a_fixed_point_guess(winding_orbits):
    # shooting's record carries no slider state: rebuilt from x alone it restarts the same orbit
    sh = shooting.solve_point(JENKINS, amplitude=WINDING_X1, harmonics=15, guess=winding_orbits[0])
    again = shooting.solve_point(JENKINS, amplitude=WINDING_X1, harmonics=15, guess=sh)
    assert again.converged
    assert again.omega == pytest.approx(sh.omega, rel=SAME_ORBIT)


@pytest.mark.parametrize("omega", [0.0, -1.0, np.nan])
def test_guess_frequency_validated(winding_orbits, omega):
    bad = replace(winding_orbits[0], omega=omega)
    with pytest.raises(InputError, match="guess omega must be positive"):
        shooting.solve_point(JENKINS, amplitude=WINDING_X1, guess=bad)
