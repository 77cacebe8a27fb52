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

from distributed import Client, LocalCluster

from compare.study.run import WarmKernels, columns, run_serial, stream
from compare.study.spec import parse, tomllib
from compare.study.table import ResultTable

SIZES = {
    "N_h=15 (short)": ("harmonics = 15", 60),
    "N_h=63 (long)": ("harmonics = 63", 24),
}


def _study(harmonics: str, n: int):
    return parse(tomllib.loads(f'system = "jenkins"\ntask = "solve"\n[options]\namplitude = 0.01\n{harmonics}\n'
                               f"[vary.mu]\nlinspace = [0.15, 0.25, {n}]\n"))


def _dask_seconds(study, workers: int) -> float:
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        client.register_plugin(WarmKernels(study))  # compile before the clock
        with tempfile.TemporaryDirectory() as tmp, ResultTable(Path(tmp) / "r.csv", columns(study)) as table:
            t0 = time.perf_counter()
            counts = stream(client, study, table, progress=False)
            seconds = time.perf_counter() - t0
    assert counts["done"] == study.n_tasks and counts["failed"] == 0, counts
    return seconds


def main() -> None:
    print(f"bench_study {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, {platform.machine()}, "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    print(f"{'task':16s} {'tasks':>5s} {'loop ms/task':>12s} {'1 worker':>10s} {'2 workers':>10s} "
          f"{'overhead 1w':>11s} {'ms/task':>8s} {'speedup 2w':>10s}")
    for label, (harmonics, n) in SIZES.items():
        study = _study(harmonics, n)
        run_serial(study, [0])  # compile in this process too
        t0 = time.perf_counter()
        run_serial(study)
        loop = time.perf_counter() - t0
        one, two = _dask_seconds(study, 1), _dask_seconds(study, 2)
        print(f"{label:16s} {n:5d} {1e3 * loop / n:12.1f} {n / one:8.1f}/s {n / two:8.1f}/s "
              f"{100 * (one / loop - 1):10.1f}% {1e3 * (one - loop) / n:8.2f} {one / two:10.2f}")
    print("overhead 1w: Dask with one worker against the plain loop; ms/task: the same per task "
          "(the scheduler's cost, o in docs/studies.md); speedup 2w: 1 worker's time over 2 workers'")


if __name__ == "__main__":
    main()
