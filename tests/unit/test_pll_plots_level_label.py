"""compare.pll_plots: the level history is labelled with what the run stepped (the force of
an ideal exciter, the shaker's voltage)."""
from types import SimpleNamespace

import numpy as np
import pytest

from compare.pll_plots import pll_figure
from systems import Branch, PeriodicSolution, Status


def _orbit(scenario):
    """A settled level: x = 0.1 sin(omega t) m under 0.005 cos(omega t) N (in quadrature)."""
    z = np.zeros((4, 1))
    xs, fc = z.copy(), z.copy()
    xs[1, 0], fc[1, 0] = 0.1, 0.005
    return PeriodicSolution(system="duffing", solver="pll", scenario=scenario, omega=1.0, x_cos=z, x_sin=xs,
                            f_cos=fc, f_sin=z, drive_dof=0, response_dof=0, status=Status.CONVERGED,
                            residual=0.0, settings={})


def _run(mode, scenario=None):
    t = np.linspace(0.0, 1.0, 5)
    hist = {k: t.copy() for k in ("t", "omega", "eps", "amplitude", "force")}
    sols = () if scenario is None else (_orbit(scenario),)
    return SimpleNamespace(system="duffing", mode=mode, history=hist, levels=(), settings={},
                           branch=sols if sols else Branch(solutions=(), stop=Status.TARGET_REACHED))


@pytest.mark.parametrize("mode,scenario,label", [("force", None, "F, N"),
                                                 ("voltage", None, "V, V"),
                                                 ("amplitude", "ec", "V, V"),
                                                 ("amplitude", "baseline", "F, N")])
def test_pll_plots_level_history_label(mode, scenario, label):
    fig = pll_figure(_run(mode, scenario))
    assert label in [ax.get_ylabel() for ax in fig.axes]


def test_pll_plots_damping_panel_and_lost_resonance():
    """Every PLL figure has the damping panel, with the settled level's EPMC damping ratio
    (Eq. 9 for the unit-mass Duffing preset at quadrature: F1 / (2 omega^2 X1) = 0.025); a level
    that lost the resonance is named in the title."""
    run = _run("force", "baseline")
    run.levels = (SimpleNamespace(message="lost the resonance: from the locked orbit"),)
    fig = pll_figure(run)
    damp = next(ax for ax in fig.axes if "damping" in ax.get_title())
    (line,) = [ln for ln in damp.lines if ln.get_label() == "PLL (settled)"]
    assert line.get_ydata()[0] == pytest.approx(0.025, rel=1e-12)
    assert any("LOST THE RESONANCE" in ax.get_title() for ax in fig.axes)
