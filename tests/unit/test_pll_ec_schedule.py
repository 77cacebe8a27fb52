"""Gain scheduling of the PLL with the shaker in the loop (shooting.pll.ec_loop.ShakerClosedLoop:
measured_plant, scheduled_gains, retune; shooting.pll.design.equivalent_shaker_plant): the
scheduled design at the linear mode is the linear design, the equivalent-damping measurement
against a linear forced response in closed form, the scheduled poles where they are placed, and
a short Jenkins run through slip onset against the EC shooting orbit."""
import numpy as np
import pytest

import shooting
from shooting.pll.experiment import ExperimentOptions, run_experiment
from shooting.pll.design import DBAR_MAX, design_plant, equivalent_shaker_plant, shaker_plant
from shooting.pll.ec_loop import ShakerClosedLoop
from shooting.pll.schedule import MeasuredPlant, measure
from systems import InputError, Status, make_shaker, make_system

ROUND_OFF = 1e-12      # the same closed forms evaluated along two paths
FILTER_ROUND_OFF = 1e-9  # atan2/sin of the filter phases against the complex response
EIG_ROUND_OFF = 1e-9   # eigenvalues of the same coupled matrix assembled two ways (~1e4 spread)
# Short runs as in test_pll_ec_loop.py: settled at 1e-4 rad, so omega within ~1e-5 delta_s/omega
QUICK = ExperimentOptions(settle_tol=1e-4, drift_tol=1e-6, settle_periods=5, capture_periods=1)
QUICK_OMEGA = 1e-6
QUICK_X1 = 1e-6
STUCK_V, SLIP_V = 0.735, 1.0   # V: Jenkins X1 = 0.0030 m (stuck), 0.0042 m (slipping)


@pytest.mark.parametrize("name", ["jenkins", "duffing"])
def test_pll_ec_equivalent_plant_of_the_linear_mode_is_the_shaker_plant(name):
    """Single-DOF systems: the modal equivalent structure is the structure itself."""
    system, sh = make_system(name), make_shaker()
    lin = shaker_plant(system, sh)
    eq = equivalent_shaker_plant(sh, omega=lin.omega_s, delta_s=lin.delta_s, phi=lin.phi_ex)
    for key in ("omega_s", "zeta_s", "phi_ex", "mu_ex"):
        assert getattr(eq, key) == pytest.approx(getattr(lin, key), rel=ROUND_OFF)
    for key in ("delta_p", "omega_p", "amplitude_gain"):
        assert getattr(eq, key) == pytest.approx(getattr(lin, key), rel=EIG_ROUND_OFF)


@pytest.mark.parametrize("name", ["jenkins", "duffing", "contact"])
def test_pll_ec_scheduled_gains_at_the_linear_mode_are_the_linear_design(name):
    """The rescheduled design (filter at omega/10, DBAR_MAX cap, conservative fallback) is the
    one the loop starts with, so a weakly nonlinear run keeps its gains."""
    cl = ShakerClosedLoop(make_system(name), make_shaker())
    g = cl.scheduled_gains(cl.design_point())
    assert g.design == "scheduled"
    for key in ("kp", "ki", "kp_amp", "ki_amp", "omega_lp", "lambda_R", "lambda_I"):
        assert getattr(g, key) == pytest.approx(getattr(cl.gains, key), rel=EIG_ROUND_OFF), key


def test_pll_ec_scheduled_poles_are_placed_for_the_slipping_plant():
    """At a slipping Jenkins orbit (structural rate 100x the stuck one, omega 4.5 rad/s) the
    phase loop on the capped equivalent plant has the designed triple pole: the characteristic
    polynomial of shooting.pll.design against (s - omega_lp lambda_R)^3 expanded."""
    cl = ShakerClosedLoop(make_system("jenkins"), make_shaker())
    m = MeasuredPlant(omega=4.5, delta=100 * cl.plant.delta_s, delta_inc=100 * cl.plant.delta_s)
    g = cl.scheduled_gains(m)
    assert g.omega_lp == pytest.approx(0.1 * m.omega, rel=ROUND_OFF)
    eq = equivalent_shaker_plant(cl.shaker, omega=m.omega, delta_s=m.delta, phi=cl.plant.phi_ex)
    assert eq.delta_p > m.delta            # the shaker's back-EMF damping adds to the structure's
    plant = design_plant(eq, g.omega_lp)
    assert plant.delta_p <= DBAR_MAX * g.omega_lp * (1 + ROUND_OFF)
    assert g.lambda_I == 0.0               # dbar >= 2: conservative
    wl, lam = g.omega_lp, g.lambda_R * g.omega_lp
    gain = plant.delta_p / plant.delta_s
    got = [plant.delta_p + wl, (plant.delta_p + gain * g.kp) * wl, gain * g.ki * wl]
    want = [-3 * lam, 3 * lam ** 2, -lam ** 3]
    np.testing.assert_allclose(got, want, rtol=ROUND_OFF)
    # the phase-loop gain follows the structural rate (the stuck design is 30x too weak here)
    assert g.kp / cl.gains.kp > 30


def _set_filters(cl, F, X):
    """Fundamental filter coefficients of the force F cos tau (N) and response
    Re(X e^{i tau}) (m): cos coefficient Re, sin coefficient -Im."""
    h = cl.H
    cl.u[cl.i_cf + 1], cl.u[cl.i_cf + 1 + h] = F, 0.0
    cl.u[cl.i_cx + 1], cl.u[cl.i_cx + 1 + h] = X.real, -X.imag


@pytest.mark.parametrize("omega", [6.5, 7.0, 7.6])
def test_pll_ec_measured_rate_is_the_viscous_damping_of_a_linear_response(omega):
    """Off resonance too (the loop reschedules before it locks): for the forced response of the
    stuck Jenkins oscillator, X = F / (k - m w^2 + i c w), the measured rate is c / (2 m)."""
    system = make_system("jenkins")
    cl = ShakerClosedLoop(system, make_shaker())
    k, c, m = system.small_amplitude_stiffness()[0, 0], system.C[0, 0], system.M[0, 0]
    F = 0.01
    _set_filters(cl, F, F / (k - m * omega ** 2 + 1j * c * omega))
    got = cl.measured_plant(omega)
    assert got.delta == pytest.approx(c / (2 * m), rel=FILTER_ROUND_OFF)
    assert got.omega == omega
    # growing at X1'/X1 = 0.002 1/s the same force fundamental is the slow flow's
    # 2 omega (X1' + delta X1): the rate left is the structure's less the growth
    assert cl.measured_plant(omega, 0.002).delta == pytest.approx(c / (2 * m) - 0.002,
                                                                  rel=FILTER_ROUND_OFF)


def test_pll_ec_measured_rate_at_lock_is_the_secant_rate_and_none_without_a_plant():
    cl = ShakerClosedLoop(make_system("jenkins"), make_shaker())
    assert cl.measured_plant(7.0) is None              # empty filters
    _set_filters(cl, 0.2, -0.01j)                      # 90 degrees lag: locked
    ref = measure(cl.plant, 3.0, 0.2, 0.01, None)
    assert cl.measured_plant(3.0).delta == pytest.approx(ref.delta, rel=ROUND_OFF)
    _set_filters(cl, 0.2, 0.01j)                       # response leads: no positive rate
    assert cl.measured_plant(3.0) is None
    _set_filters(cl, 0.2, -0.01j)
    assert cl.measured_plant(3.0, growth=10.0) is None  # growth beyond the whole quadrature force


def test_pll_ec_retune_needs_no_hold_and_keeps_omega():
    """retune switches the gains of a running, closed loop (the experiment retunes only after
    a settled level); Omega is continuous through it."""
    cl = ShakerClosedLoop(make_system("jenkins"), make_shaker())
    cl.ramp_to(0.5, 1.0, amplitude_mode=False)
    cl.advance(8, 8)
    assert cl.t > cl.p[cl._K.P_CLOSE_AT]
    before = cl.frequency()
    cl.retune(MeasuredPlant(omega=6.0, delta=0.2, delta_inc=0.2))
    assert cl.gains.design == "scheduled" and cl.gains.omega_lp == pytest.approx(0.6)
    assert cl.frequency() == pytest.approx(before, rel=ROUND_OFF)
    with pytest.raises(InputError, match="omega"):
        equivalent_shaker_plant(cl.shaker, omega=-1.0, delta_s=0.1, phi=1.0)


def test_pll_ec_jenkins_steps_through_slip_onset_on_the_shooting_orbit():
    """Stuck to slipping (structural rate 0.005 -> 0.21 1/s): the gains are rescheduled during
    the second level and it settles on the EC orbit; without scheduling it does not."""
    system = make_system("jenkins")
    run = run_experiment(system, [STUCK_V, SLIP_V], mode="voltage", shaker=make_shaker(),
                         options=QUICK)
    assert [lv.status for lv in run.levels] == [Status.CONVERGED] * 2, [lv.message for lv in run.levels]
    stuck, slip = run.branch
    assert stuck.settings["gains"]["design"] == "conservative"
    assert slip.settings["gains"]["design"] == "scheduled"
    assert slip.settings["gains"]["kp"] > 10 * stuck.settings["gains"]["kp"]
    for sol, V in zip(run.branch, (STUCK_V, SLIP_V)):
        ref = shooting.solve_point(system, scenario="ec", voltage=V)
        assert ref.converged
        assert sol.omega == pytest.approx(ref.omega, rel=QUICK_OMEGA)
        assert sol.amplitude == pytest.approx(ref.amplitude, rel=QUICK_X1)
    fixed = run_experiment(system, [STUCK_V, SLIP_V], mode="voltage", shaker=make_shaker(),
                           options=ExperimentOptions(settle_tol=1e-4, drift_tol=1e-6,
                                                     settle_periods=5, capture_periods=1,
                                                     schedule=False))
    assert fixed.levels[1].status is Status.NOT_SETTLED
