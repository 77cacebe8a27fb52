"""Fuzz every ``nfa`` subcommand's options (issue 18): no traceback, exit status 0, 1 or 2, bad
input as one line on stderr with nothing on stdout, no numpy warning printed, and no hang.

``main(argv)`` runs in-process. The values mix hostile ones (0, negatives, nan, inf, 1e300,
1e-300, out-of-range magnitudes, text, empty strings, huge counts, unwritable or occupied output
paths) with a few cheap valid ones. Valid runs that take minutes by design (a shaker with the
shooting solver or the simulated PLL, a full crosscheck, a report) are drawn only together with
an invalid argument, so their checks are fuzzed but not their computation (the crossval tests run
it). The time limit per case is a hang guard, not a performance claim.
"""
import contextlib
import faulthandler
import io
import os
import signal
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from compare.cli import main

HANG = 120  # s per case

BAD_NUMBERS = ["0", "-1", "-0.5", "1e300", "-1e300", "1e-300", "nan", "inf", "-inf", "abc", "", "1e31",
               "1e-31", "0x10", "1,5"]
BAD_HARMONICS = ["0", "-5", "1e8", "100000000", "256", "x", "", "3.5"]
BAD_RANGES = ["0.3:0.1:2", "0:1:2", "0.01:0.02", "a:b:c", "0.01:0.02:1e9", "0.01:0.02:0", "0.01:0.02:2.5",
              "nan:1:2", "1e-300:1:2", "0.01:1e300:2", "", ":::", "0.01:0.02:-1", "0.01:0.02:1e300"]
BAD_FILES = ["/nonexistent/x.csv", "x.txt", "afile/x.csv", "mydir", "figs.png", "", "/proc/x.csv"]
CHEAP_RANGES = ["0.01:0.02:2", "0.05:0.1:2"]
PARAMS = ["m", "c", "k", "k_nl", "k_p", "x_g", "c_1", "k_1", "k_2", "k_N", "k_T", "mu", "preload", "zz", "",
          "shaker.R", "shaker.G", "shaker.L", "shaker.zz"]


SMALLEST_STUDY = Path(__file__).resolve().parents[2] / "examples" / "studies" / "smallest.toml"


def _pick(items):
    return st.sampled_from(items)


def _opt(option, values):
    return [[option, v] for v in values]


# Each subcommand is a list of slots (good token lists, hostile token lists, required). A case
# takes its required slots and some optional ones, each with a good value, except at most one
# slot, which gets a hostile value: about half the cases are valid runs, and every error case
# has one cause (so the message can be read against it).
SYSTEM = ([["duffing"], ["contact"], ["jenkins"], ["duffing2dof"]], [["nosuch"], [""], ["DUFFING"]], True)
SOLVER = (_opt("--solver", ["hb", "shooting", "pll"]), [["--solver", "PLL"], ["--solver"]], False)
SCENARIO = (_opt("--scenario", ["baseline", "mppr", "ec"]), [["--scenario", "xx"]], False)
HARMONICS = (_opt("--harmonics", ["1", "3", "7"]), _opt("--harmonics", BAD_HARMONICS), False)
# k_1 = 0 is valid and slow: a Jenkins oscillator without its linear spring, 70 s a shooting point
SET = (_opt("--set", ["m=2", "c=0.1"]),
       _opt("--set", [f"{n}={v}" for n in PARAMS for v in BAD_NUMBERS if (n, v) != ("k_1", "0")]
            + ["k_nl", "=1", "m="]), False)
JSON = ([["--json"]], [], False)
# every --out here is refused: a valid one is a full report (tests/cli/test_report_out.py)
REFUSED_OUT = _opt("--out", ["", ".", "..", "afile", "mydir", "afile/rep", "/proc/rep", " "])

SLOTS = {
    "solve": [SYSTEM, SOLVER, SCENARIO, HARMONICS, SET, JSON,
              ([["--amplitude", "0.1"], ["--amplitude", "0.3"], ["--force", "0.01"]],
               [[o, v] for o in ("--amplitude", "--force", "--voltage") for v in BAD_NUMBERS]
               + [["--amplitude", "0.1", "--force", "0.1"], [], ["--voltage", "0.1"]], True),
              ([["--shaker", "bk4809"]], [["--shaker", "nosuch"]], False)],
    "backbone": [SYSTEM, SOLVER, SCENARIO, HARMONICS, SET, JSON, ([["--quiet"]], [], True),
                 (_opt("--amplitudes", CHEAP_RANGES), _opt("--amplitudes", BAD_RANGES), False),
                 ([["--csv", "out.csv"]], _opt("--csv", BAD_FILES), False)],
    "pll": [SYSTEM, SET, JSON, (_opt("--levels", CHEAP_RANGES), _opt("--levels", BAD_RANGES), True),
            (_opt("--mode", ["force", "amplitude"]), _opt("--mode", ["voltage", "xx"]), False),
            ([["--shaker", "sandia_50lbf"]], [["--shaker", "nosuch"]], False),
            (_opt("--noise", ["26.1", "40", "300"]), _opt("--noise", BAD_NUMBERS), False),
            ([["--seed", "7"]], _opt("--seed", ["-1", "1.5", "x"]), False),
            (_opt("--settle-tol", ["0.05", "1e-4"]), _opt("--settle-tol", BAD_NUMBERS + ["0.06"]), False),
            (_opt("--plot", ["fig.png", "fig.pdf"]), _opt("--plot", BAD_FILES + ["x.unknownext", "figs"]), False),
            ([["--accept-jumps"]], [], False)],
    "analytic": [SYSTEM, SET, JSON,
                 (_opt("--amplitude", ["0.1", "3", "1e30", "1e-30"]), _opt("--amplitude", BAD_NUMBERS) + [[]], True),
                 (_opt("--approximation", ["first", "with-mean", "second", "second-fundamental"]),
                  _opt("--approximation", ["third"]), False)],
    # a valid crosscheck is seconds to minutes of solves: only the cheapest, duffing --quick at
    # baseline or mppr, is drawn valid
    "crosscheck": [([["duffing"]], [["nosuch"], [""], ["duffing2dof"]], True),
                   (_opt("--scenario", ["baseline", "mppr"]), _opt("--scenario", ["xx"]), False),
                   ([["--quick"]], [], True)],
    "report": [(REFUSED_OUT, REFUSED_OUT, True), ([["--quick"]], [], False)],
    # a valid study starts a cluster: every --out here is refused (tests/studies run studies)
    "study": [([[str(SMALLEST_STUDY)]], [["nosuch.toml"], ["afile"], ["mydir"], [""], ["figs.png"]], True),
              (REFUSED_OUT, REFUSED_OUT, True),
              ([["--workers", "2"]], _opt("--workers", ["0", "-1", "x", "2000", "1.5", ""]), False),
              ([["--scheduler", "tcp://127.0.0.1:1"]], [["--scheduler"]], False),
              ([["--resume"]], [], False), ([["--quiet"]], [], False)],
}


def _heavy(argv) -> bool:
    """A valid run that takes minutes by design: the shaker with shooting or the simulated PLL
    (the crossval tests run those)."""
    shaker = "ec" in argv or "--shaker" in argv
    return shaker and ("pll" in argv or "shooting" in argv)


@st.composite
def command(draw, name):
    slots = SLOTS[name]
    hostile = draw(st.one_of(st.none(), _pick([i for i, s in enumerate(slots) if s[1]])))
    argv = [name]
    for i, (good, bad, required) in enumerate(slots):
        if i == hostile:
            argv += draw(_pick(bad))
        elif required or draw(st.booleans()):
            argv += draw(_pick(good)) if good else []
    assume(hostile is not None or not _heavy(argv))
    return argv


# tokens without a subcommand that would start minutes of valid work on its own (report)
JUNK = st.lists(st.one_of(_pick(["systems", "solve", "backbone", "pll", "crosscheck", "analytic", "--help",
                                 "-h", "--json", "--set", "--out", "--levels", "--"]),
                          st.text(max_size=8)), max_size=4)


class _Hang(BaseException):
    pass


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory):
    """A working directory with a regular file, a directory of the user's files and a directory
    named like a figure, to aim the output options at."""
    d = tmp_path_factory.mktemp("fuzz")
    (d / "afile").write_text("")
    (d / "mydir").mkdir()
    (d / "mydir" / "notes.txt").write_text("mine")
    (d / "figs.png").mkdir()
    old = os.getcwd()
    os.chdir(d)
    yield d
    os.chdir(old)


def _alarm(signum, frame):
    raise _Hang()


def run_case(argv, sandbox):
    out, err = io.StringIO(), io.StringIO()
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(HANG)
    faulthandler.dump_traceback_later(2 * HANG, exit=True)  # a hang inside compiled code
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
    except _Hang:
        pytest.fail(f"nfa {argv}: no exit after {HANG} s")
    except BaseException as exc:  # a traceback
        pytest.fail(f"nfa {argv}: {type(exc).__name__}: {exc}")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
        faulthandler.cancel_dump_traceback_later()
    out, err = out.getvalue(), err.getvalue()
    where = f"nfa {argv} -> {code}\nstdout: {out[-500:]!r}\nstderr: {err[-500:]!r}"
    assert code in (0, 1, 2), where
    assert "Traceback" not in err and "Warning:" not in err, where
    if code == 2:
        assert out == "" and err.count("\n") == 1 and err.startswith("nfa: error: "), where
    if code == 1:
        assert out or err.startswith("nfa: the computation failed"), where
    assert (sandbox / "mydir" / "notes.txt").read_text() == "mine"
    assert not (sandbox / "figs.png").exists() or not any((sandbox / "figs.png").iterdir())
    assert not (sandbox / "figs.png.png").exists() and not (sandbox / "mydir.png").exists()


# examples per subcommand: sized for about a minute on two cores (a valid PLL case is seconds)
CASES = {"solve": (command("solve"), 30), "backbone": (command("backbone"), 20), "pll": (command("pll"), 10),
         "analytic": (command("analytic"), 60), "crosscheck": (command("crosscheck"), 8),
         "report": (command("report"), 16), "study": (command("study"), 16), "systems": (st.just(["systems"]), 1),
         "junk": (JUNK, 60)}


@pytest.mark.parametrize("name", CASES)
def test_every_subcommand_survives_hostile_options(name, sandbox):
    strategy, n = CASES[name]

    @settings(max_examples=n, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(strategy)
    def case(argv):
        run_case(argv, sandbox)

    case()


def test_the_fuzz_reaches_valid_runs_and_errors(sandbox):
    """The strategies are not all errors: a few cheap valid runs of each solver are among them."""
    for argv in (["solve", "duffing", "--solver", "shooting", "--amplitude", "0.1", "--harmonics", "3"],
                 ["backbone", "contact", "--amplitudes", "0.05:0.1:2", "--csv", "out.csv", "--quiet"],
                 ["pll", "duffing", "--levels", "0.01:0.02:2", "--plot", "fig.png", "--noise", "40"]):
        run_case(argv, sandbox)
    assert (sandbox / "out.csv").is_file() and (sandbox / "fig.png").is_file()
