"""Structural models: linear ``M, C, K`` plus local nonlinear elements attached to DOFs.

The equation of motion (paper Eq. 1, generalized to n DOFs) is

    M x'' + C x' + K x + sum_e f_e(r_e, history) b_e = f(t),   r_e = b_e^T x,

where ``f_e`` is the element's restoring force, defined below (SI units: kg, N s/m, N/m, m, N),
and ``b_e = u_{dof}`` for a grounded element (``u_j``: the unit vector of DOF j) or
``u_{dof} - u_{dof2}`` for an element between two DOFs (a joint: the law acts on the relative
displacement ``x_dof - x_dof2``, the force on ``dof`` and, opposite, on ``dof2``). This module *describes* the force laws; each solver evaluates
them in its own representation (``hb`` vectorized over AFT samples, ``shooting`` pointwise with
switching events), so that a bug in one cannot reach the other.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import InputError, check_finite, check_int, check_matrix, check_nonnegative, check_positive
from .limits import MAX_MAGNITUDE, MIN_MAGNITUDE, check_magnitude


def _check_dofs(e) -> None:
    """``dof`` >= 0; ``dof2`` None (grounded) or another DOF >= 0. Every element has both:
    ``dof2`` makes it act on ``x[dof] - x[dof2]`` (module docstring)."""
    object.__setattr__(e, "dof", check_int("dof", e.dof, 0))
    if e.dof2 is not None:
        object.__setattr__(e, "dof2", check_int("dof2", e.dof2, 0))
        if e.dof2 == e.dof:
            raise InputError(f"dof2 must differ from dof (an element between two DOFs), got {e.dof2} twice")


@dataclass(frozen=True, kw_only=True)
class CubicSpring:
    """Cubic spring, paper Table 1 row 1: ``f_nl = -k_nl x^3`` (softening for ``k_nl > 0``).

    k_nl : N/m^3, any finite value (negative ``k_nl`` hardens).
    """

    dof: int = 0
    dof2: int | None = None
    k_nl: float

    def __post_init__(self):
        _check_dofs(self)
        object.__setattr__(self, "k_nl", check_magnitude("k_nl", self.k_nl))

    @property
    def odd(self) -> bool:
        return True

    @property
    def small_amplitude_stiffness(self) -> float:
        return 0.0


@dataclass(frozen=True, kw_only=True)
class ContactSpring:
    """Unilateral contact spring, paper Table 1 row 2:
    ``f_nl = k_p (x - x_g)`` for ``x >= x_g``, else 0.

    k_p : N/m, > 0 (penalty stiffness).  x_g : m, >= 0 (the gap; open at rest).
    """

    dof: int = 0
    dof2: int | None = None
    k_p: float
    x_g: float

    def __post_init__(self):
        _check_dofs(self)
        object.__setattr__(self, "k_p", check_magnitude("k_p", check_positive("k_p", self.k_p), zero=False))
        object.__setattr__(self, "x_g", check_magnitude("x_g", check_nonnegative("x_g", self.x_g)))

    @property
    def odd(self) -> bool:
        return False

    @property
    def small_amplitude_stiffness(self) -> float:
        return 0.0


@dataclass(frozen=True, kw_only=True)
class JenkinsElement:
    """Jenkins element (spring ``k_T`` in series with a Coulomb slider), paper Eqs. 33-35.

    With the normal displacement held at ``y0 < 0`` by a static preload (no x-y coupling, paper
    Section 4.3), the tangential force is ``f_T = k_T (x - w)`` while stuck,
    ``|f_T| <= F_s = mu k_N |y0|``, and the slider ``w`` moves so that ``|f_T| = F_s`` while
    slipping; slip ends when the relative velocity reverses.

    k_T : N/m, > 0.  mu : -, > 0.  k_N : N/m, > 0.  y0 : m, < 0 (slider engaged).
    """

    dof: int = 0
    dof2: int | None = None
    k_T: float
    mu: float
    k_N: float
    y0: float

    def __post_init__(self):
        _check_dofs(self)
        for name in ("k_T", "mu", "k_N"):
            object.__setattr__(self, name, check_magnitude(name, check_positive(name, getattr(self, name)),
                                                              zero=False))
        y0 = check_finite("y0", self.y0)
        if y0 >= 0.0:
            raise InputError(f"y0 must be negative (slider in contact), got {y0!r}")
        object.__setattr__(self, "y0", check_magnitude("y0", y0, zero=False))

    @classmethod
    def from_preload(cls, *, dof: int = 0, dof2: int | None = None, k_T: float, mu: float, k_N: float,
                     k_2: float, preload: float) -> "JenkinsElement":
        """Static normal equilibrium of Eq. 31, ``(k_2 + k_N) y0 = preload`` (N, < 0)."""
        k_2 = check_magnitude("k_2", check_positive("k_2", k_2), zero=False)
        k_N = check_magnitude("k_N", check_positive("k_N", k_N), zero=False)
        preload = check_finite("preload", preload)
        if preload >= 0.0:
            raise InputError(f"preload must be negative (pressing the slider), got {preload!r}")
        check_magnitude("preload", preload, zero=False)
        return cls(dof=dof, dof2=dof2, k_T=k_T, mu=mu, k_N=k_N, y0=preload / (k_2 + k_N))

    @property
    def slip_force(self) -> float:
        """``F_s = mu k_N |y0|`` in N."""
        return self.mu * self.k_N * abs(self.y0)

    @property
    def odd(self) -> bool:
        return True

    @property
    def small_amplitude_stiffness(self) -> float:
        return self.k_T


Element = CubicSpring | ContactSpring | JenkinsElement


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
        for a in (M, C, K):
            a.setflags(write=False)
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "C", C)
        object.__setattr__(self, "K", K)
        els = tuple(self.elements)
        for e in els:
            if not isinstance(e, (CubicSpring, ContactSpring, JenkinsElement)):
                raise InputError(f"elements must be CubicSpring, ContactSpring or JenkinsElement, got {e!r}")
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

    def small_amplitude_stiffness(self) -> np.ndarray:
        """``K_0``: ``K`` plus each element's tangent stiffness at rest (Jenkins: stuck ``k_T``)."""
        K0 = np.array(self.K)
        for e in self.elements:
            b = np.zeros(self.n_dof)
            b[e.dof] = 1.0
            if e.dof2 is not None:
                b[e.dof2] = -1.0
            K0 += e.small_amplitude_stiffness * np.outer(b, b)
        return K0

    def linear_modes(self) -> LinearModes:
        """Modes of the small-amplitude (underlying linear) system."""
        from scipy.linalg import eigh

        lam, phi = eigh(self.small_amplitude_stiffness(), self.M)
        lam = np.clip(lam, 0.0, None)
        omega = np.sqrt(lam)
        phi = phi / np.sqrt(np.einsum("ir,ij,jr->r", phi, self.M, phi))
        # sign convention: the largest entry of each shape is positive
        signs = np.sign(phi[np.argmax(np.abs(phi), axis=0), np.arange(phi.shape[1])])
        phi = phi * signs
        with np.errstate(divide="ignore", invalid="ignore"):
            zeta = np.einsum("ir,ij,jr->r", phi, self.C, phi) / (2.0 * omega)
        return LinearModes(omega=omega, phi=phi, zeta=zeta)
