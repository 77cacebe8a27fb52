"""Tolerances of the cross-checks, each with the reason it has its value.

hb against shooting (relative, per point)::

    tol = max(SOLVER_FLOOR, truncation_factor(p) * |q(N_h) - q(N_ref)| / |q(N_ref)|)

The second term is the hb truncation error at the report's ``N_h``, estimated from hb itself at
``N_ref`` harmonics (independent of shooting). For an error ``e(N) ~ C N^-p`` the exact error at
``N`` is ``|q(N) - q(N_ref)| / (1 - (N/N_ref)^p)``; ``p`` is the rate measured by the
convergence study of the same run (``compare.convergence``), with a margin. For Duffing the
truncation is spectrally small and ``SOLVER_FLOOR`` (what both solvers promise) rules.
"""
from __future__ import annotations

import math

# hb vs shooting for a smooth system at N_h = 15: both solvers promise ~1e-8 relative or better
# (hb: Newton tolerance on a spectrally converged basis; shooting: integration tolerance of its
# RK scheme). The same floor covers the Newton/integration part for the non-smooth systems.
SOLVER_FLOOR = 1e-8

# Margin on the rate-based truncation factor: the measured rate is a fit over N_h = 1..31, and
# algebraic convergence of non-smooth systems oscillates about its trend.
TRUNCATION_MARGIN = 2.0

# Rate assumed when the convergence study has none for a system: the slowest decay expected of
# these systems (Jenkins: kinks in the force, coefficient error ~ N^-1).
DEFAULT_RATE = 1.0

# The harmonic count hb is compared against for its truncation estimate (the issue's
# "N_h = 15 vs N_h = 31").
REFERENCE_HARMONICS = 31

# PLL against shooting, promised by the PLL's issue (relative): the PLL settles to a phase error
# of ~1e-6 rad and averages the fundamental over whole periods.
PLL_OMEGA = 1e-6
PLL_X1 = 1e-5
PLL_ZETA = 1e-4

# The three identifiers of one SDOF record are algebraically identical at exact quadrature
# (paper Section 3.4); they differ by roundoff (~1e3 eps through squares and quotients) plus the
# FRF's assumption of exactly 90 degrees, a relative bias 1/sin(pi/2 - e) - 1 <= e^2 for a
# phase error e (rad) below 0.5.
IDENT_ROUNDOFF = 1e-12


def identifier_tolerance(phase_error):
    """Relative tolerance between two identifiers of one record with phase error ``e`` (rad)."""
    return IDENT_ROUNDOFF + phase_error ** 2


def truncation_factor(rate: float | None, harmonics: int, reference: int = REFERENCE_HARMONICS) -> float:
    """``TRUNCATION_MARGIN / (1 - (N / N_ref)^p)`` (see the module docstring)."""
    p = DEFAULT_RATE if rate is None or not math.isfinite(rate) or rate <= 0.0 else rate
    return TRUNCATION_MARGIN / (1.0 - (harmonics / reference) ** p)
