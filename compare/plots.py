"""The report's figures: the paper's Figs. 2, 3, 5-9, 11-15 from hb, with shooting and the PLL
on top, and three new ones (solver disagreement, convergence in N_h, a PLL time history).

Conventions: hb is a line (its continuation curve, or its grid points), shooting open circles,
the PLL squares; one color per scenario in the scenario comparisons (Figs. 11-14). Figures are
built on ``matplotlib.figure.Figure`` directly (no pyplot state), so the Agg canvas is used
whatever the backend setting. Each function returns ``(figure, caption)``.
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from systems import make_system

from . import analytic
from .metrics import point_metrics

SOLVER_STYLE = {
    "hb": dict(color="C0", lw=1.6),
    "shooting": dict(color="C1", marker="o", mfc="none", ls="none", ms=6, mew=1.4),
    "pll": dict(color="C2", marker="s", mfc="none", ls="none", ms=7, mew=1.4),
}
SCENARIO_COLOR = {"baseline": "k", "mppr": "C3", "ec": "C4"}
SCENARIO_LABEL = {"baseline": "baseline", "mppr": "MPPR", "ec": "EC"}
SYSTEM_LABEL = {"duffing": "Duffing oscillator", "contact": "contact-gap oscillator",
                "jenkins": "Jenkins oscillator"}
LOG_X = {"duffing": False, "contact": True, "jenkins": True}  # the paper's Figs. 6-9 axes


def _curve(cs):
    """Metrics along hb's curve (continuation points, else grid points), in branch order."""
    if cs is None or not cs.hb.available:
        return []
    system = make_system(cs.system)
    if cs.hb.branch is not None and len(cs.hb.branch) > 1:
        return [point_metrics(s, system) for s in cs.hb.branch if s.converged]
    return cs.metrics_of("hb")


def _arr(rows, key):
    return np.array([r[key] for r in rows], dtype=float)


def _missing(ax, text):
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=9, wrap=True)


def _why(cs, solver="hb"):
    if cs is None:
        return "not run"
    res = getattr(cs, solver)
    return f"{solver} not available:\n{res.message}" if res is not None and not res.available else "no data"


# Harmonic magnitudes below this fraction of the largest fundamental are numerical noise (the
# stuck Jenkins and open-gap orbits are exactly linear): the axis stops there.
HARMONIC_FLOOR = 1e-8


def fig_harmonics(results, system_name, number):
    """Figs. 2, 3, 5: displacement harmonic magnitudes against frequency (baseline)."""
    cs = results.get((system_name, "baseline"))
    fig = Figure(figsize=(7, 4.5))
    ax = fig.add_subplot()
    rows = _curve(cs)
    if rows:
        w = _arr(rows, "omega")
        ratios = np.array([r["ratios"] * r["X1"] for r in rows])
        floor = HARMONIC_FLOOR * np.nanmax(ratios[:, 1])
        shown = [n for n in range(ratios.shape[1]) if np.nanmax(ratios[:, n]) > floor][:9]
        colors = dict(zip(shown, _harmonic_colors(len(shown))))
        for n in shown:
            ax.semilogy(w, np.where(ratios[:, n] > floor, ratios[:, n], np.nan), lw=1.3, color=colors[n],
                        label=("mean $|X_0|$" if n == 0 else f"n = {n}"))
        sh = cs.metrics_of("shooting")
        if sh:
            ws = _arr(sh, "omega")
            for n in shown:
                ax.semilogy(ws, [r["ratios"][n] * r["X1"] for r in sh], ls="none", marker="o", mfc="none",
                            color=colors[n], ms=5)
            ax.plot([], [], "ko", mfc="none", label="shooting")
        ax.set_ylim(bottom=floor)
        ax.legend(fontsize=7, ncol=2)
    else:
        _missing(ax, _why(cs))
    ax.set_xlabel("fundamental frequency $\\omega$ [rad/s]")
    ax.set_ylabel("$|X_n|$ [m]")
    ax.set_title(f"Fig. {number}: {SYSTEM_LABEL[system_name]}, displacement harmonics (hb lines, shooting o)")
    ax.grid(alpha=0.3)
    return fig, f"Fig. {number}. Magnitudes of the displacement harmonics against the fundamental frequency, {SYSTEM_LABEL[system_name]}, baseline."


def _harmonic_colors(n: int):
    """``n`` distinguishable colors, the fundamental darkest (a harmonic index is ordered data)."""
    from matplotlib import colormaps

    return [colormaps["viridis"](x) for x in np.linspace(0.0, 0.9, max(n, 1))][:n]


def fig_identifiers(results):
    """Fig. 6: damping ratios from EPMC, modal power and FRF against amplitude."""
    fig = Figure(figsize=(12, 4))
    axes = fig.subplots(1, 3)
    for ax, name in zip(axes, SYSTEM_LABEL):
        cs = results.get((name, "baseline"))
        rows = cs.metrics_of("hb") if cs else []
        if rows:
            X = _arr(rows, "amplitude")
            for key, ls, lab in (("zeta_epmc", "-", "EPMC (Eq. 9)"), ("zeta_modal", "--", "modal power (Eq. 25)"),
                                 ("zeta_frf", ":", "FRF (Eq. 28)")):
                ax.plot(X, _arr(rows, key), ls=ls, lw=1.8, label=lab)
            sh = cs.metrics_of("shooting")
            if sh:
                ax.plot(_arr(sh, "amplitude"), _arr(sh, "zeta_epmc"), **SOLVER_STYLE["shooting"], label="shooting (EPMC)")
            lin = make_system(name).linear_modes().zeta[0]
            ax.axhline(lin, color="0.5", lw=0.8, label="linear")
            ax.legend(fontsize=7)
        else:
            _missing(ax, _why(cs))
        if LOG_X[name]:
            ax.set_xscale("log")
        ax.set_xlabel("fundamental amplitude $X_1$ [m]")
        ax.set_ylabel("damping ratio $\\zeta$ [-]")
        ax.set_title(SYSTEM_LABEL[name])
        ax.grid(alpha=0.3)
    fig.suptitle("Fig. 6: damping ratios from the three identifiers (baseline)")
    fig.tight_layout()
    return fig, "Fig. 6. Amplitude-dependent damping ratios from the three identifiers (they coincide for these SDOF systems)."


def fig_first_order(results, system_name, number):
    """Figs. 7-9: hb against the first-order approximation (and, beyond the paper, the
    second order for Duffing and the first order with the mean for the contact gap)."""
    cs = results.get((system_name, "baseline"))
    fig = Figure(figsize=(11, 4))
    axes = fig.subplots(1, 2)
    rows = _curve(cs)
    system = make_system(system_name)
    if rows:
        X = _arr(rows, "X1")
        fo = analytic.first_order(system, X)
        extra = None
        if system_name == "duffing":
            so = analytic.duffing_second_order(system, X, resonant=(1,))
            extra = ("second order (Eqs. 57-60)", so.omega, so.zeta)
        elif system_name == "contact":
            fm = analytic.contact_first_order_with_mean(system, X)
            extra = ("first order with the mean", fm.omega, fm.zeta)
        for ax, key, fkey, lab in ((axes[0], "omega", "omega", "$\\omega$ [rad/s]"),
                                   (axes[1], "zeta_epmc", "zeta", "$\\zeta$ [-]")):
            ax.plot(X, _arr(rows, key), **SOLVER_STYLE["hb"], label="hb (N_h = 15)")
            ax.plot(X, getattr(fo, fkey), "k--", lw=1.2, label="first order (paper Sec. 5)")
            if extra is not None:
                ax.plot(X, extra[1] if key == "omega" else extra[2], "C3-.", lw=1.2, label=extra[0])
            sh = cs.metrics_of("shooting")
            if sh:
                ax.plot(_arr(sh, "X1"), _arr(sh, key), **SOLVER_STYLE["shooting"], label="shooting")
            ax.set_ylabel(lab)
            ax.legend(fontsize=8)
    else:
        for ax in axes:
            _missing(ax, _why(cs))
    for ax in axes:
        if LOG_X[system_name]:
            ax.set_xscale("log")
        ax.set_xlabel("fundamental amplitude $X_1$ [m]")
        ax.grid(alpha=0.3)
    axes[0].set_title("resonant frequency")
    axes[1].set_title("damping ratio (EPMC)")
    fig.suptitle(f"Fig. {number}: {SYSTEM_LABEL[system_name]}, hb against the analytic approximations")
    fig.tight_layout()
    return fig, f"Fig. {number}. hb and shooting against the first-order approximation, {SYSTEM_LABEL[system_name]}."


def fig_scenarios(results, system_name, number):
    """Figs. 12-14 (Fig. 11's force harmonics and phases for Duffing in fig_forces): damping
    ratio, fundamental force and frequency for baseline, MPPR and EC."""
    fig = Figure(figsize=(13, 4))
    axes = fig.subplots(1, 3)
    absent = []
    for scenario, color in SCENARIO_COLOR.items():
        cs = results.get((system_name, scenario))
        rows = _curve(cs)
        if not rows:
            absent.append(f"{SCENARIO_LABEL[scenario]}: {_why(cs).splitlines()[-1]}")
            continue
        sh = cs.metrics_of("shooting")
        for ax, key in zip(axes, ("zeta_epmc", "F1", "omega")):
            ax.plot(_arr(rows, "X1"), _arr(rows, key), color=color, lw=1.6, label=f"{SCENARIO_LABEL[scenario]} (hb)")
            if sh:
                ax.plot(_arr(sh, "X1"), _arr(sh, key), ls="none", marker="o", mfc="none", color=color, ms=6,
                        label=f"{SCENARIO_LABEL[scenario]} (shooting)")
    for ax, lab, title in zip(axes, ("$\\zeta$ (EPMC) [-]", "$|F_1|$ [N]", "$\\omega$ [rad/s]"),
                              ("(a) damping ratio", "(b) fundamental force", "(c) frequency")):
        if LOG_X[system_name]:
            ax.set_xscale("log")
        ax.set_xlabel("fundamental amplitude $X_1$ [m]")
        ax.set_ylabel(lab)
        ax.set_title(title)
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=7)
    if absent:
        axes[0].text(0.02, 0.02, "\n".join(absent), transform=axes[0].transAxes, fontsize=7, va="bottom")
    fig.suptitle(f"Fig. {number}: {SYSTEM_LABEL[system_name]}, baseline / MPPR / EC")
    fig.tight_layout()
    return fig, f"Fig. {number}. Damping ratio, fundamental force and frequency for the three scenarios, {SYSTEM_LABEL[system_name]}."


def fig_forces(results):
    """Fig. 11: Duffing displacement and force harmonics per scenario, EC relative phases."""
    fig = Figure(figsize=(13, 7.5))
    axes = fig.subplots(2, 3).ravel()
    panels = [("baseline", "ratios", "(a) displacement, baseline"), ("ec", "ratios", "(b) displacement, EC"),
              ("baseline", "force_ratios", "(c) force, baseline"), ("mppr", "force_ratios", "(d) force, MPPR"),
              ("ec", "force_ratios", "(e) force, EC"), ("ec", "force_phase", "(f) relative phase, EC")]
    for ax, (scenario, key, title) in zip(axes, panels):
        cs = results.get(("duffing", scenario))
        rows = _curve(cs)
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
        ax.set_xlabel("$\\omega$ [rad/s]")
        if not rows:
            _missing(ax, _why(cs))
            continue
        w = _arr(rows, "omega")
        scale = _arr(rows, "X1" if key == "ratios" else "F1")
        data = np.array([r[key] for r in rows])
        for n in range(1, min(data.shape[1], 16), 2):
            y = data[:, n] if key == "force_phase" else data[:, n] * scale
            if key == "force_phase":
                ax.plot(w, np.degrees(y), lw=1.2, label=f"n = {n}")
            elif np.nanmax(y) > 1e-10 * np.nanmax(scale):
                ax.semilogy(w, y, lw=1.2, label=f"n = {n}")
        ax.set_ylabel({"ratios": "$|X_n|$ [m]", "force_ratios": "$|F_n|$ [N]",
                       "force_phase": "lag of $X_n$ behind $F_n$ [deg]"}[key])
        ax.legend(fontsize=6, ncol=2)
    fig.suptitle("Fig. 11: Duffing oscillator, harmonics of displacement and force per scenario (hb)")
    fig.tight_layout()
    return fig, "Fig. 11. Duffing oscillator: displacement and force harmonics for baseline, MPPR and EC, and the EC displacement-force phases."


def fig_normalized(results):
    """Fig. 15: MPPR displacement harmonics normalized by the fundamental, against amplitude."""
    fig = Figure(figsize=(13, 4))
    axes = fig.subplots(1, 3)
    for ax, name in zip(axes, SYSTEM_LABEL):
        cs = results.get((name, "mppr"))
        rows = _curve(cs)
        if rows:
            X = _arr(rows, "X1")
            data = np.array([r["ratios"] for r in rows])
            step = 2 if make_system(name).odd else 1
            for n in range(0 if step == 1 else 3, min(data.shape[1], 12), step):
                if n == 1:
                    continue
                ax.semilogy(X, np.maximum(data[:, n], 1e-16), lw=1.2, label="mean" if n == 0 else f"n = {n}")
            sh = cs.metrics_of("shooting")
            if sh:
                ax.semilogy(_arr(sh, "X1"), [r["ratios"][3] for r in sh], **SOLVER_STYLE["shooting"], label="n = 3, shooting")
            ax.legend(fontsize=7, ncol=2)
            ax.set_ylim(1e-8, 2)
        else:
            _missing(ax, _why(cs))
        if LOG_X[name]:
            ax.set_xscale("log")
        ax.set_xlabel("fundamental amplitude $X_1$ [m]")
        ax.set_ylabel("$|X_n| / |X_1|$ [-]")
        ax.set_title(f"{SYSTEM_LABEL[name]} (MPPR)")
        ax.grid(alpha=0.3)
    fig.suptitle("Fig. 15: displacement harmonics normalized by the fundamental (MPPR)")
    fig.tight_layout()
    return fig, "Fig. 15. Higher displacement harmonics normalized by the fundamental, MPPR."


def fig_disagreement(results):
    """New: hb-against-shooting relative difference in omega and zeta against amplitude."""
    fig = Figure(figsize=(12, 4))
    axes = fig.subplots(1, 2)
    for (name, scenario), cs in results.items():
        hb = {(round(r["amplitude"], 12), r["match"]): r for r in cs.metrics_of("hb")}
        pairs = [(hb[k], r) for r in cs.metrics_of("shooting")
                 if (k := (round(r["amplitude"], 12), r["match"])) in hb]
        if not pairs:
            continue
        X = [s["X1"] for _, s in pairs]
        style = dict(marker="o", ls="-" if scenario == "baseline" else "--", color={"duffing": "C0", "contact": "C1", "jenkins": "C2"}[name])
        for ax, key in zip(axes, ("omega", "zeta_epmc")):
            d = [max(abs(h[key] - s[key]) / abs(s[key]), 1e-17) for h, s in pairs]
            ax.loglog(X, d, **style, label=f"{name}/{SCENARIO_LABEL[scenario]}")
    for ax, q in zip(axes, ("$\\omega$", "$\\zeta$")):
        ax.axhline(1e-8, color="0.4", lw=0.8, ls=":", label="solver floor 1e-8")
        ax.set_xlabel("fundamental amplitude $X_1$ [m]")
        ax.set_ylabel(f"|hb - shooting| / |shooting| in {q}")
        ax.grid(alpha=0.3, which="both")
        if ax.lines:
            ax.legend(fontsize=7)
        else:
            _missing(ax, "shooting not available")
    fig.suptitle("Solver disagreement against amplitude (hb N_h = 15 against shooting)")
    fig.tight_layout()
    return fig, "New. Relative difference between hb (N_h = 15) and shooting against amplitude."


def fig_convergence(convergence):
    """New: hb error against N_h (log-log), with the fitted rates."""
    fig = Figure(figsize=(7, 4.5))
    ax = fig.add_subplot()
    for i, (name, c) in enumerate(convergence.items()):
        if np.all(~np.isfinite(c.error)):
            continue
        unit = "/harmonic" if c.model == "exponential" else ""
        ax.loglog(c.harmonics, np.maximum(c.error, 1e-17), "o-", color=f"C{i}",
                  label=f"{name} at X1 = {c.amplitude:g} m: {c.model}, rate {c.rate:.2f}{unit}")
    ax.axhline(1e-8, color="0.4", lw=0.8, ls=":", label="solver floor 1e-8")
    ax.set_xlabel("number of harmonics $N_h$")
    ax.set_ylabel("|omega_hb - omega_ref| / omega_ref")
    ax.set_title("Convergence of hb in $N_h$ (reference: shooting)")
    ax.grid(alpha=0.3, which="both")
    if len(ax.lines) > 1:
        ax.legend(fontsize=7)
    else:
        _missing(ax, "convergence study not available")
    return fig, "New. hb-against-shooting difference in omega against the number of harmonics, with the measured rates."


def fig_pll_history(history):
    """New: a PLL time history (frequency and phase error against time)."""
    fig = Figure(figsize=(10, 4.5))
    axes = fig.subplots(2, 1, sharex=True)
    if history is None:
        for ax in axes:
            _missing(ax, "PLL time history not available")
    else:
        t = np.asarray(history["t"])
        axes[0].plot(t, history["omega"], color="C2")
        axes[0].set_ylabel("$\\Omega$ [rad/s]")
        axes[1].plot(t, np.degrees(history["eps"]), color="C2")
        axes[1].set_ylabel("phase error [deg]")
    axes[1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].set_title("Simulated PLL test: frequency and phase error over time")
    return fig, "New. A PLL time history: the loop's frequency and phase error while it steps through the levels."


def fig_curve_organization(curves, results=None):
    """New: the organization of the Jenkins baseline phase-resonance curve (X1 against omega):
    hb's branches (from the stuck state; the large-slip branch from the first-order guess),
    shooting's arc continuation on top, turning points in X1, the junction of the branches and
    the PLL's settled points."""
    fig = Figure(figsize=(10, 6))
    ax = fig.subplots()
    if curves is None or not curves.hb:
        _missing(ax, "no curves computed")
        return fig, "New. Organization of the Jenkins phase-resonance curve: not available."
    style = {"stuck": "-", "large_down": "--", "large_up": "--"}
    label = {"stuck": "from the stuck state", "large_down": "large-slip branch", "large_up": None}
    for name, b in curves.hb.items():
        lab = label[name] and f"hb N_h = {b[0].harmonics if len(b) else '?'} {label[name]}"
        ax.plot(b.omega, b.amplitude, ls=style[name], color="C0", lw=1.4, label=lab)
    first = True
    for name, b in curves.shooting.items():
        if len(b):
            ax.plot(b.omega, b.amplitude, **{**SOLVER_STYLE["shooting"], "ms": 3.5, "mew": 0.9},
                    label="shooting (arc continuation)" if first else None)
            first = False
    labelled = set()
    for (solver, _), pts in curves.folds.items():
        if pts:
            w, X = zip(*[(b, a) for a, b in pts])
            ax.plot(w, X, ls="none", marker="x" if solver == "hb" else "+", ms=9, mew=1.6,
                    color="C3" if solver == "hb" else "C1",
                    label=None if solver in labelled else f"turning points in X1 ({solver})")
            labelled.add(solver)
    if curves.junction is not None:
        X, w, _ = curves.junction
        ax.plot([w], [X], marker="*", ms=14, color="C4", ls="none", label="junction of the branches")
    cs = results.get((curves.system, "baseline")) if results else None
    if cs is not None and cs.pll is not None and cs.pll.available:
        rows = cs.metrics_of("pll")
        if rows:
            ax.plot(_arr(rows, "omega"), _arr(rows, "X1"), **SOLVER_STYLE["pll"], label="PLL (settled)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("$\\omega$ [rad/s]")
    ax.set_ylabel("$X_1$ [m]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title("Jenkins oscillator, baseline: organization of the phase-resonance curve")
    j = ("the branches join at X1 = {:.4g} m, omega = {:.4g} rad/s".format(*curves.junction[:2])
         if curves.junction is not None else "no junction of the branches found")
    return fig, (f"New. The Jenkins baseline phase-resonance curve: hb's branch from the stuck state and "
                 f"its large-slip branch (started from the first-order orbit), shooting's continuation on "
                 f"top (it stops where a slip interval nucleates inside a stick phase); {j}.")
