"""The phase-resonance curves of :mod:`compare.orbits` kept on disk between processes.

Following a curve is the whole cost of ``nfa solve`` and ``nfa orbits`` (8-12 s on the Jenkins
oscillator, minutes for shooting on a beam); every command is a new process. A curve is stored
under a key that hashes everything its orbits depend on: the solver, the system's content, the
scenario, N_h, the amplitude range, the shaker, and the source of the code that computes it
(the solver's package, ``systems/`` and the curve rule itself) with the numpy, scipy and numba
versions. Editing any of that code gives a new key, so a stored curve is never one another code
computed. A stored curve is read back exactly (``Branch.save``: arrays plus JSON, floats by
their repr).

Where: ``$NFA_CACHE_DIR``, else ``$XDG_CACHE_HOME/nfa/curves``, else ``~/.cache/nfa/curves``;
``NFA_CACHE_DIR=off`` (or empty) keeps curves in the process only. Only curves whose arrays
take at most ``MAX_BYTES`` are stored ("where cheap"). A file that cannot be read is ignored and
the curve is followed again; a directory that cannot be written is skipped silently: the cache
only saves time, it never changes an answer.
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
import tempfile
from importlib.metadata import version
from pathlib import Path

from systems import Branch

# Curves larger than this (bytes of their orbits' arrays) are not stored: a 20-orbit MDOF
# curve at 80 DOFs is ~1 MB, the Jenkins curve at N_h = 31 ~0.4 MB
MAX_BYTES = 50e6
_ROOT = Path(__file__).resolve().parent.parent
_SOURCES = {"hb": ("hb", "systems"), "shooting": ("shooting", "systems")}
_RULE = ("compare/orbits.py", "compare/curve_store.py", "compare/solvers.py")


def directory() -> Path | None:
    """Where curves are stored, or None when storing is off (module docstring)."""
    env = os.environ.get("NFA_CACHE_DIR")
    if env is not None:
        return None if env.strip().lower() in ("", "off", "0", "none") else Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "nfa" / "curves"


@functools.lru_cache(maxsize=None)
def code_fingerprint(solver: str) -> str:
    """A hash of the source files and library versions a ``solver`` curve depends on."""
    h = hashlib.sha256(" ".join(version(m) for m in ("numpy", "scipy", "numba")).encode())
    files = sorted(p for d in _SOURCES.get(solver, ("systems",)) for p in (_ROOT / d).rglob("*.py"))
    for p in files + [_ROOT / r for r in _RULE]:
        h.update(str(p.relative_to(_ROOT)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def key(solver: str, parts: tuple) -> str:
    """The store key of a curve: ``parts`` (a tuple of bytes, reprs and such tuples: the
    in-process key of ``compare.orbits``) and the code's fingerprint."""
    h = hashlib.sha256(code_fingerprint(solver).encode())

    def add(p):
        if isinstance(p, tuple):
            for q in p:
                add(q)
        else:
            h.update(p if isinstance(p, bytes) else repr(p).encode())
        h.update(b"\0")

    add(parts)
    return h.hexdigest()[:32]


def load(k: str):
    """``(header dict, up Branch, down Branch | None)`` stored under ``k``, or None."""
    where = directory()
    if where is None:
        return None
    d = where / k
    try:
        header = json.loads((d / "curve.json").read_text())
        up = Branch.load(d / "up.npz")
        down = Branch.load(d / "down.npz") if (d / "down.npz").exists() else None
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return header, up, down


def _nbytes(br: Branch | None) -> int:
    if br is None:
        return 0
    return sum(getattr(s, n).nbytes for s in br for n in ("x_cos", "x_sin", "f_cos", "f_sin"))


def save(k: str, header: dict, up: Branch, down: Branch | None) -> bool:
    """Store a curve under ``k`` (atomically: written aside, then renamed); False when it is too
    large, storing is off, or the directory cannot be written."""
    where = directory()
    if where is None or _nbytes(up) + _nbytes(down) > MAX_BYTES:
        return False
    try:
        where.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=where, prefix=".tmp-"))
        try:
            up.save(tmp / "up.npz")
            if down is not None:
                down.save(tmp / "down.npz")
            (tmp / "curve.json").write_text(json.dumps(header))
            os.replace(tmp, where / k)   # fails when another process stored it first: keep theirs
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    except OSError:
        return False
    return True
