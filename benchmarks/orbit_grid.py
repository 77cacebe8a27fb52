"""Do hb and shooting return the same orbit at every level? (issue 13, acceptance)

For each system, a grid of levels over its whole curve: X1 for ``jenkins`` (60 values, log-spaced
over 0.001-0.5 m), F1 for ``duffing`` and ``contact`` (over the force range both curves reach).
At each level both solvers apply the primary-orbit rule of ``compare/orbits.py`` on their own
curves (hb with ``--harmonics auto``), as ``nfa solve`` does. A level *agrees* when both
converge and their omegas differ (relatively) by at most the larger of the two solvers' own
error estimates (``error_estimate``), with a floor of 1e-9 (shooting's integration tolerance),
or when both find no orbit there; the summary also counts the levels within ``FACTOR`` times
it. Prints a Markdown table per system (for ``docs/findings.md``) and the summary.

    python benchmarks/orbit_grid.py [--systems jenkins,duffing,contact] [--points 60] [--tol T]

(``T`` defaults to ``--harmonics auto``'s, :data:`hb.refine.AUTO_TOL`.)
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from compare.orbits import orbits_at, curve, level_of
from hb.refine import AUTO_TOL
from systems import Status, make_system
from systems.scenarios import amplitude_range

FLOOR = 1e-9
# The estimates are of the error's size, not bounds (docs/cli.md, "Error estimates"): a level also
# counts "within 3x" the larger estimate
FACTOR = 3.0


def levels(name: str, points: int) -> tuple[str, np.ndarray]:
    system = make_system(name)
    lo, hi = amplitude_range(system)
    if name == "jenkins":
        return "amplitude", np.geomspace(lo, hi, points)
    # the force range both curves reach (their ends differ by hb's truncation)
    F = [np.array([level_of(s, "force") for s in curve(v, system).orbits()]) for v in ("hb", "shooting")]
    return "force", np.linspace(max(f.min() for f in F), min(f.max() for f in F), points + 1)[:-1]


def _has_orbit(sol) -> bool:
    return sol.converged or sol.status is Status.TOLERANCE_NOT_MET


def _estimate(sol) -> float:
    est = getattr(sol, "error_estimate", None) or {}
    return float(est.get("omega", 0.0) or 0.0)


def run(name: str, points: int, tol: float, say=print) -> list[dict]:
    system = make_system(name)
    kind, grid = levels(name, points)
    rows = []
    for L in grid:
        row = {"level": float(L)}
        for solver, kw in (("hb", dict(harmonics="auto", tol=tol)), ("shooting", {})):
            t0 = time.perf_counter()
            cat = orbits_at(solver, system, kind, float(L), **kw)
            sol = cat.pick().solution if cat.orbits else None
            row[solver] = dict(n=cat.multiplicity, sol=sol, seconds=time.perf_counter() - t0)
        a, b = row["hb"]["sol"], row["shooting"]["sol"]
        if a is None or b is None:
            row["agree"] = row["near"] = row["same"] = a is None and b is None
            row["diff"] = None
        else:
            row["diff"] = abs(a.omega - b.omega) / b.omega if _has_orbit(a) and _has_orbit(b) else None
            row["allowed"] = max(_estimate(a), _estimate(b), FLOOR)
            exact = a.converged and b.converged   # hb short of its tolerance does not agree
            row["agree"] = exact and row["diff"] <= row["allowed"]
            row["near"] = exact and row["diff"] <= FACTOR * row["allowed"]
            row["same"] = row["diff"] is not None and row["diff"] <= FACTOR * row["allowed"]
        rows.append(row)
        say(_line(kind, row))
    return rows


def _cell(r) -> str:
    s = r["sol"]
    if s is None:
        return "no orbit"
    if s.status is Status.TOLERANCE_NOT_MET:   # an orbit, short of the tolerance: its estimate
        return f"{s.omega:.8f} ({r['n']}) est {_estimate(s):.1e}, tol not met {r['seconds']:.1f}s"
    return (f"{s.omega:.8f} ({r['n']})" if s.converged else s.status.name) + f" {r['seconds']:.1f}s"


def _line(kind, row) -> str:
    d = "" if row["diff"] is None else f"{row['diff']:.1e} <= {row['allowed']:.1e}"
    return (f"| {row['level']:.5g} | {_cell(row['hb'])} | {_cell(row['shooting'])} | {d} | "
            f"{'yes' if row['agree'] else 'within 3x' if row['near'] else 'same orbit, hb short of tol' if row['same'] else 'NO'} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--systems", default="jenkins,duffing,contact")
    ap.add_argument("--points", type=int, default=60)
    ap.add_argument("--tol", type=float, default=AUTO_TOL)
    args = ap.parse_args(argv)
    summary = []
    for name in args.systems.split(","):
        kind = "X1 (m)" if name == "jenkins" else "F1 (N)"
        print(f"\n### {name}\n\n| {kind} | hb auto: omega (orbits) | shooting: omega (orbits) | "
              f"difference <= allowed | same orbit |\n| --- | --- | --- | --- | --- |", flush=True)
        t0 = time.perf_counter()
        rows = run(name, args.points, args.tol, say=lambda line: print(line, flush=True))
        agree, near, same = (sum(r[k] for r in rows) for k in ("agree", "near", "same"))
        summary.append(f"{name}: {agree}/{len(rows)} levels agree within the larger estimate, {near}/{len(rows)} "
                       f"within {FACTOR:g}x it, {same}/{len(rows)} counting hb's orbits short of the tolerance "
                       f"({time.perf_counter() - t0:.0f} s)")
    print("\n" + "\n".join(f"- {s}" for s in summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
