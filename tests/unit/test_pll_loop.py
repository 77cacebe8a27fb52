"""The simulated closed loop (shooting.pll.loop) against its linearized slow-flow design model."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from systems import InputError, System
from shooting.pll import _kernels as K
from shooting.pll.loop import ClosedLoop, PLLOptions

# The slow-flow model neglects O(dtheta^2) terms and the filter's 2-Omega ripple, and models the
# LMS filter as a first-order low-pass, which holds for coefficients slow against omega_LP: the
# conservative design (poles at 0.42 omega_LP) follows it to 2 % of the offset; the optimal
# design's pole pair (|lambda| = 1.2 omega_LP) is as fast as the filter, so only to 20 %.
SLOW_FLOW = {"conservative": 0.02, "optimal": 0.2}


def _linear():
    return System(name="linear", M=[[1.0]], C=[[0.05]], K=[[1.0]])


@pytest.mark.parametrize("design", ["conservative", "optimal"])
def test_frequency_transient_follows_designed_poles(design):
    """Hold Omega 1e-3 below resonance until steady, close the loop, and compare Omega(t) with
    the third-order linear model (plant lag, first-order filter, PI) the gains were designed on."""
    cl = ClosedLoop(_linear(), PLLOptions(design=design))
    cl.ramp_to(0.01, 1e-6, amplitude_mode=False)
    om_h = 1.0 - 1e-3
    cl.hold(om_h, 0.01)
    cl.advance(400, 16)
    cl.release()
    delta, wl, kp, ki = 0.025, cl.gains.omega_lp, cl.gains.kp, cl.gains.ki
    th0 = np.arctan2(2 * delta * om_h, 1.0 - om_h ** 2) - np.pi / 2  # exact lag - pi/2
    z0, eps0, t0 = cl.u[cl.i_z], cl.phase_error(), cl.t

    def slow(t, y):  # y = [lag - pi/2, filtered eps, z]
        om = 1.0 + kp * y[1] + ki * y[2]
        return [-delta * y[0] + (om - 1.0), wl * (-y[0] - y[1]), y[1]]

    t_pll, om_pll = [], []
    for _ in range(60):
        tau, U, rec = cl.advance(1, 16)
        t_pll.append(rec[:, K.R_T])
        om_pll.append(rec[:, K.R_OMEGA])
    t_pll, om_pll = np.concatenate(t_pll), np.concatenate(om_pll)
    sol = solve_ivp(slow, (t0, t_pll[-1]), [th0, eps0, z0],
                    t_eval=t_pll, rtol=1e-10, atol=1e-14)
    om_model = 1.0 + kp * sol.y[1] + ki * sol.y[2]
    err = np.abs(om_pll - om_model).max() / 1e-3
    assert err < SLOW_FLOW[design], f"max |Omega_pll - Omega_model| = {err:.3g} of the offset"
    assert abs(om_pll[-1] - 1.0) < 0.05 * 1e-3  # and it locks


def test_bit_for_bit_reproducible():
    runs = []
    for _ in range(2):
        cl = ClosedLoop(_linear())
        cl.ramp_to(0.01, 50.0, amplitude_mode=False)
        runs.append(cl.advance(20, 16)[2])
    assert np.array_equal(runs[0], runs[1])


def test_options_validation():
    for kw, msg in ((dict(filter_harmonics=0), "filter_harmonics must be in"),
                    (dict(detector="pll"), "detector must be one of"),
                    (dict(design="x"), "design must be one of"),
                    (dict(kp=-1.0), "kp must be non-negative"),
                    (dict(target="velocity"), "target must be 'displacement'"),
                    (dict(steps_per_period=8), "steps_per_period must be >= 16"),
                    (dict(tableau="RK4"), "tableau must be one of"),
                    (dict(band=(1.1, 2.0)), "band must bracket 1"),
                    (dict(omega_lp=0.0), "omega_lp must be positive")):
        with pytest.raises(InputError, match=msg):
            PLLOptions(**kw)
    cl = ClosedLoop(_linear())
    with pytest.raises(InputError, match="samples_per_period must divide"):
        cl.advance(1, 7)
    with pytest.raises(InputError, match="noise must have shape"):
        cl.advance(1, 16, noise=np.zeros((2, 3)))
