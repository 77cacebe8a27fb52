"""Acceptance runs of the PLL issue: default settings on the paper systems against shooting's
phase-resonant orbits at the same force level, and the identifiers' zeta on both; every level
settles and is predicted stable by the closed loop's Floquet multipliers."""
import numpy as np
import pytest

import shooting
from compare.identifiers import identify
from shooting.pll.experiment import ExperimentOptions, run_experiment
from systems import Status, make_system

# Promised by the PLL issue (relative), at the default settling tolerance of 1e-6 rad.
OMEGA = 1e-6
X1 = 1e-5
ZETA = 1e-4

CASES = [
    ("duffing", "force", np.linspace(0.0035, 0.042, 12)),       # X1 up to 1.16
    ("duffing", "amplitude", np.linspace(0.1, 1.3, 7)),         # past the force maximum
    ("contact", "force", np.linspace(0.01, 0.22, 8)),           # X1 up to 3.07
    ("jenkins", "force", np.linspace(0.01, 0.2, 8)),
]


@pytest.mark.slow
@pytest.mark.parametrize("name,mode,levels", CASES, ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_default_settings_lock_on_shooting_orbits(name, mode, levels):
    system = make_system(name)
    run = run_experiment(system, levels, mode=mode, options=ExperimentOptions(closed_loop=True))
    assert all(lv.status is Status.CONVERGED for lv in run.levels), [lv.message for lv in run.levels]
    for sol in run.branch:
        # the closed loop's multipliers at the gains that held the level (shooting.pll.stability)
        assert sol.pll_stable is True, sol.settings["pll_stability"]
        kw = dict(force=sol.force_amplitude) if mode == "force" else dict(amplitude=sol.amplitude)
        ref = shooting.solve_point(system, guess=sol, **kw)
        assert ref.converged
        assert sol.omega == pytest.approx(ref.omega, rel=OMEGA)
        assert sol.amplitude == pytest.approx(ref.amplitude, rel=X1)
        z_pll, z_ref = identify(sol, system), identify(ref, system)
        for key in z_ref:
            assert z_pll[key] == pytest.approx(z_ref[key], rel=ZETA), key


@pytest.mark.slow
def test_noise_gives_a_reproducible_zeta_distribution():
    system = make_system("duffing")
    o = dict(snr_db=40.0, settle_tol=1e-2, drift_tol=1e-2, hold_tol=1e-2, max_hold_factor=1.0)
    zetas = [identify(run_experiment(system, [0.02], options=ExperimentOptions(seed=s, **o)).branch[0],
                      system)["epmc"] for s in range(5)]
    again = identify(run_experiment(system, [0.02], options=ExperimentOptions(seed=0, **o)).branch[0],
                     system)["epmc"]
    assert again == zetas[0]
    clean = identify(run_experiment(system, [0.02]).branch[0], system)["epmc"]
    # 1 % noise averaged over the capture: the spread is small but not zero
    assert 0.0 < np.std(zetas) < 0.05 * clean
    assert abs(np.mean(zetas) - clean) < 3 * np.std(zetas) + 1e-3 * clean


@pytest.mark.slow
def test_a_stable_lock_slower_than_the_level_budget():
    """The report's Duffing PLL run steps to 0.04213 N (hb's force at X1 = 1.3 m, 0.4 % below
    the force maximum): from 0.0138 N the lock followed there (X1 = 1.178 m) is stable, but its
    slowest multiplier is 0.953, some 360 periods to the drift tolerance against the 293 the
    level has (NOT_SETTLED); with three times the budget it settles on that lock."""
    system = make_system("duffing")
    levels = (0.013769, 0.04213)
    slow = run_experiment(system, levels, options=ExperimentOptions(closed_loop=True)).levels[-1]
    assert slow.status is Status.NOT_SETTLED
    f = slow.followed
    assert f.stable is True and 0.94 < f.spectral_radius < 0.96
    need = f.periods_to_decay(1e-9 / ((1.0 - f.spectral_radius) * 0.28)) + 20
    budget = (slow.t_end - slow.t_start) * f.omega / (2.0 * np.pi)
    assert need > budget
    done = run_experiment(system, levels, options=ExperimentOptions(budget_factor=180.0)).levels[-1]
    assert done.status is Status.CONVERGED and done.settle_periods > budget
    assert done.solution.omega == pytest.approx(f.omega, rel=1e-7)
    assert done.solution.amplitude == pytest.approx(f.amplitude, rel=1e-7)
