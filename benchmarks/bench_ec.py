"""Benchmark of the experimental-conditions (EC, shaker in the loop) scenario: cost per point of
hb and shooting, against the baseline scenario of the same solver measured in the same run.

hb: one whole backbone over the paper's amplitude range (best of ``repeats`` after a warm-up),
per converged point, EC and baseline. shooting: one point solve from the hb orbit of the same
scenario as the guess (so both count only the Newton corrector), EC and baseline, at three
amplitudes; reported with the integrator's steps per period (EC: fixed steps sized from the
fastest shaker eigenvalue, see ``shooting.orbit.ec``).

Run: ``python -m benchmarks.bench_ec`` or ``python benchmarks/bench_ec.py``.
"""
from __future__ import annotations

import numpy as np

import hb
import shooting
from systems import make_system
from systems.errors import InputError
from systems.scenarios import amplitude_range

try:   # python -m benchmarks.NAME, or the script itself (run_all.py too)
    from ._timing import best
except ImportError:
    from _timing import best

SYSTEMS = ("duffing", "contact", "jenkins")



def bench_hb(repeats: int = 3) -> list[dict]:
    rows = []
    for name in SYSTEMS:
        system = make_system(name)
        row = dict(system=name)
        for scenario in ("baseline", "ec"):
            hb.continuation(system, scenario=scenario)          # warm-up (numba compile)
            t, br = best(lambda: hb.continuation(system, scenario=scenario), repeats)
            row[scenario] = dict(points=len(br), stop=br.stop.name, ms_per_point=1e3 * t / len(br))
        rows.append(row)
    return rows


def bench_shooting() -> list[dict]:
    rows = []
    for name in SYSTEMS:
        system = make_system(name)
        lo, hi = amplitude_range(system)
        if name == "jenkins":
            lo, hi = 2e-3, 2e-2      # the baseline backbone folds near 0.04 m
        for X in np.geomspace(max(lo, 1e-2 * hi), hi, 3):
            row = dict(system=name, X=float(X))
            for scenario in ("baseline", "ec"):
                g = hb.solve_point(system, amplitude=float(X), scenario=scenario)
                try:
                    shooting.solve_point(system, amplitude=float(X), scenario=scenario, guess=g)  # compile
                    t, s = best(lambda: shooting.solve_point(system, amplitude=float(X),
                                                              scenario=scenario, guess=g), 1)
                except InputError as exc:   # a solver failure is a result of the benchmark, not a crash
                    print(f"{name} X={X:g} {scenario}: shooting raised {exc}")
                    t, s = np.nan, None
                ok = s is not None and s.converged
                row[scenario] = dict(s=t, converged=ok, steps=s.settings["steps"] if s else 0,
                                     iterations=s.settings["newton_iterations"] if s else 0)
            rows.append(row)
    return rows


def main(repeats: int = 3):
    rows = bench_hb(repeats)
    print("hb backbone, N_h = 15 (ms per converged point)")
    print(f"{'system':10s} {'base pts':>8s} {'base ms':>8s} {'ec pts':>7s} {'ec ms':>8s} {'ratio':>6s}")
    for r in rows:
        b, e = r["baseline"], r["ec"]
        print(f"{r['system']:10s} {b['points']:8d} {b['ms_per_point']:8.2f} {e['points']:7d} "
              f"{e['ms_per_point']:8.2f} {e['ms_per_point'] / b['ms_per_point']:6.2f}")
    srows = bench_shooting()
    print("\nshooting point solve from the hb orbit (s; steps per period; Newton iterations)")
    print(f"{'system':10s} {'X':>8s} {'base s':>8s} {'steps':>6s} {'it':>3s} {'ec s':>8s} {'steps':>6s} "
          f"{'it':>3s} {'ratio':>6s}")
    for r in srows:
        b, e = r["baseline"], r["ec"]
        print(f"{r['system']:10s} {r['X']:8.4g} {b['s']:8.3f} {b['steps']:6d} {b['iterations']:3d} "
              f"{e['s']:8.3f} {e['steps']:6d} {e['iterations']:3d} {e['s'] / b['s']:6.1f}")
    return rows, srows


if __name__ == "__main__":
    main()
