"""Acceptance of the PLL with the shaker in the loop (issue 6, paper Section 6): a stepped
voltage test with default settings on the paper systems, every settled level against the EC
orbits of shooting and of hb at the same voltage (both solved independently of the PLL
record), within the PLL's settling tolerance."""
import numpy as np
import pytest

import hb
import shooting
from compare.identifiers import identify
from shooting.pll.experiment import run_experiment
from systems import Status, make_shaker, make_system

# Promised by the issue (relative), at the default settling tolerance of 1e-6 rad.
OMEGA = 1e-6
X1 = 1e-5
ZETA = 1e-4

CASES = [
    ("duffing", "voltage", [5.0, 10.0, 20.0, 35.0, 50.0]),      # X1 0.048 .. 0.48 m
    ("duffing", "amplitude", [0.1, 0.3]),
    ("contact", "voltage", [50.0, 150.0]),
]


@pytest.mark.slow
@pytest.mark.parametrize("name,mode,levels", CASES, ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_pll_ec_default_settings_lock_on_hb_and_shooting_orbits(name, mode, levels):
    system = make_system(name)
    run = run_experiment(system, levels, mode=mode, shaker=make_shaker())
    assert all(lv.status is Status.CONVERGED for lv in run.levels), [lv.message for lv in run.levels]
    for sol in run.branch:
        V = float(np.hypot(*sol.signals["voltage"])[1])
        refs = (shooting.solve_point(system, scenario="ec", voltage=V),
                hb.solve_point(system, scenario="ec", voltage=V))
        z_pll = identify(sol, system)
        for ref in refs:
            assert ref.converged, ref.solver
            assert sol.omega == pytest.approx(ref.omega, rel=OMEGA), ref.solver
            assert sol.amplitude == pytest.approx(ref.amplitude, rel=X1), ref.solver
            z_ref = identify(ref, system)
            for key in z_ref:
                assert z_pll[key] == pytest.approx(z_ref[key], rel=ZETA), (ref.solver, key)


# Jenkins past slip onset (voltages from hb's EC backbone, hb.continuation(jenkins, "ec")):
# stuck at 0.735 and 0.9 V (X1 0.0030, 0.0037 m), slip from 0.958 V on, X1 0.0042 .. 0.0206 m
# at 1.0 .. 2.72 V, where the structural rate F1/(2 m omega X1) grows from 0.005 to 1.8 1/s and
# omega falls from 7.14 to 2.78 rad/s. Steps close enough that the settled points keep their
# trend (experiment._is_jump). At 1.3 and 1.45 V shooting.solve_point from rest once returned
# orbits 1.3e-3 and 7e-6 away in omega, not periodic in the slider (issue 11).
JENKINS_VOLTAGES = [0.735, 0.9, 1.0, 1.1, 1.2, 1.3, 1.45, 1.65, 2.0, 2.26, 2.72]


@pytest.mark.slow
def test_pll_ec_jenkins_default_settings_lock_past_slip_onset_on_shooting_orbits():
    """The gains are rescheduled from the measured plant (shooting.pll.ec_loop, Gain scheduling);
    with the stuck design the first slipping level does not settle."""
    system = make_system("jenkins")
    run = run_experiment(system, JENKINS_VOLTAGES, mode="voltage", shaker=make_shaker())
    assert all(lv.status is Status.CONVERGED for lv in run.levels), [lv.message for lv in run.levels]
    amps = [sol.amplitude for sol in run.branch]
    assert amps[0] < 0.0031 and amps[-1] > 0.02
    assert run.branch[-1].settings["gains"]["design"] == "scheduled"
    for sol, V in zip(run.branch, JENKINS_VOLTAGES):
        ref = shooting.solve_point(system, scenario="ec", voltage=V)
        assert ref.converged, V
        assert sol.omega == pytest.approx(ref.omega, rel=OMEGA), V
        assert sol.amplitude == pytest.approx(ref.amplitude, rel=X1), V
        z_pll, z_ref = identify(sol, system), identify(ref, system)
        for key in z_ref:
            assert z_pll[key] == pytest.approx(z_ref[key], rel=ZETA), (V, key)
