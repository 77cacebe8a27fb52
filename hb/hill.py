"""Stability of hb's orbits by Hill's method (issue 13, item 4): the Floquet exponents of an orbit
from the harmonic balance of its linearization, independent of shooting's monodromy matrix.

A perturbation of the periodic orbit ``x(t)`` is sought as ``y(t) = e^{lambda t} p(theta)``,
``theta = omega t``, with ``p`` periodic in the full basis of ``N_h`` harmonics (mean and every
order, also for an odd orbit: a perturbation may break its symmetry). Balancing the linearized
equation of motion ``M y'' + C y' + K y + df/dx y + df/dv y' = 0`` harmonic by harmonic gives the
quadratic eigenproblem of Hill's matrix

    (lambda^2 D2 + lambda D1 + D0) p = 0,   D2 = I (x) M,   D1 = I (x) C + 2 omega D (x) M + J_v,
    D0 = L(omega) + J_x + omega J_v (D (x) I)

(``D`` the derivative in theta on the coefficients, ``L`` the balance's linear operator, ``J_x``
and ``J_v`` the coefficient operators of ``df/dx`` and ``df/dv`` along the orbit: hb's own AFT
Jacobian, :meth:`hb.residual.PhaseResonanceResidual.tangents`; not for hysteretic laws, see
:func:`hill`). Its
``2 n (2 N_h + 1)`` eigenvalues are the ``2 n`` Floquet exponents, each repeated at
``lambda + i k omega``; the truncation makes the copies far from ``k = 0`` inaccurate.

An odd orbit of an odd system (``odd_only``, every element odd: ``x(t + T/2) = -x(t)``) has a
linearization of period ``T/2``, whose coefficients hold the even orders only: Hill's matrix
splits into the perturbations of even and of odd orders, solved apart (a quarter of the full
eigenproblem's cost; the same eigenvalues to round-off).

Sorting (:func:`physical`): a copy shifted by ``k`` has its eigenvector shifted by ``k`` orders in
the complex exponentials ``e^{i m theta}``; the ``2 n`` eigenvectors whose weight is centred
closest to ``m = 0`` are the physical ones (Lazarus & Thomas 2010, the symmetric-eigenvector
criterion). ``tests/unit/test_hb_hill.py`` tests it on a linear oscillator (exact exponents)
and against shooting's Floquet multipliers along the Duffing and Jenkins curves.

The multipliers are ``mu = exp(lambda T)``, ``T = 2 pi / omega``; the orbit is stable when every
``|mu| <= 1 + STABLE_TOL``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from systems.solution import PeriodicSolution

from .basis import HBBasis
from .residual import PhaseResonanceResidual

# |mu| above 1 by less than this is neutral within the truncation of a converged orbit (the
# multipliers of a forced orbit are off the unit circle by the damping: 1 - |mu| ~ 1e-2..1 on the
# presets); the trivial multiplier of an autonomous orbit is excluded by the caller
STABLE_TOL = 1e-6
# Hill's matrix is dense in n_dof (2 N_h + 1): beyond this size (its eigenproblem costs O(size^3):
# 8 ms for Duffing at N_h = 15, size 62; 154 s for the 40-DOF beam, 2480) it is not computed
MAX_SIZE = 600


def verdict(mu, tol: float = STABLE_TOL) -> bool:
    """The stability verdict of multipliers ``mu``, the rule of shooting's
    ``shooting.orbit.floquet.is_stable`` at its default ``stability_tol``: stable when every
    ``|mu| <= 1 + tol``. A multiplier on the unit circle within the tolerance (a neutral
    direction) counts as stable; the exact neutral directions of the model (a slider that never
    slips) are left out of ``mu`` by both solvers before the verdict."""
    mu = np.asarray(mu)
    return bool(np.max(np.abs(mu), initial=0.0) <= 1.0 + tol)


@dataclass(frozen=True)
class HillResult:
    """``exponents`` (2 n_dof,) in 1/s, physical copies, sorted by decreasing real part;
    ``multipliers = exp(exponents T)``; ``stable``; ``spread``: how far from the centre (in
    harmonic orders) the chosen eigenvectors' weight lies, at most (0: exactly centred)."""

    exponents: np.ndarray
    multipliers: np.ndarray
    stable: bool
    spread: float


def _weights_centre(vecs: np.ndarray, basis: HBBasis, n_dof: int) -> np.ndarray:
    """Centre of each eigenvector's weight over the exponentials ``e^{i m theta}``, |m| <= N_h."""
    x = vecs[: basis.n_x].reshape(basis.n_coef, n_dof, -1)        # displacement part
    w0 = np.sum(np.abs(x[0]) ** 2, axis=0)
    orders = basis.orders
    c = x[[basis.cos_index(int(n)) for n in orders]]
    s = x[[basis.sin_index(int(n)) for n in orders]]
    wp = np.sum(np.abs(c - 1j * s) ** 2, axis=1)                    # e^{+i n theta}
    wm = np.sum(np.abs(c + 1j * s) ** 2, axis=1)                    # e^{-i n theta}
    total = w0 + wp.sum(axis=0) + wm.sum(axis=0)
    return (orders[:, None] * (wp - wm)).sum(axis=0) / total


def physical(lam: np.ndarray, vecs: np.ndarray, basis: HBBasis, n_dof: int):
    """The ``2 n_dof`` exponents whose eigenvectors are centred closest to order 0 (module
    docstring), and the largest such distance."""
    centre = _weights_centre(vecs, basis, n_dof)
    pick = np.argsort(np.abs(centre), kind="stable")[: 2 * n_dof]
    return lam[pick], float(np.max(np.abs(centre[pick])))


def hill(system, sol: PeriodicSolution, n_samples: int | None = None) -> HillResult | None:
    """Floquet exponents of hb's orbit ``sol`` of ``system`` (module docstring); None when
    Hill's matrix would exceed ``MAX_SIZE`` unknowns, or when an element is hysteretic (a
    slider's tangent remembers its last slip: for ``e^{lambda t}`` perturbations that memory
    carries ``e^{-lambda (t - t_slip)}``, which the periodic AFT tangent lacks). ``n_samples``:
    AFT samples (default the record's)."""
    if any(e.hysteretic for e in system.elements):
        return None
    N = sol.harmonics
    S = int(n_samples or sol.settings.get("n_samples") or 8 * (N + 1))
    n = system.n_dof
    basis = HBBasis(n, N, S, False)
    nx = basis.n_x
    if 2 * nx > MAX_SIZE:
        return None
    # an odd orbit of an odd system: the even and the odd orders apart (module docstring)
    blocks = [np.arange(nx)]
    if sol.settings.get("odd_only") and system.odd:
        even = np.repeat(basis.order_vector() % 2 == 0, n)
        blocks = [np.flatnonzero(even), np.flatnonzero(~even)]
    res = PhaseResonanceResidual(system, basis, (1,))
    q = basis.from_record(sol.x_cos, sol.x_sin)
    omega = sol.omega
    _, J, Jv, _ = res.tangents(q, omega, velocity=True)
    D = basis.derivative_matrix()
    M, C = (np.asarray(a, dtype=float) for a in (system.M, system.C))
    eye = np.eye(basis.n_coef)
    D1 = np.kron(eye, C) + 2.0 * omega * np.kron(D, M)
    D0 = res.linear_operator(omega) + J         # J holds omega J_v (D (x) I) already
    if Jv is not None:
        D1 = D1 + Jv
    Minv = np.kron(eye, np.linalg.inv(M))               # D2^-1: block diagonal
    A0, A1 = Minv @ D0, Minv @ D1
    lam, vecs = [], []
    for keep in blocks:
        k = keep.size
        A = np.block([[np.zeros((k, k)), np.eye(k)], [-A0[np.ix_(keep, keep)], -A1[np.ix_(keep, keep)]]])
        lk, sub = np.linalg.eig(A)
        v = np.zeros((2 * nx, lk.size), dtype=complex)
        v[np.concatenate([keep, nx + keep])] = sub
        lam.append(lk)
        vecs.append(v)
    lam, spread = physical(np.concatenate(lam), np.hstack(vecs), basis, n)
    lam = lam[np.argsort(-lam.real, kind="stable")]
    mu = np.exp(lam * 2.0 * np.pi / omega)
    return HillResult(exponents=lam, multipliers=mu, stable=verdict(mu), spread=spread)
