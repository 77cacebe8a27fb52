"""The report's figures: the paper's Figs. 2, 3, 5-9, 11-15 from hb, with shooting and the PLL
on top, and three new ones (solver disagreement, convergence in N_h, a PLL time history).

Conventions: hb is a line (its continuation curve, or its grid points), shooting open circles,
the PLL squares; one color per scenario in the scenario comparisons (Figs. 11-14). A curve
against amplitude is drawn branch by branch (:mod:`compare.branches`): where it turns back in
X1 each branch is its own labelled line, never one line zigzagging between the orbits of one
amplitude. Every title names the system, the scenario and the solver settings. Figures are
built on ``matplotlib.figure.Figure`` directly (no pyplot state), so the Agg canvas is used
whatever the backend setting. Each function returns ``(figure, caption)``.
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from systems import make_system

from . import analytic
from .branches import all_amplitudes, hb_branches, segment_of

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
    """Metrics along hb's continuation curve (else its grid points), in curve order: for the
    figures against frequency, where the curve is drawn as one line."""
    segs = [g for g in hb_branches(cs) if "past the curve" not in g.label]
    rows = [r for g in segs for r in (g.rows if g is segs[0] else g.rows[1:])]
    return rows


# Branch colors of a single-system figure: the default cycle without shooting's orange (C1) and
# the analytic lines' red (C3) and black.
BRANCH_COLORS = ("C0", "C2", "C4", "C5", "C6", "C8", "C9", "C7")
DASHES = ("-", "--", "-.", ":")


def _branch_styles(n: int, color=None):
    """``n`` line styles for the branches of one curve: with ``color`` (a scenario's), that color
    fading a little along the curve; else one color of BRANCH_COLORS per branch. The dash
    pattern cycles too, so neighbouring branches differ in both."""
    from matplotlib.colors import to_rgb

    if color is None:
        return [dict(color=BRANCH_COLORS[i % len(BRANCH_COLORS)], ls=DASHES[i % 4]) for i in range(n)]
    base = np.array(to_rgb(color))
    return [dict(color=tuple(base + (1.0 - base) * t), ls=DASHES[i % 4])
            for i, t in enumerate(np.linspace(0.0, 0.45, n) if n > 1 else [0.0])]


def _draw_branches(ax, segs, xkey, ykey, *, color=None, prefix="hb", lw=1.6):
    """Each branch of ``segs`` as its own labelled line (one label when there is one branch)."""
    for seg, st in zip(segs, _branch_styles(len(segs), color)):
        label = f"{prefix} {seg.label}" if seg.label else prefix
        ax.plot(seg.arr(xkey), seg.arr(ykey), lw=lw, label=label, **st)


def _settings(cs, shooting=True) -> str:
    """The solver settings of a case, for a title: hb's N_h and AFT samples, shooting's scheme
    (with ``shooting``)."""
    parts = []
    hb = next((p.solution for p in cs.hb.points if p.ok), None) if cs is not None and cs.hb.available else None
    if hb is not None:
        parts.append(f"hb N_h = {hb.settings.get('harmonics')}, {hb.settings.get('n_samples')} AFT samples")
    if shooting:
        parts.append(_shooting_label(cs))
    return "; ".join(parts)


def _hb_harmonics(*cases) -> str:
    """hb's N_h from the first converged hb record of ``cases`` ("?" when none)."""
    for cs in cases:
        if cs is not None and cs.hb.available:
            sol = next((p.solution for p in cs.hb.points if p.ok), None)
            if sol is not None:
                return str(sol.settings.get("harmonics"))
    return "?"


def _shooting_label(*cases) -> str:
    """``shooting SCHEME rtol R`` from the first converged shooting record of ``cases``."""
    for cs in cases:
        if cs is not None and cs.shooting is not None and cs.shooting.available:
            sol = next((p.solution for p in cs.shooting.points if p.ok), None)
            if sol is not None:
                return f"shooting {sol.settings.get('tableau')} rtol {sol.settings.get('rtol'):g}"
    return "shooting"


def _shaker(results, system_name) -> str:
    """`` (shaker NAME)`` of the system's EC case, from its records ("" when it did not run)."""
    cs = results.get((system_name, "ec"))
    sol = next((p.solution for p in cs.hb.points if p.ok), None) if cs is not None and cs.hb.available else None
    name = (sol.settings.get("shaker") or {}).get("name") if sol is not None else None
    return f" (shaker {name})" if name else ""


def _full_range(cs, n=200):
    """A geometric grid over every amplitude the case computed (for the analytic lines)."""
    X = all_amplitudes(cs)
    X = X[np.isfinite(X) & (X > 0)]
    return np.geomspace(X.min(), X.max(), n) if X.size else X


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
    fig = Figure(figsize=(8.5, 4.5), layout="constrained")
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
        past = [g for g in hb_branches(cs) if "past the curve" in g.label]
        for g in past:  # the grid beyond the continuation's end: its own dotted line
            data = np.array([r["ratios"] * r["X1"] for r in g.rows])
            for n in shown:
                ax.semilogy(g.arr("omega"), np.where(data[:, n] > floor, data[:, n], np.nan), ls=":", marker=".",
                            ms=4, lw=1.0, color=colors[n])
            ax.plot([], [], "k:", marker=".", label="hb grid points past\nthe curve's end")
        sh = cs.metrics_of("shooting")
        if sh:
            ws = _arr(sh, "omega")
            for n in shown:
                ax.semilogy(ws, [r["ratios"][n] * r["X1"] for r in sh], ls="none", marker="o", mfc="none",
                            color=colors[n], ms=5)
            ax.plot([], [], "ko", mfc="none", label="shooting")
        ax.set_ylim(bottom=floor)
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))  # off the curves
    else:
        _missing(ax, _why(cs))
    ax.set_xlabel("fundamental frequency $\\omega$ [rad/s]")
    ax.set_ylabel("$|X_n|$ [m]")
    ax.set_title(f"Fig. {number}: {SYSTEM_LABEL[system_name]}, baseline: displacement harmonics\n"
                 f"hb continuation lines ({_settings(cs, shooting=False)}), {_shooting_label(cs)} circles", fontsize=9)
    ax.grid(alpha=0.3)
    return fig, (f"Fig. {number}. Magnitudes of the displacement harmonics against the fundamental frequency, "
                 f"{SYSTEM_LABEL[system_name]}, baseline: hb's continuation curve (lines), shooting (circles).")


def _harmonic_colors(n: int):
    """``n`` distinguishable colors, the fundamental darkest (a harmonic index is ordered data)."""
    from matplotlib import colormaps

    return [colormaps["viridis"](x) for x in np.linspace(0.0, 0.9, max(n, 1))][:n]


IDENTIFIER_STYLE = (("zeta_epmc", "-", "EPMC (Eq. 9)"), ("zeta_modal", "--", "modal power (Eq. 25)"),
                    ("zeta_frf", ":", "FRF (Eq. 28)"))


def fig_identifiers(results):
    """Fig. 6: damping ratios from EPMC, modal power and FRF against amplitude, along hb's
    curve branch by branch (one color per branch, one dash pattern per identifier)."""
    fig = Figure(figsize=(13, 4.8), layout="constrained")
    axes = fig.subplots(1, 3)
    shared = {}
    for ax, name in zip(axes, SYSTEM_LABEL):
        cs = results.get((name, "baseline"))
        segs = hb_branches(cs)
        if segs:
            styles = _branch_styles(len(segs))
            for seg, st in zip(segs, styles):
                for key, ls, _ in IDENTIFIER_STYLE:
                    ax.plot(seg.arr("X1"), seg.arr(key), ls=ls, lw=1.6, color=st["color"])
            sh = cs.metrics_of("shooting")
            if sh:
                shared["shooting (EPMC)"] = ax.plot(_arr(sh, "X1"), _arr(sh, "zeta_epmc"), **SOLVER_STYLE["shooting"])[0]
            lin = make_system(name).linear_modes().zeta[0]
            shared["linear"] = ax.axhline(lin, color="0.5", lw=0.8)
            if len(segs) > 1:  # the branches' colors, in the panel's empty upper right
                ax.legend([ax.plot([], [], color=st["color"], lw=3)[0] for st in styles],
                          [f"hb {seg.label}" for seg in segs], fontsize=6.5, loc="upper right")
        else:
            _missing(ax, _why(cs))
        if LOG_X[name]:
            ax.set_xscale("log")
        ax.set_xlabel("fundamental amplitude $X_1$ [m]")
        ax.set_ylabel("damping ratio $\\zeta$ [-]")
        ax.set_title(f"{SYSTEM_LABEL[name]} ({_settings(cs, shooting=False)})", fontsize=9)
        ax.grid(alpha=0.3)
    handles = [axes[0].plot([], [], ls=ls, color="k", lw=1.4)[0] for _, ls, _ in IDENTIFIER_STYLE]
    fig.legend(handles + list(shared.values()), [lab for *_, lab in IDENTIFIER_STYLE] + list(shared),
               loc="outside lower center", ncol=5, fontsize=8)
    shoot = _shooting_label(*(results.get((n, "baseline")) for n in SYSTEM_LABEL))
    fig.suptitle(f"Fig. 6: damping ratios from the three identifiers, baseline (hb lines, {shoot} circles)",
                 fontsize=11)
    folds = {name: sum("past the curve" not in g.label for g in hb_branches(results.get((name, "baseline")))) - 1
             for name in SYSTEM_LABEL}
    turns = "; ".join(f"the {SYSTEM_LABEL[n]} curve turns back in X1 {k} times" for n, k in folds.items() if k > 0)
    return fig, ("Fig. 6. Amplitude-dependent damping ratios from the three identifiers along hb's curve "
                 "(they coincide for these SDOF systems). Each branch between two turning points of the curve "
                 "in X1 is its own color, numbered from the small-amplitude start"
                 + (f" ({turns})" if turns else "") + "; hb's grid points past the curve's end are one more branch.")


def fig_first_order(results, system_name, number):
    """Figs. 7-9: hb against the first-order approximation (and, beyond the paper, the
    second order for Duffing and the first order with the mean for the contact gap), the
    analytic lines over every amplitude the case computed."""
    cs = results.get((system_name, "baseline"))
    fig = Figure(figsize=(12, 4.6), layout="constrained")
    axes = fig.subplots(1, 2)
    segs = hb_branches(cs)
    system = make_system(system_name)
    if segs:
        X = _full_range(cs)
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
            _draw_branches(ax, segs, "X1", key, prefix="hb")
            # the analytic lines under hb's: where they agree, hb's branches stay visible
            ax.plot(X, getattr(fo, fkey), "k--", lw=1.2, label="first order (paper Sec. 5)", zorder=1.5)
            if extra is not None:
                ax.plot(X, extra[1] if key == "omega" else extra[2], "C3-.", lw=1.2, label=extra[0], zorder=1.5)
            sh = cs.metrics_of("shooting")
            if sh:
                ax.plot(_arr(sh, "X1"), _arr(sh, key), **SOLVER_STYLE["shooting"], label="shooting")
            ax.set_ylabel(lab)
        # one legend for both panels, below them: the branches' legend is long
        fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", fontsize=7,
                   ncol=min(5, len(axes[0].lines)))
    else:
        for ax in axes:
            _missing(ax, _why(cs))
    for ax in axes:
        if LOG_X[system_name]:
            ax.set_xscale("log")
        ax.set_xlabel("fundamental amplitude $X_1$ [m]")
        ax.grid(alpha=0.3)
    axes[0].set_title("resonant frequency", fontsize=10)
    axes[1].set_title("damping ratio (EPMC)", fontsize=10)
    fig.suptitle(f"Fig. {number}: {SYSTEM_LABEL[system_name]}, baseline: hb against the analytic approximations "
                 f"({_settings(cs)})", fontsize=11)
    return fig, (f"Fig. {number}. hb and shooting against the first-order approximation, {SYSTEM_LABEL[system_name]}, "
                 "baseline; hb's curve drawn branch by branch, the analytic lines over the whole computed range.")


def fig_scenarios(results, system_name, number):
    """Figs. 12-14 (Fig. 11's force harmonics and phases for Duffing in fig_forces): damping
    ratio, fundamental force and frequency for baseline, MPPR and EC, hb branch by branch."""
    fig = Figure(figsize=(14, 4.8), layout="constrained")
    axes = fig.subplots(1, 3)
    absent, settings = [], ""
    for scenario, color in SCENARIO_COLOR.items():
        cs = results.get((system_name, scenario))
        segs = hb_branches(cs)
        if not segs:
            absent.append(f"{SCENARIO_LABEL[scenario]}: {_why(cs).splitlines()[-1]}")
            continue
        settings = settings or _settings(cs)
        sh = cs.metrics_of("shooting")
        for ax, key in zip(axes, ("zeta_epmc", "F1", "omega")):
            _draw_branches(ax, segs, "X1", key, color=color, prefix=f"{SCENARIO_LABEL[scenario]} (hb)")
            if sh:
                ax.plot(_arr(sh, "X1"), _arr(sh, key), ls="none", marker="o", mfc="none", color=color, ms=6,
                        label=f"{SCENARIO_LABEL[scenario]} (shooting)")
    for ax, lab, title in zip(axes, ("$\\zeta$ (EPMC) [-]", "$|F_1|$ [N]", "$\\omega$ [rad/s]"),
                              ("(a) damping ratio", "(b) fundamental force", "(c) frequency")):
        if LOG_X[system_name]:
            ax.set_xscale("log")
        ax.set_xlabel("fundamental amplitude $X_1$ [m]")
        ax.set_ylabel(lab)
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    if axes[0].lines:  # one legend for the three panels, below them, off the curves
        fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", fontsize=7,
                   ncol=min(6, len(axes[0].lines)))
    if absent:
        axes[0].text(0.02, 0.02, "\n".join(absent), transform=axes[0].transAxes, fontsize=7, va="bottom")
    fig.suptitle(f"Fig. {number}: {SYSTEM_LABEL[system_name]}, baseline / MPPR / EC{_shaker(results, system_name)}; "
                 f"{settings}", fontsize=11)
    return fig, (f"Fig. {number}. Damping ratio, fundamental force and frequency for the three scenarios, "
                 f"{SYSTEM_LABEL[system_name]}; hb lines branch by branch (shades of the scenario's color), "
                 "shooting circles.")


def fig_forces(results):
    """Fig. 11: Duffing displacement and force harmonics per scenario, EC relative phases."""
    fig = Figure(figsize=(13, 7.5), layout="constrained")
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
            if key == "force_phase":  # NaN where the force harmonic is zero: no line, no legend entry
                if np.isfinite(y).any():
                    ax.plot(w, np.degrees(y), lw=1.2, label=f"n = {n}")
            elif np.nanmax(y) > 1e-10 * np.nanmax(scale):
                ax.semilogy(w, y, lw=1.2, label=f"n = {n}")
        ax.set_ylabel({"ratios": "$|X_n|$ [m]", "force_ratios": "$|F_n|$ [N]",
                       "force_phase": "lag of $X_n$ behind $F_n$ [deg]"}[key])
        ax.legend(fontsize=6, ncol=2)
    fig.suptitle("Fig. 11: Duffing oscillator, harmonics of displacement and force per scenario "
                 f"(hb continuation, {_settings(results.get(('duffing', 'baseline')))})", fontsize=11)
    return fig, "Fig. 11. Duffing oscillator: displacement and force harmonics for baseline, MPPR and EC, and the EC displacement-force phases."


def fig_normalized(results):
    """Fig. 15: MPPR displacement harmonics normalized by the fundamental, against amplitude."""
    fig = Figure(figsize=(13, 4.6), layout="constrained")
    axes = fig.subplots(1, 3)
    for ax, name in zip(axes, SYSTEM_LABEL):
        cs = results.get((name, "mppr"))
        segs = hb_branches(cs)
        if segs:
            step = 2 if make_system(name).odd else 1
            top = np.nanmax([r["ratios"] for g in segs for r in g.rows], axis=0)
            # orders that stay below the axis floor (the contact gap's even harmonics under MPPR) are left out
            orders = [n for n in range(0 if step == 1 else 3, min(len(top), 12), step) if n != 1 and top[n] > 1e-8]
            colors = dict(zip(orders, _harmonic_colors(len(orders))))
            for i, seg in enumerate(segs):
                data = np.array([r["ratios"] for r in seg.rows])
                for n in orders:
                    ax.semilogy(seg.arr("X1"), np.maximum(data[:, n], 1e-16), lw=1.2, color=colors[n],
                                ls=["-", "--", "-.", ":"][i % 4],
                                label=("mean" if n == 0 else f"n = {n}") if i == 0 else None)
            if len(segs) > 1:
                for i, seg in enumerate(segs):
                    ax.plot([], [], color="k", ls=["-", "--", "-.", ":"][i % 4], label=f"hb {seg.label}")
            sh = cs.metrics_of("shooting")
            if sh:
                ax.semilogy(_arr(sh, "X1"), [r["ratios"][3] for r in sh], **SOLVER_STYLE["shooting"], label="n = 3, shooting")
            ax.legend(fontsize=6.5, ncol=2)
            ax.set_ylim(1e-8, 2)
        else:
            _missing(ax, _why(cs))
        if LOG_X[name]:
            ax.set_xscale("log")
        ax.set_xlabel("fundamental amplitude $X_1$ [m]")
        ax.set_ylabel("$|X_n| / |X_1|$ [-]")
        ax.set_title(f"{SYSTEM_LABEL[name]}, MPPR ({_settings(cs, shooting=False)})", fontsize=9)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Fig. 15: displacement harmonics normalized by the fundamental, MPPR (hb lines, "
                 f"{_shooting_label(*(results.get((n, 'mppr')) for n in SYSTEM_LABEL))} circles)", fontsize=11)
    return fig, "Fig. 15. Higher displacement harmonics normalized by the fundamental, MPPR; hb lines, shooting circles (n = 3)."


def fig_disagreement(results):
    """New: hb-against-shooting relative difference in omega and zeta against amplitude, one
    line per system, scenario and branch of hb's curve (the matched points of one branch)."""
    fig = Figure(figsize=(13, 5), layout="constrained")
    axes = fig.subplots(1, 2)
    for (name, scenario), cs in results.items():
        hb = {(round(r["amplitude"], 12), r["match"]): r for r in cs.metrics_of("hb")}
        pairs = [(hb[k], r) for r in cs.metrics_of("shooting")
                 if (k := (round(r["amplitude"], 12), r["match"])) in hb]
        if not pairs:
            continue
        segs = hb_branches(cs)
        groups = {}
        for h, s in pairs:
            groups.setdefault(segment_of(segs, h["X1"], h["omega"]), []).append((h, s))
        color = {"duffing": "C0", "contact": "C1", "jenkins": "C2"}[name]
        for g, (seg_index, members) in enumerate(sorted(groups.items())):
            members.sort(key=lambda hs: hs[1]["X1"])
            X = [s["X1"] for _, s in members]
            label = f"{name}/{SCENARIO_LABEL[scenario]}"
            if len(groups) > 1 and segs[seg_index].label:
                label += f" {segs[seg_index].label.split(' (')[0]}"
            style = dict(marker="os^vD<>"[g % 7], ls="-" if scenario == "baseline" else "--", color=color,
                         mfc="none" if scenario == "ec" else color, ms=5)
            for ax, key in zip(axes, ("omega", "zeta_epmc")):
                d = [max(abs(h[key] - s[key]) / abs(s[key]), 1e-17) for h, s in members]
                ax.loglog(X, d, **style, label=label)
    for ax, q in zip(axes, ("$\\omega$", "$\\zeta$")):
        ax.axhline(1e-8, color="0.4", lw=0.8, ls=":", label="tolerance floor 1e-8 of the cross-checks")
        ax.set_xlabel("fundamental amplitude $X_1$ [m]")
        ax.set_ylabel(f"|hb - shooting| / |shooting| in {q}")
        ax.grid(alpha=0.3, which="both")
        if not ax.lines:
            _missing(ax, "shooting not available")
    if axes[1].lines:
        axes[1].legend(fontsize=6.5, ncol=2, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.suptitle("Solver disagreement against amplitude, every system and scenario "
                 f"(hb N_h = {_hb_harmonics(*results.values())} against {_shooting_label(*results.values())}; "
                 "solid baseline, dashed MPPR and EC)",
                 fontsize=11)
    return fig, ("New. Relative difference between hb (N_h = 15) and shooting against amplitude; one line per "
                 "system, scenario and branch of hb's curve.")


def fig_convergence(convergence):
    """New: hb error against N_h (log-log), with the fitted rates."""
    fig = Figure(figsize=(7.5, 4.8), layout="constrained")
    ax = fig.add_subplot()
    for i, (name, c) in enumerate(convergence.items()):
        if np.all(~np.isfinite(c.error)):
            continue
        law = f"exp(-{c.rate:.2f} N_h)" if c.model == "exponential" else f"N_h^-{c.rate:.2f}"
        ax.loglog(c.harmonics, np.maximum(c.error, 1e-17), "o-", color=f"C{i}",
                  label=f"{name}, baseline, X1 = {c.amplitude:g} m: {c.model}, ~ {law}")
    ax.axhline(1e-8, color="0.4", lw=0.8, ls=":", label="tolerance floor 1e-8 of the cross-checks")
    ns = sorted({int(n) for c in convergence.values() for n in c.harmonics})
    if ns:  # the N_h studied, as plain numbers
        ax.set_xticks(ns, [str(n) for n in ns])
        ax.xaxis.set_minor_formatter("")
    ax.set_xlabel("number of harmonics $N_h$")
    ax.set_ylabel("|omega_hb - omega_ref| / omega_ref")
    ax.set_title("Convergence of hb in $N_h$, baseline (each N_h started from hb at N_h = 15;\n"
                 "reference: shooting at the same X1, the cases' settings)", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    if len(ax.lines) > 1:
        ax.legend(fontsize=7)
    else:
        _missing(ax, "convergence study not available")
    return fig, "New. hb-against-shooting difference in omega against the number of harmonics, with the measured rates."


_OUTCOME = {"CONVERGED": "settled", "JUMPED": "jumped to another orbit"}


def _level_outcome(status: str, message: str) -> str:
    if "lost the resonance" in message:
        return "LOST THE RESONANCE"
    return _OUTCOME.get(status, status.lower().replace("_", " "))


def fig_pll_history(results):
    """New: the simulated PLL tests of the baseline cases, one row per system: the loop's
    frequency and phase error against time, each level's span shaded and labelled with its
    outcome (settled, jumped, lost the resonance), and the damping ratio of each settled level
    against shooting solved at the PLL's force and hb's curve."""
    runs = [(name, cs) for name in SYSTEM_LABEL
            if (cs := results.get((name, "baseline"))) is not None and cs.pll is not None
            and cs.pll.available and "history" in cs.pll.extra]
    fig = Figure(figsize=(14, 3.3 * max(len(runs), 1)), layout="constrained")
    if not runs:
        _missing(fig.add_subplot(), "PLL time history not available")
        return fig, "New. PLL time histories: not available."
    axes = fig.subplots(len(runs), 3, squeeze=False, width_ratios=[1.3, 1.3, 1])
    for row, (name, cs) in zip(axes, runs):
        h = cs.pll.extra["history"]
        t = np.asarray(h["t"])
        row[0].plot(t, h["omega"], color="C2", lw=0.9)
        row[0].set_ylabel("$\\Omega$ [rad/s]")
        row[1].semilogy(t, np.maximum(np.abs(np.asarray(h["eps"])), 1e-12), color="C2", lw=0.7)
        row[1].set_ylabel("|phase error| [rad]")
        for i, (level, status, ta, tb, msg) in enumerate(cs.pll.extra.get("levels", ())):
            outcome = _level_outcome(status, msg)
            bad = outcome != "settled"
            for ax in row[:2]:
                ax.axvline(ta, color="0.4", lw=0.7, ls="--")
                if bad:
                    ax.axvspan(ta, tb, color="C3", alpha=0.22, lw=0)
            # staggered heights: short levels sit side by side
            row[0].text(ta, 0.97 - 0.13 * (i % 2), f" level {i + 1}: {outcome}", transform=row[0].get_xaxis_transform(),
                        ha="left", va="top", fontsize=6.5, color="C3" if bad else "k",
                        fontweight="bold" if bad else "normal")
        for ax in row[:2]:
            ax.set_xlabel("time [s]")
            ax.grid(alpha=0.3)
        row[0].set_title(f"{SYSTEM_LABEL[name]}, baseline, force-stepped PLL: frequency", fontsize=9)
        row[1].set_title(f"{SYSTEM_LABEL[name]}: phase error of the fundamental", fontsize=9)
        _pll_damping(row[2], cs)
    pll_set = runs[0][1].pll.extra.get("settings")
    detail = (f" ({pll_set['pll']['detector']} detector, {pll_set['pll']['steps_per_period']} steps/period, "
              f"{pll_set['pll']['tableau']})") if pll_set else ""
    fig.suptitle(f"Simulated stepped PLL tests, baseline{detail}; dashed lines: a new level starts; "
                 "red: the level did not settle on the followed orbit", fontsize=11)
    return fig, ("New. The simulated PLL tests of the baseline cases: the loop's frequency and phase error over "
                 "time with each level's outcome marked (red: jumped or lost the resonance), and the damping "
                 "ratio of the settled levels against shooting at the PLL's force and hb's curve.")


def _pll_damping(ax, cs):
    """Damping ratio (EPMC) of the PLL's settled levels against shooting at the same force and
    hb's curve, against amplitude."""
    for i, seg in enumerate(hb_branches(cs)):  # hb's curve branch by branch, one legend entry
        ax.plot(seg.arr("X1"), seg.arr("zeta_epmc"), color="C0", lw=1.2, ls=DASHES[i % 4],
                label=f"hb curve (N_h = {_hb_harmonics(cs)}), branch by branch" if i == 0 else None)
    ref = cs.metrics_of("pll_ref")
    if ref:
        ax.plot(_arr(ref, "X1"), _arr(ref, "zeta_epmc"), **SOLVER_STYLE["shooting"], label="shooting at the PLL's force")
    pll = cs.metrics_of("pll")
    if pll:
        ax.plot(_arr(pll, "X1"), _arr(pll, "zeta_epmc"), **SOLVER_STYLE["pll"], label="PLL (settled)")
    else:
        _missing(ax, "no PLL level settled")
    if LOG_X[cs.system]:
        ax.set_xscale("log")
    ax.set_xlabel("$X_1$ [m]")
    ax.set_ylabel("$\\zeta$ (EPMC) [-]")
    ax.set_title("damping ratio of the settled levels", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, loc="best")


def fig_curve_organization(curves, results=None):
    """New: the organization of the Jenkins baseline phase-resonance curve (X1 against omega):
    hb's branches (from the stuck state; the large-slip branch from the first-order guess),
    shooting's arc continuation on top, turning points in X1, the junction of the branches and
    the PLL's settled points."""
    fig = Figure(figsize=(10, 6), layout="constrained")
    ax = fig.subplots()
    if curves is None or not curves.hb:
        _missing(ax, "no curves computed")
        return fig, "New. Organization of the Jenkins phase-resonance curve: not available."
    style = {"stuck": "-", "large_down": "--", "large_up": "--"}
    label = {"stuck": "from the stuck state", "large_down": "large-slip branch", "large_up": None}
    nh = "?"
    for name, b in curves.hb.items():
        nh = b[0].harmonics if len(b) else nh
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
    from matplotlib.ticker import FuncFormatter

    plain = FuncFormatter(lambda v, _: f"{v:g}")  # 0.6, 2, 3 rather than 6x10^-1, 2x10^0
    ax.xaxis.set_major_formatter(plain)
    ax.xaxis.set_minor_formatter(plain)
    ax.set_xlabel("$\\omega$ [rad/s]")
    ax.set_ylabel("$X_1$ [m]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper right")
    sh = next((b[0] for b in curves.shooting.values() if len(b)), None)
    sset = f"; shooting {sh.settings.get('tableau')} rtol {sh.settings.get('rtol'):g}" if sh is not None else ""
    ax.set_title(f"Jenkins oscillator, baseline: organization of the phase-resonance curve\n"
                 f"(hb N_h = {nh}{sset})", fontsize=10)
    j = ("the branches join at X1 = {:.4g} m, omega = {:.4g} rad/s".format(*curves.junction[:2])
         if curves.junction is not None else "no junction of the branches found")
    return fig, (f"New. The Jenkins baseline phase-resonance curve: hb's branch from the stuck state and "
                 f"its large-slip branch (started from the first-order orbit), shooting's continuation on "
                 f"top (it stops where a slip interval nucleates inside a stick phase); {j}.")


MDOF_STYLE = {"mode": dict(color="k", lw=2.4, label="nonlinear mode (EPMC backbone)"),
              "epmc": dict(color="C0", marker="o", label="EPMC identifier"),
              "modal": dict(color="C1", marker="s", label="modal power"),
              "frf": dict(color="C2", marker="^", label="FRF, drive point"),
              "frf_nc": dict(color="C3", marker="v", label="FRF, non-collocated"),
              "modal_s": dict(color="C1", marker="s", ls=":", mfc="none", label="modal power, 3 sensors, 2 modes")}


def fig_mdof(cases):
    """The MDOF section: on each structure (baseline, hb N_h = 15) the identifiers against the
    nonlinear mode's damping, and the MAC of the deflection shape against the linear mode."""
    names = [n for n, sc in (cases or {}) if sc == "baseline"]
    fig = Figure(figsize=(13, 4.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, max(len(names), 1)))
    if not names:
        _missing(axes[0], "MDOF section not run")
        return fig, "New. MDOF identifiers: not run."
    for ax, name in zip(axes, names):
        rows, failed = cases[(name, "baseline")]
        if not rows:
            _missing(ax, f"{name}: no amplitude converged")
            continue
        X = np.array([r.amplitude for r in rows])
        for key, st in MDOF_STYLE.items():
            ax.plot(X, [getattr(r, key) for r in rows], ms=5, **{"lw": 1.3, **st})
        mac = ax.twinx()
        mac.plot(X, [r.mac for r in rows], color="0.55", ls="--", lw=1.0)
        mac.set_ylabel("MAC with linear mode 1 (dashed)", color="0.4", fontsize=8)
        mac.set_ylim(min(0.5, min(r.mac for r in rows) - 0.02), 1.005)
        ax.locator_params(axis="x", nbins=4)
        ax.set_xlabel("drive-point amplitude $X_1$ [m]")
        ax.set_ylabel("damping ratio $\\zeta$ [-]")
        ax.set_title(f"{name}, baseline, hb N_h = 15" + (f" ({len(failed)} amplitudes failed)" if failed else ""),
                     fontsize=9)
        ax.grid(alpha=0.3)
    handles = [axes[0].plot([], [], **{"lw": 1.3, **st})[0] for st in MDOF_STYLE.values()]
    fig.legend(handles, [st["label"] for st in MDOF_STYLE.values()], loc="outside lower center", ncol=6, fontsize=8)
    fig.suptitle("Where the identifiers part ways: MDOF structures against the damping of the nonlinear mode",
                 fontsize=11)
    return fig, ("New. The three identifiers (model data: EPMC, modal power, FRF at the drive point and "
                 "non-collocated; a test's view: modal power from three sensors and two modes) against the "
                 "damping ratio of the nonlinear mode (hb's EPMC backbone at the same drive amplitude) on the "
                 "MDOF presets, with the MAC of the fundamental deflection shape against the first linear mode: "
                 "they agree while the shape holds and part ways as it changes (table: MDOF section).")
