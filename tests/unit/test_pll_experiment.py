"""Short simulated PLL experiments (shooting.pll.experiment) against shooting's phase-resonant orbits.

The default runs are coarse (loose settling, few periods); the acceptance runs of the PLL issue
are in tests/crossval/test_pll_acceptance.py behind the slow marker.
"""
import math

import numpy as np
import pytest

import shooting
from systems import InputError, Status, make_system
from shooting.pll.experiment import ExperimentOptions, run_experiment, solve_point
from shooting.plant.model import model_of
from shooting.plant.distance import capture_distance
from shooting.pll.loop import PLLOptions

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


def test_a_capture_before_the_transient_decayed_is_not_periodic():
    """Issue 11: the capture is an orbit only if every plant state returns over the window. A
    loose settle and a one-period hold budget leave the transient of the level step in the
    capture (measured: 5e-2 from the orbit; the hold test never passed, which the run did not
    say before the issue)."""
    system = make_system("duffing")
    hurried = ExperimentOptions(settle_tol=1e-2, settle_periods=1, drift_tol=1e-2,
                                max_hold_factor=1e-3)
    run = run_experiment(system, [0.01], options=hurried)
    lv = run.levels[0]
    assert lv.status is Status.NOT_PERIODIC and lv.solution is None and len(run.branch) == 0
    assert lv.hold_periods == 1 and "from a periodic state" in lv.message
    assert "not periodic" in run.branch.message
    sol = solve_point(system, force=0.01, options=hurried)
    assert sol.status is Status.NOT_PERIODIC and not sol.converged


def test_capture_distance_of_a_decaying_transient_is_its_size():
    """``y_k = y* + e rho^k`` over P periods: the drift over the window divided by
    ``1 - rho^P`` is ``|e|``, relative to the state's half range (a slider: its DOF's)."""
    model = model_of(make_system("jenkins"))
    rho, P = 0.9, 4
    e = np.array([1e-10, -5e-9, 3e-9])
    samples = np.array([[-1e-3, -2e-2, 0.0], [1e-3, 2e-2, 0.0]])   # half ranges 1e-3, 2e-2, 0
    y_star = np.array([1e-4, 3e-3, -2e-4])
    d, i = capture_distance(model, y_star + e, y_star + e * rho**P, samples, rho**P, 0.0)
    # relative distances 1e-7, 2.5e-7 and, for the stuck slider on x's half range, 3e-6
    assert i == 2 and d == pytest.approx(3e-6, rel=1e-9)


def test_validation_errors():
    system = make_system("duffing")
    with pytest.raises(InputError, match="mode must be one of"):
        run_experiment(system, [0.01], mode="velocity")
    with pytest.raises(InputError, match="level must be positive"):
        run_experiment(system, [0.01, -1.0])
    with pytest.raises(InputError, match="level must be of magnitude in"):
        run_experiment(system, [0.01, 1e-40])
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
