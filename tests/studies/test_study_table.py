"""The study's table and summary statistics, without Dask: a write cut short is redone on
resume, and the sensitivity ranking finds the input that moves zeta."""
import numpy as np
import pytest

from compare.study.spec import parse, tomllib
from compare.study.summary import _eta2, sensitivity
from compare.study.table import ResultTable, done_tasks, read
from systems import InputError

COLS = ["task", "mu", "point", "converged", "status"]


def test_rows_round_trip_and_a_cut_short_task_is_dropped(tmp_path):
    path = tmp_path / "results.csv"
    with ResultTable(path, COLS) as t:
        t.write([{"task": 0, "mu": 0.1 + 0.2, "point": 0, "converged": True, "status": "a, b\nc"}])
        t.write([{"task": 1, "mu": 0.2, "point": p, "converged": True, "status": "ok"} for p in range(2)])
    rows = read(path)
    assert float(rows[0]["mu"]) == 0.1 + 0.2 and rows[0]["status"] == "a, b c"  # repr: the same bits
    assert done_tasks(path, COLS) == {0, 1}
    with open(path, "a") as fh:  # task 2: one row written, the second cut short by a crash
        fh.write("2,0.3,0,True,ok\n2,0.3,1,Tr")
    assert done_tasks(path, COLS) == {0, 1}
    assert [r["task"] for r in read(path)] == ["0", "1", "1"]
    with pytest.raises(InputError, match="not this study's"):
        done_tasks(path, COLS[:-1])


def test_eta2_is_the_share_of_variance_and_zero_for_an_input_without_effect():
    rng = np.random.default_rng(0)
    a = rng.integers(0, 5, 2000)
    y = a + rng.normal(0, 1, 2000)  # Var(a) = 2: the share is 2 / 3
    assert _eta2(y, np.zeros(2000), a) == pytest.approx(2 / 3, abs=0.03)
    assert _eta2(y, np.zeros(2000), rng.integers(0, 10, 2000)) == pytest.approx(0, abs=0.01)


def test_sensitivity_ranks_the_input_that_moves_zeta_first():
    study = parse(tomllib.loads('system = "jenkins"\ntask = "solve"\ndraws = 400\nseed = 1\n'
                                '[options]\namplitude = 0.01\n[vary.mu]\nnormal = [0.2, 0.02]\n'
                                '[vary.c_1]\nuniform = [0.005, 0.015]\n'))
    rng = np.random.default_rng(2)
    rows = []
    for r in study.rows():
        z = 1.0 / r["mu"] + rng.normal(0, 0.1)  # c_1 does nothing here
        rows.append({"mu": repr(r["mu"]), "c_1": repr(r["c_1"]), "amplitude": "0.01",
                     **{k: repr(z) for k in ("zeta_epmc", "zeta_modal", "zeta_frf")}})
    sens = sensitivity(study, rows)
    assert [s["input"] for s in sens] == ["mu", "c_1"]
    assert sens[0]["eta2_zeta_epmc"] > 0.8 and sens[1]["eta2_zeta_epmc"] < 0.02
