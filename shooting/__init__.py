"""Time-domain shooting for phase-resonant orbits (numba Runge-Kutta with event location).

Public API (``docs/dev/solver-api.md``): :func:`solve_point`, :func:`continuation`,
:class:`ShootingOptions`. The integrator (:func:`integrate`, :class:`IntegratorOptions`) is
generic over a numba right-hand side with switching events (contract in ``shooting.engine._rk``).
Nothing is compiled on import; the kernels compile (or load from numba's cache) on first use.
"""
from .orbit.api import ShootingOptions, continuation, solve_point
from .engine.integrator import IntegrationStats, IntegratorOptions, integrate
from .engine.tableaux import DOP853, DP54, TABLEAUX, ButcherTableau

__all__ = ["ButcherTableau", "DOP853", "DP54", "IntegrationStats", "IntegratorOptions",
           "ShootingOptions", "TABLEAUX", "continuation", "integrate", "solve_point"]
