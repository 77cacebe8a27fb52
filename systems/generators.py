"""Linear parts built from a few numbers: a spring-mass chain and a clamped-free beam, and the
modal (or Rayleigh) damping matrix of a linear part.

Every function returns plain arrays (SI units); :mod:`systems.sysfile` turns them into a
:class:`systems.System` with its elements.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError, check_int, check_nonnegative, check_positive
from .limits import check_magnitude
from .memo import by_content


def _positive(name, value):
    return check_magnitude(name, check_positive(name, value), zero=False)


def chain(*, n: int, m: float, k: float) -> tuple[np.ndarray, np.ndarray]:
    """``(M, K)`` of ``n`` equal masses ``m`` (kg) in a line, ground - k - m - k - ... - m - k -
    ground (both ends fixed; springs ``k`` N/m). DOF i is mass i."""
    n = check_int("n", n, 1, 10000)
    m, k = _positive("m", m), _positive("k", k)
    K = k * (2.0 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1))
    return m * np.eye(n), K


@dataclass(frozen=True)
class BeamModel:
    """A clamped-free Euler-Bernoulli beam of cubic Hermite elements with consistent mass.

    DOFs in node order, transverse displacement (m) then rotation (rad) of nodes 1..n_el (the
    clamped node 0 removed); ``tip`` is the free end's transverse DOF, ``2 (n_el - 1)``.
    """

    M: np.ndarray
    K: np.ndarray
    tip: int
    EI: float
    rho_A: float
    length: float


def beam(*, length: float, width: float, height: float, E: float, rho: float, elements: int) -> BeamModel:
    """Clamped-free beam of rectangular section ``width x height`` (m), Young's modulus ``E``
    (Pa), density ``rho`` (kg/m^3), ``elements`` equal cubic Hermite elements.

    Element matrices (length ``h``): ``K_e = EI/h^3 [[12, 6h, -12, 6h], [6h, 4h^2, -6h, 2h^2],
    [-12, -6h, 12, -6h], [6h, 2h^2, -6h, 4h^2]]``, ``M_e = rho A h / 420 [[156, 22h, 54, -13h],
    [22h, 4h^2, 13h, -3h^2], [54, 13h, 156, -22h], [-13h, -3h^2, -22h, 4h^2]]``.
    """
    L, b, t = _positive("length", length), _positive("width", width), _positive("height", height)
    E, rho = _positive("E", E), _positive("rho", rho)
    n_el = check_int("elements", elements, 1, 2000)
    EI, rho_A, h = E * b * t**3 / 12.0, rho * b * t, L / n_el
    ke = EI / h**3 * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                               [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])
    me = rho_A * h / 420.0 * np.array([[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                                       [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])
    n = 2 * (n_el + 1)
    K, M = np.zeros((n, n)), np.zeros((n, n))
    for e in range(n_el):
        s = slice(2 * e, 2 * e + 4)
        K[s, s] += ke
        M[s, s] += me
    return BeamModel(M=M[2:, 2:], K=K[2:, 2:], tip=2 * (n_el - 1), EI=EI, rho_A=rho_A, length=L)


@by_content
def accurate_modes(M: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(omega, phi)`` of ``K phi = omega^2 M phi``, ascending, ``phi^T M phi = I``.

    Solved as ``L^-1 M L^-T v = (1/omega^2) v`` with the Cholesky factor ``K = L L^T``: the low
    modes are the *largest* eigenvalues of that matrix, which a symmetric eigensolver gets to
    a small relative error, while ``eigh(K, M)`` loses about ``eps omega_max^2/omega_1^2`` on
    the first (a beam's ``omega_max/omega_1`` is 1e3-1e5; measured on an 80-element cantilever:
    mode 1 within 1.3e-9 of the closed form here, 4.0e-8 by ``eigh``). ``K`` must be positive
    definite. Memoized by content (:mod:`systems.memo`): the arrays returned are read-only.
    """
    from scipy.linalg import cholesky, eigh, solve_triangular

    try:
        Lk = cholesky(K, lower=True)
    except np.linalg.LinAlgError:
        raise InputError("K must be positive definite for modal damping (a free or rigid-body "
                         "mode has no damping ratio)") from None
    A = solve_triangular(Lk, solve_triangular(Lk, M, lower=True).T, lower=True)
    mu, v = eigh(0.5 * (A + A.T))
    mu, v = mu[::-1], v[:, ::-1]
    phi = solve_triangular(Lk.T, v, lower=False)
    phi = phi / np.sqrt(np.sum(phi * (M @ phi), axis=0))   # BLAS: einsum of three operands loops (1 ms at n = 80)
    return 1.0 / np.sqrt(mu), phi


def modal_damping(M: np.ndarray, K: np.ndarray, zeta) -> np.ndarray:
    """``C = M Phi diag(2 zeta_j omega_j) Phi^T M`` (mass-normalized ``Phi``): each mode gets
    damping ratio ``zeta_j`` exactly. ``zeta``: one ratio for every mode or one per mode, >= 0."""
    omega, phi = accurate_modes(M, K)
    z = np.full(omega.shape, zeta, dtype=float) if np.ndim(zeta) == 0 else np.asarray(zeta, dtype=float)
    if z.shape != omega.shape:
        raise InputError(f"zeta must be one number or {omega.size} numbers (one per mode), got {z.size}")
    for j, zj in enumerate(z):
        check_magnitude(f"zeta[{j}]", check_nonnegative(f"zeta[{j}]", zj))
    MP = M @ phi
    C = (MP * (2.0 * z * omega)) @ MP.T
    return 0.5 * (C + C.T)


def rayleigh_damping(M: np.ndarray, K: np.ndarray, alpha: float, beta: float) -> np.ndarray:
    """``C = alpha M + beta K`` (alpha 1/s, beta s, both >= 0)."""
    a = check_magnitude("alpha", check_nonnegative("alpha", alpha))
    b = check_magnitude("beta", check_nonnegative("beta", beta))
    return a * M + b * K
