"""``nfa solve --harmonics auto --tol T`` and the error estimate in the output (issue 13 item 3)."""
import json

import pytest

from compare.cli import WARN_ESTIMATE, main


def _run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_auto_json_meets_the_tolerance(capsys):
    code, out, err = _run(["solve", "jenkins", "--amplitude", "0.36", "--harmonics", "auto", "--tol", "1e-5",
                           "--json"], capsys)
    rec = json.loads(out)
    assert code == 0 and rec["converged"], err
    # measured: the change from N_h = 63 to the returned 127 is 3.1e-6 in omega, 6.0e-6 in zeta
    # (from 31 to 63: 3.9e-5, 7.6e-5)
    assert rec["harmonics"] == 127 and max(rec["error_estimate"].values()) <= 1e-5
    auto = rec["settings"]["harmonics_auto"]
    assert auto["tol"] == 1e-5 and auto["outcome"] == "met at N_h = 127"
    assert [s["harmonics"] for s in auto["steps"]] == [31, 63, 127]


def test_auto_that_misses_the_tolerance_is_exit_1_and_leads_with_the_verdict(capsys):
    code, out, _ = _run(["solve", "jenkins", "--amplitude", "0.36", "--harmonics", "auto", "--tol", "1e-9"], capsys)
    first = out.splitlines()[0]
    assert code == 1
    assert first.startswith("jenkins [hb, baseline, N_h=255]: NOT CONVERGED: the error estimate did not fall "
                            "below the requested tolerance: the estimate at N_h = 255 is")
    assert "error estimate (relative): omega" in out


def test_human_output_warns_in_one_line_when_the_estimate_is_large(capsys):
    code, out, _ = _run(["solve", "jenkins", "--amplitude", "0.36", "--harmonics", "5"], capsys)
    warn = [line for line in out.splitlines() if "warning" in line]
    assert code == 0 and len(warn) == 1
    # measured: 8.9e-3 in omega, 1.8e-2 in zeta at N_h = 5
    assert warn[0].startswith(f"  warning: the error estimate exceeds {WARN_ESTIMATE:g} in omega (")
    assert warn[0].endswith("--harmonics auto --tol T raises N_h until it is below T")
    code, out, _ = _run(["solve", "jenkins", "--amplitude", "0.36"], capsys)   # 4.5e-4, 9.7e-4
    assert code == 0 and "warning" not in out and "error estimate (relative): omega 4.50e-04" in out


def test_shooting_json_carries_its_estimate(capsys):
    code, out, _ = _run(["solve", "duffing", "--solver", "shooting", "--amplitude", "0.5", "--json"], capsys)
    rec = json.loads(out)
    assert code == 0 and 0.0 <= max(rec["error_estimate"].values()) < 1e-10
    assert rec["settings"]["error_estimate_method"].startswith("shooting at rtol = 1e-14")


def test_backbone_points_carry_none(capsys):
    code, out, _ = _run(["backbone", "duffing", "--amplitudes", "0.1:0.2:2", "--json", "--quiet"], capsys)
    pts = json.loads(out)["points"]
    assert code == 0 and len(pts) == 2
    # grid mode solves points: each carries its estimate; continuation points do not
    assert all(p["error_estimate"] is not None for p in pts)
    code, out, _ = _run(["backbone", "duffing", "--json", "--quiet"], capsys)
    assert all(p["error_estimate"] is None for p in json.loads(out)["points"])


BAD = [
    (["--harmonics", "auto", "--tol", "-1"], "--tol must be in [1e-10, 0.1] (relative, in omega and zeta), got -1.0"),
    (["--harmonics", "auto", "--tol", "1"], "--tol must be in [1e-10, 0.1]"),
    (["--harmonics", "auto", "--tol", "nan"], "--tol must be finite"),
    (["--tol", "-1"], "--tol must be in [1e-10, 0.1]"),
    (["--tol", "1e-6"], "--tol applies only with --harmonics auto, got --harmonics 15"),
    (["--harmonics", "auto", "--solver", "shooting"], "--harmonics auto applies to nfa solve --solver hb only"),
    (["--harmonics", "auto", "--solver", "pll"], "--harmonics auto applies to nfa solve --solver hb only"),
    (["--harmonics", "0"], "--harmonics must be >= 1, got 0"),
    (["--harmonics", "many"], "argument --harmonics: must be an integer or 'auto', got 'many'"),
]


@pytest.mark.parametrize("extra,message", BAD)
def test_bad_values_are_exit_2_naming_the_parameter(extra, message, capsys):
    level = ["--force", "0.01"] if "pll" in extra else ["--amplitude", "0.5"]
    code, out, err = _run(["solve", "duffing", *level, *extra], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith("nfa: error: ") and message in err, err


def test_backbone_refuses_auto(capsys):
    code, out, err = _run(["backbone", "duffing", "--harmonics", "auto"], capsys)
    assert code == 2 and "--harmonics auto applies to nfa solve --solver hb only" in err
