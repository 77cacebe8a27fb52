"""Figures of a simulated PLL run (``shooting.experiment.PLLRun``): the stepped backbone over a
reference curve, and the time histories of Omega, phase error, amplitude and force."""
from __future__ import annotations

from matplotlib.figure import Figure


def pll_figure(run, reference=None) -> Figure:
    """Backbone (X1 against omega; settled points, jumps marked) over ``reference`` (a Branch,
    e.g. shooting or hb continuation), and the four time histories of ``run.history``."""
    fig = Figure(figsize=(11, 7), constrained_layout=True)
    gs = fig.add_gridspec(4, 2)
    ax = fig.add_subplot(gs[:, 0])
    if reference is not None and len(reference):
        ax.plot(reference.omega, reference.amplitude, "-", color="0.6",
                label=f"{reference[0].solver} continuation")
    ok = [s for s in run.branch if s.status.value == "converged"]
    jumped = [s for s in run.branch if s.status.name == "JUMPED"]
    ax.plot([s.omega for s in ok], [s.amplitude for s in ok], "o", label="PLL (settled)")
    if jumped:
        ax.plot([s.omega for s in jumped], [s.amplitude for s in jumped], "x", ms=9, label="PLL (jumped)")
    ax.set_xlabel("$\\omega$ [rad/s]")
    ax.set_ylabel("$X_1$ [m]")
    ax.set_title(f"{run.system}: stepped PLL ({run.mode} mode)")
    ax.grid(alpha=0.3)
    ax.legend()
    h = run.history
    # with the shaker the level history is the DAQ voltage amplitude (shooting.pll_ec)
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


def _has_shaker(run) -> bool:
    """Voltage mode needs the shaker; in amplitude mode its records are scenario ``"ec"``."""
    return run.mode == "voltage" or any(s.scenario == "ec" for s in run.branch)


def save_pll_figure(run, path, reference=None) -> None:
    """Write :func:`pll_figure` to ``path`` (format from the suffix)."""
    pll_figure(run, reference).savefig(path, dpi=120)
