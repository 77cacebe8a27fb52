"""Benchmark of the error estimate every converged point carries (issue 13 item 3).

For hb and shooting, one point solve (``solve_point``, cold: hb from its first-order guess,
shooting by continuation from small amplitude) with its estimate against the same solve without
it (the solvers' private ``_solve_point``): the estimate's cost is their difference, the one
refined solve started from the orbit (hb: 2 N_h + 1 harmonics and twice the samples; shooting:
100x tighter integrator tolerances). Then ``harmonics="auto"`` at ``tol`` = 1e-6. Best of
``repeats`` after a warm-up that compiles the numba kernels.

Then the estimate's accuracy (not a timing): hb's estimate at N_h = 15 against its true error,
its difference from shooting (whose own estimate is below 1e-12 here), on a few amplitudes of
each paper system.

Run: ``python benchmarks/bench_estimate.py``.
"""
from __future__ import annotations

import hb
import hb.api
import shooting
import shooting.orbit.api
from systems import make_system

try:   # python -m benchmarks.NAME, or the script itself (run_all.py too)
    from ._timing import best
except ImportError:
    from _timing import best

POINTS = [("duffing", 1.0), ("jenkins", 0.008), ("jenkins", 0.36), ("contact", 2.0)]
ACCURACY = {"duffing": (0.3, 0.6, 1.0, 1.3), "contact": (0.5, 1.0, 2.0, 3.0),
            "jenkins": (0.005, 0.01, 0.02, 0.2, 0.36, 0.5)}



def bench(repeats: int = 5) -> list[dict]:
    rows = []
    for name, X in POINTS:
        system = make_system(name)
        h15 = hb.solve_point(system, amplitude=X)                                         # warm-up
        shooting.solve_point(system, amplitude=X, guess=h15)
        kw = dict(amplitude=X, force=None, voltage=None, scenario="baseline", harmonics=15, resonant=None,
                  shaker=None, guess=None)
        t_hb0, _ = best(lambda: hb.api.with_stability(system, hb.api._solve_point(
            system, **kw, options=hb.HBOptions())), repeats)
        t_hb, sol = best(lambda: hb.solve_point(system, amplitude=X), repeats)
        skw = {**kw, "guess": h15}
        t_sh0, _ = best(lambda: shooting.orbit.api._solve_point(system, **skw, options=None), repeats)
        t_sh, ssol = best(lambda: shooting.solve_point(system, amplitude=X, guess=h15), repeats)
        t_auto, auto = best(lambda: hb.solve_point(system, amplitude=X, harmonics="auto", tol=1e-6), 1)
        rows.append(dict(system=name, X1=X, hb_ms=1e3 * t_hb0, hb_estimate_ms=1e3 * (t_hb - t_hb0),
                         hb_est=sol.error_estimate, shooting_ms=1e3 * t_sh0,
                         shooting_estimate_ms=1e3 * (t_sh - t_sh0), shooting_est=ssol.error_estimate,
                         auto_s=t_auto, auto_harmonics=auto.harmonics, auto_status=auto.status.name))
    return rows


def accuracy() -> list[dict]:
    from systems.accuracy import damping_ratio

    rows = []
    for name, amplitudes in ACCURACY.items():
        system = make_system(name)
        for X in amplitudes:
            h = hb.solve_point(system, amplitude=X)
            s = shooting.solve_point(system, amplitude=X, guess=h) if h.converged else None
            if s is None or not s.converged:
                rows.append(dict(system=name, X1=X, status="failed"))
                continue
            true = {"omega": abs(h.omega / s.omega - 1.0),
                    "zeta": abs(damping_ratio(h, system.M) / damping_ratio(s, system.M) - 1.0)}
            rows.append(dict(system=name, X1=X, status="ok", estimate=h.error_estimate, true=true,
                             shooting=s.error_estimate))
    return rows


def main() -> None:
    print(f"{'system':8s} {'X1':>6s} {'hb ms':>8s} {'+est ms':>8s} {'shoot ms':>9s} {'+est ms':>8s} "
          f"{'auto s':>7s} {'auto N':>6s}  hb estimate (omega, zeta) / shooting estimate")
    for r in bench():
        he, se = r["hb_est"], r["shooting_est"]
        print(f"{r['system']:8s} {r['X1']:6.3g} {r['hb_ms']:8.2f} {r['hb_estimate_ms']:8.2f} {r['shooting_ms']:9.2f} "
              f"{r['shooting_estimate_ms']:8.2f} {r['auto_s']:7.2f} {r['auto_harmonics']:6d}  "
              f"({he['omega']:.2e}, {he['zeta']:.2e}) / ({se['omega']:.2e}, {se['zeta']:.2e}) {r['auto_status']}")
    print(f"\n{'system':8s} {'X1':>6s}  hb N_h = 15: estimate / |hb - shooting| in omega, in zeta;  shooting's estimate")
    for r in accuracy():
        if r["status"] != "ok":
            print(f"{r['system']:8s} {r['X1']:6.3g}  {r['status']}")
            continue
        e, t, s = r["estimate"], r["true"], r["shooting"]
        print(f"{r['system']:8s} {r['X1']:6.3g}  omega {e['omega']:.2e} / {t['omega']:.2e}   zeta {e['zeta']:.2e} / "
              f"{t['zeta']:.2e};  ({s['omega']:.1e}, {s['zeta']:.1e})")


if __name__ == "__main__":
    main()
