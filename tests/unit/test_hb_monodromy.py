"""hb.monodromy and hb.api.with_stability: the physical coordinates of the time flow's state, the
window split where the flow grows perturbations, the method each record uses and says it used,
and stability on continuation records (issue 13, item 4). The comparisons with shooting are in
test_hb_stability.py."""
import numpy as np
import pytest

import hb
import hb.hill
from hb.api import with_stability
from hb.hill import hill
from hb.monodromy import _model, embedding, monodromy
from systems import make_system
from systems.solution import Status


def _sorted(mu):
    mu = np.asarray(mu, dtype=complex)
    return mu[np.lexsort((mu.imag, np.abs(mu)))]


def test_a_slipping_slider_follows_its_element():
    """Slipping, ``w = r -+ F_s / k``: its row of the embedding repeats ``x``'s and it is no
    coordinate; stuck, it is one."""
    system = make_system("jenkins")
    model, Y, _, _ = _model(system, hb.solve_point(system, amplitude=0.36))
    E, keep = embedding(model, np.array([1]))
    assert keep.tolist() == [True, True, False] and np.array_equal(E[2], E[0])
    E, keep = embedding(model, np.array([0]))
    assert keep.all() and np.array_equal(E, np.eye(3))


def test_smooth_system_monodromy_matches_hill():
    """Duffing at 1 m, one period in one window: the monodromy and Hill's method within 1e-6
    (measured 2.4e-8)."""
    system = make_system("duffing")
    h = hb.solve_point(system, amplitude=1.0)
    m = monodromy(system, h)
    assert m.windows == 1 and m.start == 0 and m.dropped == ()
    assert np.abs(_sorted(m.multipliers) - _sorted(hill(system, h).multipliers)).max() < 1e-6


def test_windows_split_where_the_flow_grows_perturbations():
    """Duffing at 1.6 m, near its separatrix: one period grows a perturbation beyond GROWTH, the
    period is split (8 windows measured). Each window restarts on hb's state, whose truncation
    error the flow amplifies there: at N_h = 15 the multipliers are 9.3e-3 off Hill's (which is
    5.8e-6 off shooting's: Duffing keeps Hill's method), at N_h = 31 1.4e-6."""
    system = make_system("duffing")
    h = hb.solve_point(system, amplitude=1.6)
    for harmonics, tol in ((15, 2e-2), (31, 1e-5)):
        sol = hb.solve_point(system, amplitude=1.6, harmonics=harmonics, guess=h)
        m = monodromy(system, sol)
        assert m.windows > 1
        assert np.abs(_sorted(m.multipliers) - _sorted(hill(system, sol).multipliers)).max() < tol


def test_record_says_which_method():
    base = hb.solve_point(make_system("duffing"), amplitude=1.0)
    assert base.settings["stability"] == "Hill's method" and base.stable is True
    mppr = hb.solve_point(make_system("duffing"), amplitude=1.0, scenario="mppr")
    assert mppr.settings["stability"] == "Hill's method" and mppr.stable is True
    jen = hb.solve_point(make_system("jenkins"), amplitude=0.02)
    assert jen.settings["stability"] == "monodromy of hb's time flow (switching element jenkins)"
    assert set(jen.settings["monodromy"]) == {"start_sample", "windows", "clearance", "neutral_sliders", "model", "method"}
    con = hb.solve_point(make_system("contact"), amplitude=1.0)
    assert con.settings["stability"] == "monodromy of hb's time flow (switching element contact)"


def test_large_hill_matrix_falls_back_to_the_monodromy(monkeypatch):
    """Beyond MAX_SIZE the record takes the monodromy, which agrees with Hill's method on a smooth
    orbit (Duffing at 0.5 m: within 1e-6)."""
    system = make_system("duffing")
    ref = hb.solve_point(system, amplitude=0.5)
    monkeypatch.setattr(hb.hill, "MAX_SIZE", 10)
    sol = with_stability(system, ref)
    assert sol.settings["stability"] == "monodromy of hb's time flow (Hill's matrix too large)"
    assert np.abs(_sorted(sol.floquet) - _sorted(ref.floquet)).max() < 1e-6


def test_no_verdict_without_an_orbit():
    """An unconverged point carries no verdict (EC and EPMC orbits do:
    tests/unit/test_hb_loop_stability.py)."""
    failed = hb.solve_point(make_system("jenkins"), amplitude=0.05)
    assert failed.status is not Status.CONVERGED and failed.stable is None and failed.floquet is None


@pytest.mark.parametrize("name", ["duffing", "contact", "chain3_joint"])
def test_continuation_records_carry_stability(name):
    branch = hb.continuation(make_system(name), max_points=12)
    assert branch.solutions and all(s.stable is not None and s.floquet is not None for s in branch.solutions)
    assert all(s.settings["stability"] in ("Hill's method",) or s.settings["stability"].startswith("monodromy")
               for s in branch.solutions)
