"""Regenerate the measured constants the tests compare against: one function per test module,
each writing ``tests/constants/<module>.json`` (read by the ``constants`` fixture of
``tests/conftest.py``).

    python tests/constants/regenerate.py [MODULE ...]          # recompute and write
    python tests/constants/regenerate.py --check [MODULE ...]  # recompute and compare, exit 1 on a change

A value is a measurement of the code as it is (a junction, a count, a difference); a test
asserts against it with a tolerance it states. ``--check`` compares numbers to ``CHECK_RTOL``
relative (round-off across machines), everything else exactly.
"""
from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from datetime import date
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parents[1]))   # the repository: the test modules hold the inputs (levels, X1)
CHECK_RTOL = 1e-6


def test_crossval_curves() -> dict:
    """The Jenkins baseline curve organization (``compare.cases.run_curves``): hb's junction at
    ``CURVE_HARMONICS`` and, as its reference, at N_h = 63; the number of shooting turning points;
    hb against shooting in omega at the top of the large-slip branch."""
    from compare.cases import CURVE_HARMONICS, curve_branches, junction, run_curves
    from compare.solvers import load
    from systems import make_system

    curves = run_curves("jenkins")
    fine = curve_branches(load("hb"), make_system("jenkins"), harmonics=63)
    X63, w63, _ = junction(fine["stuck"], fine["large_down"])
    X, w, _ = curves.junction
    shf = curves.folds[("shooting", "stuck")] + curves.folds[("shooting", "large_down")]
    top_hb, top_sh = curves.hb["large_up"][-1].omega, curves.shooting["large_up"][-1].omega
    return {"junction_harmonics": CURVE_HARMONICS, "junction_X1": X, "junction_omega": w,
            "junction_X1_63": X63, "junction_omega_63": w63, "shooting_turning_points": len(shf),
            "large_up_top_omega_difference": abs(top_sh - top_hb) / abs(top_hb)}


def test_shooting_events() -> dict:
    """The Jenkins orbit with slip inside the stick phases (``JENKINS_X``): shooting's event count
    and omega from hb guesses at N_h = 15, 31, 127, and hb's own convergence (N_h 127 vs 255)."""
    import numpy as np

    import hb
    import shooting
    from systems import make_system
    from tests.unit.test_shooting_events import JENKINS_OMEGA_NEAR, JENKINS_X

    system = make_system("jenkins")
    br = hb.continuation(system, harmonics=31)
    X = np.array([s.amplitude for s in br])
    start = br.solutions[int(np.argmin(np.abs(X - JENKINS_X) + 10 * np.abs(br.omega - JENKINS_OMEGA_NEAR)))]
    hb_omega = {n: hb.solve_point(system, amplitude=JENKINS_X, harmonics=n, guess=start).omega for n in (127, 255)}
    events, omega = [], []
    for n_h in (15, 31, 127):
        guess = hb.solve_point(system, amplitude=JENKINS_X, harmonics=n_h, guess=start)
        sol = shooting.solve_point(system, amplitude=JENKINS_X, guess=guess)
        events.append(sol.settings["events"])
        omega.append(sol.omega)
    return {"events": events, "shooting_omega": omega, "hb_omega_127": hb_omega[127], "hb_omega_255": hb_omega[255],
            "shooting_vs_hb255": max(abs(w / hb_omega[255] - 1) for w in omega),
            "hb_127_vs_255": abs(hb_omega[127] / hb_omega[255] - 1)}


def test_shooting_guess() -> dict:
    """The winding-curve Jenkins orbit at ``WINDING_X1``: hb's omega at N_h = 95 and 127 (its
    own convergence) and shooting's from the 15-harmonic guess."""
    import numpy as np

    import hb
    import shooting
    from tests.unit.test_shooting_guess import JENKINS, WINDING_X1

    br = hb.continuation(JENKINS, harmonics=15)
    i = np.flatnonzero(np.diff(np.sign(br.amplitude - WINDING_X1)))[-1]
    a = hb.solve_point(JENKINS, amplitude=WINDING_X1, harmonics=15, guess=br[i])
    c = hb.solve_point(JENKINS, amplitude=WINDING_X1, harmonics=31, guess=a)
    w95 = hb.solve_point(JENKINS, amplitude=WINDING_X1, harmonics=95, guess=c).omega
    w127 = hb.solve_point(JENKINS, amplitude=WINDING_X1, harmonics=127, guess=c).omega
    sh = shooting.solve_point(JENKINS, amplitude=WINDING_X1, harmonics=15, guess=a)
    return {"hb_omega_95": w95, "hb_omega_127": w127, "hb_95_vs_127": abs(w95 / w127 - 1),
            "shooting_omega": sh.omega, "shooting_vs_hb127": abs(sh.omega / w127 - 1)}


def test_pll_jenkins_branches() -> dict:
    """The first fold in X1 of hb's N_h = 31 Jenkins curve, and the amplitude-controlled PLL run
    of that test: how many levels do not settle, and omega at the last level (X1 = 0.5 m)."""
    import numpy as np

    import hb
    from shooting.pll.experiment import run_experiment
    from systems import make_system
    from tests.crossval.test_pll_jenkins_branches import AMPLITUDES

    system = make_system("jenkins")
    X = hb.continuation(system, harmonics=31).amplitude
    fold = int(np.flatnonzero(np.diff(X) < 0)[0])
    run = run_experiment(system, AMPLITUDES, mode="amplitude")
    return {"fold_X1": float(X[fold]), "unsettled": sum(lv.solution is None for lv in run.levels),
            "last_omega": run.levels[-1].solution.omega,
            "last_omega_hb31": hb.solve_point(system, amplitude=AMPLITUDES[-1], harmonics=31).omega}


MODULES = {f.__name__: f for f in (test_crossval_curves, test_shooting_events, test_shooting_guess,
                                   test_pll_jenkins_branches)}


def _differences(old: dict, new: dict) -> list[str]:
    out = []
    for k in sorted(set(old) | set(new)):
        a, b = old.get(k), new.get(k)
        same = (isinstance(a, float) or isinstance(b, float)) and a is not None and b is not None \
            and math.isclose(a, b, rel_tol=CHECK_RTOL, abs_tol=0.0)
        if not (same or a == b):
            out.append(f"{k}: {a!r} -> {b!r}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Regenerate (or --check) the tests' measured constants.")
    ap.add_argument("modules", nargs="*", metavar="MODULE",
                    help=f"test modules (default: all of {', '.join(MODULES)})")
    ap.add_argument("--check", action="store_true", help="compare with the committed values, write nothing")
    args = ap.parse_args(argv)
    unknown = sorted(set(args.modules) - set(MODULES))
    if unknown:
        ap.error(f"unknown module {', '.join(unknown)}; known: {', '.join(MODULES)}")
    status = 0
    for name in args.modules or MODULES:
        t0 = time.perf_counter()
        values = MODULES[name]()
        path = HERE / f"{name}.json"
        if args.check:
            diff = _differences(json.loads(path.read_text())["values"], values)
            status |= bool(diff)
            print(f"{name}: " + ("unchanged" if not diff else "CHANGED: " + "; ".join(diff)))
        else:
            record = {"regenerate": f"python tests/constants/regenerate.py {name}",
                      "date": date.today().isoformat(), "machine": f"{platform.machine()} {platform.system()}, "
                      f"Python {platform.python_version()}", "seconds": round(time.perf_counter() - t0, 1),
                      "values": values}
            path.write_text(json.dumps(record, indent=2) + "\n")
            print(f"{name}: wrote {path.name}")
    return status


if __name__ == "__main__":
    sys.exit(main())
