"""Simulated PLL tests as a cross-validation case (reference ``shared/reference/pll.md``).

The PLL steps the fundamental force level and settles at phase resonance (the drive-point
displacement fundamental lagging the force by pi/2) at each level. Its reference is shooting
solved at the PLL's settled force level, started from the PLL's orbit: both integrate the same
equations in time, so they must agree to the PLL's settling accuracy (``compare.tolerances``).
"""
from __future__ import annotations

import time

from systems import make_system

from .cases import CaseResult, Point, subset
from .solvers import ORBIT_ONLY, load


def run_pll(system_name: str, scenario: str, hb_points, *, levels: int, harmonics: int = 15,
            solvers=None, progress=None) -> tuple[CaseResult, CaseResult]:
    """The PLL at ``levels`` force levels (those of hb at evenly spread grid points) and
    shooting at the force each PLL level settled to. Returns ``(pll, reference)``; the PLL's
    time histories are in ``pll.extra["history"]``, each level's ``(level N, status name,
    t_start s, t_end s, message)`` in ``pll.extra["levels"]``."""
    t0 = time.perf_counter()
    base = dict(system=system_name, scenario=scenario)
    system = make_system(system_name)
    forces = [p.solution.force_amplitude for p in subset(hb_points, levels)]
    run = load("pll", solvers).run_experiment(system, forces, mode="force")
    # a level that did not settle has no X1: its message names the force level instead
    pts = tuple(Point(amplitude=lv.solution.amplitude if lv.solution is not None else float("nan"), match=0,
                      solution=lv.solution,
                      message=("" if lv.solution is not None else f"force level F1 = {lv.level:.4g} N: ")
                      + (lv.message or lv.status.value)) for lv in run.levels)
    # the levels' time spans and outcomes, so the time-history figure can say where a level
    # jumped or lost the resonance
    spans = tuple((lv.level, lv.status.name, lv.t_start, lv.t_end, lv.message) for lv in run.levels)
    pll = CaseResult(**base, solver="pll", available=True, points=pts, seconds=time.perf_counter() - t0,
                     extra={"history": run.history, "levels": spans, "settings": run.settings})
    shoot = load("shooting", solvers)
    ref_pts = []
    for p in pll.points:
        if p.ok:
            sol = shoot.solve_point(system, force=p.solution.force_amplitude, scenario=scenario,
                                    harmonics=harmonics, guess=p.solution, **ORBIT_ONLY["shooting"])
            ref_pts.append(Point(amplitude=p.amplitude, match=0, solution=sol, message=sol.status.value))
    ref = CaseResult(**base, solver="shooting", available=True, points=tuple(ref_pts))
    if progress:
        progress(f"  pll {system_name}/{scenario}: {len(pll.solutions)}/{len(pts)} levels settled "
                 f"({time.perf_counter() - t0:.1f} s)")
    return pll, ref
