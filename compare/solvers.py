"""The solvers that ``compare`` and ``nfa`` drive, in one table: name -> module and what it supports.

Each entry follows the contract of ``docs/dev/solver-api.md`` (``solve_point``; ``continuation``
unless ``continuation=False``; ``run_experiment`` for the stepped PLL test). This table is the
only place that names a solver's module, so a solver that moves is changed here alone.

A registered solver that cannot be imported, or lacks an entry point it declares, raises
``ImportError`` from :meth:`Solver.load`: a broken installation fails the report and the tests,
it is never reported as a missing feature. What a solver does not support (a scenario, a level
kind) is declared in its entry, and the cross-validation cases consult it.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType

# level keywords of solve_point per scenario, for a solver that runs every scenario of the paper
# and the autonomous EPMC (amplitude only: it has no force)
_ALL_SCENARIOS = {"baseline": ("amplitude", "force"), "mppr": ("amplitude", "force"),
                  "ec": ("amplitude", "force", "voltage"), "epmc": ("amplitude",)}


@dataclass(frozen=True, kw_only=True)
class Solver:
    """One solver of the registry.

    module : dotted import path of the module with the entry points.
    levels : scenario -> the level keywords its ``solve_point`` takes there (``amplitude``,
        ``force``, ``voltage``); a scenario that is absent is not supported.
    continuation : has ``continuation`` (a backbone); the PLL steps levels instead.
    experiment : has ``run_experiment`` (the simulated stepped PLL test).
    """

    name: str
    module: str
    levels: dict
    continuation: bool = True
    experiment: bool = False

    def supports(self, scenario: str, level: str | None = None) -> bool:
        """Whether ``solve_point`` runs ``scenario`` (at a ``level`` keyword, when given)."""
        return scenario in self.levels and (level is None or level in self.levels[scenario])

    def entry_points(self) -> tuple:
        return (("solve_point",) + (("continuation",) if self.continuation else ())
                + (("run_experiment",) if self.experiment else ()))

    def load(self) -> ModuleType:
        """The solver's module, its declared entry points checked; ``ImportError`` otherwise."""
        try:
            mod = importlib.import_module(self.module)
        except ImportError as exc:
            raise ImportError(f"solver {self.name!r}: module {self.module!r} cannot be imported ({exc})") from exc
        missing = [e for e in self.entry_points() if not callable(getattr(mod, e, None))]
        if missing:
            raise ImportError(f"solver {self.name!r}: module {self.module!r} lacks {', '.join(missing)}")
        return mod


REGISTRY = {
    "hb": Solver(name="hb", module="hb", levels=_ALL_SCENARIOS),
    "shooting": Solver(name="shooting", module="shooting", levels=_ALL_SCENARIOS),
    # the simulated PLL test: solve_point is the orbit one level locks onto (force or X1 steps
    # on the ideal exciter, voltage or X1 steps through the shaker)
    "pll": Solver(name="pll", module="shooting.pll.experiment", continuation=False, experiment=True,
                  levels={"baseline": ("amplitude", "force"), "ec": ("amplitude", "voltage")}),
}


# Keywords of each solver's solve_point for a caller that reads only the orbit, as the report
# does: no error estimate (one more solve per point: hb at twice the harmonics and samples, the
# refined hb's at 127 harmonics; shooting at 100x tighter tolerances) and no hb stability verdict
# (Hill's method, or a monodromy integration on the non-smooth systems). Neither enters a check,
# a table or a figure; the orbits are the same (docs/dev/solver-api.md). hb's continuation takes
# ``stability`` too.
ORBIT_ONLY = {"hb": {"estimate": False, "stability": False}, "shooting": {"estimate": False}}


def solver(name: str, solvers: dict | None = None) -> Solver:
    """The entry ``name`` of ``solvers`` (a registry like :data:`REGISTRY`, e.g. a test's), or
    of :data:`REGISTRY`."""
    return (REGISTRY if solvers is None else solvers)[name]


def load(name: str, solvers: dict | None = None) -> ModuleType:
    """The module of solver ``name`` (see :meth:`Solver.load`)."""
    return solver(name, solvers).load()
