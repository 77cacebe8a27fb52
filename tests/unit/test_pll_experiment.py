"""Short simulated PLL experiments (shooting.experiment) against shooting's phase-resonant orbits.

The default runs are coarse (loose settling, few periods); the acceptance runs of the PLL issue
are in tests/crossval/test_pll_acceptance.py behind the slow marker.
"""
import math

import numpy as np
import pytest

import shooting
from systems import InputError, Status, make_system
from shooting.experiment import ExperimentOptions, run_experiment
from shooting.pll import PLLOptions

# Coarse settling: period-mean phase error 1e-5 rad over 5 periods. At phase resonance
# d omega / d theta = zeta omega, so omega agrees to ~zeta * 1e-5 (Duffing: 2.5e-7); the capture
# holds Omega fixed, so X1 at that omega agrees to second order. 1e-6 leaves margin.
COARSE = ExperimentOptions(settle_tol=1e-5, settle_periods=5, drift_tol=1e-7, hold_tol=1e-7)
COARSE_OMEGA = 1e-6
COARSE_X1 = 1e-5


@pytest.fixture(scope="module")
def duffing_run():
    return run_experiment(make_system("duffing"), [0.01, 0.02], options=COARSE)


def test_levels_settle_on_shooting_orbits(duffing_run):
    system = make_system("duffing")
    assert [lv.status for lv in duffing_run.levels] == [Status.CONVERGED] * 2
    for sol in duffing_run.branch:
        ref = shooting.solve_point(system, force=sol.force_amplitude, guess=sol)
        assert ref.converged
        assert sol.omega == pytest.approx(ref.omega, rel=COARSE_OMEGA)
        assert sol.amplitude == pytest.approx(ref.amplitude, rel=COARSE_X1)


def test_record_is_a_pll_solution_in_the_contract_convention(duffing_run):
    sol = duffing_run.branch[0]
    assert sol.solver == "pll" and sol.harmonics == COARSE.harmonics
    assert sol.f_cos[1, 0] == pytest.approx(0.01, rel=1e-12)
    assert abs(sol.f_sin[1, 0]) < 1e-12 and sol.x_sin[1, 0] > 0.0
    assert sol.residual == pytest.approx(abs(sol.phase_lag - math.pi / 2))
    assert sol.settings["mode"] == "force" and "gains" in sol.settings
    h = duffing_run.history
    assert set(h) == {"t", "omega", "eps", "amplitude", "force"}
    assert np.all(np.diff(h["t"]) > 0)


def test_noise_is_seeded_and_off_is_reproducible():
    system = make_system("duffing")
    quick = ExperimentOptions(settle_tol=1e-3, settle_periods=3, drift_tol=1e-4, hold_tol=1e-3,
                              capture_periods=2, max_hold_factor=1.0)
    a = run_experiment(system, [0.01], options=quick)
    b = run_experiment(system, [0.01], options=quick)
    assert np.array_equal(a.branch[0].x_sin, b.branch[0].x_sin)
    noisy = [run_experiment(system, [0.01], options=ExperimentOptions(
        **{**quick.__dict__, "snr_db": 40.0, "seed": s})) for s in (1, 1, 2)]
    assert np.array_equal(noisy[0].branch[0].x_sin, noisy[1].branch[0].x_sin)
    assert not np.array_equal(noisy[0].branch[0].x_sin, noisy[2].branch[0].x_sin)


def test_band_edge_and_budget_are_reported_not_recorded():
    system = make_system("duffing")
    narrow = ExperimentOptions(settle_tol=1e-5, pll=PLLOptions(band=(0.99, 1.01)))
    run = run_experiment(system, [0.03, 0.04], options=narrow)
    assert run.levels[0].status is Status.OUT_OF_BAND and len(run.branch) == 0
    assert run.branch.stop is Status.OUT_OF_BAND and len(run.levels) == 1
    short = ExperimentOptions(budget_factor=0.5, settle_tol=1e-12)
    run = run_experiment(system, [0.01], options=short)
    assert run.levels[0].status is Status.NOT_SETTLED and len(run.branch) == 0


def test_validation_errors():
    system = make_system("duffing")
    with pytest.raises(InputError, match="mode must be one of"):
        run_experiment(system, [0.01], mode="velocity")
    with pytest.raises(InputError, match="level must be positive"):
        run_experiment(system, [0.01, -1.0])
    with pytest.raises(InputError, match="levels must be a non-empty"):
        run_experiment(system, [])
    for kw, msg in ((dict(settle_tol=0.0), "settle_tol must be positive"),
                    (dict(settle_periods=0), "settle_periods must be >= 1"),
                    (dict(harmonics=100), "harmonics must be in"),
                    (dict(record_per_period=5), "record_per_period must divide"),
                    (dict(pll="x"), "pll must be a PLLOptions"),
                    (dict(snr_db=float("inf")), "snr_db must be finite")):
        with pytest.raises(InputError, match=msg):
            ExperimentOptions(**kw)
