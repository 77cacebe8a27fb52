"""hb's own error estimate, and harmonics chosen to a tolerance (``harmonics="auto"``).

The estimate of a converged orbit at ``N`` harmonics and ``S`` AFT samples is the refinement
estimate of ``compare.tolerances`` (there against hb at 63 harmonics; here against the next
step of a doubling ladder): solve the same level again at ``N' = 2N + 1`` harmonics and ``2S``
samples, started from the orbit (its harmonics padded with zeros: two or three Newton
iterations), and take the relative change of omega and of the damping ratio
(:func:`systems.accuracy.relative_change`) times the share of the error the refinement does
not remove, for an error ``e(N) ~ C N^-p``::

    error_estimate = |q(N, S) - q(N', 2S)| / |q(N', 2S)| / (1 - (N / N')^p),    p = RATE

Harmonics and samples are refined together: the AFT sampling error of a non-smooth law is of the
truncation error's size (``compare.tolerances``), and refining one alone can agree by
cancellation. The refined solve's Newton tolerance is 100x tighter (``HBOptions.tol``), so
that a change below the tolerance is still resolved. Measured (tests/unit/test_hb_refine.py),
estimate against hb - shooting at N = 15: Jenkins X1 = 0.36 m 4.5e-4 / 3.6e-4 in omega,
9.7e-4 / 7.9e-4 in zeta; contact X1 = 2 m 2.7e-7 / 2.6e-7 and 5.2e-5 / 7.0e-5; Duffing
X1 = 1 m below 1e-15 (hb is spectrally exact there).

``harmonics="auto"`` walks the ladder ``LADDER`` = 15, 31, 63, 127, 255 (samples in proportion
to N_h + 1, starting from ``AUTO_SAMPLE_FACTOR`` times the default of a non-smooth law) and
returns the first *refined* orbit whose change from the step before is at most ``tol`` in omega
and in zeta. Its estimate is that change, without the factor: it bounds the refined orbit's
error whenever the error at least halves per step (``e' <= e / 2`` gives
``|q - q'| >= e - e' >= e'``). Where the AFT is not exact (non-polynomial laws, or samples given
by the user) each step is also re-solved at the next step's samples, and the estimate is the
larger of the two changes: the truncation and sampling errors of a stick-slip orbit can cancel in
the joint refinement. Jenkins at X1 = 0.2392 m (shooting: 0.98393617 rad/s): N_h = 31 at 4096
samples is 4.4e-6 off, N_h = 63 at 8192 is 4.3e-6 off, so their joint change is 5e-8; at 8192
samples N_h = 31 moves by 2.0e-6, which the resampling sees. The error of an orbit of a
switching law oscillates in N_h, so one change can also collapse by coincidence: at Jenkins
X1 = 0.0927 m the change falls from 9.2e-7 (63 -> 127) to 2.07e-8 (127 -> 255), and N_h = 255 is
2.08e-8 off shooting (127 was closer). For switching laws the estimate therefore falls no faster
than ``ENVELOPE_RATE``: at least ``(N / N')^5`` times the step before's (1/32 per doubling),
a rate above the fastest mean rates measured. With both guards every level of the grid of
``benchmarks/orbit_grid.py`` agrees with shooting within the estimate (``docs/findings.md``).

The ladder ends at 255 harmonics, the bound of ``--harmonics``, or earlier when a solve exceeds
the memory budget of ``systems.limits`` or does not converge. Then the last estimated orbit is
returned with status ``TOLERANCE_NOT_MET`` (not converged: the accuracy asked for was not
reached) and ``settings["message"]`` says why.
"""
from __future__ import annotations

from dataclasses import replace
from typing import Callable

from systems.accuracy import not_estimated, relative_change
from systems.errors import InputError, check_finite
from systems.limits import MAX_HARMONICS, MAX_SAMPLES, check_hb_size
from systems.solution import PeriodicSolution, Status

# The error's assumed algebraic rate p in N: below the slowest measured on the paper's systems
# (omega: Jenkins N^-3.51, contact N^-4.43; Duffing converges exponentially;
# tests/convergence/test_hb_rates.py). At the ladder's doubling the factor is 1.13..1.14.
RATE = 3.0

# The ladder of harmonics="auto": doubling from the paper's N_h to the bound of --harmonics.
# Doubling, not finer steps: the errors of nearby N_h are alike, so their change understates them
# (Jenkins X1 = 0.2 m: 127 -> 191 changes by 5e-8 where 191 is 1.3e-7 off shooting).
LADDER = (15, 31, 63, 127, 255)
AUTO_START = LADDER[0]

# How fast the estimate of a switching law may fall per step, as a rate p in N^-p: above the
# fastest mean rates measured (omega: Jenkins N^-3.51, contact N^-4.43), so it binds only where
# one change collapses by coincidence (Jenkins X1 = 0.0927 m: 9.2e-7, then 2.1e-8 with N_h = 255
# 2.1e-8 off shooting, a fall of 44x; 2^5 = 32x allowed).
ENVELOPE_RATE = 5.0

# AFT samples of harmonics="auto" for a non-smooth law, as a multiple of the default: at the
# default the sampling error stays of the truncation error's size up to N = 127 (Jenkins, X1 =
# 0.5 m: hb at 127 harmonics is 9.8e-7 off shooting in zeta at 8192 samples, 3.5e-7 at 16384).
AUTO_SAMPLE_FACTOR = 2

# Tolerances of harmonics="auto": below 1e-10 the estimate is Newton's residual tolerance
# (HBOptions.tol = 1e-10, scaled), not truncation; above 0.1 it is not an estimate.
TOL_RANGE = (1e-10, 0.1)
# When none is given: the tightest the ladder reaches at every level of the paper's systems (at
# 1e-6 it stops short at 11 of 60 Jenkins levels between 0.040 and 0.174 m, whose changes from
# N_h = 127 to 255 are 5.5e-7..2.3e-6), ten times below a test's frequency resolution (~1e-4)
AUTO_TOL = 1e-5

Solve = Callable[[int, int, "PeriodicSolution | None"], PeriodicSolution]


def check_tol(name: str, tol) -> float:
    """The tolerance of ``harmonics="auto"``: a number in ``TOL_RANGE``."""
    t = check_finite(name, tol)
    lo, hi = TOL_RANGE
    if not lo <= t <= hi:
        raise InputError(f"{name} must be in [{lo:g}, {hi:g}] (relative, in omega and zeta), got {tol!r}")
    return t


def refinement(harmonics: int, n_samples: int) -> tuple[int, int]:
    """The refined discretization of an orbit at ``(N, S)``: ``(2 N + 1, 2 S)``."""
    return 2 * harmonics + 1, 2 * n_samples


def factor(harmonics: int, reference: int, rate: float = RATE) -> float:
    """``1 / (1 - (N / N_ref)^p)``: the error at ``N`` as a multiple of its change to ``N_ref``
    (for ``e(N) ~ C N^-p``; ``compare.tolerances.truncation_factor`` is this times its margin)."""
    return 1.0 / (1.0 - (harmonics / reference) ** rate)


def _too_large(n_dof: int, harmonics: int, n_samples: int) -> str:
    """Why hb cannot solve at ``(harmonics, n_samples)``, or ""."""
    if harmonics > MAX_HARMONICS:
        return f"{harmonics} harmonics exceed the bound {MAX_HARMONICS}"
    if n_samples > MAX_SAMPLES:
        return f"{n_samples} AFT samples exceed the bound {MAX_SAMPLES}"
    try:
        check_hb_size(n_dof, harmonics, n_samples)
    except InputError as exc:
        return str(exc)
    return ""


def _estimated(sol: PeriodicSolution, ref: PeriodicSolution, mass) -> PeriodicSolution:
    N, N1 = sol.harmonics, ref.harmonics
    f = factor(N, N1)
    est = relative_change(sol, ref, mass, f)
    how = (f"hb at N_h = {N1}, {ref.settings['n_samples']} samples, from this orbit: relative change "
           f"x {f:.4g} (= 1 / (1 - ({N}/{N1})^{RATE:g}))")
    return replace(sol, error_estimate=est, settings={**sol.settings, "error_estimate_method": how})


def _refine(solve: Solve, sol: PeriodicSolution, to: tuple[int, int] | None = None
            ) -> tuple[PeriodicSolution | None, str]:
    """``(sol's level solved at to = (N', S'), "")`` (default :func:`refinement`; at N' = N a
    resampling), or ``(None, why not)``."""
    N1, S1 = to or refinement(sol.harmonics, int(sol.settings["n_samples"]))
    what = (f"the resampling of N_h = {N1} to {S1} samples" if N1 == sol.harmonics
            else f"the refinement to N_h = {N1} at {S1} samples")
    why = _too_large(sol.n_dof, N1, S1)
    if why:
        return None, f"{what} is too large ({why})"
    ref = solve(N1, S1, sol)
    if not ref.converged:
        return None, (f"{what} did not converge ({ref.status.value}" + (f": {ref.reason}" if ref.reason else "") + ")")
    return ref, ""


def with_estimate(solve: Solve, sol: PeriodicSolution, mass) -> PeriodicSolution:
    """``sol`` with ``error_estimate`` (module docstring) when it converged, else as it is;
    ``solve(N, S, guess)`` solves the same level at ``N`` harmonics and ``S`` samples.
    ``mass`` (kg, (n_dof, n_dof)) weighs the damping ratio."""
    if not sol.converged:
        return sol
    ref, why = _refine(solve, sol)
    return _estimated(sol, ref, mass) if ref is not None else not_estimated(sol, why)


def solve_auto(solve: Solve, n_samples: int, tol: float, mass, resample: bool = True,
               switching: bool = True) -> PeriodicSolution:
    """The first refined orbit of the ladder whose estimate is at most ``tol`` in omega and zeta
    (module docstring); ``n_samples`` is the first step's, ``solve`` as for :func:`with_estimate`;
    ``resample``: also re-solve each step at the next step's samples (False where the AFT is
    exact, polynomial laws at their default samples); ``switching``: an element switches
    (contact, slider), so the estimate does not fall faster than ``ENVELOPE_RATE``."""
    sol = solve(AUTO_START, n_samples, None)
    steps, best, why = [], None, f"N_h = {LADDER[-1]} is its last step"
    for N1 in LADDER[1:]:
        if not sol.converged:
            break
        S1 = n_samples * (N1 + 1) // (AUTO_START + 1)
        ref, failed = _refine(solve, sol, (N1, S1))
        if ref is None:
            why = failed
            break
        N0, S0 = sol.harmonics, sol.settings["n_samples"]
        est, how = relative_change(sol, ref, mass), f"the relative change to this orbit from hb at N_h = {N0} ({S0} samples"
        if resample:
            again, failed = _refine(solve, sol, (sol.harmonics, S1))
            if again is None:
                why = failed
                break
            est = {k: max(v, relative_change(sol, again, mass)[k]) for k, v in est.items()}
            how += f", and re-solved at {S1}"
        how += ")"
        if switching and steps:
            f = (N0 / N1) ** ENVELOPE_RATE
            est = {k: max(v, f * steps[-1][k]) for k, v in est.items()}
            how += f", at least ({N0}/{N1})^{ENVELOPE_RATE:g} times the step before's"
        cand = replace(ref, error_estimate=est, settings={
            **ref.settings, "error_estimate_method": how + ": an upper estimate of its error where the error halves "
                                                           "per step"})
        steps.append({"harmonics": cand.harmonics, "n_samples": cand.settings["n_samples"], **est})
        if max(est.values()) <= tol:
            return _auto(cand, tol, steps, Status.CONVERGED, f"met at N_h = {cand.harmonics}")
        best, sol = cand, ref
    if best is None:   # the first orbit failed, or could not be refined
        if not sol.converged:
            return _auto(sol, tol, steps, sol.status, f"the solve at N_h = {sol.harmonics} did not converge")
        return _auto(not_estimated(sol, why), tol, steps, Status.TOLERANCE_NOT_MET, why)
    e = best.error_estimate
    return _auto(best, tol, steps, Status.TOLERANCE_NOT_MET,
                 f"the estimate at N_h = {best.harmonics} is {e['omega']:.3g} in omega, {e['zeta']:.3g} in "
                 f"zeta, above the tolerance {tol:g}; the ladder ends: {why}")


def _auto(sol: PeriodicSolution, tol: float, steps: list, status: Status, outcome: str) -> PeriodicSolution:
    settings = {**sol.settings, "harmonics_auto": {"tol": tol, "steps": steps, "outcome": outcome}}
    if status is Status.TOLERANCE_NOT_MET:
        settings["message"] = outcome
    return replace(sol, status=status, settings=settings)
