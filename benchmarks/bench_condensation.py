"""Benchmark of hb's condensation (issue 14): a point of a clamped-free beam with 40 elements
(80 DOFs) and one nonlinear DOF, condensed and full, against the SDOF Duffing point, N_h = 15.

Two costs per case, best of ``repeats``, the same options for every case (``hb.solve_point``'s
defaults): the Newton solve from the first-order guess (``_Problem.solve``: what condensation
shrinks) and the whole ``hb.solve_point``: that solve's time check (:mod:`hb.timecheck`), the
error estimate (a second solve and check at 2 N_h + 1, :mod:`hb.refine`) and the stability
(Hill's method on Duffing; the monodromy of the beam's Craig-Bampton model, whose Hill matrix
is too large). The whole point is timed cold, every content-keyed cache of :mod:`systems.memo`
(the omega-independent parts: modes, checked modal receptance) cleared before every call, as a first point on a new structure pays them; a
backbone's later points reuse them (printed as "warm"). Target (issue 14): the condensed beam
within 2x the Duffing point, printed for the Newton solve and for the whole point; the full
(uncondensed) balance's costs are printed alongside.

Run: ``python benchmarks/bench_condensation.py``.
"""
from __future__ import annotations

from hb.api import HBOptions, _problem, solve_point
from systems import CubicSpring, System, make_system
from systems.generators import beam, modal_damping
from systems.memo import cache_clear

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


def _cold(fn):
    def run():
        cache_clear()
        return fn()
    return run


def _case(system, X, condense, repeats):
    options = HBOptions(condense=condense)
    p = _problem(system, "baseline", 15, None, None, options)
    z0 = p.first_order_guess(X)
    t_newton, r = best(lambda: p.solve(z0, p.i_amp, X), repeats)
    point = lambda: solve_point(system, amplitude=X, options=options)   # noqa: E731
    t_point, sol = best(_cold(point), repeats)
    t_warm, _ = best(point, repeats)
    st = sol.settings
    return dict(newton_ms=1e3 * t_newton, point_ms=1e3 * t_point, warm_ms=1e3 * t_warm,
                unknowns=p.res.n_unknowns, omega=sol.omega, status=sol.status.name,
                model=st.get("time_check_model"), integrator=st.get("time_check_integrator"),
                stability=st.get("stability"))


def main(repeats: int = 6) -> dict:
    duffing = make_system("duffing")
    b = beam_system()
    solve_point(duffing, amplitude=0.8)                       # warm-up (numba compile)
    solve_point(b, amplitude=0.002)
    rows = {"duffing (1 DOF)": _case(duffing, 0.8, None, repeats),
            "beam, condensed (80 DOFs)": _case(b, 0.002, True, repeats),
            "beam, full (80 DOFs)": _case(b, 0.002, False, max(1, repeats // 3))}
    print(f"{'case':28s} {'unknowns':>8s} {'Newton ms':>10s} {'point ms':>9s} {'warm ms':>8s}  status")
    for name, r in rows.items():
        print(f"{name:28s} {r['unknowns']:8d} {r['newton_ms']:10.2f} {r['point_ms']:9.1f} "
              f"{r['warm_ms']:8.1f}  {r['status']}")
    d, c, f = rows.values()
    print(f"beam time check: {c['integrator']} on {c['model']}; stability: {c['stability']}")

    def verdict(ratio):
        return f"{ratio:.2f}x, {'meets' if ratio <= TARGET_RATIO else 'MISSES'} the {TARGET_RATIO:g}x target"

    print(f"condensed beam / Duffing: Newton {verdict(c['newton_ms'] / d['newton_ms'])}; "
          f"whole point {verdict(c['point_ms'] / d['point_ms'])} (warm {c['warm_ms'] / d['warm_ms']:.2f}x)")
    print(f"uncondensed beam / Duffing: Newton {f['newton_ms'] / d['newton_ms']:.0f}x, whole point "
          f"{f['point_ms'] / d['point_ms']:.0f}x; full / condensed Newton {f['newton_ms'] / c['newton_ms']:.0f}x; "
          f"omega condensed vs full {abs(c['omega'] / f['omega'] - 1):.1e}")
    return rows


if __name__ == "__main__":
    main()
