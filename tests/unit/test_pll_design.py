"""PLL gain design (shooting.pll.design) against the reference numbers and the simulated loop."""
import math

import numpy as np
import pytest

from systems import InputError, System, make_system
from shooting.pll.design import LinearPlant, design_gains, linear_plant, override_gains, ramp_time

# The reference note's example (1 kg, 50 Hz, 0.5 %, omega_LP = omega_0/10) quotes two digits.
REFERENCE_DIGITS = 0.02
# Root finding of a cubic: rounding only.
ROOTS = 1e-9


def _example():
    w = 2 * math.pi * 50
    return LinearPlant(omega_s=w, zeta_s=0.005, phi_ex=1.0, omega_p=w, zeta_p=0.005, phi_p=1.0)


def test_optimal_design_reproduces_reference_example():
    g = design_gains(_example())
    assert g.kp == pytest.approx(31.0, rel=REFERENCE_DIGITS)
    assert g.ki == pytest.approx(276.0, rel=REFERENCE_DIGITS)


@pytest.mark.parametrize("design", ["optimal", "conservative"])
def test_poles_land_where_placed(design):
    p = _example()
    g = design_gains(p, design=design)
    want = g.omega_lp * np.array([g.lambda_R, g.lambda_R + 1j * g.lambda_I, g.lambda_R - 1j * g.lambda_I])
    got = g.closed_loop_poles(p)
    assert np.sort_complex(got) == pytest.approx(np.sort_complex(want), abs=ROOTS * g.omega_lp, rel=1e-5)


def test_conservative_is_a_triple_real_pole():
    g = design_gains(_example(), design="conservative")
    assert g.lambda_I == 0.0
    assert g.lambda_R == pytest.approx(-(0.05 + 1) / 3)


def test_optimal_lambda_i_is_continuous_through_the_branch_switch():
    """Eq. C.34 switches branch (n = 0 -> 1) at dbar = 0.5, where eta = num/0; the default
    omega_LP = omega_s/10 meets it at zeta = 0.05 (Duffing with c = 0.1). The root there is the
    limit of its neighbours (they differ by about 1.2e-7 per 1e-7 of dbar)."""
    from shooting.pll.design import _optimal_lambda_I

    def at(d):
        return _optimal_lambda_I(d, -(d + 1.0) / 3.0)

    below, mid, above = at(0.5 - 1e-7), at(0.5), at(0.5 + 1e-7)
    assert mid == pytest.approx(0.5 * (below + above), rel=1e-12)
    g = design_gains(linear_plant(make_system("duffing", c=0.1)))
    assert g.design == "optimal" and g.lambda_I == pytest.approx(mid, rel=1e-6)


def test_linear_plant_of_paper_systems():
    j = linear_plant(make_system("jenkins"))
    assert j.omega_s == pytest.approx(math.sqrt(51.0))
    assert j.zeta_s == pytest.approx(0.01 / (2 * math.sqrt(51.0)))
    assert ramp_time(j) == pytest.approx(-math.log(0.05) / (0.005))


def test_validation_errors():
    with pytest.raises(InputError, match="design must be one of"):
        design_gains(_example(), design="fast")
    with pytest.raises(InputError, match="omega_lp must be positive"):
        design_gains(_example(), omega_lp=-1.0)
    undamped = System(name="u", M=[[1.0]], C=[[0.0]], K=[[1.0]])
    with pytest.raises(InputError, match="damping ratio"):
        linear_plant(undamped)
    with pytest.raises(InputError, match="kp must be non-negative"):
        override_gains(design_gains(_example()), kp=-1.0)
