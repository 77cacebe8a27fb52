"""The nfa command's documented outputs (docs/cli.md): --json keys, values, CSV."""
import csv
import json

import numpy as np
import pytest

from compare import analytic
from compare.cli import main
from systems import make_system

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
