"""Shooting on a Craig-Bampton model (systems.reduction): exact with every mode kept, converging
to hb on the full model as modes are added, and records expanded to every physical DOF."""
import numpy as np
import pytest

import hb
import shooting
from shooting import ShootingOptions
from systems import CubicSpring, InputError, System
from systems.generators import beam, chain, modal_damping
from systems.reduction import craig_bampton


def _chain6():
    M, K = chain(n=6, m=1.0, k=1.0)
    return System(name="chain6", M=M, C=modal_damping(M, K, 0.02), K=K,
                  elements=(CubicSpring(dof=2, dof2=3, k_nl=0.4),), drive_dof=0)


def _beam10():
    b = beam(length=0.7, width=0.014, height=0.014, E=2.05e11, rho=7800.0, elements=10)
    return System(name="beam10", M=b.M, C=modal_damping(b.M, b.K, 0.01), K=b.K,
                  elements=(CubicSpring(dof=b.tip, k_nl=-6e9),), drive_dof=b.tip,
                  amplitude_range=(1e-4, 3e-3))


def test_reduction_keeping_every_mode_is_exact():
    s = _chain6()
    red = craig_bampton(s, modes=3)
    assert red.T.shape == (6, 6) and red.interface.tolist() == [0, 2, 3]
    np.testing.assert_allclose(red.system.linear_modes().omega, s.linear_modes().omega, rtol=1e-12)
    x = np.random.default_rng(1).normal(size=(4, 6))
    np.testing.assert_allclose(red.expand(red.project(x)), x, atol=1e-12)
    full = shooting.solve_point(s, amplitude=0.3, options=ShootingOptions(reduce=False))
    cb = shooting.solve_point(s, amplitude=0.3, options=ShootingOptions(reduce=True, modes=3))
    assert full.converged and cb.converged and cb.n_dof == 6
    assert cb.omega == pytest.approx(full.omega, rel=1e-11)
    np.testing.assert_allclose(cb.x_sin, full.x_sin, atol=1e-11)
    assert cb.settings["reduction"]["modes"] == 3 and "reduction" not in full.settings


def test_shooting_on_the_reduced_beam_converges_to_hb_on_the_full_beam():
    """Errors against hb (N_h 15, full 20-DOF beam, condensed exactly) fall with the kept modes
    as the first dropped mode's (Omega/omega_j)^2: measured omega 2.7e-3, 2.9e-4, 2.0e-5
    (1, 2, 4 modes) and, with the default band (6 N_h omega_1: 5 modes), 7.6e-6 (F1 1.3e-4)."""
    s = _beam10()
    ref = hb.solve_point(s, amplitude=0.002)
    assert ref.converged
    errors = []
    for modes in (1, 2, 4):
        sol = shooting.solve_point(s, amplitude=0.002, options=ShootingOptions(modes=modes))
        assert sol.converged and sol.settings["reduction"]["modes"] == modes
        errors.append(abs(sol.omega / ref.omega - 1.0))
    assert errors[0] > 5 * errors[1] > 25 * errors[2]
    default = shooting.solve_point(s, amplitude=0.002)
    assert default.converged and default.n_dof == s.n_dof
    assert default.settings["reduction"]["modes"] == 5
    assert default.omega == pytest.approx(ref.omega, rel=2e-5)
    assert default.force_amplitude == pytest.approx(ref.force_amplitude, rel=5e-4)
    # the record is the full structure's: the tip in quadrature with the force, X1 = 0.002 m
    tip = s.drive_dof
    assert default.x_sin[1, tip] == pytest.approx(0.002, rel=1e-9)
    assert abs(default.x_cos[1, tip]) < 1e-12


def test_reduction_errors():
    with pytest.raises(InputError, match="exactly one of modes or cutoff"):
        craig_bampton(_chain6())
    with pytest.raises(InputError, match="modes must be in"):
        craig_bampton(_chain6(), modes=4)
    with pytest.raises(InputError, match="modes must be"):
        ShootingOptions(modes=-1)
