"""``nfa study FILE [--scheduler ADDRESS] [--workers N] [--out DIR] [--resume] [--quiet]``
(wired by :mod:`compare.cli`; ``docs/studies.md``).

Order of work: the studies extra is importable, the study file and every row are checked, the
``--out`` directory is checked and locked, and only then does a cluster start. Exit status 0
when every task converged, 1 when some did not (their rows say why), 2 for bad input, 130 / 143
when interrupted (the rows written so far stay; ``--resume`` finishes the study).
"""
from __future__ import annotations

import shutil
import time
from datetime import datetime, timezone
from pathlib import Path

from systems import InputError

INSTALL = "nfa study needs the studies extra (Dask, tqdm): pip install '.[studies]'"


def add_study_parser(sub) -> None:
    p = sub.add_parser("study", help="a parameter or Monte-Carlo study on Dask (docs/studies.md)")
    p.add_argument("file", help="the study file (TOML)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask scheduler, e.g. tcp://host:8786 (default: a local cluster)")
    p.add_argument("--workers", type=int, help="worker processes of the local cluster (default: one per core)")
    p.add_argument("--out", help="output directory (default: the study file's name without .toml, "
                                 "plus -study, in the current directory)")
    p.add_argument("--resume", action="store_true", help="finish an interrupted study in --out")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run_study_cli)


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def run_study_cli(args) -> int:
    try:
        import distributed  # noqa: F401
        import tqdm  # noqa: F401
    except ImportError:
        raise InputError(INSTALL) from None
    from systems.errors import check_int

    from .outdir import StudyDir
    from .run import columns, connect, stream
    from .spec import load
    from .summary import write_summary
    from .table import ResultTable, done_tasks

    if args.workers is not None:
        check_int("--workers", args.workers, 1, 1024)
        if args.scheduler is not None:
            raise InputError("--workers sizes the local cluster; with --scheduler the cluster's own workers run")
    study = load(args.file)
    out = args.out if args.out is not None else f"{Path(args.file).stem}-study"
    cols = columns(study)
    with StudyDir(out, study.canonical(), args.resume) as d:
        skip = done_tasks(d.table, cols) if args.resume else set()
        runs = d.runs()
        if not runs:
            shutil.copyfile(args.file, d.out / "study.toml")
        entry = {"run": len(runs) + 1, "started": _now(), "tasks": study.n_tasks, "skipped": len(skip),
                 "scheduler": args.scheduler or "local", "finished": False}
        runs.append(entry)
        d.log(runs)
        t0 = time.perf_counter()
        try:
            if len(skip) < study.n_tasks:
                with connect(args.scheduler, args.workers) as client, ResultTable(d.table, cols) as table:
                    entry.update(stream(client, study, table, skip=skip, run=entry["run"],
                                        progress=not args.quiet))
            else:
                entry.update(submitted=0, done=0, failed=0)
            entry["finished"] = True
        finally:
            entry["seconds"] = round(time.perf_counter() - t0, 3)
            d.log(runs)
        summary = write_summary(d.out, study, cols)
    print(f"{study.n_tasks} tasks ({entry['submitted']} run now, {len(skip)} already in the table): "
          f"{summary['rows'] - summary['failed']} of {summary['rows']} rows converged; "
          f"table {d.table}, summary {d.out / 'index.html'}")
    return 0 if summary["failed"] == 0 else 1
