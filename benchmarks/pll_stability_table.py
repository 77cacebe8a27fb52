"""The closed-loop prediction (``shooting.pll.stability``) against the simulated PLL on every
level of the PLL acceptance runs: the Jenkins branch runs (tests/crossval/test_pll_jenkins_branches.py),
the default-settings runs (tests/crossval/test_pll_acceptance.py), the README's ``nfa pll``
examples and the report's PLL runs (``compare.pll.run_pll``: hb's force levels at
``Plan.pll_levels`` evenly spread grid points).

A level agrees when it settled on the branch of the previous levels (``CONVERGED``) and its
record is predicted stable, or it did not (``NOT_SETTLED``, ``JUMPED``) and the previous lock
followed to it (``LevelResult.followed``) is unstable or ends at a fold before it; a ``JUMPED``
level's own record (where it settled) must be predicted stable too, and a jump the trend test
reports on the same orbit (the followed lock is stable and is the record) agrees. A
``NOT_SETTLED`` level whose followed lock is stable agrees when the lock's slowest mode needs
more periods than the level had: ``ln(drift_tol omega / ((1 - rho) |delta omega|)) / ln rho``
plus ``settle_periods``, ``delta omega`` the frequency step from the previous lock (the
settling test's drift criterion on the slowest mode alone; an estimate). The first level
starts from rest and is checked on its record only.

    python benchmarks/pll_stability_table.py [--quick]    # --quick: the Jenkins runs only

Prints one line per level and the cost (one-period integrations and seconds) of the
predictions; exits 1 on a disagreement. Not a ``bench_*`` (``run_all.py`` skips it: about 4 min
on an idle two-core machine, half of it the predictions).
"""
from __future__ import annotations

import sys
import time

import numpy as np

from shooting.pll.experiment import ExperimentOptions, run_experiment
from systems import Status, make_system

RUNS = [
    ("jenkins", "amplitude", tuple(np.geomspace(0.003, 0.5, 12)), "test_pll_jenkins_branches"),
    ("jenkins", "force", (0.2, 0.22, 0.23, 0.24, 0.245, 0.25), "test_pll_jenkins_branches"),
    ("duffing", "force", tuple(np.linspace(0.0035, 0.042, 12)), "test_pll_acceptance"),
    ("duffing", "amplitude", tuple(np.linspace(0.1, 1.3, 7)), "test_pll_acceptance"),
    ("contact", "force", tuple(np.linspace(0.01, 0.22, 8)), "test_pll_acceptance"),
    ("jenkins", "force", tuple(np.linspace(0.01, 0.2, 8)), "test_pll_acceptance"),
    ("duffing", "force", tuple(np.linspace(0.005, 0.04, 4)), "README nfa pll"),
    ("jenkins", "amplitude", tuple(np.linspace(0.003, 0.02, 4)), "README nfa pll"),
]


def report_levels(name: str) -> tuple:
    """The force levels of the report's PLL run of ``name`` (``compare.pll.run_pll``)."""
    from compare.cases import amplitude_grid, run_hb, subset
    from compare.crosscheck import FULL

    hb = run_hb(name, "baseline", amplitude_grid(name, FULL.hb_points), harmonics=FULL.harmonics)
    return tuple(p.solution.force_amplitude for p in subset(hb.points, FULL.pll_levels))


def verdict(lv, first: bool, prev, options: ExperimentOptions) -> tuple:
    """``(agrees, prediction text)`` of one level (module docstring); ``prev`` is the record
    of the previous settled level."""
    sol, fol = lv.solution, lv.followed
    own = None if sol is None else sol.pll_stable
    if lv.status is Status.CONVERGED or first:
        rho = sol.settings["pll_stability"]["spectral_radius"] if sol is not None else float("nan")
        return own is True, f"record {'stable' if own else own}, max|mu| {rho:.4f}"
    if fol is None:
        return False, "no followed lock"
    lost = fol.stable is False or (fol.stable is None and "fold" in fol.message)
    text = (f"followed lock {'UNSTABLE' if fol.stable is False else 'ends at a fold' if lost else 'stable'}"
            + (f" near {fol.level:.5g}" if fol.stable is None else
               f", max|mu| {fol.spectral_radius:.4f} at X1 {fol.amplitude:.5g} m, omega {fol.omega:.5g}"))
    if sol is not None:   # JUMPED: settled elsewhere, or the jump detector's (the same orbit)
        same = (fol.stable is True and abs(fol.omega / sol.omega - 1) < 1e-3
                and abs(fol.amplitude / sol.amplitude - 1) < 1e-3)
        text += f"; record where it settled {'stable' if own else own}"
        if same:
            text += " (the same orbit: the trend test's jump, not a loss of lock)"
        return (lost or same) and own is True, text
    if fol.stable:        # NOT_SETTLED at a stable lock: slower than the level's time budget?
        step = abs(fol.omega - prev.omega)
        drift = max((1 - fol.spectral_radius) * step, 1e-300)
        need = fol.periods_to_decay(options.drift_tol * prev.omega / drift)
        need += options.settle_periods
        budget = (lv.t_end - lv.t_start) * fol.omega / (2 * np.pi)
        text += f"; needs ~{need:.0f} periods to settle, the level had {budget:.0f}"
        return need > budget, text
    return lost, text


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    runs = [r for r in RUNS if r[0] == "jenkins"] if "--quick" in argv else list(RUNS)
    if "--quick" not in argv:
        runs += [(n, "force", report_levels(n), "report") for n in ("duffing", "contact", "jenkins")]
    bad = 0
    for name, mode, levels, source in runs:
        t0 = time.perf_counter()
        options = ExperimentOptions(closed_loop=True)
        run = run_experiment(make_system(name), levels, mode=mode, options=options)
        wall = time.perf_counter() - t0
        cost = sum(lv.solution.settings["pll_stability"]["seconds"] for lv in run.levels
                   if lv.solution is not None and "pll_stability" in lv.solution.settings)
        cost += sum(lv.followed.seconds for lv in run.levels if lv.followed is not None)
        periods = sum(lv.solution.settings["pll_stability"]["periods"] for lv in run.levels
                      if lv.solution is not None and "pll_stability" in lv.solution.settings)
        periods += sum(lv.followed.periods for lv in run.levels if lv.followed is not None)
        sim = sum(lv.settle_periods + lv.hold_periods for lv in run.levels)
        print(f"== {name} {mode} ({source}): {len(levels)} levels, {wall:.1f} s, of which the "
              f"predictions {cost:.1f} s ({periods} one-period passes; the test simulated "
              f"{sim} periods)")
        prev = None
        for i, lv in enumerate(run.levels):
            ok, text = verdict(lv, i == 0, prev, options)
            prev = lv.solution or prev
            bad += not ok
            print(f"  {lv.level:10.5g} {lv.status.name:12s} {'agrees' if ok else 'DISAGREES'}: {text}")
    print(f"{'every level agrees' if not bad else f'{bad} levels disagree'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
