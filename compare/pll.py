"""Simulated PLL tests as a cross-validation case (reference ``shared/reference/pll.md``).

The PLL steps the fundamental force level and settles at phase resonance (the drive-point
displacement fundamental lagging the force by pi/2) at each level. Its reference is shooting
solved at the PLL's settled force level, started from the PLL's orbit: both integrate the same
equations in time, so they must agree to the PLL's settling accuracy (``compare.tolerances``).
"""
from __future__ import annotations

import importlib
import time

from systems import make_system

from .cases import UNSUPPORTED, CaseResult, NotAvailable, Point, load_solver, subset


def _pll_entry(solvers):
    """``run_experiment`` of the PLL simulator (``shooting.experiment``), or NotAvailable."""
    mod = solvers.get("pll") if solvers and "pll" in solvers else None
    if mod is None:
        try:
            mod = importlib.import_module("shooting.experiment")
        except ImportError as exc:
            raise NotAvailable(f"the PLL simulator cannot be imported ({exc})") from None
    fn = getattr(mod, "run_experiment", None)
    if not callable(fn):
        raise NotAvailable("the simulated PLL test (shooting.experiment.run_experiment) is not available yet")
    return fn


def run_pll(system_name: str, scenario: str, hb_points, *, levels: int, harmonics: int = 15,
            solvers=None, progress=None) -> tuple[CaseResult, CaseResult | None]:
    """The PLL at ``levels`` force levels (those of hb at evenly spread grid points) and
    shooting at the force each PLL level settled to. Returns ``(pll, reference)``; the PLL's
    time histories are in ``pll.extra["history"]``."""
    t0 = time.perf_counter()
    base = dict(system=system_name, scenario=scenario)
    system = make_system(system_name)
    forces = [p.solution.force_amplitude for p in subset(hb_points, levels)]
    try:
        fn = _pll_entry(solvers)
        try:
            run = fn(system, forces, mode="force")
        except UNSUPPORTED as exc:
            raise NotAvailable(f"{type(exc).__name__}: {exc}") from None
    except NotAvailable as exc:
        return CaseResult(**base, solver="pll", available=False, message=str(exc),
                          seconds=time.perf_counter() - t0), None
    pts = tuple(Point(amplitude=lv.solution.amplitude if lv.solution is not None else float("nan"), match=0,
                      solution=lv.solution, message=lv.message or lv.status.value) for lv in run.levels)
    pll = CaseResult(**base, solver="pll", available=True, points=pts, seconds=time.perf_counter() - t0,
                     extra={"history": run.history})
    ref_pts = []
    try:
        shoot = load_solver("shooting", solvers)
        for p in pll.points:
            if p.ok:
                sol = shoot.solve_point(system, force=p.solution.force_amplitude, scenario=scenario,
                                        harmonics=harmonics, guess=p.solution)
                ref_pts.append(Point(amplitude=p.amplitude, match=0, solution=sol, message=sol.status.value))
    except (NotAvailable, *UNSUPPORTED) as exc:
        return pll, CaseResult(**base, solver="shooting", available=False, message=str(exc))
    ref = CaseResult(**base, solver="shooting", available=True, points=tuple(ref_pts))
    if progress:
        progress(f"  pll {system_name}/{scenario}: {len(pll.solutions)}/{len(pts)} levels settled "
                 f"({time.perf_counter() - t0:.1f} s)")
    return pll, ref
