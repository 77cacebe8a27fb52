"""compare.pll_plots: the level history is labelled with what the run stepped (the force of
an ideal exciter, the shaker's voltage)."""
from types import SimpleNamespace

import numpy as np
import pytest

from compare.pll_plots import pll_figure
from systems import Branch, Status


def _run(mode, scenario=None):
    t = np.linspace(0.0, 1.0, 5)
    hist = {k: t.copy() for k in ("t", "omega", "eps", "amplitude", "force")}
    sols = () if scenario is None else (SimpleNamespace(scenario=scenario, status=Status.CONVERGED,
                                                        omega=1.0, amplitude=0.1),)
    return SimpleNamespace(system="duffing", mode=mode, history=hist,
                           branch=sols if sols else Branch(solutions=(), stop=Status.TARGET_REACHED))


@pytest.mark.parametrize("mode,scenario,label", [("force", None, "F, N"),
                                                 ("voltage", None, "V, V"),
                                                 ("amplitude", "ec", "V, V"),
                                                 ("amplitude", "baseline", "F, N")])
def test_pll_plots_level_history_label(mode, scenario, label):
    fig = pll_figure(_run(mode, scenario))
    assert label in [ax.get_ylabel() for ax in fig.axes]
