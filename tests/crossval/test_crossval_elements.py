"""The element kit's new elements in both solvers (issue 12): hb and shooting, each with its own
implementation of the law, find the same phase-resonant orbit; smooth laws to 1e-9 in omega at
N_h = 15, the others within hb's own refinement estimate ``|hb(15) - hb(63)|``."""
import numpy as np
import pytest

import hb
import shooting
from compare.cli import main
from systems import PolynomialSpring, System, TanhCoulomb, make_system

SMOOTH = 1e-9
# hb at N_h = 63 against shooting where N_h = 15 is not resolved (measured <= 8.5e-9: Iwan at 2 cm)
REFINED = 5e-8


def _systems():
    return {
        "duffing_quadratic": make_system("duffing_quadratic"),
        "polynomial": System(name="polynomial", M=[[1.0]], C=[[0.05]], K=[[1.0]],
                             elements=(PolynomialSpring(a=(0.0, 0.1, -0.5)),)),
        "tanh_coulomb": System(name="tanh_coulomb", M=[[1.0]], C=[[0.02]], K=[[1.0]],
                               elements=(TanhCoulomb(f_s=0.01, v_reg=0.05),)),
        "iwan": make_system("iwan"),
    }


# measured 2026-12-21 (|hb15 - shooting| / omega): duffing_quadratic 4e-12 .. 9e-11, polynomial
# 1e-13 .. 9e-13 (a mean and even harmonics), tanh 2e-12 at 0.1 m and 3.3e-7 at 0.5 m (the steep
# tanh: hb's own estimate 3.3e-7), iwan 3.8e-8 .. 1.7e-6 (hb's estimate the same)
CASES = [("duffing_quadratic", 0.1, True), ("duffing_quadratic", 0.5, True), ("duffing_quadratic", 1.0, True),
         ("polynomial", 0.1, True), ("polynomial", 0.5, True),
         ("tanh_coulomb", 0.1, False), ("tanh_coulomb", 0.5, False),
         ("iwan", 3e-4, False), ("iwan", 3e-3, False), ("iwan", 2e-2, False)]


@pytest.mark.parametrize("name, X, smooth", CASES)
def test_hb_and_shooting_find_the_same_orbit(name, X, smooth):
    system = _systems()[name]
    h15 = hb.solve_point(system, amplitude=X)
    sh = shooting.solve_point(system, amplitude=X, guess=h15)
    assert h15.converged and sh.converged
    diff = abs(h15.omega / sh.omega - 1)
    if smooth:
        assert diff < SMOOTH
        return
    h63 = hb.solve_point(system, amplitude=X, harmonics=63, guess=h15)
    estimate = abs(h15.omega / h63.omega - 1)
    assert diff <= 1.5 * estimate + SMOOTH
    assert abs(h63.omega / sh.omega - 1) < REFINED


@pytest.mark.parametrize("preset", ["iwan", "duffing_quadratic"])
@pytest.mark.parametrize("solver", ["hb", "shooting"])
def test_the_new_presets_solve_from_the_command_line(preset, solver, capsys):
    X = 0.003 if preset == "iwan" else 0.5
    assert main(["solve", preset, "--solver", solver, "--amplitude", str(X), "--json"]) == 0
    out = capsys.readouterr().out
    assert '"converged": true' in out


@pytest.mark.slow
@pytest.mark.parametrize("preset", ["iwan", "duffing_quadratic"])
@pytest.mark.parametrize("solver", ["hb", "shooting"])
def test_the_new_presets_backbone_from_the_command_line(preset, solver, capsys):
    """Both reach the end of the preset's range (measured: iwan hb 9 s, shooting 44 s)."""
    assert main(["backbone", preset, "--solver", solver]) == 0
    assert "stopped: target reached" in capsys.readouterr().out
