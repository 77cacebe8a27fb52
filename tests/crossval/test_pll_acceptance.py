"""Acceptance runs of the PLL issue: default settings on the paper systems against shooting's
phase-resonant orbits at the same force level, and the identifiers' zeta on both."""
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
    run = run_experiment(system, levels, mode=mode)
    assert all(lv.status is Status.CONVERGED for lv in run.levels), [lv.message for lv in run.levels]
    for sol in run.branch:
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
