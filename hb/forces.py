"""Element force laws evaluated over the AFT samples of one period, with their derivatives.

Each law takes the samples ``x`` (shape (S,)) of its DOF at ``theta_j = 2 pi j / S`` and the
basis matrix ``E`` (shape (S, n_coef), ``x = E q``) and returns the force samples ``f`` (S,) and
``G = df/dq`` (S, n_coef). All three laws are rate-independent (functions of the displacement
and, for Jenkins, of its history over theta), so their Fourier coefficients depend on ``q`` only
and their derivative with respect to omega is zero.

- Cubic, Table 1 row 1: ``f = -k_nl x^3``, ``df/dx = -3 k_nl x^2``.
- Contact, Table 1 row 2: ``f = k_p max(x - x_g, 0)``, ``df/dx = k_p [x > x_g]``.
- Jenkins, Eqs. 34-35 with ``y = y0`` fixed: slider ``w``, trial force ``k_T (x_j - w)``; stuck
  while ``|k_T (x_j - w)| <= F_s`` (``f_j = k_T (x_j - w)``), else slipping with
  ``f_j = F_s sign(.)`` and ``w = x_j - f_j / k_T``. The samples are marched through the period
  twice from ``w = 0``: the first pass erases the initial state once the slider has slipped, so
  the second pass is the periodic steady state (``w = 0`` persists only if it never slips: the
  stuck orbit about the rest position). Derivatives follow the stick/slip sequence of the
  second pass: a slipping sample has ``df_j/dq = 0``; a stuck one ``k_T (E_j - E_k)``, where
  ``k`` is the sample of the last slip (``k_T E_j`` if there was none).
"""
from __future__ import annotations

import numpy as np
from numba import njit


def cubic(x: np.ndarray, E: np.ndarray, k_nl: float):
    """``f = -k_nl x^3`` and ``G`` (see the module docstring)."""
    return -k_nl * x**3, (-3.0 * k_nl * x**2)[:, None] * E


def contact(x: np.ndarray, E: np.ndarray, k_p: float, x_g: float):
    """``f = k_p max(x - x_g, 0)`` and ``G``."""
    closed = x > x_g
    return np.where(closed, k_p * (x - x_g), 0.0), (k_p * closed)[:, None] * E


@njit(cache=True)
def _jenkins_march(x, k_T, f_s, f, source):
    """Two passes over the samples (see the module docstring). ``source[j]`` is -2 for a
    slipping sample, else the sample index of the last slip (-1: none)."""
    w = 0.0
    last = -1
    S = x.shape[0]
    for _ in range(2):
        for j in range(S):
            trial = k_T * (x[j] - w)
            if trial > f_s:
                f[j] = f_s
                w = x[j] - f_s / k_T
                last = j
                source[j] = -2
            elif trial < -f_s:
                f[j] = -f_s
                w = x[j] + f_s / k_T
                last = j
                source[j] = -2
            else:
                f[j] = trial
                source[j] = last


def jenkins(x: np.ndarray, E: np.ndarray, k_T: float, f_s: float):
    """Jenkins element force ``f`` and ``G`` (see the module docstring); ``f_s = mu k_N |y0|``."""
    x = np.ascontiguousarray(x, dtype=float)
    f = np.empty_like(x)
    source = np.empty(x.shape[0], dtype=np.int64)
    _jenkins_march(x, float(k_T), float(f_s), f, source)
    stuck = source != -2
    G = np.where(stuck[:, None], k_T * E, 0.0)
    held = source >= 0
    G[held] -= k_T * E[source[held]]
    return f, G
