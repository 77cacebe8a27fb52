"""``results.csv``: the study's table, streamed as tasks finish.

One physical line per row (text fields lose their line breaks), floats written with ``repr`` so
that reading the table back gives the same bits. A finished task's rows go to the file in one
``write`` as soon as it arrives (a crash loses only the tasks in flight), and the file is
``fsync``-ed every :data:`SYNC_SECONDS` and at the end (a power cut loses at most those seconds).

:func:`done_tasks` reads a table back for ``--resume``: its header must be the study's, a last
line without its newline (a write cut short) is dropped together with every other row of its
task, and the ids of the tasks whose rows remain are returned.
"""
from __future__ import annotations

import csv
import io
import os
import time
from pathlib import Path

from systems import InputError

SYNC_SECONDS = 2.0


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v).replace("\r", " ").replace("\n", " ")


def format_rows(columns, rows) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in columns])
    return buf.getvalue()


class ResultTable:
    """Append rows to ``path`` (created with the header ``columns`` when absent)."""

    def __init__(self, path, columns):
        self.path, self.columns = Path(path), list(columns)
        new = not self.path.exists()
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        if new:
            os.write(self._fd, format_rows(self.columns, [dict(zip(self.columns, self.columns))]).encode())
        self._synced = time.monotonic()

    def write(self, rows) -> None:
        """Write one task's rows (one ``write`` call)."""
        os.write(self._fd, format_rows(self.columns, rows).encode())
        if time.monotonic() - self._synced > SYNC_SECONDS:
            os.fsync(self._fd)
            self._synced = time.monotonic()

    def close(self) -> None:
        if self._fd is not None:
            os.fsync(self._fd)
            os.close(self._fd)
            self._fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def done_tasks(path, columns) -> set:
    """The task ids with rows in the table ``path`` (module docstring); repairs a cut-short end."""
    p = Path(path)
    data = p.read_bytes()
    text = data.decode("utf-8", errors="replace")
    lines = text.split("\n")
    head = next(csv.reader([lines[0]])) if lines and lines[0] else []
    if head != list(columns):
        raise InputError(f"--resume: {p} has the columns {', '.join(head) or '(none)'}, not this study's "
                         f"({', '.join(columns)})")
    complete, tail = lines[1:-1], lines[-1]
    rows = list(csv.reader(complete))
    if tail:  # the last write was cut short: its task is redone
        cut = next(csv.reader([tail]))[0]
        kept = [(line, r) for line, r in zip(complete, rows) if r[0] != cut]
        with open(p, "w", newline="") as fh:
            fh.write("\n".join([lines[0]] + [line for line, _ in kept]) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        rows = [r for _, r in kept]
    return {int(r[0]) for r in rows}


def read(path) -> list[dict]:
    """The table as dicts of strings (empty cells as "")."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))
