"""Studies on Dask: tasks per second against the number of workers, and the scheduler's cost
against calling the same task function in a plain loop, all in one run (issue 16, item 4).

Two task sizes on the Jenkins preset (hb solves, baseline): N_h = 15 (~10 ms a task) shows the
per-task overhead of the scheduler; N_h = 63 (~85 ms on an idle core) is the size the goal
is about: Dask with one worker within 5 % of the plain loop. The loop runs in this
process; the Dask runs on a LocalCluster of 1 and 2 worker processes whose kernels are
compiled before the clock starts (the worker plugin), so each figure is steady-state work.

    python benchmarks/bench_study.py
"""
from __future__ import annotations

import logging
import os
import platform
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import dask
from distributed import Client, LocalCluster

from compare.study.run import WarmKernels, columns, run_serial, stream, worker_environ
from compare.study.spec import parse, tomllib
from compare.study.table import ResultTable, read

SIZES = {
    "N_h=15 (short)": ("harmonics = 15", 60),
    "N_h=63 (long)": ("harmonics = 63", 24),
}


def _study(harmonics: str, n: int):
    return parse(tomllib.loads(f'system = "jenkins"\ntask = "solve"\n[options]\namplitude = 0.01\n{harmonics}\n'
                               f"[vary.mu]\nlinspace = [0.15, 0.25, {n}]\n"))


ROUNDS = 3  # each figure is the fastest of this many rounds: the machine is shared


def _cluster(workers: int):
    with dask.config.set({"distributed.nanny.pre-spawn-environ": worker_environ()}):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                            silence_logs=logging.ERROR)


def _dask_seconds(client, study) -> tuple[float, float]:
    """Wall time of the study on ``client``'s workers, and the sum of its tasks' own wall times
    (the ``seconds`` column, measured on the workers)."""
    with tempfile.TemporaryDirectory() as tmp:
        with ResultTable(Path(tmp) / "r.csv", columns(study)) as table:
            t0 = time.perf_counter()
            counts = stream(client, study, table, progress=False, warm_up=False)
            seconds = time.perf_counter() - t0
        work = sum(float(r["seconds"]) for r in read(Path(tmp) / "r.csv"))
    assert counts["done"] == study.n_tasks and counts["failed"] == 0, counts
    return seconds, work


def _loop_seconds(study) -> float:
    t0 = time.perf_counter()
    run_serial(study)
    return time.perf_counter() - t0


def main() -> None:
    print(f"bench_study {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, {platform.machine()}, "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}; fastest of {ROUNDS} rounds")
    print(f"{'task':15s} {'tasks':>5s} {'loop ms':>8s} {'1w task/s':>9s} {'2w task/s':>9s} {'1w/loop':>8s} "
          f"{'on worker':>9s} {'o ms/task':>9s} {'2w speedup':>10s}")
    with _cluster(1) as c1, Client(c1) as one_worker, _cluster(2) as c2, Client(c2) as two_workers:
        for label, (harmonics, n) in SIZES.items():
            study = _study(harmonics, n)
            run_serial(study, [0])  # compile in this process too
            for client in (one_worker, two_workers):
                client.register_plugin(WarmKernels(study))  # and on the workers, before the clock
            loop, one, two = [], [], []
            for _ in range(ROUNDS):  # interleaved: the load of the machine drifts
                loop.append(_loop_seconds(study))
                one.append(_dask_seconds(one_worker, study))
                two.append(_dask_seconds(two_workers, study))
            loop, (one, work1), two = min(loop), min(one), min(t for t, _ in two)
            print(f"{label:15s} {n:5d} {1e3 * loop / n:8.1f} {n / one:9.1f} {n / two:9.1f} "
                  f"{100 * (one / loop - 1):+7.1f}% {1e3 * work1 / n:7.1f}ms {1e3 * (one - work1) / n:9.2f} "
                  f"{one / two:10.2f}")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
    print("loop ms: the plain loop in this process, per task; 1w/loop: Dask with one worker against "
          "the loop; on worker: the task's own time on the worker; o ms/task: Dask's cost per task, "
          "one worker's wall time less its tasks' own (scheduler, transfer, the table write); "
          "2w speedup: one worker's wall time over two workers'")


if __name__ == "__main__":
    main()
