"""The error estimate a solution record carries (``PeriodicSolution.error_estimate``).

Both solvers estimate their error the same way: solve the same orbit once more with a finer
discretization, started from the converged one, and take the relative change of the two
quantities a force appropriation test reports, the frequency and the damping ratio::

    error_estimate = {"omega": |omega - omega_ref| / |omega_ref|,
                      "zeta":  |zeta - zeta_ref| / |zeta_ref|}      (times a solver's factor)

``zeta`` is the EPMC damping ratio of the fundamental (paper Eqs. 8-9 with the structure's mass
matrix, Eq. 30 for an SDOF: ``P_1 / (omega^3 psi_1^H M psi_1)``, the identifier
``compare.identifiers.zeta_epmc``), and for the autonomous ``epmc`` scenario the mode's own
``xi / (2 omega)`` (``settings["zeta_epmc_mode"]``). What "finer" means is the solver's: hb
doubles the harmonics and the AFT samples (:mod:`hb.refine`), shooting tightens its integrator
tolerance a hundredfold (``shooting.orbit.api``).
"""
from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np

from .solution import Branch, PeriodicSolution

# Why a continuation point carries no estimate: one more solve per point would double the cost
# of a backbone (hb: ~9 ms a Jenkins point at N_h = 15), for points no one reads one by one
CONTINUATION = ("not computed: a continuation point (one more solve per point would double a backbone's "
                "cost); a point solve (nfa solve, solve_point) at its level gives it")


def damping_ratio(sol: PeriodicSolution, mass: np.ndarray) -> float:
    """The record's damping ratio: ``settings["zeta_epmc_mode"]`` for an ``epmc`` record, else the
    EPMC ratio of its fundamental (Eqs. 8-9) with ``mass`` (kg, (n_dof, n_dof)); NaN without a
    fundamental motion."""
    if sol.scenario == "epmc":
        return float(sol.settings.get("zeta_epmc_mode", np.nan))
    c, s = sol.x_cos[1], sol.x_sin[1]
    norm = float(c @ mass @ c + s @ mass @ s)
    power = 0.5 * sol.omega * float(np.sum(sol.f_cos[1] * s - sol.f_sin[1] * c))  # P_1, Eq. 7
    return power / (sol.omega ** 3 * norm) if norm > 0.0 and sol.omega > 0.0 else float("nan")


def _relative(a: float, ref: float) -> float:
    if a == ref:
        return 0.0
    return abs(a - ref) / abs(ref) if ref != 0.0 else float("inf")


def relative_change(sol: PeriodicSolution, ref: PeriodicSolution, mass: np.ndarray,
                    factor: float = 1.0) -> dict:
    """``{"omega", "zeta"}``: the relative changes of ``sol`` against the refined ``ref`` (both
    records of one system), times ``factor``."""
    return {"omega": factor * _relative(sol.omega, ref.omega),
            "zeta": factor * _relative(damping_ratio(sol, mass), damping_ratio(ref, mass))}


def not_estimated(sol: PeriodicSolution, why: str) -> PeriodicSolution:
    """``sol`` without an estimate, ``settings["error_estimate_method"]`` saying why."""
    return replace(sol, error_estimate=None,
                   settings={**sol.settings, "error_estimate_method": f"not computed: {why}"})


def not_asked(sol: PeriodicSolution) -> PeriodicSolution:
    """``sol`` without an estimate because its caller asked for none (``solve_point(...,
    estimate=False)``: a caller that reads only the orbit, as ``nfa report`` does, saves the
    one more solve per point); an unconverged record as it is (it never carries one)."""
    return not_estimated(sol, "not asked for (estimate=False)") if sol.converged else sol


def continuation_points(continuation):
    """Decorate a solver's ``continuation``: the points of its Branch carry no estimate, and
    their settings say why (:data:`CONTINUATION`)."""
    @functools.wraps(continuation)
    def wrapper(*args, **kwargs) -> Branch:
        br = continuation(*args, **kwargs)
        return replace(br, solutions=tuple(replace(s, error_estimate=None, settings={
            **s.settings, "error_estimate_method": CONTINUATION}) for s in br))
    return wrapper
