"""Figures of a simulated PLL run (``shooting.pll.experiment.PLLRun``): the stepped backbone over a
reference curve, the damping ratio of the settled levels, and the time histories of Omega,
phase error, amplitude and force."""
from __future__ import annotations

from matplotlib.figure import Figure

from systems import make_system

from .metrics import point_metrics


def pll_figure(run, reference=None) -> Figure:
    """Backbone (X1 against omega; settled points, jumps marked) and damping ratio (EPMC, Eq. 9,
    against X1) over ``reference`` (a Branch, e.g. shooting or hb continuation), and the four
    time histories of ``run.history``. A level that lost the resonance is named in the title."""
    fig = Figure(figsize=(11, 8), constrained_layout=True)
    gs = fig.add_gridspec(4, 2)
    ax = fig.add_subplot(gs[:2, 0])
    damp = fig.add_subplot(gs[2:, 0])
    ref_label = None
    if reference is not None and len(reference):
        ref_label = f"{reference[0].solver} continuation (N_h = {reference[0].harmonics})"
        ax.plot(reference.omega, reference.amplitude, "-", color="0.6", label=ref_label)
    ok = [s for s in run.branch if s.status.value == "converged"]
    jumped = [s for s in run.branch if s.status.name == "JUMPED"]
    ax.plot([s.omega for s in ok], [s.amplitude for s in ok], "o", label="PLL (settled)")
    if jumped:
        ax.plot([s.omega for s in jumped], [s.amplitude for s in jumped], "x", ms=9, label="PLL (jumped)")
    ax.set_xlabel("$\\omega$ [rad/s]")
    ax.set_ylabel("$X_1$ [m]")
    lost = [i + 1 for i, lv in enumerate(run.levels) if "lost the resonance" in (lv.message or "")]
    note = f"; level {', '.join(map(str, lost))} LOST THE RESONANCE" if lost else ""
    loop = run.settings.get("pll", {})
    scenario = "shaker in the loop (EC)" if _has_shaker(run) else "ideal exciter"
    detail = (f", {loop['detector']} detector, {loop['steps_per_period']} steps/period" if loop else "")
    ax.set_title(f"{run.system}, {scenario}: stepped PLL ({run.mode} mode{detail}){note}",
                 color="C3" if lost else "k", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend()
    _damping(damp, run, reference, ok, jumped, ref_label)
    h = run.history
    # with the shaker the level history is the DAQ voltage amplitude (shooting.pll.ec_loop)
    level = "V, V" if _has_shaker(run) else "F, N"
    for i, (key, label) in enumerate((("omega", "Omega, rad/s"), ("eps", "|phase error|, rad"),
                                      ("amplitude", "|X1| estimate, m"), ("force", level))):
        a = fig.add_subplot(gs[i, 1])
        if key == "eps":  # the lock is judged on a log scale: from ~1 rad down to ~1e-8
            a.semilogy(h["t"], abs(h[key]), lw=0.8)
        else:
            a.plot(h["t"], h[key], lw=0.8)
        a.set_ylabel(label)
        a.grid(alpha=0.3)
    a.set_xlabel("t, s")
    return fig


def _damping(ax, run, reference, ok, jumped, ref_label):
    """The damping ratio (EPMC) of the settled (and jumped-to) levels against X1, over the
    reference curve's."""
    system = make_system(run.system)
    if ref_label is not None:
        ax.plot(reference.amplitude, [point_metrics(s, system)["zeta_epmc"] for s in reference], "-",
                color="0.6", label=ref_label)
    for sols, style, label in ((ok, "o", "PLL (settled)"), (jumped, "x", "PLL (jumped)")):
        if sols:
            ax.plot([s.amplitude for s in sols], [point_metrics(s, system)["zeta_epmc"] for s in sols], style,
                    ms=9 if style == "x" else 6, label=label)
    ax.set_xlabel("$X_1$ [m]")
    ax.set_ylabel("$\\zeta$ (EPMC, Eq. 9) [-]")
    ax.set_title("damping ratio at the settled levels")
    ax.grid(alpha=0.3)
    if ax.lines:
        ax.legend()


def _has_shaker(run) -> bool:
    """Voltage mode needs the shaker; in amplitude mode its records are scenario ``"ec"``."""
    return run.mode == "voltage" or any(s.scenario == "ec" for s in run.branch)


def save_pll_figure(run, path, reference=None) -> None:
    """Write :func:`pll_figure` to ``path`` (format from the suffix)."""
    pll_figure(run, reference).savefig(path, dpi=120)
