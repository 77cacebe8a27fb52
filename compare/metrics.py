"""Per-point metrics of a phase-resonant record, relative differences and pass/fail checks.

For one :class:`systems.PeriodicSolution` at the drive DOF ``d``:

- ``omega`` (rad/s), ``X1 = |X_1|`` (m), ``F1 = |F_1|`` (N);
- ``zeta_epmc``, ``zeta_modal``, ``zeta_frf``: Eqs. 9, 25, 28 (``compare.identifiers``);
- ``ratio_n = |X_n| / |X_1|`` for ``n = 0..N`` (``|X_0|`` is the magnitude of the plain mean,
  see ``systems.fourier``) and the force ratios ``|F_n| / |F_1|``;
- ``distortion = sqrt(sum_{n != 1} |X_n|^2) / |X_1|``, the size of what the first-order ansatz
  (Eq. 36) neglects.

A relative difference is ``|a - b| / |b|`` with ``b`` the reference.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems import PeriodicSolution, System

from .identifiers import identify

IDENTIFIERS = ("epmc", "modal", "frf")


def point_metrics(sol: PeriodicSolution, system: System) -> dict:
    """The scalar metrics above for one solution, plus ``ratios`` (N + 1,), ``force_ratios``
    (N + 1,) and ``force_phase`` (N + 1,): the lag of displacement harmonic n behind force
    harmonic n, rad (``pi/2`` at phase resonance of that harmonic; NaN where the force harmonic
    is zero)."""
    d = sol.drive_dof
    xa = np.hypot(sol.x_cos[:, d], sol.x_sin[:, d])
    fa = np.hypot(sol.f_cos[:, d], sol.f_sin[:, d])
    X1, F1 = xa[1], fa[1]
    z = identify(sol, system)
    lag = np.arctan2(sol.x_sin[:, d], sol.x_cos[:, d]) - np.arctan2(sol.f_sin[:, d], sol.f_cos[:, d])
    lag = np.mod(lag + np.pi, 2.0 * np.pi) - np.pi
    with np.errstate(invalid="ignore", divide="ignore"):
        lag = np.where(fa > 1e-12 * F1, lag, np.nan)
    rest = np.delete(xa, 1)
    return {
        "omega": sol.omega, "X1": X1, "F1": F1,
        **{f"zeta_{k}": float(v) for k, v in z.items()},
        "distortion": float(np.sqrt(np.sum(rest ** 2)) / X1),
        "phase_error": float(abs(sol.phase_lag - np.pi / 2.0)),
        "ratios": xa / X1, "force_ratios": fa / F1, "force_phase": lag,
    }


def relative(a, b) -> np.ndarray:
    """``|a - b| / |b|`` elementwise (b the reference)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return np.abs(a - b) / np.abs(b)


@dataclass(frozen=True, kw_only=True)
class Check:
    """One cross-check of one quantity over a case's points.

    Two points of the case are reported, because each point has its own tolerance:

    - the largest difference: ``value`` (relative), ``value_tolerance`` (the tolerance at that
      same point) and ``value_amplitude`` (its X1, m);
    - the worst margin ``margin = difference / tolerance`` (over 1 fails), with ``tolerance``
      (the tolerance at that point) and ``worst_amplitude`` (its X1, m).

    n_points : points compared.  rule : how the tolerance was derived.  passed : every point
    within its own tolerance.
    """

    system: str
    scenario: str
    kind: str
    quantity: str
    value: float
    value_tolerance: float
    value_amplitude: float
    tolerance: float
    margin: float
    worst_amplitude: float
    n_points: int
    rule: str

    @property
    def passed(self) -> bool:
        return bool(self.n_points > 0 and self.margin <= 1.0)


def make_check(*, system, scenario, kind, quantity, diffs, tolerances, amplitudes, rule) -> Check:
    """A :class:`Check` from per-point differences and per-point (or one scalar) tolerances.

    A NaN difference (a quantity a solver could not produce) fails the check: its margin is
    infinite; the largest difference is then over the points that have one (NaN if none).
    """
    diffs = np.asarray(diffs, dtype=float)
    tol = np.broadcast_to(np.asarray(tolerances, dtype=float), diffs.shape)
    amps = np.asarray(amplitudes, dtype=float)
    nan = float("nan")
    if diffs.size == 0:
        return Check(system=system, scenario=scenario, kind=kind, quantity=quantity,
                     value=nan, value_tolerance=nan, value_amplitude=nan, tolerance=nan,
                     margin=float("inf"), worst_amplitude=nan, n_points=0, rule=rule)
    finite = np.isfinite(diffs)
    ratio = np.where(finite, diffs / tol, np.inf)
    i = int(np.argmax(ratio))
    j = int(np.nanargmax(np.where(finite, diffs, -np.inf))) if finite.any() else None
    return Check(system=system, scenario=scenario, kind=kind, quantity=quantity,
                 value=float(diffs[j]) if j is not None else nan,
                 value_tolerance=float(tol[j]) if j is not None else nan,
                 value_amplitude=float(amps[j]) if j is not None else nan,
                 tolerance=float(tol[i]), margin=float(ratio[i]), worst_amplitude=float(amps[i]),
                 n_points=int(diffs.size), rule=rule)


@dataclass(frozen=True, kw_only=True)
class Estimate:
    """A measured error beside its independent estimate, reported, not checked: hb's truncation
    error at the report's N_h (``measured``: hb against shooting, relative) against what hb
    predicts of itself from the refined hb (``estimate``), at the point of the largest measured
    error (``amplitude``, X1 in m). ``ratio_range``: (min, max) of measured / estimate over the
    points whose estimate is above ``floor`` (below it both are at the solvers' accuracy and the
    ratio is noise; NaN when there is none). ``n_points``: points with both. ``rule``: how the
    estimate is formed."""

    system: str
    scenario: str
    quantity: str
    measured: float
    estimate: float
    amplitude: float
    ratio_range: tuple
    n_points: int
    floor: float
    rule: str


def make_estimate(*, system, scenario, quantity, measured, estimates, amplitudes, floor, rule) -> Estimate:
    m = np.asarray(measured, dtype=float)
    e = np.asarray(estimates, dtype=float)
    amps = np.asarray(amplitudes, dtype=float)
    ok = np.isfinite(m) & np.isfinite(e)
    nan = float("nan")
    if not ok.any():
        return Estimate(system=system, scenario=scenario, quantity=quantity, measured=nan, estimate=nan,
                        amplitude=nan, ratio_range=(nan, nan), n_points=0, floor=floor, rule=rule)
    j = int(np.argmax(np.where(ok, m, -np.inf)))
    big = ok & (e > floor)
    r = m[big] / e[big]
    return Estimate(system=system, scenario=scenario, quantity=quantity, measured=float(m[j]),
                    estimate=float(e[j]), amplitude=float(amps[j]),
                    ratio_range=(float(np.min(r)), float(np.max(r))) if r.size else (nan, nan),
                    n_points=int(ok.sum()), floor=floor, rule=rule)
