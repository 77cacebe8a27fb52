"""Structural models: linear ``M, C, K`` plus local nonlinear elements attached to DOFs.

The equation of motion (paper Eq. 1, generalized to n DOFs) is

    M x'' + C x' + K x + sum_e f_e(r_e, history) b_e = f(t),   r_e = b_e^T x,

where ``f_e`` is the element's restoring force, defined below (SI units: kg, N s/m, N/m, m, N),
and ``b_e = u_{dof}`` for a grounded element (``u_j``: the unit vector of DOF j) or
``u_{dof} - u_{dof2}`` for an element between two DOFs (a joint: the law acts on the relative
displacement ``x_dof - x_dof2``, the force on ``dof`` and, opposite, on ``dof2``). The laws
and their properties are the element kit, ``systems.elements``; each solver evaluates them in its
own representation (``hb`` vectorized over AFT samples, ``shooting`` pointwise with switching
events), so that a bug in one cannot reach the other.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .elements import check_element
from .errors import InputError, check_int, check_matrix
from .limits import MAX_MAGNITUDE, MIN_MAGNITUDE
from .memo import by_content


@dataclass(frozen=True)
class LinearModes:
    """Undamped modes of ``(M, K_0)``, sorted by frequency.

    omega : rad/s, shape (n_dof,).  phi : mass-normalized shapes, shape (n_dof, n_dof), column r
    is mode r.  zeta : modal damping ratios ``phi_r^T C phi_r / (2 omega_r)`` (exact for
    proportional damping).
    """

    omega: np.ndarray
    phi: np.ndarray
    zeta: np.ndarray


@dataclass(frozen=True, kw_only=True)
class System:
    """A structure: linear ``M, C, K`` (n_dof x n_dof), local elements, drive and response DOF.

    ``M`` must be symmetric positive definite; ``C`` and ``K`` symmetric positive semi-definite.
    """

    name: str
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    elements: tuple = ()
    drive_dof: int = 0
    response_dof: int | None = None
    parameters: dict = field(default_factory=dict)
    # (low, high) fundamental amplitude in m that commands default to; None: the paper's range
    # for a preset name, else a generic one (systems.scenarios.amplitude_range)
    amplitude_range: tuple | None = None

    def __post_init__(self):
        M = check_matrix("M", self.M)
        n = M.shape[0]
        C = check_matrix("C", self.C, n)
        K = check_matrix("K", self.K, n)
        for label, a, strict in (("M", M, True), ("C", C, False), ("K", K, False)):
            _check_linear(label, a, strict)
        for a in (M, C, K):
            a.setflags(write=False)
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "C", C)
        object.__setattr__(self, "K", K)
        els = tuple(self.elements)
        for e in els:
            check_element(e)
            for label, d in (("dof", e.dof), ("dof2", e.dof2)):
                if d is not None and d >= n:
                    raise InputError(f"element {label} must be in [0, {n - 1}], got {d}")
        object.__setattr__(self, "elements", els)
        object.__setattr__(self, "drive_dof", check_int("drive_dof", self.drive_dof, 0, n - 1))
        resp = self.drive_dof if self.response_dof is None else self.response_dof
        object.__setattr__(self, "response_dof", check_int("response_dof", resp, 0, n - 1))

    @property
    def n_dof(self) -> int:
        return self.M.shape[0]

    @property
    def interface_dofs(self) -> np.ndarray:
        """The DOFs a reduced model must keep as they are: every element's DOFs, the drive and
        the response (ascending)."""
        keep = {self.drive_dof, self.response_dof}
        for e in self.elements:
            keep.update(d for d in (e.dof, e.dof2) if d is not None)
        return np.array(sorted(keep), dtype=np.int64)

    @property
    def odd(self) -> bool:
        """True when every element is odd, so orbits have no mean and only odd harmonics."""
        return all(e.odd for e in self.elements)

    def _plus_elements(self, stiffness) -> np.ndarray:
        """``K`` plus ``stiffness[i] b_i b_i^T`` for each element ``i`` (``b_i``: its direction)."""
        K = np.array(self.K)
        for e, k in zip(self.elements, stiffness):
            b = np.zeros(self.n_dof)
            b[e.dof] = 1.0
            if e.dof2 is not None:
                b[e.dof2] = -1.0
            K += k * np.outer(b, b)
        return K

    def small_amplitude_stiffness(self) -> np.ndarray:
        """``K_0``: ``K`` plus each element's tangent stiffness at rest (Jenkins: stuck ``k_T``)."""
        return self._plus_elements([e.small_amplitude_stiffness for e in self.elements])

    def large_amplitude_stiffness(self) -> np.ndarray | None:
        """``K_inf``: ``K`` plus each element's tangent stiffness at large amplitude (a slipping
        slider adds nothing), or None when an element's force grows without bound (cubic,
        contact): the linear limit of the orbits far above every element's onset."""
        k = [e.large_amplitude_stiffness for e in self.elements]
        return None if any(v is None for v in k) else self._plus_elements(k)

    def linear_modes(self) -> LinearModes:
        """Modes of the small-amplitude (underlying linear) system (memoized by content: the
        arrays are read-only)."""
        return LinearModes(*_linear_modes(self.small_amplitude_stiffness(), np.asarray(self.M, dtype=float),
                                          np.asarray(self.C, dtype=float)))


@by_content
def _linear_modes(K0: np.ndarray, M: np.ndarray, C: np.ndarray):
    """``(omega, phi, zeta)`` of :meth:`System.linear_modes`."""
    from scipy.linalg import eigh

    lam, phi = eigh(K0, M)
    lam = np.clip(lam, 0.0, None)
    omega = np.sqrt(lam)
    phi = phi / np.sqrt(np.sum(phi * (M @ phi), axis=0))
    # sign convention: the largest entry of each shape is positive
    signs = np.sign(phi[np.argmax(np.abs(phi), axis=0), np.arange(phi.shape[1])])
    phi = phi * signs
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta = np.sum(phi * (C @ phi), axis=0) / (2.0 * omega)
    return omega, phi, zeta


@by_content
def _check_linear(label: str, a: np.ndarray, strict: bool) -> bool:
    """Raise ``InputError`` unless ``a``'s entries are 0 or of a bounded magnitude and ``a`` is
    symmetric, positive definite (``strict``) or semi-definite. Memoized by content (a verdict
    on the same matrix is the same; a point builds its reduced models' systems several times)."""
    mags = np.abs(a[a != 0.0])
    if mags.size and not (MIN_MAGNITUDE <= mags.min() and mags.max() <= MAX_MAGNITUDE):
        raise InputError(f"{label} entries must be 0 or of magnitude in [{MIN_MAGNITUDE:g}, "
                         f"{MAX_MAGNITUDE:g}] (systems.limits), got {mags.min():g}..{mags.max():g}")
    if not np.allclose(a, a.T, rtol=1e-12, atol=0.0):
        raise InputError(f"{label} must be symmetric")
    lam = np.linalg.eigvalsh(a).min()
    scale = max(np.abs(a).max(), 1e-300)
    if strict and lam <= 0.0:
        raise InputError(f"{label} must be positive definite (a mass must be positive), "
                         f"smallest eigenvalue {lam!r}")
    if not strict and lam < -1e-12 * scale:
        raise InputError(f"{label} must be positive semi-definite, smallest eigenvalue {lam!r}")
    return True
