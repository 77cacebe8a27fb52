"""The PLL with the shaker in the loop (paper Section 6; shooting.pll.ec_loop): the design plant
against independent forms, a short voltage-mode experiment against the EC shooting orbit, the
record conventions, the CLI and validation. The full acceptance is in
tests/crossval/test_pll_ec_acceptance.py (slow)."""
import json

import numpy as np
import pytest

import shooting
from compare.cli import main
from shooting.plant.shaker import ShakerModel
from shooting.pll.experiment import ExperimentOptions, run_experiment, solve_point
from shooting.pll.design import (DBAR_MAX, design_plant, linear_plant, shaker_plant,
                                 shaker_state_matrix, voltage_transfer)
from shooting.pll.ec_loop import ShakerClosedLoop
from systems import InputError, Status, make_shaker, make_system

ROUND_OFF = 1e-9        # eigenvalues / transfers of one linear system in two forms (~1e4 spread)
SLOPE_FD = 2e-3         # central difference at +-1e-3 rad/s: O(h^2 / delta_s^2) = 7e-4 relative
LAG_ROUND_OFF = 1e-5    # k_s2 (x_a - x) loses 8 digits of the force: 1e-8 rad over 2e-3 rad/s
# A short run: settling at 1e-4 rad for 5 periods instead of the default 1e-6 for 20. The lag
# error left is ~1e-5 rad, so omega is within 1e-5 * delta_s / omega ~ 3e-7 of the orbit's and
# X1 (second order in the lag) far closer; the capture itself is exact (hold at fixed Omega).
QUICK = ExperimentOptions(settle_tol=1e-4, drift_tol=1e-6, settle_periods=5, capture_periods=1)
QUICK_OMEGA = 1e-6
QUICK_X1 = 1e-6
VOLTAGE = 10.0          # V: X1 = 0.095 m on Duffing with sandia_50lbf


@pytest.mark.parametrize("preset", ["sandia_50lbf", "modal_shop_100lbf", "bk4809"])
def test_pll_ec_state_matrix_matches_the_ec_model(preset):
    """Two independent state-space forms ([x_a, x_a'] here, stinger deflection in shooting.plant.shaker);
    Duffing has no element tangent at rest, so both linearizations coincide."""
    system, sh = make_system("duffing"), make_shaker(preset)
    a = np.sort_complex(np.linalg.eigvals(shaker_state_matrix(system, sh)))
    b = np.sort_complex(ShakerModel.from_system(system, sh).linear_eigenvalues())
    np.testing.assert_allclose(a, b, rtol=ROUND_OFF)


@pytest.mark.parametrize("preset", ["sandia_50lbf", "bk4809"])
def test_pll_ec_voltage_transfer_matches_the_state_space(preset):
    """Condensed impedances (shaker.md) against C (i w - A)^-1 B of the coupled state space."""
    system, sh = make_system("duffing"), make_shaker(preset)
    A = shaker_state_matrix(system, sh)
    B = np.zeros(A.shape[0])
    if sh.L > 0:
        B[-1] = sh.G_A / sh.L
    else:
        B[3] = sh.G * sh.G_A / (sh.R * sh.m_a)
    for w in (0.5, 1.0, 3.0):
        H = np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B)[0]
        assert voltage_transfer(system, sh, w) == pytest.approx(H, rel=ROUND_OFF)


def test_pll_ec_lag_slope_is_the_structure_s_not_the_exciter_mass_s():
    """The design's mu_ex = 0: the stinger-force-to-displacement lag of the coupled forced
    response has the slope 1/delta_s at omega_s (40 s), not (1 + m_a phi^2)/delta_s (49 s)."""
    system, sh = make_system("duffing", k_nl=0.0), make_shaker()
    A = shaker_state_matrix(system, sh)
    B = np.zeros(A.shape[0])
    B[-1] = sh.G_A / sh.L

    def lag(w):
        y = np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B)
        f = sh.k_s2 * (y[2] - y[0]) + sh.c_s2 * (y[3] - y[1])
        return np.angle(f / y[0])

    def structure_lag(w):   # arg of the bare structure's dynamic stiffness k - m w^2 + i c w
        return np.angle(1.0 - w**2 + 0.05j * w)

    h = 1e-3
    plant = shaker_plant(system, sh)
    slope = (lag(1.0 + h) - lag(1.0 - h)) / (2 * h)
    assert slope == pytest.approx((structure_lag(1.0 + h) - structure_lag(1.0 - h)) / (2 * h),
                                  rel=LAG_ROUND_OFF)
    assert slope == pytest.approx(1.0 / plant.delta_s, rel=SLOPE_FD)
    assert abs(slope * plant.delta_s - (1.0 + sh.m_a * plant.phi_ex**2)) > 0.2
    assert plant.mu_ex == 0.0 and plant.delta_s == linear_plant(system).delta_s


def test_pll_ec_plant_is_the_slowest_coupled_eigenvalue_and_the_design_caps_it():
    system, sh = make_system("duffing"), make_shaker()
    plant = shaker_plant(system, sh)
    lam = np.linalg.eigvals(shaker_state_matrix(system, sh))
    assert plant.delta_p == pytest.approx(-lam.real.max(), rel=ROUND_OFF)
    assert plant.amplitude_gain == pytest.approx(
        plant.delta_p * abs(voltage_transfer(system, sh, 1.0)), rel=ROUND_OFF)
    wl = 0.1
    assert plant.delta_p > DBAR_MAX * wl       # 3.3 1/s: the case the cap is for
    assert design_plant(plant, wl).delta_p == pytest.approx(DBAR_MAX * wl, rel=1e-12)
    slow = linear_plant(system)                # 0.025 1/s: left alone
    assert design_plant(slow, wl) is slow


def test_pll_ec_short_voltage_run_locks_on_the_ec_shooting_orbit():
    system = make_system("duffing")
    run = run_experiment(system, [VOLTAGE], mode="voltage", shaker=make_shaker(), options=QUICK)
    assert run.levels[0].status is Status.CONVERGED, run.levels[0].message
    sol = run.branch[0]
    ref = shooting.solve_point(system, scenario="ec", voltage=VOLTAGE, guess=sol)
    assert ref.converged
    assert sol.solver == "pll" and sol.scenario == "ec"
    assert sol.omega == pytest.approx(ref.omega, rel=QUICK_OMEGA)
    assert sol.amplitude == pytest.approx(ref.amplitude, rel=QUICK_X1)
    assert sol.force_amplitude == pytest.approx(ref.force_amplitude, rel=QUICK_X1)
    # record convention: the stinger-force fundamental is a positive cosine
    assert sol.f_sin[1, 0] == pytest.approx(0.0, abs=1e-12 * sol.force_amplitude)
    assert sol.f_cos[1, 0] > 0 and sol.x_sin[1, 0] > 0
    for name in ("voltage", "armature", "current"):
        c, s = sol.signals[name]
        assert np.hypot(c[1], s[1]) == pytest.approx(np.hypot(*ref.signals[name])[1], rel=QUICK_X1)
    assert np.hypot(*sol.signals["voltage"])[1] == pytest.approx(VOLTAGE, rel=1e-12)
    assert sol.settings["shaker"]["name"] == "sandia_50lbf"


def test_pll_ec_captured_samples_are_refined_while_held():
    cl = ShakerClosedLoop(make_system("duffing"), make_shaker())
    free = cl.steps_per_period(1.0)
    cl.hold(1.0, 1.0)
    assert cl.steps_per_period(1.0) >= 4 * (free - cl.options.steps_per_period)
    cl.release()
    assert cl.steps_per_period(1.0) == free


def test_pll_ec_solve_point_contract_and_cli_wiring(capsys):
    system = make_system("duffing")
    with pytest.raises(InputError, match="steps the voltage"):
        solve_point(system, scenario="ec", force=0.01)
    with pytest.raises(InputError, match="for scenario 'ec'"):
        solve_point(system, voltage=10.0)
    with pytest.raises(InputError, match="scenario 'baseline'"):
        solve_point(system, scenario="unknown", force=0.01)
    with pytest.raises(InputError, match="exactly one"):
        solve_point(system, scenario="ec", voltage=1.0, amplitude=0.1)
    with pytest.raises(InputError, match="needs a shaker"):
        run_experiment(system, [10.0], mode="voltage")
    with pytest.raises(InputError, match="not available with a shaker"):
        run_experiment(system, [0.01], mode="force", shaker=make_shaker())
    with pytest.raises(InputError, match="shaker must be a systems.ShakerParams"):
        ShakerClosedLoop(system, "sandia_50lbf")
    assert main(["pll", "duffing", "--shaker", "bk4809", "--mode", "force", "--levels", "1:1:1"]) == 2
    assert "not available with a shaker" in capsys.readouterr().err


@pytest.mark.slow
def test_pll_ec_cli_voltage_levels(capsys):
    assert main(["pll", "duffing", "--shaker", "sandia_50lbf", "--set", "shaker.G_A=2",
                 "--levels", "5:5:1", "--settle-tol", "1e-4", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    sol = rec["levels"][0]["solution"]
    assert rec["mode"] == "voltage" and sol["scenario"] == "ec" and sol["solver"] == "pll"
    assert sol["settings"]["shaker"]["G_A"] == 2.0
