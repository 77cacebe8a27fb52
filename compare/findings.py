"""The paper's qualitative findings and the findings beyond it, checked on the computed data and
stated with the numbers.

Paper (Sections 5-6): the three identifiers coincide for the SDOF systems; damping rises with
amplitude for Duffing and Jenkins and falls for the contact gap; the baseline, MPPR and EC damping
ratios differ for Duffing and the contact gap and much less for Jenkins.

Beyond the paper: the Duffing phase-resonant force F1(X1) has a maximum (located by a parabola
through the three points of hb's curve around the largest F1, then by shooting at those
amplitudes; the two vertices must agree to 1e-4 relative, far below the parabola's own error);
the Jenkins phase-resonance curve winds and splits into a branch from the stuck state and a
large-slip branch that join at one orbit (turning points in X1 from hb and shooting, from
``compare.cases.run_curves``); how far the
first-order approximations drift, against the harmonic content and, for the contact gap, the
mean the paper's ansatz drops.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems import make_system

from . import analytic
from .cases import _solve
from .metrics import IDENTIFIERS, relative
from .solvers import ORBIT_ONLY, load

SYSTEMS = ("duffing", "contact", "jenkins")


@dataclass(frozen=True, kw_only=True)
class Finding:
    """source : "paper" or "beyond the paper".  holds : True, False, or None (not available)."""

    source: str
    statement: str
    holds: bool | None


def _rows(results, name, scenario, which="hb", match0=True):
    cs = results.get((name, scenario))
    rows = cs.metrics_of(which) if cs else []
    return [r for r in rows if r["match"] == 0] if match0 else rows


def _na(source, what, why):
    return Finding(source=source, statement=f"{what}: not available ({why})", holds=None)


def identifiers_identical(results) -> Finding:
    worst = {}
    for name in SYSTEMS:
        for scenario in ("baseline", "mppr", "ec"):
            for which in ("hb", "shooting"):
                for r in _rows(results, name, scenario, which, match0=False):
                    d = max(relative(r[f"zeta_{k}"], r["zeta_epmc"]) for k in IDENTIFIERS)
                    worst[name] = max(worst.get(name, 0.0), float(d))
    if not worst:
        return _na("paper", "identical identifiers", "no solutions")
    text = ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
    ok = all(v < 1e-8 for v in worst.values())
    return Finding(source="paper", holds=ok,
                   statement=f"EPMC, modal power and FRF damping ratios coincide for the SDOF systems "
                             f"(largest relative difference over all points: {text}).")


def damping_trends(results) -> Finding:
    want = {"duffing": "rises", "contact": "falls", "jenkins": "rises"}
    parts, ok = [], True
    for name, trend in want.items():
        rows = _rows(results, name, "baseline")
        if len(rows) < 2:
            return _na("paper", "damping trends", f"{name} baseline not solved")
        lin = make_system(name).linear_modes().zeta[0]
        z = np.array([r["zeta_epmc"] for r in rows])
        end = z[-1]
        holds = end > lin if trend == "rises" else end < lin
        ok &= bool(holds)
        parts.append(f"{name} {lin:.4g} -> {end:.4g} at X1 = {rows[-1]['amplitude']:.3g} m "
                     f"({'rises' if end > lin else 'falls'})")
    return Finding(source="paper", holds=ok,
                   statement="Damping rises with amplitude for Duffing and Jenkins and falls for the "
                             "contact gap (linear value -> top of the range, hb): " + "; ".join(parts) + ".")


# Jenkins fundamental amplitude (m) above which the baseline phase-resonance curve is a single
# monotone branch (the large-slip branch; below it, down to slip onset F_s / k_T = 3.96 mm, the
# curve winds through superharmonic resonances, docs/findings.md). The paper's scenario claim is
# checked there; the winding range is reported beside it.
JENKINS_LARGE_SLIP = 0.2


def _scenario_spread(results, name, lo=0.0, hi=np.inf):
    """Largest relative zeta difference from baseline per scenario over ``lo <= X1 < hi`` (m),
    and the amplitude where it occurs: ``{scenario: (spread, X1)}``."""
    base = {round(r["amplitude"], 12): r["zeta_epmc"] for r in _rows(results, name, "baseline")}
    spread = {}
    for scenario in ("mppr", "ec"):
        d = [(relative(r["zeta_epmc"], base[k]), r["amplitude"]) for r in _rows(results, name, scenario)
             if (k := round(r["amplitude"], 12)) in base and lo <= r["amplitude"] < hi]
        if d:
            v, X = max(d)
            spread[scenario] = (float(v), float(X))
    return spread


def _spread_text(sp):
    return ", ".join(f"{s.upper()} {v:.2%} (at X1 = {X:.3g} m)" for s, (v, X) in sp.items())


def scenario_sensitivity(results) -> Finding:
    """The paper's claim for Jenkins concerns its large-slip regime, where the baseline curve is
    one monotone branch; below ``JENKINS_LARGE_SLIP`` the baseline curve winds (superharmonic
    resonances MPPR suppresses), so there the scenarios differ by design. Both are stated."""
    spreads = {name: _scenario_spread(results, name) for name in ("duffing", "contact")}
    spreads["jenkins"] = _scenario_spread(results, "jenkins", lo=JENKINS_LARGE_SLIP)
    winding = _scenario_spread(results, "jenkins", hi=JENKINS_LARGE_SLIP)
    if not all(spreads.values()):
        return _na("paper", "scenario sensitivity", "MPPR or baseline missing for a system "
                   f"(Jenkins: at X1 >= {JENKINS_LARGE_SLIP:g} m)")
    common = [s for s in ("mppr", "ec") if all(s in sp for sp in spreads.values())]
    ok = all(spreads["jenkins"][s][0] < min(spreads["duffing"][s][0], spreads["contact"][s][0]) for s in common)
    missing = "" if "ec" in common else " EC not available: baseline against MPPR only."
    text = (f"duffing: {_spread_text(spreads['duffing'])}; contact: {_spread_text(spreads['contact'])}; "
            f"jenkins at large slip (X1 >= {JENKINS_LARGE_SLIP:g} m): {_spread_text(spreads['jenkins'])}")
    where = (f" It does not hold below {JENKINS_LARGE_SLIP:g} m, where the baseline Jenkins curve winds "
             f"through superharmonic resonances that MPPR suppresses: {_spread_text(winding)}."
             if winding else "")
    return Finding(source="paper", holds=ok,
                   statement="The damping ratio depends on the scenario much less for Jenkins (large-slip "
                             f"regime) than for Duffing and the contact gap (largest relative difference "
                             f"from baseline: {text}).{where}{missing}")


def _parabola_max(x, y):
    a, b, c = np.polyfit(x, y, 2)
    xm = -b / (2 * a)
    return float(xm), float(np.polyval([a, b, c], xm))


def duffing_force_maximum(results, solvers=None) -> Finding:
    cs = results.get(("duffing", "baseline"))
    br = cs.hb.branch if cs is not None else None
    if br is None or len(br) < 3:
        return _na("beyond the paper", "Duffing force maximum", "no hb curve for Duffing baseline")
    F, X = br.force_amplitude, br.amplitude
    i = int(np.argmax(F))
    if i in (0, len(F) - 1):
        return Finding(source="beyond the paper", holds=False,
                       statement=f"Duffing F1(X1) has no interior maximum on hb's curve (largest at X1 = {X[i]:.3g} m).")
    xs = X[i - 1:i + 2]
    xm, fm = _parabola_max(xs, F[i - 1:i + 2])
    fo = analytic.first_order(make_system("duffing"), np.linspace(X[0], X[-1], 2001))
    j = int(np.nanargmax(fo.force))
    text = (f"The Duffing phase-resonant fundamental force has a maximum: hb F1 = {fm:.6g} N at X1 = {xm:.4g} m "
            f"(first order: {fo.force[j]:.4g} N at {fo.X[j]:.4g} m)")
    shoot = load("shooting", solvers)
    system = make_system("duffing")
    Fs = []
    for k in range(i - 1, i + 2):
        sol, _ = _solve(shoot, system, amplitude=float(X[k]), harmonics=15, guess=br[k], **ORBIT_ONLY["shooting"])
        Fs.append(sol.force_amplitude if sol is not None and sol.converged else np.nan)
    if np.all(np.isfinite(Fs)):
        sxm, sfm = _parabola_max(xs, np.array(Fs))
        text += f"; shooting F1 = {sfm:.6g} N at X1 = {sxm:.4g} m."
        return Finding(source="beyond the paper", holds=bool(abs(sxm - xm) < 1e-4 * xm), statement=text)
    text += "; shooting did not converge at the bracketing points."
    return Finding(source="beyond the paper", holds=False, statement=text)


# A shooting turning point in X1 confirms hb's when both lie within this relative distance in X1
# and omega: the turning point's tip is resolved only to the continuation steps (~1e-2 in omega).
FOLD_MATCH = 2e-2


def jenkins_branches(results, curves=None) -> Finding:
    """The organization of the Jenkins baseline curve (``compare.cases.run_curves``): turning
    points in X1 from both solvers, the junction of the branch from the stuck state with the
    large-slip branch, and the multiple orbits at one amplitude on the report's grid. Holds when
    the branches join and every shooting turning point matches one of hb's."""
    if curves is None or "stuck" not in curves.hb:
        return _na("beyond the paper", "Jenkins branch structure", "no curves computed")
    hbf = curves.folds.get(("hb", "stuck"), []) + curves.folds.get(("hb", "large_down"), [])
    shf = curves.folds.get(("shooting", "stuck"), []) + curves.folds.get(("shooting", "large_down"), [])

    def fmt(pts):
        return ", ".join(f"({X:.4g} m, {w:.4g} rad/s)" for X, w in pts) or "none"

    N = curves.hb["stuck"][0].harmonics
    text = (f"The Jenkins baseline phase-resonance curve is one connected curve that winds: hb (N_h = {N}) "
            f"from the stuck state turns back in X1 at {fmt(curves.folds.get(('hb', 'stuck'), []))}; "
            f"its large-slip branch (from the first-order orbit at 0.35 m; monotone up to 0.5 m) turns at "
            f"{fmt(curves.folds.get(('hb', 'large_down'), []))}")
    if curves.junction is not None:
        X, w, F = curves.junction
        text += (f"; both branches end at the same orbit, X1 = {X:.5g} m, omega = {w:.5g} rad/s, "
                 f"F1 = {F:.5g} N (where an interior stick interval shrinks to nothing)")
    else:
        text += "; the two branches do not meet"
    confirmed = bool(shf) and all(any(abs(Xs - Xh) <= FOLD_MATCH * Xh and abs(ws - wh) <= FOLD_MATCH * wh
                                      for Xh, wh in hbf) for Xs, ws in shf)
    text += (f". Shooting's continuation passes the turning points {fmt(shf)} "
             f"({'each matching one of hb' if confirmed else 'not all matching hb'}'s within "
             f"{FOLD_MATCH:.0%}) and stops at grazing points: "
             + "; ".join(f"{n}: {curves.messages.get(('shooting', n), '')}" for n in curves.shooting))
    cs = results.get(("jenkins", "baseline"))
    if cs is not None:
        multi = {}
        for p in cs.hb.points:
            if p.ok:
                multi.setdefault(round(p.amplitude, 12), []).append(p.solution.omega)
        if multi:
            X = max(multi, key=lambda k: len(multi[k]))
            if len(multi[X]) > 1:
                text += (f". At X1 = {X:.4g} m the report's grid finds {len(multi[X])} orbits (omega = "
                         + ", ".join(f"{v:.6g}" for v in sorted(multi[X])) + ")")
    return Finding(source="beyond the paper", holds=bool(curves.junction is not None and confirmed),
                   statement=text + ".")


def first_order_drift(results) -> list[Finding]:
    out = []
    for name in SYSTEMS:
        rows = _rows(results, name, "baseline")
        if not rows:
            out.append(_na("beyond the paper", f"{name} first-order drift", "no hb solutions"))
            continue
        system = make_system(name)
        X = np.array([r["amplitude"] for r in rows])
        w = np.array([r["omega"] for r in rows])
        z = np.array([r["zeta_epmc"] for r in rows])
        d = np.array([r["distortion"] for r in rows])
        mean = np.array([r["ratios"][0] for r in rows])
        fo = analytic.first_order(system, X)
        ew, ez = relative(fo.omega, w), relative(fo.zeta, z)
        k = int(np.nanargmax(ew))
        text = (f"{name}: the first order (paper Sec. 5) drifts up to {ew[k]:.2%} in omega and "
                f"{np.nanmax(ez):.2%} in zeta (at X1 = {X[k]:.3g} m, where the harmonics hb keeps add up to "
                f"{d[k]:.2%} of X1")
        if name == "contact":
            fm = analytic.contact_first_order_with_mean(system, X)
            em = relative(fm.omega, w)
            text += (f", of which the mean is {mean[k]:.2%}); balancing the mean too cuts the omega error "
                     f"at the top of the range from {ew[-1]:.2%} to {em[-1]:.2%}.")
            holds = bool(em[-1] < ew[-1])
        elif name == "duffing":
            so = analytic.duffing_second_order(system, X, resonant=(1,))
            e2 = relative(so.omega, w)
            text += f"); the second order (Eqs. 57-60, third harmonic) cuts it to {np.nanmax(e2):.2e}."
            holds = bool(np.nanmax(e2) < np.nanmax(ew))
        else:
            text += ")."
            holds = bool(ew[k] <= max(d[k], 1e-8) * 10)
        out.append(Finding(source="beyond the paper", holds=holds, statement=text))
    return out


def all_findings(results, solvers=None, curves=None) -> list[Finding]:
    """Every finding above, in order (paper first)."""
    return [identifiers_identical(results), damping_trends(results), scenario_sensitivity(results),
            duffing_force_maximum(results, solvers), jenkins_branches(results, curves),
            *first_order_drift(results)]
