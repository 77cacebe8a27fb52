"""The closed-loop Floquet multipliers of a PLL (shooting.pll.stability): the central differences
of the compiled loop against the variational equations of an independent model of the same
loop, their convergence with the difference step, the growth a simulation of the loop shows,
and the records that carry them."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import shooting
from compare.cli_common import solution_record
from shooting.pll.design import PLLGains
from shooting.pll.experiment import ExperimentOptions, run_experiment
from shooting.pll.loop import PLLOptions
from shooting.pll.stability import (STABILITY_TOL, _PeriodMap, closed_loop_floquet, follow_lock,
                                    locked_gains, with_pll_stability)
from systems import Branch, InputError, System, make_system

# Agreement of the central differences of the discrete period map (128 fixed DOP853 steps,
# step 1e-6 in scaled coordinates) with the variational equations of the numpy model (adaptive
# DOP853 at 1e-12): measured 5e-10 .. 1e-8 on the multipliers of a linear SDOF loop.
VARIATIONAL = 2e-7
# The multipliers' change from a difference step of 1e-6 to 1e-5 and 1e-7 on a stick-slip orbit
# (measured 2e-9 and 2e-8)
STEP_CHANGE = 5e-7


def _linear():
    return System(name="linear", M=[[1.0]], C=[[0.05]], K=[[1.0]])


def _sdof_loop_rhs(m, c, k, H, g: PLLGains, omega0, mode, level, demod):
    """The closed loop of ``shooting.pll._kernels`` for ``m x'' + c x' + k x = F cos tau``,
    written again in numpy (no clipping), as ``(f(tau, u), df/du)`` on ``u = [x, v, c_f (2H+1),
    c_x (2H+1), z, z_a]`` (the kernels' layout without ``t``)."""
    nc = 2 * H + 1
    i_cf, i_cx = 2, 2 + nc
    i_z, i_za = 2 + 2 * nc, 3 + 2 * nc
    n = 4 + 2 * nc
    mu, wl = 2.0 * g.omega_lp, g.omega_lp

    def parts(tau, u):
        hk = np.arange(1, H + 1)
        phi = np.concatenate([[1.0], np.cos(hk * tau), np.sin(hk * tau)])
        cfc, cfs, cxc, cxs = u[i_cf + 1], u[i_cf + 1 + H], u[i_cx + 1], u[i_cx + 1 + H]
        rf, rx = cfc ** 2 + cfs ** 2, cxc ** 2 + cxs ** 2
        lag = math.atan2(cxs, cxc) - math.atan2(cfs, cfc)
        eps = (math.pi / 2 - lag + math.pi) % (2 * math.pi) - math.pi
        deps = np.zeros(n)
        deps[i_cx + 1], deps[i_cx + 1 + H] = cxs / rx, -cxc / rx
        deps[i_cf + 1], deps[i_cf + 1 + H] = -cfs / rf, cfc / rf
        A = math.sqrt(rx)
        dA = np.zeros(n)
        dA[i_cx + 1], dA[i_cx + 1 + H] = cxc / A, cxs / A
        if mode == "amplitude":
            F = g.kp_amp * (level - A) + g.ki_amp * u[i_za]
            dF = -g.kp_amp * dA
            dF[i_za] += g.ki_amp
        else:
            F, dF = level, np.zeros(n)
        om = omega0 + g.kp * eps + g.ki * u[i_z]
        dom = g.kp * deps
        dom[i_z] += g.ki
        rate, G = np.zeros(n), np.zeros((n, n))        # d/dt and its Jacobian
        rate[0], G[0, 1] = u[1], 1.0
        rate[1] = (F * math.cos(tau) - c * u[1] - k * u[0]) / m
        G[1] = dF * math.cos(tau) / m
        G[1, 0] -= k / m
        G[1, 1] -= c / m
        for c0, y, dy in ((i_cf, F * math.cos(tau), dF * math.cos(tau)), (i_cx, u[0], np.eye(n)[0])):
            if demod:
                for slot, w in ((1, math.cos(tau)), (1 + H, math.sin(tau))):
                    rate[c0 + slot] = wl * (2.0 * y * w - u[c0 + slot])
                    G[c0 + slot] = wl * 2.0 * w * dy
                    G[c0 + slot, c0 + slot] -= wl
            else:
                e = y - phi @ u[c0:c0 + nc]
                de = dy.copy()
                de[c0:c0 + nc] -= phi
                rate[c0:c0 + nc] = mu * e * phi
                G[c0:c0 + nc] = mu * np.outer(phi, de)
        rate[i_z], G[i_z] = eps, deps
        if mode == "amplitude":
            rate[i_za], G[i_za] = level - A, -dA
        return rate / om, G / om - np.outer(rate, dom) / om ** 2

    return parts, n


def _reference_monodromy(system, r, pm, demod):
    """dP/du of the numpy model by its variational equations from the lock ``r.state``."""
    cl = pm.cl
    H = cl.H
    parts, n = _sdof_loop_rhs(1.0, 0.05, 1.0, H, r.gains, cl.omega0, r.mode, r.level, demod)
    keep = np.array([0, 1] + list(range(cl.i_cf, cl.n_u)))        # drop t
    u0 = r.state[keep]

    def f(tau, y):
        rate, J = parts(tau, y[:n])
        return np.concatenate([rate, (J @ y[n:].reshape(n, n)).ravel()])

    out = solve_ivp(f, (0.0, 2 * np.pi), np.concatenate([u0, np.eye(n).ravel()]),
                    method="DOP853", rtol=1e-12, atol=1e-14)
    end, M = out.y[:n, -1], out.y[n:, -1].reshape(n, n)
    # the module's coordinates: the plant, the controller rows with a rate
    rows = np.concatenate([[0, 1], pm.controller_rows() - cl.i_cf + 2])
    return end, u0, M[np.ix_(rows, rows)]


@pytest.mark.parametrize("mode,detector", [("force", "lms"), ("amplitude", "lms"), ("force", "demod"),
                                           ("amplitude", "demod")])
def test_differences_match_the_variational_equations_of_a_linear_loop(mode, detector):
    """Linear SDOF, H = 3 filters, designed gains: every multiplier of the compiled loop's
    differences equals one of the variational equations' of the numpy model (and that model's
    period map returns the lock to itself)."""
    system = _linear()
    options = PLLOptions(filter_harmonics=3, detector=detector)
    sol = shooting.solve_point(system, force=0.01)
    r = closed_loop_floquet(system, sol, mode=mode, options=options)
    assert r.stable is True and r.kinks == 0
    pm = _PeriodMap(system, r.gains, mode, r.level, options)
    end, u0, M = _reference_monodromy(system, r, pm, detector == "demod")
    assert np.abs(end - u0).max() < 1e-9 * np.abs(u0).max()
    ref = np.linalg.eigvals(M)
    assert ref.size == r.multipliers.size
    dist = [np.abs(ref - mu).min() for mu in r.multipliers]
    assert max(dist) < VARIATIONAL, dist
    # the slowest of them are the designed loop's: max |mu| near exp(-lambda_R omega_LP T)
    assert np.abs(r.multipliers).max() < 1.0


def test_multipliers_converge_with_the_difference_step():
    """Jenkins in stick-slip (X1 = 0.012 m): the multipliers at steps 1e-5, 1e-6, 1e-7 agree."""
    system = make_system("jenkins")
    sol = shooting.solve_point(system, amplitude=0.012)
    gains = locked_gains(system, sol, mode="force")
    mus = [closed_loop_floquet(system, sol, mode="force", gains=gains, step=h).multipliers
           for h in (1e-5, 1e-6, 1e-7)]
    assert mus[1].size == mus[0].size == mus[2].size
    for other in (mus[0], mus[2]):
        assert max(np.abs(other - mu).min() for mu in mus[1]) < STEP_CHANGE


@pytest.mark.parametrize("scale,stable", [(1.0, True), (6.0, False)])
def test_a_simulation_of_the_loop_grows_or_decays_as_predicted(scale, stable):
    """Linear SDOF with the designed integral gain and 6x it (past the phase loop's stability
    limit): the loop simulated from the lock plus a small random offset (``ClosedLoop.advance``,
    the experiment's own simulator) decays or grows per period at the largest multiplier's
    modulus (its envelope from periods 30..40 to 70..80, after the faster modes have gone,
    while the offset stays small)."""
    system = _linear()
    sol = shooting.solve_point(system, force=0.01)
    g0 = locked_gains(system, sol, mode="force")
    gains = PLLGains(**{**g0.__dict__, "ki": scale * g0.ki})
    r = closed_loop_floquet(system, sol, mode="force", gains=gains)
    assert r.stable is stable
    rho = r.spectral_radius
    cl = _PeriodMap(system, gains, "force", r.level, PLLOptions()).cl
    rng = np.random.default_rng(3)
    size = 1e-4 if stable else 1e-9
    cl.u = r.state * (1.0 + size * rng.standard_normal(cl.n_u))
    cl.u[cl.i_t] = 0.0
    dev = []
    for _ in range(80):
        cl.advance(1, 8)
        dev.append(np.abs(cl.u[:2] - r.state[:2]).max() / sol.amplitude)
    # envelopes over 10 periods (a complex pair turns the offset within them)
    grow = (max(dev[70:80]) / max(dev[30:40])) ** (1.0 / 40)
    assert grow == pytest.approx(rho, rel=1e-2)
    assert max(dev) < 1e-3


def test_duffing_orbits_are_held_in_both_modes_and_follow_ends_at_the_force_maximum():
    """Duffing at F1 = 0.04 N: stable in force and amplitude mode; in force mode the lock followed
    to 0.05 N ends at the force maximum of the curve (0.0423 N)."""
    system = make_system("duffing")
    sol = shooting.solve_point(system, force=0.04)
    for mode in ("force", "amplitude"):
        r = closed_loop_floquet(system, sol, mode=mode)
        assert r.stable is True and r.omega == pytest.approx(sol.omega, rel=1e-9)
        assert 0.5 < r.spectral_radius < 1.0
    f = follow_lock(system, sol, 0.05, mode="force", gains=locked_gains(system, sol))
    assert f.stable is None and "fold" in f.message
    assert f.level == pytest.approx(0.0423, rel=2e-3)


def test_at_the_force_maximum_the_force_loop_has_a_multiplier_of_one():
    """Duffing: F1(X1) peaks at X1 = 1.239 m, a fold of the force-held lock (a multiplier
    crosses 1 there, 0.9997 at the maximum; past it, 1.066 at X1 = 1.3 m), while the
    amplitude-held lock stays stable (0.85, 0.89); open loop every one is stable."""
    system = make_system("duffing")
    radius = {}
    for X in (1.239, 1.3):
        sol = shooting.solve_point(system, amplitude=X)
        assert sol.stable is True
        radius[X] = {m: closed_loop_floquet(system, sol, mode=m) for m in ("force", "amplitude")}
    assert radius[1.239]["force"].spectral_radius == pytest.approx(1.0, abs=1e-3)
    assert radius[1.3]["force"].stable is False and radius[1.3]["force"].spectral_radius > 1.05
    assert radius[1.239]["amplitude"].stable and radius[1.3]["amplitude"].stable
    # the crossing multiplier is real (a fold, not a Neimark-Sacker pair)
    mu = radius[1.3]["force"].multipliers[0]
    assert abs(mu.imag) < 1e-9 and mu.real > 1.0


def test_the_record_carries_the_prediction_through_save_load_and_json(tmp_path):
    system = make_system("duffing")
    sol = with_pll_stability(system, shooting.solve_point(system, force=0.02), mode="force")
    assert sol.pll_stable is True and sol.pll_floquet.dtype == complex
    info = sol.settings["pll_stability"]
    assert info["mode"] == "force" and info["spectral_radius"] == pytest.approx(np.abs(sol.pll_floquet).max())
    assert info["stability_tol"] == STABILITY_TOL
    path = tmp_path / "b.npz"
    Branch(solutions=(sol,)).save(path)
    back = Branch.load(path)[0]
    assert back.pll_stable is True and np.array_equal(back.pll_floquet, sol.pll_floquet)
    assert back.settings["pll_stability"]["gains"] == info["gains"]
    rec = solution_record(sol, system)
    assert rec["pll_stable"] is True
    assert np.allclose([complex(*p) for p in rec["pll_floquet"]], sol.pll_floquet)
    # an old record without the fields loads with None
    plain = shooting.solve_point(system, force=0.02)
    Branch(solutions=(plain,)).save(path)
    assert Branch.load(path)[0].pll_stable is None and Branch.load(path)[0].pll_floquet is None
    assert solution_record(plain, system)["pll_stable"] is None


def test_experiment_records_its_levels_prediction():
    system = make_system("duffing")
    run = run_experiment(system, [0.005, 0.01], options=ExperimentOptions(closed_loop=True))
    for lv in run.levels:
        sol = lv.solution
        assert sol.pll_stable is True and lv.followed is None
        assert sol.settings["pll_stability"]["gains"] == lv.gains == sol.settings["gains"]
    plain = run_experiment(system, [0.005])
    assert plain.levels[0].solution.pll_stable is None


def test_bad_input():
    system = make_system("duffing")
    sol = shooting.solve_point(system, force=0.02)
    with pytest.raises(InputError, match="mode"):
        closed_loop_floquet(system, sol, mode="voltage")
    with pytest.raises(InputError, match="baseline"):
        closed_loop_floquet(system, shooting.solve_point(system, amplitude=0.1, scenario="epmc"))
    with pytest.raises(InputError, match="step"):
        closed_loop_floquet(system, sol, step=0.0)
    # not a converged orbit: the record is returned as it is
    from dataclasses import replace
    from systems import Status

    failed = replace(sol, status=Status.MAX_ITERATIONS)
    assert with_pll_stability(system, failed) is failed
