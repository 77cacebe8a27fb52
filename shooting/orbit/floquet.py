"""Floquet multipliers and the stability flag of a periodic orbit.

The multipliers are the eigenvalues of the monodromy matrix ``dy(T)/dy(0)`` (with saltation
at the switching events) restricted to the free coordinates of ``StructureModel.free_mask``;
the orbit is asymptotically stable when every ``|mu| < 1``. For a linear oscillator
``m x'' + c x' + k x = f`` they are ``exp((-zeta omega_n +- i omega_d) T)``.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dgeev

from systems.errors import check_nonnegative


def multipliers(monodromy) -> np.ndarray:
    """Eigenvalues of ``monodromy`` (n, n), sorted by decreasing modulus (LAPACK ``dgeev``
    directly: ``numpy.linalg.eigvals`` wraps it in ~6 us of checks, once per orbit)."""
    m = np.asarray(monodromy, dtype=float)
    if not np.isfinite(m).all():
        raise np.linalg.LinAlgError("the monodromy matrix is not finite")
    wr, wi, _, _, info = dgeev(m, compute_vl=0, compute_vr=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"dgeev did not converge (info={info})")
    mu = wr + 1j * wi
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def is_stable(mu, tol: float) -> bool:
    """``max |mu| <= 1 + tol``; ``tol`` (>= 0) absorbs the integration error of the monodromy."""
    tol = check_nonnegative("tol", tol)
    return bool(np.max(np.abs(mu), initial=0.0) <= 1.0 + tol)
