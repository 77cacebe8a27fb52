"""Benchmark of hb: time per converged continuation point and per whole backbone (N_h = 15).

For each system and scenario the backbone over the paper's amplitude range is computed
``repeats`` times (after one warm-up run that compiles the numba kernel); the best time is
reported, divided by the number of points. The baseline measured in the same run is one
residual-and-Jacobian evaluation of the same problem, so ``ratio`` is the cost of a point in
evaluations (Newton iterations plus tangent and bookkeeping). Target: < 1 ms per point for
Duffing.

Level solves: a warm Duffing point at a force level against the same point at its amplitude
(same guess, X = 0.78 -> 0.8 m), and the same force solve without a guess. Target: the warm
force solve within 2x the amplitude solve (issue 15 item 3; it was 30x).

Run: ``python -m benchmarks.bench_hb`` or ``python benchmarks/bench_hb.py``.
"""
from __future__ import annotations

from hb.api import _problem, continuation, solve_point
from systems import make_system

try:   # python -m benchmarks.NAME, or the script itself (run_all.py too)
    from ._timing import best
except ImportError:
    from _timing import best

CASES = [("duffing", "baseline"), ("duffing", "mppr"), ("contact", "baseline"), ("contact", "mppr"),
         ("jenkins", "baseline"), ("jenkins", "mppr"), ("duffing2dof", "baseline")]
DUFFING_TARGET_MS = 1.0
LEVEL_TARGET_RATIO = 2.0



def bench(repeats: int = 3) -> list[dict]:
    rows = []
    for name, scenario in CASES:
        system = make_system(name)
        continuation(system, scenario=scenario)                      # warm-up (numba compile)
        t_branch, br = best(lambda: continuation(system, scenario=scenario), repeats)
        p = _problem(system, scenario, 15, None, None, None)
        z = p.first_order_guess(0.5 * sum(br.amplitude[[0, -1]]))
        n_eval = 200
        t_eval, _ = best(lambda: [p.res(z) for _ in range(n_eval)], repeats)
        per_point = t_branch / len(br)
        rows.append(dict(system=name, scenario=scenario, points=len(br), stop=br.stop.name,
                         backbone_s=t_branch, point_ms=1e3 * per_point,
                         eval_ms=1e3 * t_eval / n_eval, ratio=per_point / (t_eval / n_eval)))
    return rows


def bench_levels(repeats: int = 9) -> dict:
    system = make_system("duffing")
    at = solve_point(system, amplitude=0.8)
    guess = solve_point(system, amplitude=0.78)
    force = at.force_amplitude
    t_amp, _ = best(lambda: solve_point(system, amplitude=0.8, guess=guess), repeats)
    t_force, warm = best(lambda: solve_point(system, force=force, guess=guess), repeats)
    t_cold, cold = best(lambda: solve_point(system, force=force), max(1, repeats // 3))
    return dict(amplitude_ms=1e3 * t_amp, force_ms=1e3 * t_force, cold_force_ms=1e3 * t_cold,
                ratio=t_force / t_amp, omega_diff=max(abs(warm.omega - at.omega), abs(cold.omega - at.omega)))


def main(repeats: int = 3) -> list[dict]:
    lv = bench_levels()
    verdict = "meets" if lv["ratio"] <= LEVEL_TARGET_RATIO else "MISSES"
    print(f"duffing level solves: amplitude (warm) {lv['amplitude_ms']:.2f} ms, force (warm) "
          f"{lv['force_ms']:.2f} ms = {lv['ratio']:.2f}x, {verdict} the {LEVEL_TARGET_RATIO:g}x target; "
          f"force without a guess {lv['cold_force_ms']:.1f} ms; omega agree to {lv['omega_diff']:.1e}")
    rows = bench(repeats)
    print(f"{'system':12s} {'scenario':9s} {'points':>6s} {'stop':15s} {'backbone s':>10s} "
          f"{'ms/point':>9s} {'ms/eval':>8s} {'evals/point':>11s}")
    for r in rows:
        print(f"{r['system']:12s} {r['scenario']:9s} {r['points']:6d} {r['stop']:15s} "
              f"{r['backbone_s']:10.3f} {r['point_ms']:9.3f} {r['eval_ms']:8.3f} {r['ratio']:11.1f}")
    duff = next(r for r in rows if r["system"] == "duffing" and r["scenario"] == "baseline")
    verdict = "meets" if duff["point_ms"] < DUFFING_TARGET_MS else "MISSES"
    print(f"duffing baseline: {duff['point_ms']:.3f} ms per point, {verdict} the "
          f"{DUFFING_TARGET_MS} ms target")
    return rows


if __name__ == "__main__":
    main()
