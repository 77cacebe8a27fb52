"""Floquet multipliers and the stability flag of a periodic orbit.

The multipliers are the eigenvalues of the monodromy matrix ``dy(T)/dy(0)`` (with saltation
at the switching events) restricted to the free coordinates of ``StructureModel.free_mask``;
the orbit is asymptotically stable when every ``|mu| < 1``. For a linear oscillator
``m x'' + c x' + k x = f`` they are ``exp((-zeta omega_n +- i omega_d) T)``.

An orbit of an autonomous flow (the EPMC's) has the trivial multiplier 1 of the time shift,
eigenvector the flow direction ``v``. :func:`deflated` removes it by projection, not by dropping
the eigenvalue nearest 1: on a conservative orbit that 1 is a Jordan block of size 2 with the
family's multiplier, whose eigenvalues a perturbation ``e`` splits into ``1 +- sqrt(e)``, while
the reduced map ``B = Q2^T Phi Q2`` (``[v/|v|, Q2]`` orthonormal; the block triangular form of
``Phi`` in that basis, so its eigenvalues are the others of ``Phi``: the Poincare map's Jacobian)
keeps the family's multiplier at ``1 + O(e)``.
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


def deflated(monodromy, flow) -> np.ndarray:
    """The multipliers of ``monodromy`` (n, n) other than the time shift's 1, whose eigenvector
    is ``flow`` (n,) (module docstring): the eigenvalues of ``Q2^T monodromy Q2`` (n - 1 of them,
    sorted as :func:`multipliers`)."""
    v = np.asarray(flow, dtype=float)
    if not (np.isfinite(v).all() and np.any(v != 0.0)):
        raise np.linalg.LinAlgError("the flow direction is zero or not finite")
    # the Householder reflector H = I - 2 w w^T / w^T w maps v to a multiple of e_1: H is
    # orthonormal and symmetric, so its columns 2..n are an orthonormal Q2 (np.linalg.qr costs
    # ~50 us more on these sizes)
    w = v / np.linalg.norm(v)
    w[0] += 1.0 if w[0] >= 0.0 else -1.0
    q2 = np.eye(v.size)[:, 1:] - np.outer(w, (2.0 / (w @ w)) * w[1:])
    return multipliers(q2.T @ np.asarray(monodromy, dtype=float) @ q2)


def is_stable(mu, tol: float) -> bool:
    """``max |mu| <= 1 + tol``; ``tol`` (>= 0) absorbs the integration error of the monodromy."""
    tol = check_nonnegative("tol", tol)
    return bool(np.max(np.abs(mu), initial=0.0) <= 1.0 + tol)
