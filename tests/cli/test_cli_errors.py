"""The nfa command's error contract: bad input is one line on stderr and exit status 2."""
import pytest

from compare.cli import main, parse_range
from systems import InputError

BAD = [
    (["frobnicate"], "invalid choice"),
    (["solve", "nosuch", "--amplitude", "0.1"], "unknown system 'nosuch'"),
    (["solve", "duffing", "--amplitude", "-0.5"], "--amplitude must be positive"),
    (["solve", "duffing", "--amplitude", "nan"], "--amplitude must be finite"),
    (["solve", "duffing"], "exactly one of --amplitude, --force, --voltage"),
    (["solve", "duffing", "--amplitude", "0.1", "--force", "0.1"], "exactly one of"),
    (["solve", "duffing", "--voltage", "1"], "--voltage is the level of the ec scenario"),
    (["solve", "duffing", "--amplitude", "0.1", "--harmonics", "0"], "--harmonics must be >= 1"),
    (["solve", "duffing", "--amplitude", "0.1", "--set", "k_nl"], "--set expects NAME=VALUE"),
    (["solve", "duffing", "--amplitude", "0.1", "--set", "zz=1"], "unknown parameter 'zz'"),
    (["solve", "duffing", "--amplitude", "0.1", "--set", "m=0"], "m must be positive"),
    (["solve", "duffing", "--amplitude", "0.1", "--set", "k=-1"], "k must be positive"),
    (["solve", "duffing", "--amplitude", "0.1", "--set", "k=x"], "value must be a number"),
    (["solve", "duffing", "--amplitude", "0.1", "--scenario", "ec", "--set", "shaker.R=-1"], "shaker.R must be positive"),
    (["solve", "duffing", "--amplitude", "0.1", "--scenario", "ec", "--set", "shaker.Q=1"], "unknown shaker parameter"),
    (["backbone", "duffing", "--amplitudes", "1:0.5:3"], "STOP must exceed START"),
    (["backbone", "duffing", "--amplitudes", "0.1:0.5"], "START:STOP:COUNT"),
    (["backbone", "duffing", "--amplitudes", "0.1:0.5:1"], "COUNT must be >= 2"),
    (["backbone", "duffing", "--amplitudes", "0.1:0.5:2.5"], "COUNT must be an integer"),
    (["analytic", "duffing", "--amplitude", "0"], "--amplitude must be positive"),
    (["pll", "duffing", "--levels", "0.01:0.02"], "--levels must be START:STOP:COUNT"),
    (["pll", "duffing", "--levels", "0.01:0.02:0"], "--levels COUNT must be >= 1"),
    (["pll", "duffing", "--levels", "0.01:0.02:2", "--seed", "-1"], "--seed must be >= 0"),
    (["solve", "duffing", "--solver", "pll", "--force", "-0.01"], "--force must be positive"),
    # issue 18, item 2: every size bounded before anything is allocated, the memory it would need named
    (["solve", "duffing", "--amplitude", "0.5", "--harmonics", "100000000"],
     "--harmonics must be in [1, 255], got 100000000 (a solve would need about"),
    (["solve", "duffing", "--solver", "shooting", "--amplitude", "0.5", "--harmonics", "256"],
     "--harmonics must be in [1, 255]"),
    (["solve", "duffing", "--solver", "pll", "--force", "0.01", "--harmonics", "64"], "--harmonics must be in [1, 63]"),
    (["pll", "duffing", "--levels", "0.01:0.04:1e9"], "--levels COUNT must be in [1, 1000], got 1000000000 (the time"),
    (["backbone", "duffing", "--amplitudes", "0.01:0.04:1e9"], "--amplitudes COUNT must be in [2, 10000]"),
    (["backbone", "duffing", "--amplitudes", "0.01:0.04:1e300"], "got 1.00e+300"),
    # item 3: one line, not a traceback
    (["backbone", "duffing", "--solver", "pll"], "--solver pll has no continuation"),
    (["backbone", "duffing", "--amplitudes", "0.1:0.2:2", "--csv", "/nonexistent/x.csv"],
     "--csv: directory /nonexistent does not exist"),
    (["backbone", "duffing", "--amplitudes", "0.1:0.2:2", "--csv", "table.txt"], "--csv must be a file name ending in .csv"),
    (["pll", "duffing", "--levels", "0.01:0.02:1", "--plot", "/nonexistent/x.png"], "--plot: directory /nonexistent"),
    (["pll", "duffing", "--levels", "0.01:0.02:1", "--plot", "x.unknownext"], "--plot must be a file name ending in"),
    (["solve", "duffing", "--force", "1e300"], "--force must be of magnitude in [1e-30, 1e+30]"),
    (["solve", "duffing", "--scenario", "ec", "--voltage", "1e300"], "--voltage must be of magnitude in [1e-30, 1e+30]"),
    (["solve", "duffing", "--amplitude", "0.5", "--set", "k_nl=1e300"], "k_nl must be 0 or of magnitude in [1e-30, 1e+30]"),
    (["solve", "duffing", "--amplitude", "0.5", "--set", "m=1e300"], "m must be of magnitude in [1e-30, 1e+30]"),
    (["solve", "duffing", "--amplitude", "0.5", "--set", "m=1e-300"], "m must be of magnitude in [1e-30, 1e+30]"),
    (["solve", "duffing", "--amplitude", "0.5", "--scenario", "ec", "--set", "shaker.G=1e300"], "G must be of magnitude"),
    (["backbone", "duffing", "--amplitudes", "1e-300:0.1:3"], "--amplitudes START must be of magnitude"),
    (["solve", "duffing", "--amplitude", "0.5", "--set", "k_nl=inf"], "--set k_nl: value must be finite"),
    # item 5: no silent loosening, errors name the option the user gave
    (["solve", "duffing", "--amplitude", "0.5", "--set", "k=0"], "k must be positive, got 0.0"),
    (["solve", "contact", "--amplitude", "0.5", "--set", "k=0"], "k must be positive, got 0.0"),
    (["pll", "duffing", "--levels", "0.01:0.02:2", "--noise", "0"], "--noise must be >= 26.02 dB"),
    (["pll", "duffing", "--levels", "0.01:0.02:2", "--noise", "-20"], "10^(-SNR/20) = 10 rad, would exceed 0.05 rad"),
    (["pll", "duffing", "--levels", "0.01:0.02:2", "--noise", "nan"], "--noise must be finite"),
    (["pll", "duffing", "--levels", "0.01:0.02:2", "--settle-tol", "0.2"], "--settle-tol must be in (0, 0.05] rad"),
    (["pll", "duffing", "--levels", "0.01:0.02:2", "--mode", "voltage"], "--mode voltage needs a shaker"),
    (["pll", "duffing", "--levels", "0.01:0.02:2", "--shaker", "bk4809", "--mode", "force"], "--mode force is not available"),
]


@pytest.mark.parametrize("argv, message", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_is_one_line_and_status_2(argv, message, capsys):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("nfa: error: ")
    assert message in err


def test_parse_range_is_inclusive():
    assert parse_range("0.1:0.5:5").tolist() == pytest.approx([0.1, 0.2, 0.3, 0.4, 0.5], abs=1e-15)
    with pytest.raises(InputError, match="START must be positive"):
        parse_range("0:1:3")


def test_systems_lists_every_preset_and_shaker(capsys):
    assert main(["systems"]) == 0
    out = capsys.readouterr().out
    for name in ("duffing", "contact", "jenkins", "duffing2dof", "sandia_50lbf", "modal_shop_100lbf", "bk4809"):
        assert name in out
    assert "k_nl=0.5" in out and "x_g=0.5" in out and "preload=-1" in out
