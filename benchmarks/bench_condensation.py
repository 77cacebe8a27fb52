"""Benchmark of hb's condensation (issue 14): a point of a clamped-free beam with 40 elements
(80 DOFs) and one nonlinear DOF, condensed and full, against the SDOF Duffing point, N_h = 15.

Two costs per case, best of ``repeats``: the Newton solve from the first-order guess
(``_Problem.solve``: what condensation shrinks) and the whole ``hb.solve_point`` (with the
a-posteriori time check of :mod:`hb.timecheck`, which integrates every DOF of the structure).
Target (issue 14): the condensed beam within 2x the Duffing point; printed for the Newton solve
and for the whole point, whose time check integrates the beam's Craig-Bampton model.

Run: ``python benchmarks/bench_condensation.py``.
"""
from __future__ import annotations

from hb.api import HBOptions, _problem, solve_point
from systems import CubicSpring, System, make_system
from systems.generators import beam, modal_damping

try:   # python -m benchmarks.NAME, or the script itself (run_all.py too)
    from ._timing import best
except ImportError:
    from _timing import best

TARGET_RATIO = 2.0


def beam_system(elements: int = 40) -> System:
    """The issue's beam_cubic with ``elements`` elements (2 DOFs each)."""
    b = beam(length=0.7, width=0.014, height=0.014, E=2.05e11, rho=7800.0, elements=elements)
    return System(name=f"beam{elements}", M=b.M, C=modal_damping(b.M, b.K, 0.01), K=b.K,
                  elements=(CubicSpring(dof=b.tip, k_nl=-6e9),), drive_dof=b.tip)



def _case(system, X, condense, repeats):
    options = HBOptions(condense=condense)
    p = _problem(system, "baseline", 15, None, None, options)
    z0 = p.first_order_guess(X)
    t_newton, r = best(lambda: p.solve(z0, p.i_amp, X), repeats)
    t_point, sol = best(lambda: solve_point(system, amplitude=X, options=options), max(1, repeats // 3))
    return dict(newton_ms=1e3 * t_newton, point_ms=1e3 * t_point, unknowns=p.res.n_unknowns,
                omega=sol.omega, status=sol.status.name, model=sol.settings.get("time_check_model"))


def main(repeats: int = 6) -> dict:
    duffing = make_system("duffing")
    solve_point(duffing, amplitude=0.8)                       # warm-up (numba compile)
    b = beam_system()
    rows = {"duffing (1 DOF)": _case(duffing, 0.8, None, repeats),
            "beam, condensed (80 DOFs)": _case(b, 0.002, True, repeats),
            "beam, full (80 DOFs)": _case(b, 0.002, False, max(1, repeats // 3))}
    print(f"{'case':28s} {'unknowns':>8s} {'Newton ms':>10s} {'point ms':>10s}  status")
    for name, r in rows.items():
        print(f"{name:28s} {r['unknowns']:8d} {r['newton_ms']:10.2f} {r['point_ms']:10.1f}  {r['status']}")
    d, c, f = rows.values()
    ratio = c["newton_ms"] / d["newton_ms"]
    verdict = "meets" if ratio <= TARGET_RATIO else "MISSES"
    print(f"condensed beam Newton / Duffing Newton: {ratio:.1f}x, {verdict} the {TARGET_RATIO:g}x target; "
          f"full / condensed Newton {f['newton_ms'] / c['newton_ms']:.0f}x; "
          f"omega condensed vs full {abs(c['omega'] / f['omega'] - 1):.1e}; "
          f"the point's time check: {c['point_ms'] - c['newton_ms']:.0f} ms of {c['point_ms']:.0f} ms "
          f"({c['model']}); condensed beam point / Duffing point: {c['point_ms'] / d['point_ms']:.0f}x")
    return rows


if __name__ == "__main__":
    main()
