"""Forcing scenarios (paper Sections 4-6) and the paper's amplitude ranges.

- ``baseline``: phase resonance at the fundamental only; every higher force harmonic is zero.
- ``mppr``: multi-harmonic phase resonance; each harmonic of the *resonant set* is forced in
  quadrature with its displacement harmonic (paper Section 6: all odd harmonics for Duffing and
  Jenkins, all harmonics for the contact gap; in general odd harmonics for odd systems).
- ``ec``: experimental conditions; the structure is driven by a voltage-driven shaker through a
  stinger, quadrature is enforced between the *stinger force* and the displacement at the
  fundamental, and the higher force harmonics are whatever the interaction makes them.
- ``epmc``: no force; the extended periodic motion concept (Krack 2015), the autonomous
  nonlinear mode of ``M q'' + (C - xi M) q' + K q + f_nl = 0`` with its modal damping
  ``zeta = xi / (2 omega)``, the reference the identifiers are compared against.

``SCENARIOS`` are the forced scenarios of the paper (what the report runs); ``ALL_SCENARIOS``
adds the autonomous ``epmc``, which the solvers and ``nfa solve`` / ``nfa backbone`` accept.
"""
from __future__ import annotations

import numpy as np

from .errors import InputError, check_int
from .oscillators import System

SCENARIOS = ("baseline", "mppr", "ec")
AUTONOMOUS = ("epmc",)
ALL_SCENARIOS = SCENARIOS + AUTONOMOUS

# Fundamental displacement amplitudes (m) the paper's figures cover, used as defaults.
PAPER_AMPLITUDE_RANGE = {
    "duffing": (0.01, 1.3),
    "contact": (0.1, 3.0),
    "jenkins": (1e-3, 0.5),
    "duffing2dof": (0.01, 0.8),
}


def check_scenario(scenario: str) -> str:
    if scenario not in ALL_SCENARIOS:
        raise InputError(f"scenario must be one of {', '.join(ALL_SCENARIOS)}, got {scenario!r}")
    return scenario


def resonant_set(system: System, scenario: str, harmonics: int) -> tuple[int, ...]:
    """Harmonic indices held in phase resonance: ``(1,)`` for baseline and EC; for MPPR the odd
    harmonics up to N for an odd system, else all of 1..N; none for the autonomous EPMC."""
    check_scenario(scenario)
    check_int("harmonics", harmonics, 1)
    if scenario in AUTONOMOUS:
        return ()
    if scenario != "mppr":
        return (1,)
    step = 2 if system.odd else 1
    return tuple(range(1, harmonics + 1, step))


def amplitude_range(system: System) -> tuple[float, float]:
    """The system's own amplitude range (m) if it has one (a system file's
    ``excitation.amplitude_range``), else the paper's for a preset, scaled with the preset's
    parameters (:func:`onset`: ``--set mu=0.4`` doubles the Jenkins range), else a generic one."""
    if system.amplitude_range is not None:
        return tuple(system.amplitude_range)
    lo, hi = PAPER_AMPLITUDE_RANGE.get(system.name, (0.01, 1.0))
    if system.name in PAPER_AMPLITUDE_RANGE:
        from .presets import make_system

        here, base = onset(system), onset(make_system(system.name))
        if here is not None and base is not None:
            return lo * here / base, hi * here / base
    return lo, hi


def onset(system: System) -> float | None:
    """The displacement (m) where the first element with one leaves its small-amplitude law:
    ``sqrt(k / |k_nl|)`` of a cubic spring (``k`` the linear stiffness on its DOF), the gap of a
    contact, the slip displacement ``F_s / k_T`` of a Jenkins or Iwan joint; None without one."""
    K0 = system.small_amplitude_stiffness()
    for e in system.elements:
        if e.kind == "cubic" and e.k_nl != 0.0 and K0[e.dof, e.dof] > 0.0:
            return float(np.sqrt(K0[e.dof, e.dof] / abs(e.k_nl)))
        if e.kind == "contact" and e.x_g > 0.0:
            return float(e.x_g)
        if e.kind == "jenkins":
            return float(e.slip_force / e.k_T)
        if e.kind == "iwan":
            return float(e.f_s / e.k_T)
    return None
