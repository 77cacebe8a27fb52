"""compare.analytic and compare.identifiers against phase-resonant HB orbits (15 harmonics).

The analytic approximations are independent of hb (closed forms and small scipy solves), so
agreement within the truncation error of the approximation is a cross-check of both."""
import numpy as np
import pytest

import hb
from compare.analytic import contact_first_order_with_mean, duffing_second_order, first_order
from compare.identifiers import identify, zeta_multiharmonic
from systems import make_system

ROUNDOFF = 1e-12
# Harmonics 5 and above, which Eqs. 55-60 drop, shift the HB frequency by ~1e-6 relative at
# X1 <= 0.8 for the Table 2 Duffing oscillator (measured: 1e-6 at 0.3 and 0.8, 2e-4 at 1.2).
SECOND_ORDER = 1e-5


@pytest.mark.parametrize("scenario, resonant", [("baseline", (1,)), ("mppr", (1, 3))])
def test_duffing_second_order_matches_hb(scenario, resonant):
    sys = make_system("duffing")
    X1 = np.array([0.3, 0.8])
    so = duffing_second_order(sys, X1, resonant=resonant)
    fo = first_order(sys, X1)
    for i, X in enumerate(X1):
        sol = hb.solve_point(sys, amplitude=X, scenario=scenario, harmonics=15)
        assert sol.converged
        z = identify(sol, sys)
        assert max(z.values()) - min(z.values()) <= ROUNDOFF  # SDOF: the three coincide
        assert so.omega[i] == pytest.approx(sol.omega, rel=SECOND_ORDER)
        assert so.zeta[i] == pytest.approx(z["epmc"], rel=10 * SECOND_ORDER)
        assert so.X3s[i] == pytest.approx(sol.x_sin[3, 0], rel=100 * SECOND_ORDER, abs=1e-8)
        assert abs(fo.omega[i] - sol.omega) > 10 * abs(so.omega[i] - sol.omega)
        # the all-harmonic active-power ratio is c / (2 m w) in every scenario (energy balance)
        assert zeta_multiharmonic(sol, mass=sys.M) == pytest.approx(0.05 / (2 * sol.omega), rel=1e-6)


def test_contact_mean_explains_first_order_drift():
    """Balancing the mean (beyond the paper) removes most of the first-order error at large
    amplitude: measured at X = 3, omega 27% -> 2.3%, zeta 25% -> 3%."""
    sys = make_system("contact")
    X = np.array([1.0, 3.0])
    fo, fm = first_order(sys, X), contact_first_order_with_mean(sys, X)
    for i, a in enumerate(X):
        sol = hb.solve_point(sys, amplitude=a, scenario="baseline", harmonics=15)
        assert sol.converged
        z = identify(sol, sys)["epmc"]
        assert abs(fm.omega[i] - sol.omega) < 0.2 * abs(fo.omega[i] - sol.omega)
        assert abs(fm.zeta[i] - z) < 0.2 * abs(fo.zeta[i] - z)
        assert np.sign(fm.mean[i]) == np.sign(sol.x_cos[0, 0]) == -1.0
        assert fm.mean[i] == pytest.approx(sol.x_cos[0, 0], rel=0.3)
