"""Floquet multipliers of shooting's EPMC orbits (the autonomous flow ``M q'' + (C - xi M) q' +
K q + f_nl = 0`` at the converged xi, the time shift's multiplier deflated;
``shooting.orbit.epmc``): against the closed form of linear systems, the conservative SDOF
orbits (the family's multiplier 1), a finite-difference monodromy of the period map, and the
deflation itself on a perturbed Jordan block."""
import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq

import shooting
from shooting.orbit import epmc, epmc_api
from shooting.orbit.floquet import deflated, multipliers
from shooting.plant.model import model_of
from systems import Status, System, make_system
from systems.scenarios import amplitude_range

STABILITY_TOL = shooting.ShootingOptions().stability_tol


def _solve(system, X, **kw):
    s = shooting.solve_point(system, amplitude=X, scenario="epmc", estimate=False, **kw)
    assert s.converged, s.status
    assert s.floquet is not None and np.isfinite(s.floquet).all() and isinstance(s.stable, bool)
    assert "time-shift multiplier deflated" in s.settings["stability"]
    return s


def _first_order(system, xi):
    """The first-order matrix of the linear EPMC flow ``M q'' + (C - xi M) q' + K q = 0``."""
    n = system.n_dof
    Minv = np.linalg.inv(system.M)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ system.K, -Minv @ (system.C - xi * system.M)]])


def test_deflation_keeps_the_family_multiplier_of_a_perturbed_jordan_block():
    """``[[1, 1], [e, 1]]`` has eigenvalues ``1 +- sqrt(e)`` (1e-5 at e = 1e-10: "unstable" at
    the 1e-6 tolerance); deflated along its flow direction ``[1, 0]`` it keeps 1."""
    e = 1e-10
    jordan = np.array([[1.0, 1.0], [e, 1.0]])
    assert np.abs(multipliers(jordan)).max() == pytest.approx(1.0 + 1e-5, rel=1e-9)
    np.testing.assert_allclose(deflated(jordan, [1.0, 0.0]), [1.0], rtol=0, atol=1e-15)
    # the exact case: block triangular in any orthonormal basis [v, Q2] -> the other eigenvalues
    rng = np.random.default_rng(1)
    a, v = rng.standard_normal((5, 5)), rng.standard_normal(5)
    phi = a - np.outer(a @ v - v, v) / (v @ v)      # phi v = v
    rest = multipliers(phi)
    rest = np.delete(rest, np.argmin(np.abs(rest - 1.0)))
    np.testing.assert_allclose(np.sort_complex(deflated(phi, v)), np.sort_complex(rest), atol=1e-12)


def test_linear_sdof_is_conservative_multiplier_one():
    """``m x'' + c x' + k x = 0``: xi = c/m cancels the damping; every orbit has the period
    ``2 pi sqrt(m/k)``, so the monodromy is the identity and the deflated multiplier is 1."""
    system = System(name="lin1", M=[[2.0]], C=[[0.3]], K=[[5.0]])
    s = _solve(system, 0.01)
    assert s.settings["xi"] == pytest.approx(0.15, rel=1e-10)
    assert s.floquet.shape == (1,)
    assert abs(s.floquet[0] - 1.0) <= 1e-8 and s.stable is True


@pytest.mark.parametrize("rtol, tol", [(1e-12, 1e-7), (1e-14, 1e-9)])
def test_linear_2dof_nonproportional_damping_closed_form(rtol, tol):
    """A damper at DOF 0 only (C not a combination of M and K), EPMC on mode 1. Closed form,
    independent of shooting: xi is the root of Re lambda_1(xi) = 0 of the first-order matrix
    with damping C - xi M, omega = Im lambda_1, and the multipliers are exp(lambda T),
    T = 2 pi / omega, of the other eigenvalues: the mode-1 plane gives 1 (linear: every
    amplitude has the same period) and mode 2 the pair exp(lambda_2 T). Measured: xi 1.5e-11,
    omega 6e-12 relative; multipliers 2.4e-8 at the default rtol = atol = 1e-12 and 2.4e-10 at
    1e-14 (2.7e-6 at 1e-10: the integration error of the monodromy, ~2e4 rtol here)."""
    M = np.diag([1.0, 1.5])
    K = np.array([[2.5, -1.0], [-1.0, 1.2]])
    C = np.diag([0.5, 0.0])
    system = System(name="lin2", M=M, C=C, K=K)
    s = _solve(system, 0.01, options=shooting.ShootingOptions(rtol=rtol, atol=rtol))

    def low_pair(xi):
        lam = scipy.linalg.eigvals(_first_order(system, xi))
        return lam, lam[np.argmin(np.abs(lam.imag) + 1e3 * (lam.imag < 0))]   # the lower, Im > 0

    w1 = np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True)[0])
    xi = brentq(lambda x: low_pair(x)[1].real, 0.0, 1.0, xtol=1e-15)
    lam, lam1 = low_pair(xi)
    assert s.settings["xi"] == pytest.approx(xi, rel=1e-9) and s.omega == pytest.approx(lam1.imag, rel=1e-10)
    assert abs(lam1.imag - w1) > 5e-3 * w1      # the damping is non-proportional: not the undamped mode
    T = 2.0 * np.pi / s.omega
    mode2 = lam[np.argsort(-np.abs(lam.imag))[:2]]
    expected = np.concatenate([[1.0], np.exp(mode2 * T)])
    assert s.floquet.shape == (3,)
    np.testing.assert_allclose(np.sort_complex(s.floquet), np.sort_complex(expected), rtol=0, atol=tol)
    assert s.stable is True       # mode 2 decays (|mu| < 1), mode 1's plane is neutral


@pytest.mark.parametrize("name, X", [("duffing", 0.05), ("duffing", 0.5), ("duffing", 1.2),
                                     ("contact", 0.3), ("contact", 1.0), ("contact", 1.5)])
def test_conservative_sdof_family_multiplier_is_one(name, X):
    """Viscous damping only: xi = c/m and the flow is conservative, so the family's multiplier is
    exactly 1 (a Jordan block with the time shift's). Measured: |mu - 1| <= 2e-10 (the last
    iterate's xi); the eigenvalue nearest 1 of the undeflated monodromy is 1 +- 7.6e-6 on the
    Duffing at 1.2 m."""
    system = make_system(name)
    s = _solve(system, X)
    assert s.settings["xi"] == pytest.approx(system.C[0, 0] / system.M[0, 0], rel=1e-9)
    assert s.floquet.shape == (1,) and abs(s.floquet[0] - 1.0) <= 1e-8 and s.stable is True


def _march_and_differences(system, X, rel=1e-6):
    """``(floquet, fd)``: the multipliers of the orbit ``solve_point`` reaches (its march from the
    linear mode), and those from central differences of the period map at that orbit (passes
    without the variational equations): the monodromy in free coordinates and the flow
    direction ``d y(2 pi) / d omega``, deflated. (Re-solving from the record instead is not the
    same orbit test: the record's 15-harmonic state is a poor start for the Jenkins at 0.1 m.)"""
    model, options = model_of(system), shooting.ShootingOptions()
    lo = amplitude_range(system)[0]
    out, status, _ = epmc_api._march(model, options, 15, lo, X, epmc.linear_start(system, model, lo))
    assert status is Status.TARGET_REACHED
    p = out[-1].point
    flow = epmc._Flow(model, 1, options.integrator)
    (y0, m0, me, _, _), _ = flow.run(p.y0, p.omega, p.xi, sensitivities=True)
    free, E = epmc._free(model, m0, me)
    E = np.eye(model.n_y) if E is None else E

    def end(y, omega):
        (_, _, _, u, _), ok = flow.run(y, omega, p.xi, sensitivities=False)
        assert ok
        return u[:model.n_y][free]

    h = rel * np.abs(y0).max()
    mono = np.column_stack([(end(y0 + h * E[:, j], p.omega) - end(y0 - h * E[:, j], p.omega)) / (2 * h)
                            for j in range(E.shape[1])])
    hw = rel * p.omega
    v = (end(y0, p.omega + hw) - end(y0, p.omega - hw)) / (2 * hw)
    return out[-1].floquet, deflated(mono, v)


@pytest.mark.parametrize("name, X, tol", [("jenkins", 0.01, 1e-8), ("jenkins", 0.1, 1e-6),
                                          ("jenkins", 0.36, 1e-8), ("duffing2dof", 0.5, 1e-8),
                                          ("contact", 1.5, 1e-8)])
def test_multipliers_agree_with_finite_differences_of_the_period_map(name, X, tol):
    """The variational equations (with the saltation at the stick / slip and contact events)
    against differences of the period map at step 1e-6 relative, relative to max(1, |mu|).
    Measured: jenkins 0.01 m 8e-10 (mu 0.3647), 0.1 m 6e-8 (mu 2212: an offset grows 2212x in
    a period, the differences' truncation with it), 0.36 m 2e-10 (9.511), duffing2dof 5e-10,
    contact 1.5 m 1e-10."""
    floquet, fd = _march_and_differences(make_system(name), X)
    assert floquet is not None and fd.shape == floquet.shape
    err = np.abs(np.sort_complex(fd) - np.sort_complex(floquet)).max() / max(1.0, np.abs(fd).max())
    assert err <= tol


@pytest.mark.parametrize("X, stable", [(0.01, True), (0.1, False), (0.36, False)])
def test_jenkins_records_carry_multipliers_and_a_verdict(X, stable):
    """Measured (defaults): X1 = 0.01 m mu = 0.3647, 0.1 m 2212 (zeta 1.03: the strongly
    self-excited flow grows between slips), 0.36 m 9.511; at rtol = atol = 1e-13 the same to
    5e-11 relative. The slider slips at tau = 0 (slaved to x): one multiplier."""
    s = _solve(make_system("jenkins"), X)
    assert s.floquet.shape == (1,) and s.stable is stable
    assert s.stable is bool(np.abs(s.floquet).max() <= 1.0 + STABILITY_TOL)


@pytest.mark.parametrize("X", [0.005, 0.01, 0.03, 0.36])
def test_jenkins_verdict_follows_the_slope_of_the_backbone_damping(X):
    """In a two-dimensional flow the family's multiplier crosses 1 exactly at a fold of the
    family in xi (a saddle-node of periodic orbits), and small amplitudes are stable where the
    equivalent damping grows with the amplitude (averaging): stable where d xi / d X1 > 0,
    independent of the monodromy. Measured d xi / d ln X1: 5.05 (X1 = 0.005 m, mu 0.863 and the
    stuck slider's erased memory 2e-14), 1.22 (0.01 m, 0.365), -0.571 (0.03 m, 67.1), -0.696
    (0.36 m, 9.51)."""
    system = make_system("jenkins")
    s = _solve(system, X)
    xi = [_solve(system, X * f, guess=s).settings["xi"] for f in (0.99, 1.01)]
    assert s.stable is bool(xi[1] > xi[0])


def test_mdof_multiplier_count_and_the_full_monodromy():
    """duffing2dof: 4 free coordinates, 3 multipliers; they and the time shift's 1 are the
    eigenvalues of the undeflated monodromy (no Jordan block: the MDOF flow at xi is not
    conservative)."""
    system = make_system("duffing2dof")
    s = _solve(system, 0.5)
    model = model_of(system)
    assert model.n_y == 4 and s.floquet.shape == (3,)
    assert np.all(np.abs(s.floquet) < 1.0) and s.stable is True
    p = epmc.start_from(s, model)
    (_, _, _, u, _), _ = epmc._Flow(model, 1, shooting.ShootingOptions().integrator).run(
        p.y0, p.omega, p.xi, sensitivities=True)
    full = multipliers(u[4:].reshape(4, -1)[:, :4])
    trivial = np.argmin(np.abs(full - 1.0))
    assert abs(full[trivial] - 1.0) <= 1e-8
    np.testing.assert_allclose(np.sort_complex(np.delete(full, trivial)), np.sort_complex(s.floquet),
                               rtol=0, atol=1e-9)


def test_failed_record_has_no_verdict():
    system = make_system("duffing")
    s = shooting.solve_point(system, amplitude=0.5, scenario="epmc", estimate=False,
                             options=shooting.ShootingOptions(max_iterations=1))
    assert s.status is not Status.CONVERGED and s.stable is None and s.floquet is None
