"""The paper's qualitative findings and the findings beyond it, checked on the computed data and
stated with the numbers.

Paper (Sections 5-6): the three identifiers coincide for the SDOF systems; damping rises with
amplitude for Duffing and Jenkins and falls for the contact gap; the baseline, MPPR and EC damping
ratios differ for Duffing and the contact gap and much less for Jenkins.

Beyond the paper: the Duffing phase-resonant force F1(X1) has a maximum (located by a parabola
through the three points of hb's curve around the largest F1, then by shooting at those
amplitudes; the two vertices must agree to 1e-4 relative, far below the parabola's own error);
the Jenkins phase-resonance curve turns back in X1 (its turning points along hb's curve, and
shooting started from each hb match at one amplitude converging to distinct orbits); how far the
first-order approximations drift, against the harmonic content and, for the contact gap, the
mean the paper's ansatz drops.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems import make_system

from . import analytic
from .cases import NotAvailable, _solve, load_solver
from .metrics import IDENTIFIERS, relative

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


def _scenario_spread(results, name):
    base = {round(r["amplitude"], 12): r["zeta_epmc"] for r in _rows(results, name, "baseline")}
    spread = {}
    for scenario in ("mppr", "ec"):
        d = [relative(r["zeta_epmc"], base[k]) for r in _rows(results, name, scenario)
             if (k := round(r["amplitude"], 12)) in base]
        if d:
            spread[scenario] = float(np.max(d))
    return spread


def scenario_sensitivity(results) -> Finding:
    spreads = {name: _scenario_spread(results, name) for name in SYSTEMS}
    if not all(spreads.values()):
        return _na("paper", "scenario sensitivity", "MPPR or baseline missing for a system")
    text = "; ".join(f"{n}: " + ", ".join(f"{s.upper()} {v:.2%}" for s, v in sp.items()) for n, sp in spreads.items())
    common = [s for s in ("mppr", "ec") if all(s in sp for sp in spreads.values())]
    ok = all(spreads["jenkins"][s] < min(spreads["duffing"][s], spreads["contact"][s]) for s in common)
    missing = "" if "ec" in common else " (EC not available: baseline against MPPR only)"
    return Finding(source="paper", holds=ok,
                   statement="The damping ratio depends on the scenario much less for Jenkins than for "
                             f"Duffing and the contact gap (largest relative difference from baseline "
                             f"over the common amplitudes: {text}){missing}.")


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
    try:
        shoot = load_solver("shooting", solvers)
        system = make_system("duffing")
        Fs = []
        for k in range(i - 1, i + 2):
            sol, _ = _solve(shoot, system, amplitude=float(X[k]), harmonics=15, guess=br[k])
            Fs.append(sol.force_amplitude if sol is not None and sol.converged else np.nan)
        if np.all(np.isfinite(Fs)):
            sxm, sfm = _parabola_max(xs, np.array(Fs))
            text += f"; shooting F1 = {sfm:.6g} N at X1 = {sxm:.4g} m."
            return Finding(source="beyond the paper", holds=bool(abs(sxm - xm) < 1e-4 * xm), statement=text)
        text += "; shooting did not converge at the bracketing points."
        return Finding(source="beyond the paper", holds=False, statement=text)
    except NotAvailable as exc:
        return Finding(source="beyond the paper", holds=None, statement=text + f"; shooting not available ({exc}).")


def jenkins_branches(results, solvers=None) -> Finding:
    cs = results.get(("jenkins", "baseline"))
    if cs is None or cs.hb.branch is None or len(cs.hb.branch) < 3:
        return _na("beyond the paper", "Jenkins branch structure", "no hb curve")
    br = cs.hb.branch
    A, w = br.amplitude, br.omega
    turns = np.where(np.diff(np.sign(np.diff(A))) != 0)[0] + 1
    where = ", ".join(f"X1 = {A[i]:.4g} m at omega = {w[i]:.4g} rad/s" for i in turns)
    text = (f"The Jenkins phase-resonance curve (hb, {len(br)} points, omega {w[0]:.4g} -> {w[-1]:.4g} rad/s) "
            f"turns back in X1 {len(turns)} times ({where or 'never'}); it stopped: {br.message}")
    multi = {}
    for p in cs.hb.points:
        if p.ok:
            multi.setdefault(round(p.amplitude, 12), []).append(p)
    multi = {k: v for k, v in multi.items() if len(v) > 1}
    if not multi:
        return Finding(source="beyond the paper", holds=len(turns) == 0, statement=text + ".")
    X = max(multi, key=lambda k: len(multi[k]))
    hb_w = sorted(p.solution.omega for p in multi[X])
    text += f". At X1 = {X:.4g} m hb finds {len(hb_w)} orbits (omega = " + ", ".join(f"{v:.6g}" for v in hb_w) + ")"
    try:
        shoot = load_solver("shooting", solvers)
        system = make_system("jenkins")
        sw = []
        for p in multi[X]:
            sol, _ = _solve(shoot, system, amplitude=X, harmonics=15, guess=p.solution)
            sw.append(sol.omega if sol is not None and sol.converged else np.nan)
        sw = sorted(sw)
        text += "; shooting from each: omega = " + ", ".join(f"{v:.6g}" for v in sw) + "."
        distinct = np.all(np.isfinite(sw)) and np.min(np.diff(sw)) > 1e-6
        agree = np.all(np.isfinite(sw)) and np.max(relative(sw, hb_w)) < 1e-2
        return Finding(source="beyond the paper", holds=bool(distinct and agree), statement=text)
    except NotAvailable as exc:
        return Finding(source="beyond the paper", holds=None, statement=text + f"; shooting not available ({exc}).")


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


def all_findings(results, solvers=None) -> list[Finding]:
    """Every finding above, in order (paper first)."""
    return [identifiers_identical(results), damping_trends(results), scenario_sensitivity(results),
            duffing_force_maximum(results, solvers), jenkins_branches(results, solvers),
            *first_order_drift(results)]
