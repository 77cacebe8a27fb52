"""The orbits of one level and the primary-orbit rule (compare/orbits.py, issue 13 item 1), by
both solvers independently: the same orbits, the same count, the same unreachable levels."""
import json

import numpy as np
import pytest

from compare import orbits
from compare.cli import main
from systems import make_system
from systems.scenarios import amplitude_range

SOLVERS = ("hb", "shooting")


@pytest.fixture(scope="module")
def duffing():
    return make_system("duffing")


def test_force_above_the_maximum_is_unreachable_with_the_maximum_stated(duffing):
    # the softening Duffing curve's force maximum: F1 = 0.04228 N at X1 = 1.239 m (issue 13's
    # own example), found by each solver on its own curve
    for solver in SOLVERS:
        cat = orbits.orbits_at(solver, duffing, "force", 0.05)
        assert cat.multiplicity == 0
        line = cat.unreachable()
        assert line.startswith("no phase-resonant orbit with F1 = 0.05 N: the maximum on this curve is")
        F, X = (float(line.split(" is ")[1].split()[0]), float(line.split("X1 = ")[-1].split()[0]))
        assert F == pytest.approx(0.0422863, rel=2e-6) and X == pytest.approx(1.2393, rel=1e-3)


def test_a_force_below_the_maximum_has_two_orbits_the_primary_below_the_fold(duffing):
    cats = {s: orbits.orbits_at(s, duffing, "force", 0.0422) for s in SOLVERS}
    for cat in cats.values():
        assert cat.multiplicity == 2
        a, b = (o.solution for o in cat.orbits)
        assert a.converged and b.converged and a.amplitude < 1.2393 < b.amplitude
        assert cat.pick().solution is a and cat.pick(branch=2).solution is b
        assert cat.pick(near_omega=b.omega).solution is b
        assert a.force_amplitude == pytest.approx(0.0422, rel=1e-10)
    for k in range(2):   # hb and shooting: the same orbit (Duffing agrees to round-off)
        w_hb, w_sh = (cats[s].orbits[k].solution.omega for s in SOLVERS)
        assert abs(w_hb - w_sh) <= 1e-9 * w_sh


def test_a_branch_that_does_not_exist_is_bad_input(duffing, capsys):
    assert main(["solve", "duffing", "--force", "0.0422", "--branch", "3"]) == 2
    assert "--branch must be in 1..2" in capsys.readouterr().err


def test_solve_json_carries_multiplicity_and_branch(capsys):
    assert main(["solve", "duffing", "--force", "0.0422", "--branch", "2", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["multiplicity"] == 2 and rec["branch"] == 2 and rec["amplitude"] > 1.2393
    assert main(["orbits", "duffing", "--force", "0.0422", "--json", "--solver", "shooting"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["multiplicity"] == 2 and [o["branch"] for o in out["orbits"]] == [1, 2]
    assert main(["solve", "duffing", "--force", "0.05"]) == 1
    line = capsys.readouterr().out
    assert line.startswith("duffing [hb, baseline]: NO ORBIT: no phase-resonant orbit with F1 = 0.05 N")
    assert "omega =" not in line


def test_the_amplitude_range_follows_the_parameters():
    assert amplitude_range(make_system("jenkins")) == (1e-3, 0.5)
    lo, hi = amplitude_range(make_system("jenkins", mu=0.4))     # slip displacement doubled
    assert (lo, hi) == pytest.approx((2e-3, 1.0), rel=1e-12)
    lo, hi = amplitude_range(make_system("duffing", k_nl=2.0))   # sqrt(k / k_nl) halved
    assert (lo, hi) == pytest.approx((5e-3, 0.65), rel=1e-12)


@pytest.mark.slow
def test_jenkins_both_solvers_follow_one_curve_and_return_the_same_orbits():
    s = make_system("jenkins")
    curves = {v: orbits.curve(v, s) for v in SOLVERS}
    for v, c in curves.items():
        assert c.covered and c.joined, (v, c.describe())
        assert max(c.down.amplitude) <= 0.5 * (1 + 1e-9)     # the downward branch stays in range
        assert c.junction.amplitude == pytest.approx(0.05924, rel=1e-3)
    # levels on the stuck side, the winding part, past the winding part's top (only the part
    # followed down from the large end reaches 0.2), and the large-slip branch. hb at N_h = 31
    # (its curve's own N_h) against shooting: measured 2e-13 stuck, 5e-6..5e-5 for the seven
    # orbits at 0.02 m, 3.0e-4 at 0.05, 5.8e-5 at 0.2, 4.0e-5 at 0.36; neighbouring orbits of one
    # level differ by >= 5e-2, so 5e-4 tells the same orbit from another
    for X, n in ((0.002, 1), (0.02, 7), (0.05, 1), (0.2, 1), (0.36, 1)):
        cats = {v: orbits.orbits_at(v, s, "amplitude", X, harmonics=31 if v == "hb" else 15) for v in SOLVERS}
        assert [c.multiplicity for c in cats.values()] == [n, n], X
        for k in range(n):
            a, b = (cats[v].orbits[k].solution for v in SOLVERS)
            assert a.converged and b.converged
            assert abs(a.omega - b.omega) <= 5e-4 * b.omega, (X, k, a.omega, b.omega)


@pytest.mark.slow
@pytest.mark.parametrize("solver", SOLVERS)
def test_jenkins_backbone_covers_the_curve_with_the_junction_marked(solver, capsys):
    assert main(["backbone", "jenkins", "--solver", solver, "--quiet", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    X = np.array([p["amplitude"] for p in out["points"]])
    assert out["covered"] and X.min() == pytest.approx(1e-3) and X.max() == pytest.approx(0.5)
    assert out["junction"]["amplitude"] == pytest.approx(0.05924, rel=1e-3)
    assert {p["piece"] for p in out["points"]} == {"up", "down"}


@pytest.mark.slow
@pytest.mark.parametrize("X", [0.0927, 0.2392])
def test_jenkins_auto_primary_within_its_estimate_of_shootings(X):
    """Levels of the acceptance grid where a two-step estimate understated the error (the change
    collapsed at 0.0927 m; truncation and sampling cancelled at 0.2392 m): hb at the default
    tolerance and shooting return the same primary orbit within hb's estimate."""
    s = make_system("jenkins")
    a = orbits.orbits_at("hb", s, "amplitude", X, harmonics="auto").pick().solution
    b = orbits.orbits_at("shooting", s, "amplitude", X).pick().solution
    assert a.converged and b.converged
    assert abs(a.omega / b.omega - 1.0) <= max(a.error_estimate["omega"], b.error_estimate["omega"])
