"""Acceptance of the PLL with the shaker in the loop (issue 6, paper Section 6): a stepped
voltage test with default settings on the paper systems, every settled level against the EC
orbits of shooting and of hb at the same voltage (both solved independently of the PLL
record), within the PLL's settling tolerance."""
import numpy as np
import pytest

import hb
import shooting
from compare.identifiers import identify
from shooting.experiment import run_experiment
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
