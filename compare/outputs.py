"""Where ``nfa`` writes: output files checked before the computation, and the report directory.

Output files (``--csv``, ``--plot``): the name has a known extension, is not a directory, and its
directory exists and takes a new file (probed by creating and removing one), all before any
work, so a long run never fails at its last step.

The report directory (:class:`ReportDir`, ``nfa report --out DIR``):

- ``DIR`` is refused (before any work) unless it is absent, an empty directory, or a directory
  written by ``nfa report`` (it holds the marker file ``.nfa-report``; a report written before
  the marker existed is recognized by ``index.html``, ``summary.md`` and ``data/``) that holds
  nothing a report does not (its files, ``findings.md``, PNG figures, ``data/*.csv``): a file
  the user put into
  it would go with the old report. It must not be the current directory or one of its parents,
  whose replacement would pull the directory from under the shell. The checks run again just
  before the swap.
- One run at a time: a lock file ``.DIR.lock`` beside ``DIR`` is held from the checks to the
  swap; a second run into the same ``DIR`` fails at once with one line.
- The report is rendered into ``.DIR.partial-*`` beside ``DIR`` and swapped in place by one
  atomic exchange of the two directories (Linux ``renameat2(RENAME_EXCHANGE)``; elsewhere, or
  on a file system without it, two renames); the previous report is then removed.
- A run killed before its cleanup leaves ``.DIR.partial-*`` (or ``.DIR.old-*``); the next run
  into ``DIR`` removes them once it holds the lock.
"""
from __future__ import annotations

import ctypes
import errno
import fcntl
import os
import shutil
import sys
import tempfile
from pathlib import Path

from systems import InputError

MARKER = ".nfa-report"
MARKER_TEXT = "written by nfa report; the next nfa report into this directory replaces it\n"


def _probe_directory(option: str, directory: Path) -> None:
    """Raise ``InputError`` unless ``directory`` exists and takes a new file."""
    if not directory.is_dir():
        what = "is not a directory" if directory.exists() else "does not exist"
        raise InputError(f"{option}: directory {directory} {what}")
    try:
        fd, probe = tempfile.mkstemp(prefix=".nfa-probe-", dir=directory)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{option}: cannot write in {directory}: {exc.strerror}") from None


def check_output_file(option: str, path, extensions) -> Path:
    """``path`` as a ``Path`` once it can be written: a known extension (one of
    ``extensions``, e.g. ``(".csv",)``), not a directory, a writable directory that exists."""
    p = Path(path)
    if not str(path) or p.suffix.lower() not in extensions:
        raise InputError(f"{option} must be a file name ending in {', '.join(extensions)}, got "
                         f"{str(path)!r}")
    if p.is_dir():
        raise InputError(f"{option}: {p} is a directory, give a file name")
    if p.exists() and not os.access(p, os.W_OK):
        raise InputError(f"{option}: {p} exists and is not writable")
    _probe_directory(option, p.parent)
    return p


# the formats matplotlib writes without optional plugins (tests/cli check it still does)
PLOT_EXTENSIONS = (".png", ".pdf", ".svg", ".svgz", ".eps", ".ps", ".pgf", ".jpg", ".jpeg",
                   ".tif", ".tiff", ".webp")


# ---- the report directory -------------------------------------------------------------------

_REPORT_FILES = {"index.html", "summary.md", "data"}


def _foreign(out: Path, entries: set) -> list[str]:
    """Entries of the report directory ``out`` that a report does not hold (its own files,
    PNG figures, CSV data): a user's files, which replacing the report would delete."""
    own = _REPORT_FILES | {MARKER, "findings.md"}
    bad = sorted(e for e in entries if e not in own and not e.endswith(".png"))
    data = out / "data"
    if data.is_dir():
        bad += sorted(f"data/{e}" for e in os.listdir(data) if not e.endswith(".csv"))
    return bad


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap directories ``a`` and ``b`` (Linux ``renameat2``); False when the
    platform or the file system cannot."""
    if not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    renameat2 = getattr(libc, "renameat2", None)
    if renameat2 is None:
        return False
    AT_FDCWD, RENAME_EXCHANGE = -100, 2
    if renameat2(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


class ReportDir:
    """The output directory of ``nfa report`` (module docstring). A context manager: entering
    checks ``out``, takes the lock and removes stale partial directories, all before any work;
    :meth:`staging` gives the directory to render into and :meth:`commit` swaps it in place.

    """

    command = "nfa report"  # who writes the directory, in the lock's message

    def __init__(self, out, option: str = "--out"):
        self.option = option
        if not str(out).strip():
            raise InputError(f"{option} must name a directory, got {str(out)!r}")
        self.out = Path(out).resolve()
        self._lock_fd = None

    # -- checks --------------------------------------------------------------------------------
    def _check_target(self) -> None:
        out = self.out
        cwd = Path.cwd().resolve()
        if out == cwd or out in cwd.parents:
            raise InputError(f"{self.option} {out} is the current directory or one of its parents; "
                             f"the report replaces its directory: give a new or empty directory")
        if not out.exists():
            return
        if not out.is_dir():
            raise InputError(f"{self.option} {out} exists and is not a directory")
        try:
            entries = set(os.listdir(out))
        except OSError as exc:
            raise InputError(f"{self.option} {out}: cannot read the directory: {exc.strerror}") from None
        if not entries:
            return
        if MARKER not in entries and not _REPORT_FILES <= entries:  # nor a report from before the marker
            raise InputError(f"{self.option} {out} is a non-empty directory not written by nfa report "
                             f"(no {MARKER} marker): give a new or empty directory")
        foreign = _foreign(out, entries)
        if foreign:
            more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
            raise InputError(f"{self.option} {out} holds files nfa report did not write "
                             f"({', '.join(foreign[:3])}{more}): move them or give another directory")

    def _lock(self) -> None:
        parent = self.out.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"{self.option}: cannot create {parent}: {exc.strerror}") from None
        path = parent / f".{self.out.name}.lock"
        while True:
            try:
                fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise InputError(f"{self.option}: cannot write in {parent}: {exc.strerror}") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise InputError(f"{self.option} {self.out}: another {self.command} is writing it "
                                 f"(lock {path}); wait for it or choose another directory") from None
            # the holder before us may have removed the file after we opened it: retry on the
            # file now at the path, else two runs would hold locks on different files
            try:
                same = os.stat(path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                self._lock_fd, self._lock_path = fd, path
                return
            os.close(fd)

    def _unlock(self) -> None:
        if self._lock_fd is not None:
            try:
                os.unlink(self._lock_path)  # still held: nobody else can be inside
            except OSError:
                pass
            os.close(self._lock_fd)
            self._lock_fd = None

    def _stale(self) -> list[Path]:
        name = self.out.name
        return [p for pattern in (f".{name}.partial-*", f".{name}.old-*") for p in self.out.parent.glob(pattern)
                if p.is_dir() and not p.is_symlink()]

    def __enter__(self) -> "ReportDir":
        self._check_target()
        self._lock()
        try:
            self._check_target()  # again under the lock
            for p in self._stale():  # left by a killed run: nobody else holds the lock
                shutil.rmtree(p, ignore_errors=True)
        except BaseException:
            self._unlock()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self._unlock()

    # -- writing -------------------------------------------------------------------------------
    def staging(self) -> Path:
        """A new empty directory beside ``out`` to render into (removed by :meth:`discard`)."""
        if self._lock_fd is None:
            raise RuntimeError("ReportDir.staging outside its with-block")
        return Path(tempfile.mkdtemp(prefix=f".{self.out.name}.partial-", dir=self.out.parent))

    def commit(self, tmp: Path) -> Path:
        """Mark ``tmp`` as a report and swap it into ``out`` atomically; remove the old one."""
        (tmp / MARKER).write_text(MARKER_TEXT)
        os.chmod(tmp, 0o755)
        self._check_target()  # the user may have put files into it during the run
        if not self.out.exists():
            tmp.rename(self.out)
            return self.out
        if _exchange(tmp, self.out):
            shutil.rmtree(tmp, ignore_errors=True)  # tmp now holds the previous report
            return self.out
        old = self.out.parent / f".{self.out.name}.old-{os.getpid()}"
        self.out.rename(old)
        tmp.rename(self.out)
        shutil.rmtree(old, ignore_errors=True)
        return self.out

    @staticmethod
    def discard(tmp: Path) -> None:
        shutil.rmtree(tmp, ignore_errors=True)
