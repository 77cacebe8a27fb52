"""hb.epmc: the EPMC residual's analytic Jacobian against finite differences; EPMC = MPPR on
the SDOF Duffing oscillator (viscous damping, conservative element); the linear limit of the
modal damping (SDOF closed form, duffing2dof's mode); the time check of EPMC orbits; bad input."""
import numpy as np
import pytest

import hb
from hb.basis import HBBasis
from hb.epmc import EPMCResidual
from systems import CubicSpring, InputError, JenkinsElement, System, make_system
from systems.solution import Status

FD_STEP = 1e-7
FD_TOL = 1e-6


def _joint():
    """Two masses with a Jenkins joint between them (the element acts on x0 - x1)."""
    M = np.diag([1.0, 0.5])
    K = np.array([[2.0, -1.0], [-1.0, 1.0]])
    return System(name="joint", M=M, C=0.02 * K + 0.01 * M, K=K,
                  elements=(JenkinsElement(dof=0, dof2=1, k_T=5.0, mu=0.2, k_N=1.0, y0=-0.5),
                            CubicSpring(dof=1, k_nl=0.3)), drive_dof=1)


@pytest.mark.parametrize("name", ["duffing", "contact", "jenkins", "duffing2dof", "joint"])
@pytest.mark.parametrize("amp", [0.005, 0.8])
def test_jacobian_against_finite_differences(name, amp):
    system = _joint() if name == "joint" else make_system(name)
    r = EPMCResidual(system, HBBasis(system.n_dof, 5, 128, system.odd))
    rng = np.random.default_rng(3)
    z = amp * rng.normal(size=r.n_unknowns) / np.sqrt(np.arange(1, r.n_unknowns + 1))
    z[r.amplitude_index()] = amp
    z[-2], z[-1] = 0.07, 1.3
    R, J = r(z)
    assert R.shape == (r.n_equations,) and J.shape == (r.n_equations, r.n_equations + 1)
    fd = np.empty_like(J)
    for k in range(r.n_unknowns):
        h = FD_STEP * max(abs(z[k]), amp)
        dz = np.zeros_like(z)
        dz[k] = h
        fd[:, k] = (r(z + dz)[0] - r(z - dz)[0]) / (2 * h)
    np.testing.assert_allclose(J, fd, atol=FD_TOL * np.abs(J).max())


def test_epmc_equals_mppr_on_sdof_duffing():
    """MPPR cancels c x' in every harmonic, EPMC with xi = c / m removes it: the same
    conservative orbit at the same X1. Along hb's MPPR backbone (measured over the EPMC
    backbone's 25 points: omega 1.5e-16, zeta 3.7e-16, shapes 1.4e-16 relative)."""
    system = make_system("duffing")
    mppr = hb.continuation(system, scenario="mppr")
    assert mppr.stop is Status.TARGET_REACHED and len(mppr) > 10
    for m in mppr.solutions[:: max(1, len(mppr) // 8)]:
        e = hb.solve_point(system, amplitude=m.amplitude, scenario="epmc", guess=m)   # xi from its power
        assert e.converged and e.settings["time_check"] == "passed"
        zeta_mppr = m.force_amplitude / (2.0 * m.omega ** 2 * m.amplitude)   # Eq. 39, m = 1
        assert abs(e.omega - m.omega) <= 1e-12 * m.omega
        assert abs(e.settings["zeta_epmc_mode"] - zeta_mppr) <= 1e-12 * zeta_mppr
        np.testing.assert_allclose(e.x_sin, m.x_sin, rtol=0, atol=1e-12 * e.amplitude)
        # both are c / (2 m omega): viscous damping seen through omega (reference epmc.md)
        assert abs(e.settings["zeta_epmc_mode"] - 0.05 / (2.0 * e.omega)) <= 1e-12
        assert e.force_amplitude == 0.0 and e.settings["xi"] == pytest.approx(0.05, rel=1e-12)


def test_epmc_continuation_reaches_the_range():
    """The EPMC backbone by pseudo-arclength over the paper's range, every point verified."""
    system = make_system("duffing")
    b = hb.continuation(system, scenario="epmc")
    assert b.stop is Status.TARGET_REACHED and b.amplitude[-1] == pytest.approx(1.3, rel=1e-9)
    assert all(s.converged and s.scenario == "epmc" for s in b)
    assert np.all(np.diff(b.omega) < 0)     # softening


@pytest.mark.parametrize("m, c, k", [(1.0, 0.05, 1.0), (2.0, 0.3, 5.0)])
def test_linear_limit_sdof(m, c, k):
    """At small amplitude zeta -> c / (2 sqrt(k m)); the Duffing shift of omega is
    3/8 k_nl X^2 / k relative, 4e-9 at X = 1e-4."""
    system = make_system("duffing", m=m, c=c, k=k)
    sol = hb.solve_point(system, amplitude=1e-4, scenario="epmc")
    assert sol.converged
    zeta0 = c / (2.0 * np.sqrt(k * m))
    assert sol.settings["zeta_epmc_mode"] == pytest.approx(zeta0, rel=1e-8)
    assert sol.omega == pytest.approx(np.sqrt(k / m), rel=1e-8)


def test_linear_limit_duffing2dof_mode():
    """Proportional damping C = (c/k) K: the first mode's zeta = (c/k) omega_1 / 2."""
    system = make_system("duffing2dof")
    modes = system.linear_modes()
    sol = hb.solve_point(system, amplitude=1e-4, scenario="epmc")
    assert sol.converged
    assert sol.settings["zeta_epmc_mode"] == pytest.approx(modes.zeta[0], rel=1e-8)
    assert sol.settings["zeta_epmc_mode"] == pytest.approx(0.02 / 2.0, rel=1e-8)
    shape = sol.x_sin[1] / sol.x_sin[1, 0]
    np.testing.assert_allclose(shape, modes.phi[:, 0] / modes.phi[0, 0], atol=1e-7)


def test_time_check_rejects_a_wrong_xi():
    """The check integrates the autonomous flow with C - xi M: the same orbit recorded with the
    wrong xi (a 10 % larger self-excitation) is not an orbit of its equation."""
    system = make_system("jenkins")
    from hb.api import _problem

    p = _problem(system, "epmc", 15, None, None, None)
    sol = hb.solve_point(system, amplitude=0.05, scenario="epmc")
    assert sol.converged and sol.settings["time_check"] == "passed"
    z = p.from_solution(sol)
    assert p.verify(z).passed
    z[p.i_xi] *= 1.1
    assert not p.verify(z).passed


def test_jenkins_dissipation_raises_zeta():
    """Friction adds damping: zeta rises far above the viscous c / (2 m omega) once it slips."""
    system = make_system("jenkins")
    sol = hb.solve_point(system, amplitude=0.1, scenario="epmc")
    assert sol.converged
    assert sol.settings["zeta_epmc_mode"] > 10.0 * 0.01 / (2.0 * sol.omega)


def test_bad_input():
    system = make_system("duffing")
    with pytest.raises(InputError, match="autonomous"):
        hb.solve_point(system, force=0.1, scenario="epmc")
    with pytest.raises(InputError, match="resonant"):
        hb.solve_point(system, amplitude=0.1, scenario="epmc", resonant=(1, 3))
    with pytest.raises(InputError, match="shaker"):
        hb.solve_point(system, amplitude=0.1, scenario="epmc", shaker=object())
    with pytest.raises(InputError, match="voltage"):
        hb.solve_point(system, voltage=1.0, scenario="epmc")
    with pytest.raises(InputError, match="amplitude"):
        hb.solve_point(system, amplitude=-1.0, scenario="epmc")
    with pytest.raises(InputError, match="scenario"):
        hb.solve_point(system, amplitude=0.1, scenario="nma")


def test_mass_proportional_damping_gives_xi_alpha_at_every_amplitude():
    """C = alpha M: C - xi M vanishes at xi = alpha, so the EPMC orbit is the conservative
    nonlinear normal mode and xi = alpha exactly, at any amplitude (hb and shooting)."""
    import shooting

    M = np.diag([1.0, 2.0])
    K = np.array([[3.0, -1.0], [-1.0, 1.5]])
    alpha = 0.04
    system = System(name="massprop", M=M, C=alpha * M, K=K, elements=(CubicSpring(dof=0, k_nl=0.4),))
    for X in (0.05, 0.6):
        h = hb.solve_point(system, amplitude=X, scenario="epmc")
        s = shooting.solve_point(system, amplitude=X, scenario="epmc", guess=h)
        assert h.converged and s.converged
        assert h.settings["xi"] == pytest.approx(alpha, rel=1e-12)
        assert s.settings["xi"] == pytest.approx(alpha, rel=1e-9)
