"""The timing helper every benchmark shares (imported as ``_timing``: the scripts run from this
directory, directly or through ``run_all.py``)."""
from __future__ import annotations

import time

import numpy as np


def best(fn, repeats: int):
    """``(seconds, result)``: the fastest of ``repeats`` calls of ``fn`` and the last result."""
    fastest, out = np.inf, None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        fastest = min(fastest, time.perf_counter() - t)
    return fastest, out
