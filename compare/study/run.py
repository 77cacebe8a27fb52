"""The Dask driver of a study: a ``LocalCluster`` of worker processes or an existing scheduler,
one task per parameter row, results streamed into the table as they complete.

- Tasks travel in batches of up to ``MAX_BATCH`` consecutive rows, as long as every worker still
  gets ``BATCHES_PER_WORKER`` batches: Dask costs 3-7 ms per submitted item on this 2-core
  machine (benchmarks/bench_study.py), 5-13 % of a 50 ms task alone; a batch pays it once. A
  batch's rows are written when it completes, so a crash loses the batches in flight.

- Processes, not threads (``threads_per_worker=1``): the numba kernels hold the GIL. The local
  cluster has one worker per available core unless ``workers`` is given.
- Each worker compiles (or loads from numba's cache) the study's kernels once, in the worker
  plugin :class:`WarmKernels`, before its first task: a task's wall time is its own.
- A lost worker is Dask's to handle: its tasks are rescheduled on the others (a task whose
  workers die ``distributed.scheduler.allowed-failures`` times becomes a row with status
  ``error: KilledWorker``). A task that raised or did not converge is a row with its status; the
  study goes on.
- Rows already in the table (``skip``, the ``--resume`` set) are not submitted.
"""
from __future__ import annotations

import asyncio
import contextlib
import hashlib
import logging
import math
import os
import sys
import time

import dask
from distributed import Client, LocalCluster, as_completed, get_worker
from distributed.diagnostics.plugin import WorkerPlugin
from tqdm import tqdm

from systems import InputError

from .table import ResultTable
from .tasks import OUTPUTS, run_task, warm


def columns(study) -> list[str]:
    """The table's columns: ``task``, the varied names (and ``draw``), the task kind's outputs,
    ``seconds`` (the task's wall time), ``worker`` (its Dask worker) and ``run`` (which run of the
    study, 1 and up with ``--resume``, computed it)."""
    draw = ("draw",) if any(v.random for v in study.varied) else ()
    return ["task", *study.names, *draw, *OUTPUTS[study.task], "seconds", "worker", "run"]


class WarmKernels(WorkerPlugin):
    """Worker plugin: compile the study's kernels once per worker (module docstring)."""

    name = "nfa-warm-kernels"

    def __init__(self, study):
        self.study = study

    async def setup(self, worker):
        # in a thread: a compilation of tens of seconds must not stall the worker's event loop
        try:
            await asyncio.get_running_loop().run_in_executor(None, warm, self.study)
        except Exception:  # noqa: BLE001 - a broken solver is each task's row to report, not a crash
            pass


MAX_BATCH = 8
BATCHES_PER_WORKER = 8


def batch_size(n_tasks: int, n_workers: int) -> int:
    """Rows per submitted batch: at most ``MAX_BATCH``, and at least ``BATCHES_PER_WORKER``
    batches per worker (1 for small studies)."""
    return max(1, min(MAX_BATCH, n_tasks // (BATCHES_PER_WORKER * max(1, n_workers))))


def execute_batch(study, rows: list) -> list:
    """:func:`execute` of each row of a batch, in order."""
    return [execute(study, row) for row in rows]


def execute(study, row: dict) -> tuple[list, float, str]:
    """Run one task on a worker: ``(rows, wall time s, worker address)``."""
    t0 = time.perf_counter()
    rows = run_task(study, row)
    seconds = time.perf_counter() - t0
    try:
        where = get_worker().address
    except ValueError:  # not on a Dask worker
        where = "local"
    return rows, seconds, where


def assemble(task: int, params: dict, rows: list, seconds: float, worker: str, run: int) -> list[dict]:
    """A task's table rows: its id and inputs, then each output row, wall time, worker, run."""
    return [{"task": task, **params, **r, "seconds": seconds, "worker": worker, "run": run} for r in rows]


def run_serial(study, tasks=None, run: int = 1) -> list[dict]:
    """The table rows of ``tasks`` (ids, default all) computed in this process, in order: the
    reference the Dask run is checked against, and the plain loop of the benchmark."""
    rows = study.rows()
    out = []
    for i in (range(len(rows)) if tasks is None else tasks):
        out += assemble(i, rows[i], *execute(study, rows[i]), run)
    return out


def worker_environ() -> dict:
    """The environment Dask's nannies set before starting a worker, less
    ``MALLOC_TRIM_THRESHOLD_`` (Dask's 64 kB): hb solves (Jenkins, N_h = 63) ran 1.5-2.3x
    slower with it, in a plain process as on a worker (docs/studies.md).
    The one-thread settings of the numerical libraries stay."""
    env = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}))
    env.pop("MALLOC_TRIM_THRESHOLD_", None)
    return env


@contextlib.contextmanager
def connect(scheduler: str | None, workers: int | None):
    """A Dask client: of the scheduler at ``scheduler``, or of a new ``LocalCluster`` of
    ``workers`` processes (default: one per available core), closed at the end."""
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, ValueError, TypeError) as exc:  # refused, timed out (OSError), bad address
            raise InputError(f"--scheduler {scheduler}: cannot connect: {exc}") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers if workers is not None else len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") \
        else (os.cpu_count() or 1)
    with dask.config.set({"distributed.nanny.pre-spawn-environ": worker_environ()}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=logging.ERROR, preload=["compare.study.local_worker"])
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close(timeout=10)


def _error_row(exc) -> dict:
    text = str(exc).splitlines()[0] if str(exc) else ""
    return {"converged": False, "status": f"error: {type(exc).__name__}" + (f": {text}" if text else "")}


def stream(client, study, table: ResultTable, *, skip=frozenset(), run: int = 1, progress: bool = True,
           on_result=None, warm_up: bool = True) -> dict:
    """Submit every task of ``study`` not in ``skip`` to ``client`` and write each one's rows to
    ``table`` as it completes. ``on_result(done, failed, total)`` is called after each task;
    ``warm_up``: register :class:`WarmKernels` first (False: the caller did).
    Returns ``{"submitted", "done", "failed"}`` (failed: tasks with a row not converged)."""
    rows = study.rows()
    todo = [i for i in range(len(rows)) if i not in skip]
    if warm_up:
        client.register_plugin(WarmKernels(study))
    token = hashlib.sha1(study.canonical().encode()).hexdigest()[:10]
    k = batch_size(len(todo), len(client.scheduler_info().get("workers", {})))
    batches = [todo[i:i + k] for i in range(0, len(todo), k)]
    keys = [f"nfa-study-{token}-r{run}-{b[0]}-{len(b)}" for b in batches]
    futures = client.map(execute_batch, [study] * len(batches), [[rows[i] for i in b] for b in batches],
                         key=keys)
    tasks_of = dict(zip(keys, batches))
    done = failed = 0
    bar = tqdm(total=len(rows), initial=len(rows) - len(todo), unit="task", file=sys.stderr,
               disable=not progress, smoothing=0.05, dynamic_ncols=True)
    try:
        for fut in as_completed(futures):
            batch = tasks_of[fut.key]
            if fut.status == "finished":
                results = fut.result()
            else:  # the batch could not run (its workers kept dying, it could not be unpickled)
                results = [([_error_row(fut.exception())], math.nan, "")] * len(batch)
            for i, (out, seconds, worker) in zip(batch, results):
                table.write(assemble(i, rows[i], out, seconds, worker, run))
                done += 1
                failed += not all(r.get("converged") for r in out)
                bar.update(1)
                bar.set_postfix(failed=failed, refresh=False)
                if on_result is not None:
                    on_result(done, failed, len(todo))
            fut.release()
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        bar.close()
    return {"submitted": len(todo), "done": done, "failed": failed}
