"""Branches of a phase-resonance curve for plotting against amplitude.

A curve plotted against the fundamental amplitude ``X_1`` is single-valued only between the
points where it turns back in ``X_1`` (folds): the Jenkins baseline curve winds through five of
them, and a line drawn through its grid points in grid order zigzags between different orbits
of one amplitude. Here a curve is cut at its folds into *branches*, numbered along the curve
from its small-amplitude start ("branch 1", "branch 2", ...); each is drawn as its own labelled
line. Grid points past the end of the continuation (hb's curve stalls, the grid goes on) are one
more branch of their own: they were solved from the curve's last point, not followed along it.

There is no branch labelling in the orbit records themselves: this is the figures' own reading
of the curve, from its point order alone.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems import make_system

from .metrics import point_metrics


@dataclass(frozen=True)
class Segment:
    """One branch: its ``label`` and its rows (``point_metrics`` dicts, in curve order)."""

    label: str
    rows: list

    def arr(self, key) -> np.ndarray:
        return np.array([r[key] for r in self.rows], dtype=float)


def fold_indices(X) -> list[int]:
    """Indices of the points where ``X`` turns back (a local extremum of the sequence)."""
    X = np.asarray(X, dtype=float)
    if X.size < 3:
        return []
    d = np.sign(np.diff(X))
    return [int(i) + 1 for i in np.flatnonzero(d[1:] * d[:-1] < 0)]


def split_at_folds(rows, key="X1") -> list[list]:
    """``rows`` cut at the folds of ``rows[i][key]``; neighbouring pieces share the fold point,
    so the lines meet there."""
    cuts = fold_indices([r[key] for r in rows])
    edges = [0] + cuts + [len(rows) - 1]
    return [rows[a:b + 1] for a, b in zip(edges[:-1], edges[1:]) if b > a] or ([rows] if rows else [])


_CACHE: dict = {}  # id(case) -> (case, segments): every figure reads the same cases


def forget() -> None:
    """Drop the cached branches (the report calls this when its figures are written)."""
    _CACHE.clear()


def hb_branches(cs) -> list[Segment]:
    """hb's curve of the case ``cs`` (a ``compare.crosscheck.CaseSet``) as branches: its
    continuation cut at the folds in X1, then the converged grid points beyond the
    continuation's amplitude range as one more branch; without a continuation, the converged
    grid points of each branch match (see ``compare.cases``). Empty when hb did not run."""
    if cs is None or not cs.hb.available:
        return []
    hit = _CACHE.get(id(cs))
    if hit is not None and hit[0] is cs:
        return hit[1]
    system = make_system(cs.system)
    segments = []
    branch = cs.hb.branch
    if branch is not None and len(branch) > 1:
        rows = [point_metrics(s, system) for s in branch if s.converged]
        pieces = split_at_folds(rows)
        segments = [Segment(f"branch {i + 1}" if len(pieces) > 1 else "", p) for i, p in enumerate(pieces)]
        lo, hi = min(r["X1"] for r in rows), max(r["X1"] for r in rows)
        beyond = sorted((r for r in cs.metrics_of("hb") if r["match"] == 0 and not lo <= r["X1"] <= hi * (1 + 1e-9)),
                        key=lambda r: r["X1"])
        if beyond:
            segments.append(Segment(f"branch {len(segments) + 1} (grid points past the curve's end)", beyond))
    else:
        grid = cs.metrics_of("hb")
        matches = sorted({r["match"] for r in grid})
        segments = [Segment(f"match {k}" if len(matches) > 1 else "",
                            sorted((r for r in grid if r["match"] == k), key=lambda r: r["X1"]))
                    for k in matches]
    _CACHE[id(cs)] = (cs, segments)
    return segments


def segment_of(segments, X: float, omega: float) -> int:
    """Index of the branch among ``segments`` that passes through amplitude ``X`` nearest in
    omega to ``omega`` (the branch a point solved elsewhere, e.g. by shooting, lies on)."""
    best, where = np.inf, 0
    for i, seg in enumerate(segments):
        x, w = seg.arr("X1"), seg.arr("omega")
        if len(x) == 1:
            d = abs(w[0] - omega) if np.isclose(x[0], X, rtol=1e-6) else np.inf
        elif x.min() * (1 - 1e-9) <= X <= x.max() * (1 + 1e-9):
            order = np.argsort(x)
            d = abs(np.interp(X, x[order], w[order]) - omega)
        else:
            d = np.inf
        if d < best:
            best, where = d, i
    return where


def all_amplitudes(cs) -> np.ndarray:
    """Every X1 (m) the case computed: hb's curve and grid points, shooting's points."""
    X = [r["X1"] for seg in hb_branches(cs) for r in seg.rows]
    X += [r["X1"] for r in cs.metrics_of("shooting")] if cs is not None else []
    return np.array(X, dtype=float)
