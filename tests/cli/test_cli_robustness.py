"""Issue 18 beyond one-line errors: broken pipes, collected warnings, the PLL's stated lock
tolerances and jumps, output paths, numerical failures, and the Python API's bounds and types."""
import json
import os
import subprocess
import sys
import warnings

import matplotlib
import numpy as np
import pytest

from compare import cli
from compare.cli import main
from compare.outputs import PLOT_EXTENSIONS
from systems import InputError, Status, make_system
from systems.limits import MAX_HARMONICS, MEMORY_BUDGET


# ---- item 3: a broken pipe is quiet ---------------------------------------------------------

def test_a_broken_pipe_exits_quietly():
    """``nfa ... | head``: the reader goes away before the output is written."""
    p = subprocess.Popen([sys.executable, "-c", "import sys; from compare.cli import main; sys.exit(main())",
                          "backbone", "duffing", "--amplitudes", "0.1:0.5:3", "--json", "--quiet"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()  # nothing will read: the first write breaks the pipe
    err = p.stderr.read().decode()
    assert p.wait(timeout=120) == 141
    assert err == ""


def test_broken_pipe_in_process(monkeypatch):
    class Closed:
        def write(self, _):
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self):
            pass

    monkeypatch.setattr(sys, "stdout", Closed())
    assert main(["systems"]) == 141


# ---- item 5: numpy warnings become the result's message --------------------------------------

def test_solver_warnings_are_collected_into_the_record(monkeypatch, capsys):
    import hb

    real = hb.solve_point

    def noisy(*args, **kw):
        warnings.warn("overflow encountered in multiply", RuntimeWarning)
        warnings.warn("overflow encountered in multiply", RuntimeWarning)
        warnings.warn("divide by zero encountered in divide", RuntimeWarning)
        return real(*args, **kw)

    monkeypatch.setattr(hb, "solve_point", noisy)
    assert main(["solve", "duffing", "--amplitude", "0.3", "--json"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    rec = json.loads(out)
    assert rec["warnings"] == ("numerical warnings: overflow encountered in multiply (x2), "
                               "divide by zero encountered in divide")
    assert main(["solve", "duffing", "--amplitude", "0.3"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and "status: converged" in out and "(numerical warnings: overflow" in out


def test_a_numerical_failure_is_one_line_and_status_1(monkeypatch, capsys):
    """A step numpy cannot take (here a singular matrix put into shooting's linear guess; the
    undamped system that once caused it converges now) is one line and exit status 1."""
    import shooting.orbit.api
    from compare import orbits

    def singular(*args, **kwargs):
        raise np.linalg.LinAlgError("Singular matrix")

    orbits.forget()   # a curve an earlier test followed would answer without the linear guess
    monkeypatch.setattr(shooting.orbit.api, "_linear_guess", singular)
    assert main(["solve", "duffing", "--solver", "shooting", "--amplitude", "0.3"]) == 1
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert err.startswith("nfa: the computation failed: LinAlgError")
    monkeypatch.undo()
    assert main(["solve", "duffing", "--solver", "shooting", "--amplitude", "0.3", "--set", "c=0"]) == 0
    assert "status: converged" in capsys.readouterr().out


# ---- item 5: the PLL's lock tolerance never changes silently ---------------------------------

def test_noise_states_the_lock_tolerances_it_derives(capsys):
    assert main(["pll", "duffing", "--levels", "0.01:0.01:1", "--noise", "40", "--json"]) == 0
    out = capsys.readouterr().out
    rec = json.loads(out)
    rel = 10.0 ** (-40.0 / 20.0)
    assert rec["tolerances"] == {"settle_tol": rel, "drift_tol": rel, "hold_tol": rel, "max_hold_factor": 1.0}
    assert rec["levels"][0]["solution"]["settings"]["settle_tol"] == rel  # in the record's settings
    assert rec["levels"][0]["solution"]["residual"] < 0.05  # a lag error that is phase resonance


def test_the_table_states_the_lock_tolerances(monkeypatch, capsys):
    import shooting.pll.experiment as ex

    monkeypatch.setattr(ex, "run_experiment", lambda *a, **k: _fake_run(Status.NOT_SETTLED))
    assert main(["pll", "duffing", "--levels", "0.01:0.01:1", "--noise", "40"]) == 1
    out = capsys.readouterr().out
    assert ("lock tolerances: settle_tol 0.01, drift_tol 0.01, hold_tol 0.01, max_hold_factor 1 "
            "(--noise 40 dB: max(default, 10^(-SNR/20)))") in out


def test_noise_never_tightens_below_the_defaults():
    from compare.pll_cli import lock_tolerances
    from shooting.pll.experiment import ExperimentOptions

    args = cli.build_parser().parse_args(["pll", "duffing", "--levels", "0.01:0.02:2", "--noise", "300"])
    kw, default = lock_tolerances(args), ExperimentOptions()
    assert kw["settle_tol"] == default.settle_tol and kw["drift_tol"] == default.drift_tol


def _fake_run(status):
    from shooting.pll.experiment import LevelResult, PLLRun
    from systems import Branch

    lv = LevelResult(level=0.01, status=status, solution=None, t_start=0.0, t_end=1.0, settle_periods=1,
                     hold_periods=0, max_eps=0.0, message="jumped from here to there")
    return PLLRun(system="duffing", mode="force", branch=Branch(solutions=(), stop=Status.TARGET_REACHED,
                                                                  message=""),
                  levels=(lv,), history={}, gains={}, settings={})


@pytest.mark.parametrize("status, accept, code", [(Status.JUMPED, False, 1), (Status.JUMPED, True, 0),
                                                   (Status.CONVERGED, False, 0)])
def test_a_jump_fails_unless_accepted(monkeypatch, capsys, status, accept, code):
    import shooting.pll.experiment as ex

    monkeypatch.setattr(ex, "run_experiment", lambda *a, **k: _fake_run(status))
    argv = ["pll", "duffing", "--levels", "0.01:0.01:1"] + (["--accept-jumps"] if accept else [])
    assert main(argv) == code
    out = capsys.readouterr().out
    if status is Status.JUMPED:
        assert "jumped between branches" in out and ("accepted" in out) == accept


# ---- item 3 and 5: output paths --------------------------------------------------------------

def test_plot_into_a_directory_is_refused_and_writes_nothing_beside_it(tmp_path, capsys):
    d = tmp_path / "figs.png"
    d.mkdir()
    for target in (tmp_path / "figs", d):
        assert main(["pll", "duffing", "--levels", "0.01:0.02:1", "--plot", str(target)]) == 2
    err = capsys.readouterr().err
    assert "figs.png is a directory" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figs.png"] and not any(d.iterdir())


def test_csv_into_a_file_below_a_regular_file_is_refused_before_the_run(tmp_path, monkeypatch, capsys):
    (tmp_path / "afile").write_text("")
    monkeypatch.setattr(cli, "_backbone", lambda *a: pytest.fail("the computation started"))
    assert main(["backbone", "duffing", "--csv", str(tmp_path / "afile" / "x.csv")]) == 2
    assert "is not a directory" in capsys.readouterr().err


def test_every_plot_extension_is_one_matplotlib_writes():
    from matplotlib.backend_bases import FigureCanvasBase

    assert matplotlib.get_backend()  # imported
    assert {e[1:] for e in PLOT_EXTENSIONS} <= set(FigureCanvasBase.get_supported_filetypes())


# ---- item 2 and 5: the Python API --------------------------------------------------------------

def test_api_harmonics_are_bounded_and_typed():
    import hb
    import shooting

    duffing = make_system("duffing")
    for solve in (hb.solve_point, shooting.solve_point):
        with pytest.raises(InputError, match=r"harmonics must be in \[1, 255\], got 100000000 \(a solve would"):
            solve(duffing, amplitude=0.5, harmonics=100_000_000)
        with pytest.raises(InputError, match="harmonics must be an integer, got '15'"):
            solve(duffing, amplitude=0.5, harmonics="15")
    assert MAX_HARMONICS == 255


def test_api_samples_and_memory_are_bounded():
    import hb
    from shooting.pll.loop import PLLOptions

    with pytest.raises(InputError, match=r"n_samples must be in \[3, 131072\]"):
        hb.HBOptions(n_samples=10**9)
    with pytest.raises(InputError, match=r"steps_per_period must be in \[16, 131072\]"):
        PLLOptions(steps_per_period=10**9)
    with pytest.raises(InputError, match="more than the 2 GB budget"):
        hb.solve_point(make_system("contact"), amplitude=0.5, harmonics=255, options=hb.HBOptions(n_samples=2**17))
    assert MEMORY_BUDGET == 2 * 2**30


def test_api_system_names_and_parameters_are_typed():
    with pytest.raises(InputError, match="system name must be a string, got list"):
        make_system(["duffing"])
    with pytest.raises(InputError, match="m must be a finite real number, got '1'"):
        make_system("duffing", m="1")
    with pytest.raises(InputError, match="k_nl must be a finite real number, got True"):
        make_system("duffing", k_nl=True)
    params = make_system("duffing", m=2, k_nl=0).parameters
    assert params == {"m": 2.0, "c": 0.05, "k": 1.0, "k_nl": 0.0}
    assert all(type(v) is float for v in params.values())


def test_api_levels_overflowing_the_physics_are_refused():
    import hb
    import shooting

    duffing = make_system("duffing")
    for solve in (hb.solve_point, shooting.solve_point):
        for level in ("amplitude", "force"):
            with pytest.raises(InputError, match=rf"{level} must be of magnitude in \[1e-30, 1e\+30\]"):
                solve(duffing, **{level: 1e300})
    with pytest.raises(InputError, match=r"voltage must be of magnitude"):
        hb.solve_point(duffing, scenario="ec", voltage=1e300)


@pytest.mark.parametrize("preset, expect", [({}, "1"), ({"OMP_NUM_THREADS": "2"}, None)])
def test_one_blas_thread_per_process_unless_the_user_chose(preset, expect):
    """docs/cli.md "Threads": importing the command line sets the BLAS thread variables to 1
    before numpy loads, and leaves them alone when the user set one."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")} | preset
    code = "import os, compare.cli; print(os.environ.get('OPENBLAS_NUM_THREADS'))"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == str(expect)
