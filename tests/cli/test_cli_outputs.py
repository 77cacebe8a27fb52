"""The nfa command's documented outputs (docs/cli.md): --json keys, values, CSV."""
import csv
import json
from dataclasses import replace

import numpy as np
import pytest

from compare import analytic
from compare.cli import main
from systems import Status, make_system

REQUIRED = {"system", "solver", "scenario", "harmonics", "omega", "amplitude", "displacement",
            "force", "zeta", "converged", "residual", "settings"}


def _json(argv, capsys):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("approx, fn", [("first", "first_order"), ("with-mean", "contact_first_order_with_mean")])
def test_analytic_json_is_the_library_value(approx, fn, capsys):
    rec = _json(["analytic", "contact", "--amplitude", "2", "--approximation", approx, "--json"], capsys)
    ref = getattr(analytic, fn)(make_system("contact"), np.array([2.0]))
    assert rec["omega"] == ref.omega[0] and rec["zeta"] == ref.zeta[0] and rec["force"] == ref.force[0]


def test_analytic_second_order_rejects_a_non_duffing_system(capsys):
    assert main(["analytic", "jenkins", "--amplitude", "0.1", "--approximation", "second"]) == 2
    assert "CubicSpring" in capsys.readouterr().err


def test_solve_json_record(capsys):
    N = 7
    rec = _json(["solve", "duffing", "--solver", "hb", "--amplitude", "0.5", "--harmonics", str(N), "--json"], capsys)
    assert REQUIRED <= rec.keys()
    assert rec["converged"] is True and rec["harmonics"] == N
    for key in ("displacement", "force"):
        assert len(rec[key]["cos"]) == len(rec[key]["sin"]) == N
    # phase convention of docs/dev/solver-api.md: x = X sin, f = F cos at the fundamental
    assert rec["displacement"]["cos"][0] == 0.0 and rec["displacement"]["sin"][0] == pytest.approx(0.5, abs=1e-12)
    assert rec["force"]["sin"][0] == 0.0 and rec["force"]["cos"][0] > 0.0
    z = rec["zeta"]
    assert set(z) == {"epmc", "modal", "frf"}
    assert z["epmc"] == pytest.approx(z["frf"], rel=1e-12) == pytest.approx(z["modal"], rel=1e-12)


def test_backbone_csv_matches_json(tmp_path, capsys):
    path = tmp_path / "b.csv"
    rec = _json(["backbone", "duffing", "--solver", "hb", "--amplitudes", "0.1:0.9:3", "--csv", str(path),
                 "--json", "--quiet"], capsys)
    rows = list(csv.DictReader(path.open()))
    assert [float(r["amplitude"]) for r in rows] == pytest.approx([0.1, 0.5, 0.9], abs=1e-12)
    assert [float(r["omega"]) for r in rows] == [p["omega"] for p in rec["points"]]


def test_pll_json_levels_carry_solution_records(capsys):
    rec = _json(["pll", "duffing", "--levels", "0.01:0.02:2", "--json"], capsys)
    assert [lv["status"] for lv in rec["levels"]] == ["converged", "converged"]
    for lv, level in zip(rec["levels"], (0.01, 0.02)):
        sol = lv["solution"]
        assert REQUIRED <= sol.keys() and sol["solver"] == "pll"
        assert sol["force_amplitude"] == pytest.approx(level, rel=1e-12)


def test_solve_record_carries_the_time_check(capsys):
    rec = _json(["solve", "jenkins", "--solver", "hb", "--amplitude", "0.01", "--json"], capsys)
    st = rec["settings"]
    assert st["time_check"] == "passed" and 0.0 < st["time_defect"] <= st["time_defect_limit"]
    assert st["truncation_estimate"] > 0.0 and st["sample_check"] <= st["sample_check_limit"]


def test_failed_hb_solve_leads_with_the_verdict(capsys, monkeypatch):
    """Duffing at X1 = 1.7 m from the first-order guess: the balance converges to omega < 0
    (issue 11); the output says so first and marks the numbers as the last iterate. (From its
    curve, hb reaches the orbit there, omega = 0.2658 rad/s, confirmed at N_h = 31 to 1.8e-6: the
    failed solve is put in place of the primary orbit here.)"""
    import hb
    from compare import cli, orbits
    from systems import make_system

    failed = hb.solve_point(make_system("duffing"), amplitude=1.7)
    assert not failed.converged
    real = cli.orbits_at

    def catalogue(*a, **kw):
        cat = real(*a, **kw)
        return replace(cat, orbits=(orbits.Orbit(solution=failed, branch=1, piece="up"),))

    monkeypatch.setattr(cli, "orbits_at", catalogue)
    assert main(["solve", "duffing", "--solver", "hb", "--amplitude", "1.7"]) == 1
    first, second = capsys.readouterr().out.splitlines()[:2]
    assert "NOT CONVERGED" in first and "not a positive frequency" in first and "X1 =" not in first
    assert second.lstrip().startswith("last iterate (not an answer)")


def test_a_level_past_the_curve_says_where_it_ends(capsys):
    """Duffing at X1 = 1.9 m: both curves end below it (hb's where omega -> 0 near the
    separatrix, 1.788 m; shooting's where its continuation stops, 1.636 m, unstable orbits whose
    period map escapes over the potential barrier); one line says so, with no number of a
    failed solve."""
    for solver, end in (("hb", "1.788"), ("shooting", "1.636")):
        assert main(["solve", "duffing", "--solver", solver, "--amplitude", "1.9"]) == 1
        line, = capsys.readouterr().out.splitlines()
        assert line.startswith(f"duffing [{solver}, baseline]: NO ORBIT: no phase-resonant orbit with "
                               f"X1 = 1.9 m: the maximum on this curve is {end}")
        assert "omega = -" not in line


def test_failed_pll_solve_gives_the_reason_and_no_fabricated_numbers(capsys):
    """Jenkins at F1 = 0.5 N, past the saturation of its phase-resonant force: the PLL's
    frequency runs to the band edge; there is no orbit, so no numbers. (The range is the
    run's: 0.642044 rad/s at its 128 steps a period, 0.642039 at 512 and 2048; 0.479285 before
    the slider that sticks started inside its slip limit, shooting.plant._elements.inside.)"""
    assert main(["solve", "jenkins", "--solver", "pll", "--force", "0.5"]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].endswith("NOT CONVERGED: frequency left the allowed band: Omega reached the band edge "
                             "(0.357071..0.642044 rad/s)")
    assert lines[1:] == ["  no last iterate: the solver ended without an orbit"]


def test_failed_backbone_point_progress_leads_with_the_verdict(capsys):
    assert main(["backbone", "duffing", "--solver", "hb", "--amplitudes", "1.7:1.85:2"]) == 1
    line = capsys.readouterr().err.splitlines()[0]
    assert line.startswith("[1/2] X1 = 1.7 m: NOT CONVERGED: ") and "not a positive frequency" in line


def test_failed_hb_solve_json(capsys, monkeypatch):
    """The record of a solve hb's time check rejects (Duffing at 1.65 m from the first-order
    guess; from its curve hb reaches the orbit there), put in place of the primary orbit."""
    import hb
    from compare import cli, orbits

    failed = hb.solve_point(make_system("duffing"), amplitude=1.65)
    real = cli.orbits_at
    monkeypatch.setattr(cli, "orbits_at", lambda *a, **kw: replace(
        real(*a, **kw), orbits=(orbits.Orbit(solution=failed, branch=1, piece="up"),)))
    assert main(["solve", "duffing", "--solver", "hb", "--amplitude", "1.65", "--json"]) == 1
    rec = json.loads(capsys.readouterr().out)
    assert rec["converged"] is False and rec["status"] == Status.NOT_AN_ORBIT.value
    assert "diverged" in rec["settings"]["time_check"] and rec["settings"]["time_defect"] is None


def test_backbone_grid_marks_a_point_that_is_not_an_orbit_and_goes_on(capsys):
    """From 1.6 m the next grid point, 1.78 m, is past where N_h = 15 resolves the Duffing branch:
    it is marked, without its numbers, and the stop line says why."""
    assert main(["backbone", "duffing", "--solver", "hb", "--amplitudes", "1.6:1.78:2", "--quiet"]) == 1
    out = capsys.readouterr().out.splitlines()
    rows = [line for line in out[1:] if not line.startswith("stopped")]
    assert len(rows) == 2 and rows[0].split()[0] == "1.6"
    assert rows[1].split()[0] == "1.78" and rows[1].split(None, 1)[1] == f"NOT CONVERGED: {Status.NOT_AN_ORBIT.value}"
    assert "1 of 2 grid points did not converge (X1 = 1.78 m); at X1 = 1.78 m: time defect" in out[-1]


def test_shooting_solve_says_whether_a_pll_holds_the_orbit(capsys):
    """Duffing past its force maximum (X1 = 1.3 m): stable open loop and with the amplitude
    loop; a force-controlled PLL cannot hold it (the closed loop's multipliers)."""
    assert main(["solve", "duffing", "--solver", "shooting", "--amplitude", "1.3"]) == 0
    out = capsys.readouterr().out
    assert "stable True" in out and "PLL holding the amplitude (scheduled gains): pll_stable True" in out
    rec = _json(["solve", "duffing", "--solver", "shooting", "--force", "0.02", "--json"], capsys)
    assert rec["pll_stable"] is True and rec["settings"]["pll_stability"]["mode"] == "force"
    assert max(abs(complex(*m)) for m in rec["pll_floquet"]) == pytest.approx(
        rec["settings"]["pll_stability"]["spectral_radius"], rel=1e-12)
    # hb records are not predicted
    hb_rec = _json(["solve", "duffing", "--solver", "hb", "--force", "0.02", "--json"], capsys)
    assert hb_rec["pll_stable"] is None


def test_pll_levels_carry_the_closed_loop_prediction(capsys):
    assert main(["pll", "duffing", "--levels", "0.01:0.02:2"]) == 0
    out = capsys.readouterr().out
    assert "closed loop" in out.splitlines()[0] and out.count("  stable ") == 2
    rec = _json(["pll", "duffing", "--levels", "0.01:0.02:2", "--json"], capsys)
    assert all(lv["solution"]["pll_stable"] is True and "followed" not in lv for lv in rec["levels"])
