"""Benchmark of hb's stability on continuation records (issue 13, item 4): each preset's default
backbone (``hb.continuation``) with and without ``hb.api.with_stability`` (Hill's method for
smooth laws, the monodromy of hb's time flow for switching ones), interleaved, best of
``repeats``; prints both times and the added cost per point.

Run: ``python benchmarks/bench_stability.py [PRESET ...]`` (default: the paper's three, the
2-DOF Duffing and the three-mass chain; ``iwan`` and ``beam_cubic`` take minutes).
Measured (2-core machine under load, OPENBLAS_NUM_THREADS=1): Duffing 0.142 -> 0.258 s
(+3.5 ms / point), contact +2.7, Jenkins 1.51 -> 2.39 s (+5.4), duffing2dof +10.1, chain3_joint
+8.6, iwan 10.1 -> 25.7 s (+99), beam_cubic 6.5 -> 29.1 s (+302 ms / point). Since the time
check and the monodromy integrate stiff smooth models by exponential collocation (hb.expflow;
2026-12-21, same machine, load ~3): beam_cubic 0.961 -> 1.965 s (75 points, +13.4 ms / point).
"""
from __future__ import annotations

import sys
import time

import hb
import hb.api as api
from systems import make_system

DEFAULT = ("duffing", "contact", "jenkins", "duffing2dof", "chain3_joint")


def measure(name: str, repeats: int = 3) -> tuple[int, float, float]:
    """``(points, seconds without, seconds with)`` for preset ``name``."""
    system = make_system(name)
    hb.continuation(system, max_points=3)            # compile and warm the caches
    keep = api.with_stability
    without, with_ = [], []
    try:
        for _ in range(repeats):
            api.with_stability = lambda s, sol: sol
            t = time.perf_counter()
            hb.continuation(system)
            without.append(time.perf_counter() - t)
            api.with_stability = keep
            t = time.perf_counter()
            branch = hb.continuation(system)
            with_.append(time.perf_counter() - t)
    finally:
        api.with_stability = keep
    return len(branch.solutions), min(without), min(with_)


def main(names=DEFAULT) -> None:
    for name in names:
        n, t0, t1 = measure(name)
        print(f"{name}: {n} points, {t0:.3f} s without stability, {t1:.3f} s with "
              f"(+{(t1 - t0) / n * 1e3:.1f} ms per point)", flush=True)


if __name__ == "__main__":
    main(tuple(sys.argv[1:]) or DEFAULT)
