"""``--scenario epmc`` through nfa solve / backbone: the record (docs/cli.md), both solvers
agree, and every command that cannot run it says so in one line with exit status 2."""
import json

import pytest

from compare.cli import main


def _json(argv, capsys):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_solve_epmc_record_both_solvers(capsys):
    recs = [_json(["solve", "duffing", "--solver", s, "--scenario", "epmc", "--amplitude", "0.5", "--json"], capsys)
            for s in ("hb", "shooting")]
    for r in recs:
        assert r["scenario"] == "epmc" and r["converged"] and r["force_amplitude"] == 0.0
        assert r["zeta"] == {} and r["zeta_multiharmonic"] is None
        assert r["zeta_epmc_mode"] == pytest.approx(r["xi"] / (2.0 * r["omega"]), rel=1e-15)
        assert r["xi"] == pytest.approx(0.05, rel=1e-9)     # xi = c / m: EPMC = MPPR on SDOF
    assert recs[0]["zeta_epmc_mode"] == pytest.approx(recs[1]["zeta_epmc_mode"], rel=1e-10)
    # shooting: the autonomous orbit's multipliers, the time shift's deflated: the conservative
    # family's 1 (xi = c/m)
    shot = recs[1]
    assert shot["stable"] is True and len(shot["floquet"]) == 1
    assert shot["floquet"][0] == pytest.approx([1.0, 0.0], abs=1e-8)
    assert "deflated" in shot["settings"]["stability"]
    assert recs[0]["settings"]["time_check"] == "passed"


def test_backbone_epmc(capsys):
    rec = _json(["backbone", "duffing2dof", "--scenario", "epmc", "--quiet", "--json"], capsys)
    assert rec["scenario"] == "epmc" and len(rec["points"]) > 5
    assert rec["points"][0]["zeta_epmc_mode"] == pytest.approx(0.01, rel=1e-3)   # the linear mode's


BAD = [
    (["solve", "duffing", "--solver", "pll", "--scenario", "epmc", "--amplitude", "0.5"], "does not run --scenario epmc"),
    (["backbone", "duffing", "--solver", "pll", "--scenario", "epmc", "--amplitudes", "0.1:0.2:2"],
     "does not run --scenario epmc"),
    (["solve", "duffing", "--scenario", "epmc", "--force", "0.5"], "autonomous"),
    (["solve", "duffing", "--scenario", "epmc", "--voltage", "1"], "--voltage is the level of the ec scenario"),
    (["solve", "duffing", "--scenario", "epmc", "--amplitude", "0.5", "--shaker", "bk4809"], "shaker applies only"),
    (["crosscheck", "duffing", "--scenario", "epmc"], "invalid choice: 'epmc'"),
]


@pytest.mark.parametrize("argv, message", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_epmc_refused_in_one_line(argv, message, capsys):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and message in err
