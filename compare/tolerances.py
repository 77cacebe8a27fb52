"""Tolerances of the cross-checks, each with the reason it has its value.

Shooting against the refined hb (``N_ref`` harmonics, 4x the AFT samples; relative, per point)::

    d(N) = |q(N, 4 S_N) - q(N_ref, 4 S_ref)| / |q|    (hb at N harmonics vs the refined hb)
    tol  = max(SOLVER_FLOOR, max(reference_factor(p, N_h) d(N_h), reference_factor(p, N_mid) d(N_mid))
                             + REFERENCE_SAMPLING)

(``d(N_h)`` at the report's default samples.) Each ``d`` is hb's own measure of its error at
``N`` (independent of shooting): the refined hb's truncation error is the share of it that
survives going from ``N`` to ``N_ref`` harmonics at the measured rate ``p``
(``reference_factor``). Two steps, because on the non-smooth curves hb's convergence in ``N``
oscillates about its trend: at Jenkins MPPR, X1 = 0.19 m, omega goes 1.09681, 1.09700, 1.09698,
1.09698 at N = 15, 31, 63, 127 (shooting 1.096978): the refined hb is 3e-6 off, more than the
step from 15 predicts (2.4e-6 with its margin), less than the step from 31 does (4.6e-6). The
refined hb's AFT sampling error (non-smooth laws only; 0 for the cubic law) is measured,
``REFERENCE_SAMPLING``. hb at ``N_h`` against shooting is then not a check
but a measurement of hb's truncation error, reported beside hb's estimate of it,
``truncation_factor(p, N_h) / TRUNCATION_MARGIN * d``: shooting sits on the refined hb, so a
tolerance built from ``d`` would fix the margin by construction.

hb's error has two parts: truncation in harmonics (for ``e(N) ~ C N^-p`` the exact
error at ``N`` is ``|q(N) - q(N_ref)| / (1 - (N/N_ref)^p)``, ``p`` the rate measured by the
convergence study of the same run, ``compare.convergence``, with a margin) and the AFT sampling
error of the non-smooth laws (switches fall between samples). For the contact gap at N_h = 15
the two are of one size and oscillate with X1 and N_h, so a reference that refines only one of
them (N_ref = 31 at the default samples) can agree with N_h = 15 by cancellation while both are
1e-7 off; the reference refines both, and then agrees with shooting to 1e-9 .. 1e-7 (contact,
Jenkins, EC included). For Duffing both errors are spectrally small and ``SOLVER_FLOOR`` (what
both solvers promise) rules.
"""
from __future__ import annotations

import math

from hb.refine import factor as refinement_factor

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

# The harmonic count of hb's accuracy reference: four times the report's N_h = 15, so that its
# truncation error is 60-100x smaller at the measured algebraic rates (3.4-4.4).
REFERENCE_HARMONICS = 63

# The refined hb's previous step: its truncation error is also estimated from hb at this harmonic
# count (with SAMPLE_REFINEMENT x its default samples), where the step from N_h does not show it.
MIDDLE_HARMONICS = 31

# AFT samples of the reference for a non-smooth law, as a multiple of the default for
# REFERENCE_HARMONICS (the sampling error falls like S^-1.5 .. S^-2: 8-16x smaller).
SAMPLE_REFINEMENT = 4

# The refined hb's own AFT sampling error for a non-smooth law (relative): hb at N_ref with
# 4x the default samples (16384) against 16x (65536) differs by up to 1.2e-7 (contact, F1 and
# zeta, X1 = 1 .. 3 m) and 2.2e-7 (Jenkins, zeta, X1 = 0.26 m); twice the largest, rounded up.
# Measured by tests/crossval/test_reference_sampling.py (slow). It does not follow a rate that a
# cheaper measurement at N_h could scale: the switches' positions relative to the sample grid
# move with X1, so a difference at fewer samples can be small by chance (contact, EC, 3 m).
REFERENCE_SAMPLING = 5e-7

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


def _rate(rate):
    return DEFAULT_RATE if rate is None or not math.isfinite(rate) or rate <= 0.0 else rate


def truncation_factor(rate: float | None, harmonics: int, reference: int = REFERENCE_HARMONICS) -> float:
    """``TRUNCATION_MARGIN / (1 - (N / N_ref)^p)`` (see the module docstring; without the margin,
    the factor of hb's own error estimate, :func:`hb.refine.factor`)."""
    return TRUNCATION_MARGIN * refinement_factor(harmonics, reference, _rate(rate))


def reference_factor(rate: float | None, harmonics: int, reference: int = REFERENCE_HARMONICS) -> float:
    """The refined hb's truncation error as a multiple of its difference ``d`` from hb at
    ``harmonics``: ``TRUNCATION_MARGIN / ((N_ref / N)^p - 1)`` (for ``e(N) ~ C N^-p``,
    ``d = e(N) - e(N_ref)`` gives ``e(N_ref) = d / ((N_ref / N)^p - 1)``)."""
    return TRUNCATION_MARGIN / ((reference / harmonics) ** _rate(rate) - 1.0)
