"""The study file (issue 16, item 1): rows as documented, and every mistake one line, exit 2,
before anything runs."""
import sys
from pathlib import Path

import numpy as np
import pytest

from compare.cli import main
from compare.study.spec import load, parse, tomllib
from systems import InputError

# the smallest study file, as written
SMALLEST = (Path(__file__).parents[2] / "examples" / "studies" / "smallest.toml").read_text()


def study(text):
    return parse(tomllib.loads(text))


def test_grids_are_crossed_first_name_slowest():
    rows = study(SMALLEST).rows()
    assert len(rows) == 9
    assert [r["mu"] for r in rows] == [0.15] * 3 + [0.2] * 3 + [0.25] * 3
    assert [r["c_1"] for r in rows[:3]] == np.linspace(0.005, 0.015, 3).tolist()


def test_draws_are_joint_reproducible_and_crossed_with_the_grid():
    text = """system = "jenkins"
task = "solve"
draws = 50
seed = 7
[options]
amplitude = 0.01
scenario = "ec"
[vary.mu]
normal = [0.2, 0.01]
[vary.shaker.k_s2]
lognormal = [4e6, 0.3]
[vary.harmonics]
values = [7, 15]
"""
    s = study(text)
    rows = s.rows()
    assert len(rows) == 100 and s.names == ("mu", "shaker.k_s2", "harmonics")
    assert rows == study(text).rows()  # same seed, same draws
    first, second = rows[:50], rows[50:]
    assert [r["mu"] for r in first] == [r["mu"] for r in second]  # the same draws at each grid point
    assert {r["harmonics"] for r in first} == {7} and [r["draw"] for r in first] == list(range(50))
    rng = np.random.default_rng(7)
    assert [r["mu"] for r in first] == rng.normal(0.2, 0.01, 50).tolist()
    assert [r["shaker.k_s2"] for r in first] == (4e6 * np.exp(rng.normal(0.0, 0.3, 50))).tolist()


def test_geomspace_uniform_and_the_quoted_shaker_name():
    s = study('system = "duffing"\ntask = "solve"\ndraws = 3\nseed = 0\n[options]\nforce = 0.01\n'
              '[vary.k_nl]\ngeomspace = [0.1, 10, 3]\n[vary."shaker.c_s2"]\nuniform = [1, 2]\n')
    rows = s.rows()
    assert [r["k_nl"] for r in rows[::3]] == pytest.approx([0.1, 1.0, 10.0])
    assert all(1 <= r["shaker.c_s2"] < 2 for r in rows)


BAD = [
    ('system = "jenkins"\ntask = "solve"\n[options]\namplitude = 0.01\n[vary.muu]\nvalues = [1]\n',
     "unknown name 'muu'"),
    ('system = "jenkins"\ntask = "solve"\n[options]\namplitude = 0.01\n[vary.mu]\nlinspace = [0.1, 0.1, 3]\n',
     "the range is empty"),
    ('system = "jenkins"\ntask = "solve"\n[options]\namplitude = 0.01\n[vary.mu]\nvalues = []\n',
     "must be a non-empty list"),
    ('system = "jenkins"\ntask = "solve"\n[options]\namplitude = 0.01\n[vary.mu]\nlinspace = [0.1, 0.2, 0]\n',
     "count must be >= 1"),
    ('system = "jenkins"\ntask = "solve"\ndraws = 5\nseed = 1\n[options]\namplitude = 0.01\n'
     '[vary.mu]\nnormal = [0.2, -0.1]\n', "standard deviation must be >= 0"),
    ('system = "jenkins"\ntask = "solve"\ndraws = 5\nseed = 1\n[options]\namplitude = 0.01\n'
     '[vary.mu]\nuniform = [0.3, 0.2]\n', "need low < high"),
    ('system = "jenkins"\ntask = "solve"\n[options]\namplitude = 0.01\n[vary.mu]\nnormal = [0.2, 0.1]\n',
     "needs draws = N and seed = S"),
    ('system = "jenkins"\ntask = "solve"\ndraws = 5\n[options]\namplitude = 0.01\n', "draws and seed apply"),
    ('system = "jenkins"\ntask = "solve"\n[options]\namplitude = 0.01\n[vary.shaker.Q]\nvalues = [1]\n',
     "unknown shaker parameter 'Q'"),
    ('system = "jenkins"\ntask = "solve"\n[options]\namplitud = 0.01\n', "unknown option 'amplitud'"),
    ('system = "jenkins"\ntask = "solve"\n[options]\nsolver = "hb"\n', "exactly one of amplitude, force, voltage"),
    ('system = "jenkins"\ntask = "fly"\n', "task must be one of"),
    ('system = "nosuch"\ntask = "solve"\n', "system must be one of"),
    ('system = "jenkins"\ntask = "solve"\nfoo = 1\n', "unknown key 'foo'"),
    ('system = "jenkins"\ntask = "solve"\n[options]\namplitude = 0.01\n[vary.mu]\nvalues = [0.1, -0.1]\n',
     "task 1 (mu = -0.1): mu must be"),
    ('system = "jenkins"\ntask = "solve"\ndraws = 200\nseed = 3\n[options]\namplitude = 0.01\n'
     '[vary.m]\nnormal = [1, 1]\n', "m must be positive"),
    ('system = "jenkins"\ntask = "solve"\n[options]\namplitude = 0.01\n[vary.harmonics]\nvalues = [15, 300]\n',
     "harmonics must be in [1, 255]"),
    ('system = "jenkins"\ntask = "solve"\ndraws = 2\nseed = 0\n[options]\namplitude = 0.01\n'
     '[vary.harmonics]\nnormal = [15, 1]\n', "takes integers"),
    ('system = "jenkins"\ntask = "crosscheck"\n[vary.mu]\nvalues = [0.1, 0.2]\n', "cannot vary the system parameter"),
    ('system = "duffing"\ntask = "pll"\n[options]\nlevels = [0.01, 0.02, 2]\nnoise = 20\n', "--noise must be >= 26.02 dB"),
    ('system = "duffing"\ntask = "pll"\n', "needs levels"),
    ('system = "duffing"\ntask = "solve"\n[options]\nvoltage = 1\n', "does not take voltage in scenario 'baseline'"),
    ('system = "jenkins"\ntask = "solve"\n[options]\namplitude = 0.01\n[vary.mu]\nvalues = [0.1]\n[set]\nmu = 0.2\n',
     "'mu' is also fixed in [set]"),
    ('system = "duffing"\ntask = "solve"\n[options]\namplitude = 0.1\n[vary.k]\nlinspace = [1, 2, 1000]\n'
     '[vary.c]\nlinspace = [0.01, 0.02, 1001]\n', "the number of tasks must be in [1, 1000000], got 1001000"),
    ("system = [", "not valid TOML"),
]


@pytest.mark.parametrize("text, message", BAD)
def test_a_bad_study_file_is_one_line_and_exit_2(tmp_path, capsys, text, message):
    f = tmp_path / "s.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert main(["study", str(f), "--out", str(out), "--quiet"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("nfa: error: ") and captured.err.count("\n") == 1, captured.err
    assert message in captured.err
    assert not out.exists()  # nothing ran, nothing was written


def test_a_missing_file_is_exit_2(tmp_path, capsys):
    assert main(["study", str(tmp_path / "none.toml")]) == 2
    assert "cannot read it" in capsys.readouterr().err


def test_without_dask_one_line_says_how_to_install(tmp_path, capsys, monkeypatch):
    f = tmp_path / "s.toml"
    f.write_text(SMALLEST)
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed raises ImportError
    assert main(["study", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err == "nfa: error: nfa study needs the studies extra (Dask, tqdm): pip install '.[studies]'\n"
    assert not (tmp_path / "out").exists()


def test_out_rules_before_any_work(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(SMALLEST)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    assert main(["study", str(f), "--out", str(mine)]) == 2
    assert "not written by nfa study" in capsys.readouterr().err
    assert (mine / "notes.txt").read_text() == "keep"
    assert main(["study", str(f), "--out", str(tmp_path / "new"), "--resume"]) == 2
    assert "no study to resume" in capsys.readouterr().err
    assert main(["study", str(f), "--workers", "0", "--out", str(tmp_path / "new")]) == 2
    assert "--workers must be in [1, 1024], got 0" in capsys.readouterr().err
    assert main(["study", str(f), "--workers", "2", "--scheduler", "tcp://127.0.0.1:1",
                 "--out", str(tmp_path / "new")]) == 2
    assert "with --scheduler the cluster's own workers run" in capsys.readouterr().err
    assert not (tmp_path / "new").exists()


def test_load_checks_every_row(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(SMALLEST)
    assert load(f).n_tasks == 9
    f.write_text(SMALLEST.replace("[0.15, 0.2, 0.25]", "[0.15, 0.2, -0.25]"))
    with pytest.raises(InputError, match=r"task 6 \(mu = -0.25, c_1 = 0.005\)"):
        load(f)


MY_DUFFING = """name = "my_duffing"
[linear]
M = [[1.0]]
C = [[0.05]]
K = [[1.0]]
[[elements]]
type = "cubic"
dof = 0
k_nl = 0.5
[excitation]
drive_dof = 0
response_dof = 0
"""


def test_a_system_file_beside_the_study_with_its_dotted_keys_varied(tmp_path):
    from compare.study.run import run_serial

    (tmp_path / "structures").mkdir()
    (tmp_path / "structures" / "my_duffing.toml").write_text(MY_DUFFING)
    f = tmp_path / "s.toml"
    f.write_text('system = "structures/my_duffing.toml"\ntask = "solve"\n[options]\namplitude = 0.5\n'
                 'harmonics = 7\n[vary.elements.0.k_nl]\nvalues = [0.4, 0.5]\n')
    study = load(f)
    assert study.names == ("elements.0.k_nl",)
    rows = run_serial(study)
    preset = run_serial(parse(tomllib.loads('system = "duffing"\ntask = "solve"\n[options]\namplitude = 0.5\n'
                                            'harmonics = 7\n[vary.k_nl]\nvalues = [0.4, 0.5]\n')))
    assert [r["omega"] for r in rows] == [r["omega"] for r in preset]  # the file is the preset
    f.write_text(f.read_text().replace("elements.0.k_nl", "elements.0.k_nll"))
    with pytest.raises(InputError, match="the file has no key 'elements.0.k_nll'"):
        load(f)
    f.write_text('system = "nope.toml"\ntask = "solve"\n')
    with pytest.raises(InputError, match="system file 'nope.toml' not found"):
        load(f)
