"""Floquet multipliers and the stability flag of a periodic orbit.

The multipliers are the eigenvalues of the monodromy matrix ``dy(T)/dy(0)`` (with saltation
at the switching events) restricted to the free coordinates of ``StructureModel.free_mask``;
the orbit is asymptotically stable when every ``|mu| < 1``. For a linear oscillator
``m x'' + c x' + k x = f`` they are ``exp((-zeta omega_n +- i omega_d) T)``.
"""
from __future__ import annotations

import numpy as np

from systems.errors import check_nonnegative


def multipliers(monodromy) -> np.ndarray:
    """Eigenvalues of ``monodromy`` (n, n), sorted by decreasing modulus."""
    mu = np.linalg.eigvals(np.asarray(monodromy, dtype=float))
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def is_stable(mu, tol: float) -> bool:
    """``max |mu| <= 1 + tol``; ``tol`` (>= 0) absorbs the integration error of the monodromy."""
    tol = check_nonnegative("tol", tol)
    return bool(np.max(np.abs(mu), initial=0.0) <= 1.0 + tol)
