"""The ``--out`` directory of ``nfa study``: the rules of :mod:`compare.outputs` for a directory
that grows instead of being replaced.

- ``DIR`` is absent or an empty directory (a new study; the marker file ``.nfa-study`` is
  written into it), or a directory an earlier ``nfa study`` wrote (it holds the marker). Anything
  else is refused before any work, and nothing of the user's is ever deleted or overwritten.
- A directory holding a study's table is continued only with ``--resume``, and only for the
  same study (its canonical form, :meth:`compare.study.spec.Study.canonical`, is kept in
  ``study.json``); ``--resume`` on a directory without a table is refused.
- One run at a time: the lock file ``.DIR.lock`` beside ``DIR``
  (:class:`compare.outputs.ReportDir`'s lock) is held for the whole run.

Files: ``.nfa-study``, ``study.toml`` (a copy of the study file), ``study.json`` (the study and
one entry per run), ``results.csv``, the summary (``index.html``, ``*.png``, ``sensitivity.csv``).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from systems import InputError

from ..outputs import ReportDir

MARKER = ".nfa-study"
MARKER_TEXT = "written by nfa study; nfa study --resume continues it\n"
TABLE = "results.csv"
LOG = "study.json"


class StudyDir(ReportDir):
    """The output directory of one study run (module docstring); a context manager holding the
    lock. ``canonical`` is the study's canonical text, ``resume`` the ``--resume`` flag."""

    command = "nfa study"

    def __init__(self, out, canonical: str, resume: bool, option: str = "--out"):
        super().__init__(out, option)
        self.canonical, self.resume = canonical, resume

    @property
    def table(self) -> Path:
        return self.out / TABLE

    def _check_target(self) -> None:
        out, o = self.out, self.option
        if not out.exists():
            if self.resume:
                raise InputError(f"--resume: {out} does not exist; there is no study to resume")
            return
        if not out.is_dir():
            raise InputError(f"{o} {out} exists and is not a directory")
        try:
            entries = set(os.listdir(out))
        except OSError as exc:
            raise InputError(f"{o} {out}: cannot read the directory: {exc.strerror}") from None
        if not entries and not self.resume:
            return
        if MARKER not in entries:
            raise InputError(f"{o} {out} is " + ("empty" if not entries else "a non-empty directory not written "
                             f"by nfa study (no {MARKER} marker)") + ": give a new or empty directory"
                             + (" without --resume" if self.resume and not entries else ""))
        if TABLE in entries and not self.resume:
            raise InputError(f"{o} {out} holds a study's {TABLE}: finish it with --resume, or give a new "
                             f"or empty directory")
        if self.resume:
            if TABLE not in entries:
                raise InputError(f"--resume: {out} holds no {TABLE} to resume; run without --resume")
            try:
                held = json.loads((out / LOG).read_text())["study"]
            except (OSError, ValueError, KeyError, TypeError):
                raise InputError(f"--resume: {out}/{LOG} is missing or unreadable: cannot tell which "
                                 f"study the table belongs to") from None
            if held != self.canonical:
                raise InputError(f"--resume: {out} holds a different study (its {LOG} differs from this "
                                 f"file's system, task, options or varied names): give another directory")

    def __enter__(self) -> "StudyDir":
        self._check_target()
        self._lock()
        try:
            self._check_target()  # again under the lock
            self.out.mkdir(parents=True, exist_ok=True)
            (self.out / MARKER).write_text(MARKER_TEXT)
        except OSError as exc:
            self._unlock()
            raise InputError(f"{self.option} {self.out}: cannot write: {exc.strerror}") from None
        except BaseException:
            self._unlock()
            raise
        return self

    def runs(self) -> list:
        """The runs recorded in ``study.json`` (empty for a new study)."""
        try:
            return json.loads((self.out / LOG).read_text())["runs"]
        except (OSError, ValueError, KeyError):
            return []

    def log(self, runs: list) -> None:
        """Rewrite ``study.json`` atomically with the study and ``runs``."""
        tmp = self.out / f".{LOG}.tmp"
        tmp.write_text(json.dumps({"study": self.canonical, "runs": runs}, indent=2) + "\n")
        os.replace(tmp, self.out / LOG)
