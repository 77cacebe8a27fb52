"""Studies on a Dask LocalCluster of 2 worker processes (issue 16, acceptance): the table
against the same tasks run serially, a worker killed mid-study, --resume after SIGINT, and the
issue's smallest study file through ``nfa study``."""
import csv
import json
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

# the studies extra is part of the test install (README, .ci/run): without it these fail, not skip
import dask
import pytest
from distributed import Client, LocalCluster

from compare.cli import main
from compare.study.run import columns, run_serial, stream, worker_environ
from compare.study.spec import parse, tomllib
from compare.study.table import ResultTable, format_rows, read

SMALLEST = (Path(__file__).parents[2] / "examples" / "studies" / "smallest.toml").read_text()

# provenance columns: when and where a task ran, not what it computed
PROVENANCE = ("seconds", "worker", "run")

SOLVES = """system = "duffing"
task = "solve"
[options]
solver = "hb"
harmonics = 7
[vary.amplitude]
values = [0.5, 2.0]
[vary.k_nl]
values = [0.4, 0.5, 0.6]
"""
# noise on: the same seeds give the same noise, so the same bits too
NOISY_PLL = """system = "duffing"
task = "pll"
[options]
levels = [0.01, 0.02, 2]
noise = 40
[vary.seed]
values = [0, 1, 2]
"""
# one PLL level, ~0.2 s a task on an idle core: long enough to kill a worker or interrupt in the middle
SLOW_PLL = """system = "duffing"
task = "pll"
[options]
levels = [0.02, 0.02, 1]
[vary.k_nl]
linspace = [0.3, 0.5, {n}]
"""


def _cluster():
    with dask.config.set({"distributed.nanny.pre-spawn-environ": worker_environ()}):
        return LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                            silence_logs=logging.ERROR)


@pytest.fixture(scope="module")
def client():
    with _cluster() as cluster, Client(cluster) as c:
        yield c


def _table(rows, cols):
    """Rows as the strings the table holds, provenance left out."""
    text = format_rows(cols, rows)
    return [{k: v for k, v in zip(cols, r) if k not in PROVENANCE} for r in csv.reader(text.splitlines())]


def _sorted(rows):
    return sorted(({k: v for k, v in r.items() if k not in PROVENANCE} for r in rows),
                  key=lambda r: (int(r["task"]), int(r.get("point") or 0)))


# 40 hb solves on 2 workers: batches of 2 rows (batch_size), the path a large study takes
BATCHED = """system = "duffing"
task = "solve"
[options]
solver = "hb"
harmonics = 5
amplitude = 0.5
[vary.k_nl]
linspace = [0.3, 0.6, 40]
"""


def test_batch_size_keeps_every_worker_busy():
    from compare.study.run import BATCHES_PER_WORKER, MAX_BATCH, batch_size

    assert batch_size(9, 2) == 1 and batch_size(40, 2) == 2 and batch_size(10 ** 6, 4) == MAX_BATCH
    for n, w in ((100, 1), (1000, 3), (17, 2)):
        assert n // batch_size(n, w) >= min(n, BATCHES_PER_WORKER * w) or batch_size(n, w) == 1


@pytest.mark.parametrize("text", [SOLVES, NOISY_PLL, BATCHED], ids=["hb-solves", "noisy-pll", "batched"])
def test_cluster_table_is_the_serial_table_bit_for_bit(client, tmp_path, text):
    study = parse(tomllib.loads(text))
    cols = columns(study)
    with ResultTable(tmp_path / "results.csv", cols) as table:
        counts = stream(client, study, table, progress=False)
    got = _sorted(read(tmp_path / "results.csv"))
    assert got == _table(run_serial(study), cols)
    assert counts["submitted"] == counts["done"] == study.n_tasks
    if text is BATCHED:
        assert counts["failed"] == 0 and len({r["worker"] for r in read(tmp_path / "results.csv")}) == 2
    if text is SOLVES:  # X1 = 2 m is past the softening Duffing's fold: a row, not a gap
        assert counts["failed"] == 3
        bad = [r for r in got if r["converged"] == "False"]
        assert len(bad) == 3 and all(r["amplitude"] == "2.0" and r["omega"] == "" for r in bad)
        assert all("Newton" in r["status"] for r in bad)


def test_a_study_on_an_existing_scheduler_uses_its_workers(client, tmp_path, capsys):
    f = tmp_path / "solves.toml"
    f.write_text(SOLVES)
    out = tmp_path / "out"
    assert main(["study", str(f), "--scheduler", client.scheduler.address, "--out", str(out), "--quiet"]) == 1
    assert "3 of 6 rows converged" in capsys.readouterr().out  # X1 = 2 m: past the fold
    rows = read(out / "results.csv")
    workers = set(client.scheduler_info()["workers"])
    assert {r["worker"] for r in rows} <= workers
    study = parse(tomllib.loads(SOLVES))
    assert _sorted(rows) == _table(run_serial(study), columns(study))
    assert json.loads((out / "study.json").read_text())["runs"][0]["scheduler"] == client.scheduler.address


def test_a_killed_worker_costs_nothing_but_time(client, tmp_path):
    study = parse(tomllib.loads(SLOW_PLL.format(n=10)))
    killed = {}

    def kill_one(done, failed, total):
        if done == 2 and not killed:
            address, pid = sorted(client.run(os.getpid).items())[0]
            os.kill(pid, signal.SIGKILL)  # the nanny starts a new worker; the scheduler reschedules
            killed.update(address=address, done=done, total=total)

    with ResultTable(tmp_path / "results.csv", columns(study)) as table:
        counts = stream(client, study, table, progress=False, on_result=kill_one)
    assert killed and killed["done"] < killed["total"]  # the kill landed in the middle
    rows = read(tmp_path / "results.csv")
    tasks = [int(r["task"]) for r in rows]
    assert sorted(tasks) == list(range(10))  # each task exactly once
    assert all(r["converged"] == "True" and r["status"] == "converged" for r in rows)
    assert counts == {"submitted": 10, "done": 10, "failed": 0}


def _session_alive(sid: int) -> list:
    """Processes still in session ``sid`` (the study's workers, if any survived)."""
    alive = []
    for pid in os.listdir("/proc"):
        if pid.isdigit():
            try:
                if os.getsid(int(pid)) == sid:
                    alive.append(int(pid))
            except (ProcessLookupError, PermissionError):
                pass
    return alive


def _data_lines(path):
    try:
        return path.read_text().splitlines()[1:]
    except FileNotFoundError:
        return []


def test_resume_after_sigint_runs_only_the_missing_tasks(tmp_path):
    n = 12
    f = tmp_path / "slow.toml"
    f.write_text(SLOW_PLL.format(n=n))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "compare.cli", "study", str(f), "--out", str(out), "--workers", "2", "--quiet"]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)
    deadline = time.monotonic() + 300
    while len(_data_lines(out / "results.csv")) < 3 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)  # as Ctrl-C: to the whole process group, workers included
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert err == "nfa: interrupted\n"  # one line: no worker's traceback
    for _ in range(100):  # the cluster's processes end with the run
        if not _session_alive(proc.pid):
            break
        time.sleep(0.1)
    assert _session_alive(proc.pid) == []

    first = _data_lines(out / "results.csv")
    done_first = {int(line.split(",")[0]) for line in first}
    assert 3 <= len(done_first) < n
    log = json.loads((out / "study.json").read_text())["runs"]
    assert len(log) == 1 and log[0]["finished"] is False

    res = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, res.stderr
    final = _data_lines(out / "results.csv")
    assert final[:len(first)] == first  # the written rows are kept as they were
    rows = read(out / "results.csv")
    tasks = [int(r["task"]) for r in rows]
    assert sorted(tasks) == list(range(n))  # each task exactly once
    # task calls: the second run computed exactly the missing tasks, none of the written ones
    second = {int(r["task"]) for r in rows if r["run"] == "2"}
    assert second == set(range(n)) - done_first
    assert {int(r["task"]) for r in rows if r["run"] == "1"} == done_first
    log = json.loads((out / "study.json").read_text())["runs"]
    assert log[1]["skipped"] == len(done_first) and log[1]["submitted"] == n - len(done_first)
    assert log[1]["finished"] is True and log[1]["failed"] == 0
    assert "already in the table" in res.stdout


def test_the_smallest_study_file_works_as_written(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "jenkins.toml").write_text(SMALLEST)
    assert main(["study", "jenkins.toml", "--workers", "2", "--quiet"]) == 0
    out = tmp_path / "jenkins-study"
    rows = read(out / "results.csv")
    assert len(rows) == 9 and [int(r["task"]) for r in sorted(rows, key=lambda r: int(r["task"]))] == list(range(9))
    assert list(rows[0])[:3] == ["task", "mu", "c_1"]
    assert all(r["converged"] == "True" and float(r["zeta_epmc"]) > 0 for r in rows)
    for name in ("index.html", "zeta_mu.png", "zeta_c_1.png", "sensitivity.png", "sensitivity.csv", ".nfa-study"):
        assert (out / name).exists(), name
    ranking = list(csv.DictReader(open(out / "sensitivity.csv")))
    assert ranking[0]["input"] == "mu"  # friction moves Jenkins' damping, not the linear damper
    assert "9 of 9 rows converged" in capsys.readouterr().out
    # a second run into the same directory without --resume is refused; --resume has nothing to do
    assert main(["study", "jenkins.toml", "--quiet"]) == 2
    assert "finish it with --resume" in capsys.readouterr().err
    assert main(["study", "jenkins.toml", "--resume", "--quiet"]) == 0
    assert "0 run now, 9 already in the table" in capsys.readouterr().out
