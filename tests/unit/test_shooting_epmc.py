"""shooting.orbit.epmc against hb.epmc (independent solvers of the same autonomous EPMC flow): smooth
systems to round-off of the integration, non-smooth ones to hb's truncation (which shrinks with
N_h); the linear limit; the continuation; bad input."""
import numpy as np
import pytest

import hb
import shooting
from systems import CubicSpring, InputError, JenkinsElement, System, make_system


def _zeta(sol):
    return sol.settings["zeta_epmc_mode"]


@pytest.mark.parametrize("name, X", [("duffing", 0.3), ("duffing", 1.2), ("duffing2dof", 0.5)])
def test_smooth_agrees_with_hb(name, X):
    """Measured: omega 1e-13 .. 5e-13, zeta 1e-13 .. 3e-12, shapes 3e-13 .. 7e-13 relative."""
    system = make_system(name)
    h = hb.solve_point(system, amplitude=X, scenario="epmc")
    s = shooting.solve_point(system, amplitude=X, scenario="epmc")   # from the linear mode
    assert h.converged and s.converged
    assert s.force_amplitude == 0.0 and s.scenario == "epmc" and s.solver == "shooting"
    assert abs(s.omega - h.omega) <= 1e-10 * h.omega
    assert abs(_zeta(s) - _zeta(h)) <= 1e-10 * _zeta(h)
    np.testing.assert_allclose(s.x_sin, h.x_sin, rtol=0, atol=1e-10 * X)
    np.testing.assert_allclose(s.x_cos, h.x_cos, rtol=0, atol=1e-10 * X)
    assert s.amplitude == pytest.approx(X, rel=1e-10) and abs(s.x_cos[1, 0]) <= 1e-10 * X


@pytest.mark.parametrize("X, tol", [(0.02, 3e-4), (0.3, 1.5e-3)])
def test_jenkins_agrees_to_hb_truncation(X, tol):
    """Measured at N_h = 15: zeta 1.5e-4 (X1 = 0.02 m) and 7.4e-4 (0.3 m) relative, omega 5e-5
    and 3e-4; at N_h = 31 the zeta difference falls to 6e-6 and 1.1e-4: it is hb's truncation."""
    system = make_system("jenkins")
    h = hb.solve_point(system, amplitude=X, scenario="epmc")
    s = shooting.solve_point(system, amplitude=X, scenario="epmc", guess=h)
    assert h.converged and s.converged
    d15 = abs(_zeta(s) - _zeta(h)) / _zeta(h)
    assert d15 <= tol and abs(s.omega - h.omega) <= tol * h.omega
    h31 = hb.solve_point(system, amplitude=X, scenario="epmc", harmonics=31, guess=h)
    assert abs(_zeta(s) - _zeta(h31)) / _zeta(h31) <= d15 / 5.0


def test_contact_agrees_to_hb_truncation():
    """Measured: omega and zeta 1.0e-7, shapes 4.4e-7 relative at X1 = 1.5 m (gap 0.5 m)."""
    system = make_system("contact")
    h = hb.solve_point(system, amplitude=1.5, scenario="epmc")
    s = shooting.solve_point(system, amplitude=1.5, scenario="epmc")
    assert h.converged and s.converged
    assert abs(s.omega - h.omega) <= 1e-5 * h.omega
    assert abs(_zeta(s) - _zeta(h)) <= 1e-5 * _zeta(h)


@pytest.mark.parametrize("X, tol", [(0.1, 1e-10), (0.5, 1e-3)])
def test_joint_between_two_dofs_agrees_with_hb(X, tol):
    """A Jenkins joint on x0 - x1 plus a cubic spring, driven at DOF 1. Measured: stuck
    (X1 = 0.1 m) zeta 7e-15; slipping (0.5 m, zeta 0.054) zeta 1.3e-4, omega 5e-6 (hb's N_h = 15
    truncation)."""
    M = np.diag([1.0, 0.5])
    K = np.array([[2.0, -1.0], [-1.0, 1.0]])
    system = System(name="joint", M=M, C=0.02 * K + 0.01 * M, K=K, drive_dof=1,
                    elements=(JenkinsElement(dof=0, dof2=1, k_T=5.0, mu=0.2, k_N=1.0, y0=-0.5),
                              CubicSpring(dof=1, k_nl=0.3)))
    h = hb.solve_point(system, amplitude=X, scenario="epmc")
    s = shooting.solve_point(system, amplitude=X, scenario="epmc")
    assert h.converged and s.converged
    assert abs(_zeta(s) - _zeta(h)) <= tol * _zeta(h) and abs(s.omega - h.omega) <= tol * h.omega


def test_linear_limit():
    system = make_system("duffing", m=2.0, c=0.3, k=5.0)
    s = shooting.solve_point(system, amplitude=1e-4, scenario="epmc")
    assert s.converged
    assert _zeta(s) == pytest.approx(0.3 / (2.0 * np.sqrt(5.0 * 2.0)), rel=1e-8)


def test_continuation_matches_hb_points():
    system = make_system("duffing")
    b = shooting.continuation(system, scenario="epmc", start_amplitude=0.05, stop_amplitude=1.0)
    assert b.stop.ok and b.amplitude[-1] == pytest.approx(1.0, rel=1e-9)
    assert all(s.converged for s in b)
    # every record's multiplier (tests/unit/test_shooting_epmc_stability.py): the conservative
    # family's 1
    assert all(s.stable is True and abs(s.floquet[0] - 1.0) <= 1e-8 for s in b)
    for s in b.solutions[:: max(1, len(b) // 4)]:
        h = hb.solve_point(system, amplitude=s.amplitude, scenario="epmc")
        assert abs(_zeta(s) - _zeta(h)) <= 1e-10 * _zeta(h)


def test_bad_input():
    system = make_system("duffing")
    with pytest.raises(InputError, match="autonomous"):
        shooting.solve_point(system, force=0.1, scenario="epmc")
    with pytest.raises(InputError, match="autonomous"):
        shooting.solve_point(system, amplitude=0.1, scenario="epmc", resonant=(1,))
    with pytest.raises(InputError, match="amplitude"):
        shooting.solve_point(system, scenario="epmc")
    with pytest.raises(InputError, match="voltage"):
        shooting.solve_point(system, voltage=1.0, scenario="epmc")
    with pytest.raises(InputError, match="guess"):
        shooting.solve_point(system, amplitude=0.1, scenario="epmc", guess=1.0)


def test_strongly_self_excited_jenkins():
    """Jenkins near its damping peak (zeta ~ 1: xi = 2.3 1/s against c/m = 0.01): the flow
    C - xi M grows ~600x per period between slips, which amplifies the integration error of
    the default tolerances (1e-12) past the periodicity tolerance; at rtol = atol = 1e-13 the
    shooting backbone covers the whole range. hb converges onto it as N_h grows (measured at
    X1 = 0.1 m, zeta: N_h = 15 3.7e-3, 31 3.0e-4, 63 1.2e-5, 127 1.2e-6)."""
    system = make_system("jenkins")
    tight = shooting.ShootingOptions(rtol=1e-13, atol=1e-13)
    h15 = hb.solve_point(system, amplitude=0.1, scenario="epmc")
    h63 = hb.solve_point(system, amplitude=0.1, scenario="epmc", harmonics=63, guess=h15)
    s = shooting.solve_point(system, amplitude=0.1, scenario="epmc", guess=h63, options=tight)
    assert s.converged and h15.converged and h63.converged
    assert _zeta(s) > 0.9
    assert abs(_zeta(s) - _zeta(h63)) <= 3e-5 * _zeta(s) < abs(_zeta(s) - _zeta(h15)) <= 6e-3 * _zeta(s)
    b = shooting.continuation(system, scenario="epmc", options=tight)
    assert b.stop.ok and b.amplitude[-1] == pytest.approx(0.5, rel=1e-9)


def test_large_linear_part_is_reduced_as_for_forced_orbits():
    """beam_cubic (38 DOFs): the EPMC integrates the Craig-Bampton model the forced orbits use
    (5 fixed-interface modes at N_h = 15; unreduced, minutes a point), within its truncation of hb
    on the whole beam: omega 1.9e-6 (0.5 mm) and 8.1e-6 (2 mm), zeta 1.4e-6 and 1.1e-4."""
    system = make_system("beam_cubic")
    for X, tol_w, tol_z in ((5e-4, 1e-5, 1e-5), (2e-3, 3e-5, 3e-4)):
        s = shooting.solve_point(system, amplitude=X, scenario="epmc")
        h = hb.solve_point(system, amplitude=X, scenario="epmc", estimate=False, stability=False)
        assert s.converged and h.converged and s.n_dof == system.n_dof
        assert s.settings["reduction"]["method"] == "craig_bampton"
        assert s.omega == pytest.approx(h.omega, rel=tol_w)
        assert s.settings["zeta_epmc_mode"] == pytest.approx(h.settings["zeta_epmc_mode"], rel=tol_z)
        assert s.stable is True


def test_start_from_a_record_uses_its_initial_state():
    """Jenkins X1 = 0.05 m (the self-excited orbit amplifies a perturbation ~2e3 times a period):
    from a neighbouring record of the march, Newton converges at the level from the record's own
    state; from the state rebuilt from its 15 harmonics it reaches the iteration limit."""
    from dataclasses import replace

    system = make_system("jenkins")
    b = shooting.continuation(system, scenario="epmc", start_amplitude=0.001, stop_amplitude=0.06)
    near = min(b.solutions, key=lambda s: abs(s.amplitude - 0.05))
    assert near.settings["initial_state"] and abs(near.amplitude - 0.05) > 1e-6
    s = shooting.solve_point(system, amplitude=0.05, scenario="epmc", guess=near)
    assert s.converged and s.amplitude == pytest.approx(0.05, rel=1e-9)
    rebuilt = replace(near, settings={k: v for k, v in near.settings.items() if k != "initial_state"})
    assert not shooting.solve_point(system, amplitude=0.05, scenario="epmc", guess=rebuilt).converged
