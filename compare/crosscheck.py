"""Cross-checks of one system and scenario: solver against solver, identifier against
identifier, solver against the analytic approximations (paper Sections 3.4, 5, 6.1).

Checks (each a :class:`compare.metrics.Check`, tolerances from :mod:`compare.tolerances`):

- ``shooting-refined-hb``: omega, zeta (EPMC, Eq. 9) and F1 of shooting against the refined
  hb (63 harmonics, 4x the AFT samples) at matched points, within the refined hb's own error
  estimate (``compare.tolerances``: its truncation error from hb at the report's N_h against
  the refined hb, its AFT sampling error as measured) and the solvers' floor. Beside it, not a
  check: hb at the report's N_h against shooting, its truncation error, with hb's own estimate
  of it (:class:`compare.metrics.Estimate`, ``CaseSet.estimates``).
- ``pll-shooting``: omega, X1 and zeta of each settled PLL level against shooting solved at the
  PLL's force level (baseline).
- ``identifiers``: modal power (Eq. 25) and FRF (Eq. 28) against EPMC (Eq. 9) on every hb and
  shooting point (identical for an SDOF, Section 3.4).
- ``first-order``: Eqs. 42-54 against hb where the response is nearly single-harmonic
  (distortion below ``LOW_DISTORTION``): the approximation neglects exactly the harmonics, so
  its relative error in omega and zeta is bounded by the distortion (the nonlinear share of the
  restoring force is below one there).
- ``second-order`` (Duffing): Eqs. 57-60 against hb; one more harmonic in the ansatz gains one
  factor of the distortion, so its error must stay below ``distortion * first-order error``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from systems import make_system
from systems.scenarios import resonant_set

from . import analytic
from .cases import CaseResult, amplitude_grid, run_following, run_hb, run_shooting, subset
from .metrics import Check, make_check, make_estimate, point_metrics, relative
from .pll import run_pll
from .solvers import solver
from .tolerances import (DEFAULT_RATE, MIDDLE_HARMONICS, PLL_OMEGA, PLL_X1, PLL_ZETA, REFERENCE_HARMONICS, SAMPLE_REFINEMENT,
                         REFERENCE_SAMPLING, SOLVER_FLOOR, TRUNCATION_MARGIN, identifier_tolerance,
                         reference_factor, truncation_factor)

# Distortion (neglected-harmonic content) below which the first-order bound is checked.
LOW_DISTORTION = 1e-2


@dataclass(frozen=True, kw_only=True)
class Plan:
    """Sizes of a run: grid points per solver, harmonics, the convergence study's N_h list.

    ``ec_shooting_points`` is smaller than ``shooting_points`` because a shooting orbit with the
    shaker in the loop costs ~1 s (its electrical and stinger modes need ~2e4 explicit steps per
    period), against ~5 ms without it.
    """

    hb_points: int = 20
    shooting_points: int = 7
    ec_shooting_points: int = 3
    pll_levels: int = 4
    harmonics: int = 15
    convergence_harmonics: tuple = (1, 3, 5, 7, 9, 11, 15, 21, 31)


FULL = Plan()
QUICK = Plan(hb_points=8, shooting_points=3, ec_shooting_points=2, pll_levels=2,
             convergence_harmonics=(1, 3, 7, 15, 31))


@dataclass(frozen=True, kw_only=True)
class CaseSet:
    """Everything computed for one system and scenario, and the checks on it."""

    system: str
    scenario: str
    hb: CaseResult
    shooting: CaseResult
    hb_ref: CaseResult
    hb_mid: CaseResult | None = None  # hb at MIDDLE_HARMONICS: the refined hb's last refinement step
    pll: CaseResult | None = None
    pll_ref: CaseResult | None = None
    checks: tuple = ()
    estimates: tuple = ()  # compare.metrics.Estimate: hb's truncation error, measured and estimated
    notes: tuple = ()
    metrics: dict = field(default_factory=dict)

    def metrics_of(self, which: str) -> list[dict]:
        return self.metrics.get(which, [])


def run_caseset(system_name: str, scenario: str, plan: Plan = FULL, *, solvers=None, progress=None,
                rate: float | None = None, curves=()) -> CaseSet:
    """Solve one system and scenario with every solver of the registry ``solvers`` (default
    :data:`compare.solvers.REGISTRY`) and check the results.

    rate : measured hb convergence rate for this system (sets the truncation factor).
    curves : shooting's own Branches of this case (``compare.cases.run_curves``), extra guesses
    where hb's orbit does not lead shooting to the matched orbit.
    """
    grid = amplitude_grid(system_name, plan.hb_points)
    hb = run_hb(system_name, scenario, grid, harmonics=plan.harmonics, solvers=solvers, progress=progress)
    pts = subset(hb.points, plan.ec_shooting_points if scenario == "ec" else plan.shooting_points)
    follow = dict(solvers=solvers, progress=progress, system_name=system_name, scenario=scenario)
    # the reference keeps the compared problem's forced harmonics (MPPR forces 1..N_h only)
    hb_ref = _reference(system_name, scenario, pts, plan.harmonics, follow)
    hb_mid = _reference(system_name, scenario, pts, plan.harmonics, follow, reference=MIDDLE_HARMONICS)
    shooting = run_shooting(pts, hb_ref.points if hb_ref.available else (), harmonics=plan.harmonics,
                            curves=tuple(curves), **follow)
    pll = pll_ref = None
    if solver("pll", solvers).supports(scenario, "force"):  # checked at hb's force levels
        pll, pll_ref = run_pll(system_name, scenario, hb.points, levels=plan.pll_levels,
                               harmonics=plan.harmonics, solvers=solvers, progress=progress)
    cs = CaseSet(system=system_name, scenario=scenario, hb=hb, shooting=shooting, hb_ref=hb_ref,
                 hb_mid=hb_mid, pll=pll, pll_ref=pll_ref)
    return evaluate(cs, rate=rate, harmonics=plan.harmonics)


def _reference(system_name: str, scenario: str, pts, harmonics: int, follow: dict,
               reference: int = REFERENCE_HARMONICS) -> CaseResult:
    """hb's own accuracy reference at the points ``pts``: ``reference`` harmonics, the
    compared problem's forced harmonics (MPPR forces 1..N_h only) and, for a non-smooth law,
    SAMPLE_REFINEMENT x the default AFT samples (a cubic law is sampled alias-free already)."""
    from hb import HBOptions
    from hb.basis import default_samples

    system = make_system(system_name)
    options, label = None, ""
    if not _smooth(system):
        samples = SAMPLE_REFINEMENT * default_samples(reference, smooth=False)
        options, label = HBOptions(n_samples=samples), f", S={samples}"
    return run_following("hb", pts, harmonics=reference, options=options, label=label,
                         resonant=resonant_set(system, scenario, harmonics), **follow)


def _smooth(system) -> bool:
    """Every element a polynomial law (the element kit's ``smooth``): sampled alias-free."""
    return all(e.smooth == "polynomial" for e in system.elements)


def _metrics(res: CaseResult | None, system) -> list[dict]:
    if res is None or not res.available:
        return []
    out = []
    for p in res.points:
        if p.ok:
            out.append({"amplitude": p.amplitude, "match": p.match, **point_metrics(p.solution, system)})
    return out


def _by_key(rows):
    return {(round(r["amplitude"], 12), r["match"]): r for r in rows}


def evaluate(cs: CaseSet, *, rate=None, harmonics=15) -> CaseSet:
    """Fill in ``metrics``, ``checks``, ``estimates`` and ``notes`` of a CaseSet from its solver results."""
    system = make_system(cs.system)
    m = {k: _metrics(getattr(cs, k), system) for k in ("hb", "shooting", "hb_ref", "hb_mid", "pll", "pll_ref")}
    checks, notes = [], []
    kw = dict(system=cs.system, scenario=cs.scenario)
    for res in (cs.hb, cs.shooting, cs.pll):
        if res is not None and not res.available:
            notes.append(f"{res.solver} {cs.system}/{cs.scenario}: not available ({res.message})")
        elif res is not None:
            for p in res.failures:
                where = f"X1 = {p.amplitude:.4g} m " if np.isfinite(p.amplitude) else ""
                notes.append(f"{res.solver} {cs.system}/{cs.scenario}: {where}failed ({p.message})")

    # shooting against the refined hb at the matched points (a check), and hb at N_h against
    # shooting (a measurement of hb's truncation error, beside hb's own estimate of it)
    estimates = []
    if m["hb"] and cs.shooting.available:
        hb, ref, shot = _by_key(m["hb"]), _by_key(m["hb_ref"]), _by_key(m["shooting"])
        keys = [k for k in shot if k in hb]
        # a shooting point that did not converge counts as a failed comparison
        failed = [(round(p.amplitude, 12), p.match) for p in cs.shooting.points if not p.ok]
        amps = [k[0] for k in keys + failed]
        mid = _by_key(m["hb_mid"])
        rt, rm = reference_factor(rate, harmonics), reference_factor(rate, MIDDLE_HARMONICS)
        sampling = 0.0 if _smooth(system) else REFERENCE_SAMPLING  # the reference's own AFT error
        tf = truncation_factor(rate, harmonics) / TRUNCATION_MARGIN

        def to_ref(rows, q):
            """Relative difference of ``rows`` from the refined hb per point; NaN where missing."""
            return np.array([relative(rows[k][q], ref[k][q]) if k in rows and k in ref else np.nan
                             for k in keys + failed])

        for q, label in (("omega", "omega"), ("zeta_epmc", "zeta"), ("F1", "F1")):
            # the refined hb's truncation error, estimated from both of its refinement steps (its
            # convergence oscillates on the non-smooth curves: either step alone can be small by chance)
            d, dm = to_ref(hb, q), to_ref(mid, q)
            allowance = np.fmax(rt * d, rm * dm)
            diffs = [relative(shot[k][q], ref[k][q]) if k in ref else np.nan for k in keys] + [np.nan] * len(failed)
            rule = (f"max({SOLVER_FLOOR:g}, max({rt:.3g} x |hb(N_h={harmonics}) - hb_ref|, {rm:.3g} x "
                    f"|hb(N_h={MIDDLE_HARMONICS}) - hb_ref|)" + (f" + {sampling:g})" if sampling else ")")
                    + f", hb_ref = hb(N_h={REFERENCE_HARMONICS}, {SAMPLE_REFINEMENT}x S)")
            checks.append(make_check(**kw, kind="shooting-refined-hb", quantity=label, diffs=diffs,
                                     tolerances=np.maximum(SOLVER_FLOOR, np.nan_to_num(allowance, nan=0.0) + sampling),
                                     amplitudes=amps, rule=rule))
            measured = [relative(hb[k][q], shot[k][q]) for k in keys]
            estimates.append(make_estimate(**kw, quantity=label, measured=measured, estimates=tf * d[:len(keys)],
                                           amplitudes=amps[:len(keys)], floor=SOLVER_FLOOR,
                                           rule=f"{tf:.4g} x |hb(N_h={harmonics}) - hb(N_h={REFERENCE_HARMONICS}, "
                                                f"{SAMPLE_REFINEMENT}x S)| (rate {_rate_text(rate)})"))

    # identifiers against each other
    for which in ("hb", "shooting"):
        rows = m[which]
        if not rows:
            continue
        tol = np.array([identifier_tolerance(r["phase_error"]) for r in rows])
        amps = [r["amplitude"] for r in rows]
        for other in ("modal", "frf"):
            diffs = [relative(r[f"zeta_{other}"], r["zeta_epmc"]) for r in rows]
            checks.append(make_check(**kw, kind=f"identifiers ({which})", quantity=f"zeta {other} vs epmc",
                                     diffs=diffs, tolerances=tol, amplitudes=amps,
                                     rule="1e-12 + (phase error)^2"))

    # PLL against shooting at the PLL's force levels
    if cs.pll is not None and cs.pll.available and m["pll"] and m["pll_ref"]:
        pl, ref = m["pll"], _by_key(m["pll_ref"])
        sh = [ref.get((round(r["amplitude"], 12), 0)) for r in pl]
        amps = [r["X1"] for r in pl]
        for q, label, tol in (("omega", "omega", PLL_OMEGA), ("X1", "X1", PLL_X1), ("zeta_epmc", "zeta", PLL_ZETA)):
            # levels that did not settle are in the notes (the PLL's own verdict); the check
            # compares what settled, and fails when nothing did
            diffs = [relative(a[q], b[q]) if b is not None else np.nan for a, b in zip(pl, sh)]
            checks.append(make_check(**kw, kind="pll-shooting", quantity=label, diffs=diffs,
                                     tolerances=tol, amplitudes=amps, rule="promised by the PLL issue"))

    if cs.scenario == "baseline" and m["hb"]:
        checks += _analytic_checks(cs.system, system, m["hb"], kw)
    return CaseSet(**{**cs.__dict__, "checks": tuple(checks), "estimates": tuple(estimates), "notes": tuple(notes),
                      "metrics": m})


def _rate_text(rate) -> str:
    return f"{rate:.3g}" if rate is not None and np.isfinite(rate) else f"none measured, {DEFAULT_RATE:g} assumed"


def _analytic_checks(name, system, rows, kw) -> list[Check]:
    X = np.array([r["amplitude"] for r in rows])
    omega = np.array([r["omega"] for r in rows])
    zeta = np.array([r["zeta_epmc"] for r in rows])
    dist = np.array([r["distortion"] for r in rows])
    fo = analytic.first_order(system, X)
    e1w, e1z = relative(fo.omega, omega), relative(fo.zeta, zeta)
    out = []
    low = dist < LOW_DISTORTION
    for q, e in (("omega", e1w), ("zeta", e1z)):
        out.append(make_check(**kw, kind="first-order", quantity=f"{q} (distortion < {LOW_DISTORTION:g})",
                              diffs=e[low], tolerances=dist[low] + SOLVER_FLOOR, amplitudes=X[low],
                              rule="error <= distortion + 1e-8"))
    if name == "duffing":
        so = analytic.duffing_second_order(system, X, resonant=(1,))
        e2 = relative(so.omega, omega)
        out.append(make_check(**kw, kind="second-order", quantity="omega (Eqs. 57-60)", diffs=e2,
                              tolerances=dist * e1w + SOLVER_FLOOR, amplitudes=X,
                              rule="error <= distortion x first-order error + 1e-8"))
    return out
