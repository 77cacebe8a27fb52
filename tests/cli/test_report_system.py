"""nfa report --system: the report of one structure (a preset or a system file)."""
import csv

from compare.cli import main


def test_report_of_a_system_file(tmp_path, capsys):
    """chain3_joint restated as a file: every grid point solved by hb (15, 31), shooting and the
    EPMC backbone, cross-checked within the solvers' own estimates, and written."""
    src = (tmp_path / "joint.toml")
    src.write_text('[linear]\ngenerator = "chain"\nn = 3\nm = 1.0\nk = 1.0\nalpha = 0.0\nbeta = 0.02\n'
                   '[[elements]]\ntype = "jenkins"\ndofs = [1, 2]\nk_T = 2.0\nmu = 0.1\nk_N = 1.0\n'
                   'k_2 = 1.0\npreload = -0.5\n[excitation]\ndrive_dof = 0\namplitude_range = [0.01, 0.5]\n')
    out = tmp_path / "r"
    assert main(["report", "--system", str(src), "--quick", "--out", str(out)]) == 0
    assert "joint: 4/4 cross-checks passed - PASS" in capsys.readouterr().out
    rows = list(csv.DictReader(open(out / "data" / "points.csv")))
    assert len(rows) == 4 and all(r["passed"] == "True" for r in rows)
    # stuck at the low end: the joint is a spring, every identifier is the mode's damping
    low = rows[0]
    assert abs(float(low["zeta_frf"]) / float(low["zeta_mode"]) - 1) < 1e-3
    assert (out / "system.png").stat().st_size > 10_000 and (out / "index.html").is_file()


def test_report_system_errors(tmp_path, capsys):
    assert main(["report", "--system", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "r")]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["report", "--set", "c=1", "--out", str(tmp_path / "r")]) == 2
    assert "--set applies to nfa report --system only" in capsys.readouterr().err
