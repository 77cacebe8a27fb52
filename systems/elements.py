"""The element kit: local nonlinear force laws and the properties the solvers ask of them.

Every element adds ``f_e(r_e, r_e', history) b_e`` to the left-hand side of the equation of
motion (``systems.oscillators``), with ``r_e = b_e^T x`` its displacement: ``x[dof]``, or
``x[dof] - x[dof2]`` for an element between two DOFs. SI units throughout (m, m/s, N).

Each class states its law in its docstring and declares, as class attributes, what a solver
needs to know without asking for the class:

- ``kind``: the registry key both solvers and system files use (``"cubic"``, ``"iwan"``, ...);
- ``smooth``: ``"polynomial"`` (a polynomial in ``r``, ``r'``: its Fourier coefficients are
  exact from enough samples), ``"C1"`` (continuously differentiable, not polynomial) or
  ``"switching"`` (a kink or stick-slip: the force or its slope jumps at events);
- ``hysteretic``: carries internal state (slider positions) that depends on the history;
- ``rate_dependent``: depends on the velocity ``r'`` (the hb Jacobian then has an omega term);

and as properties the ``parameters`` vector the solvers receive (its order documented per
class), ``odd`` (``f(-r, -r') = -f(r, r')``: odd orbits have no even harmonics) and
``small_amplitude_stiffness`` (the tangent stiffness at rest that the underlying linear system
includes) and ``large_amplitude_stiffness`` (the tangent stiffness the law tends to at large
amplitude where its force stays bounded: 0 for a slider that slips, None where the force grows
without bound; the linear limit a solver can start a large-amplitude orbit from). This module only *describes* the laws: ``hb`` and ``shooting`` each evaluate them in
their own representation, so that a bug in one cannot reach the other.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .errors import InputError, check_finite, check_int, check_nonnegative, check_positive
from .limits import check_magnitude

SMOOTHNESS = ("polynomial", "C1", "switching")
MAX_SLIDERS = 200
MAX_DEGREE = 9
SLIP_DECADES = 3.0   # the Iwan joint's smallest slip displacement relative to phi_max


@dataclass(frozen=True, kw_only=True)
class _Attached:
    """Where an element acts: ``dof`` >= 0, and ``dof2`` None (grounded) or another DOF >= 0
    (the law then acts on ``x[dof] - x[dof2]``). Subclasses check their parameters in
    ``_check``."""

    dof: int = 0
    dof2: int | None = None

    def __post_init__(self):
        object.__setattr__(self, "dof", check_int("dof", self.dof, 0))
        if self.dof2 is not None:
            object.__setattr__(self, "dof2", check_int("dof2", self.dof2, 0))
            if self.dof2 == self.dof:
                raise InputError(f"dof2 must differ from dof (an element between two DOFs), "
                                 f"got {self.dof2} twice")
        self._check()

    def _check(self) -> None:
        """Validate (and normalize) the law's own parameters: each element type's."""


def _positive(e, *names: str) -> None:
    for name in names:
        object.__setattr__(e, name, check_magnitude(name, check_positive(name, getattr(e, name)), zero=False))


@dataclass(frozen=True, kw_only=True)
class CubicSpring(_Attached):
    """Cubic spring, paper Table 1 row 1: ``f = -k_nl r^3`` (softening for ``k_nl > 0``).

    k_nl : N/m^3, any finite value (negative ``k_nl`` hardens). parameters: ``[k_nl]``.
    """

    kind: ClassVar[str] = "cubic"
    smooth: ClassVar[str] = "polynomial"
    hysteretic: ClassVar[bool] = False
    rate_dependent: ClassVar[bool] = False

    k_nl: float

    def _check(self):
        object.__setattr__(self, "k_nl", check_magnitude("k_nl", self.k_nl))

    @property
    def parameters(self) -> np.ndarray:
        return np.array([self.k_nl])

    odd: ClassVar[bool] = True
    small_amplitude_stiffness: ClassVar[float] = 0.0
    large_amplitude_stiffness: ClassVar[float | None] = None


@dataclass(frozen=True, kw_only=True)
class ContactSpring(_Attached):
    """Unilateral contact spring, paper Table 1 row 2: ``f = k_p (r - x_g)`` for ``r >= x_g``,
    else 0.

    k_p : N/m, > 0 (penalty stiffness).  x_g : m, >= 0 (the gap; open at rest).
    parameters: ``[k_p, x_g]``.
    """

    kind: ClassVar[str] = "contact"
    smooth: ClassVar[str] = "switching"
    hysteretic: ClassVar[bool] = False
    rate_dependent: ClassVar[bool] = False

    k_p: float
    x_g: float

    def _check(self):
        _positive(self, "k_p")
        object.__setattr__(self, "x_g", check_magnitude("x_g", check_nonnegative("x_g", self.x_g)))

    @property
    def parameters(self) -> np.ndarray:
        return np.array([self.k_p, self.x_g])

    odd: ClassVar[bool] = False
    small_amplitude_stiffness: ClassVar[float] = 0.0
    large_amplitude_stiffness: ClassVar[float | None] = None


@dataclass(frozen=True, kw_only=True)
class JenkinsElement(_Attached):
    """Jenkins element (spring ``k_T`` in series with a Coulomb slider), paper Eqs. 33-35.

    With the normal displacement held at ``y0 < 0`` by a static preload (no x-y coupling, paper
    Section 4.3), the tangential force is ``f = k_T (r - w)`` while stuck,
    ``|f| <= F_s = mu k_N |y0|``, and the slider ``w`` moves so that ``|f| = F_s`` while
    slipping; slip ends when the relative velocity reverses.

    k_T : N/m, > 0.  mu : -, > 0.  k_N : N/m, > 0.  y0 : m, < 0 (slider engaged).
    parameters: ``[k_T, F_s]``.
    """

    kind: ClassVar[str] = "jenkins"
    smooth: ClassVar[str] = "switching"
    hysteretic: ClassVar[bool] = True
    rate_dependent: ClassVar[bool] = False

    k_T: float
    mu: float
    k_N: float
    y0: float

    def _check(self):
        _positive(self, "k_T", "mu", "k_N")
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
    def parameters(self) -> np.ndarray:
        return np.array([self.k_T, self.slip_force])

    odd: ClassVar[bool] = True

    @property
    def small_amplitude_stiffness(self) -> float:
        return self.k_T

    large_amplitude_stiffness: ClassVar[float | None] = 0.0


@dataclass(frozen=True, kw_only=True)
class QuadraticDamper(_Attached):
    """Quadratic (aerodynamic / orifice) damper: ``f = c_q |r'| r'``.

    c_q : N s^2/m^2, > 0. parameters: ``[c_q]``. Its equivalent viscous damping at amplitude
    ``X`` and frequency ``omega`` is ``8 c_q omega X / (3 pi)`` (first harmonic of ``|v| v``).
    """

    kind: ClassVar[str] = "quadratic_damper"
    smooth: ClassVar[str] = "C1"
    hysteretic: ClassVar[bool] = False
    rate_dependent: ClassVar[bool] = True

    c_q: float

    def _check(self):
        _positive(self, "c_q")

    @property
    def parameters(self) -> np.ndarray:
        return np.array([self.c_q])

    odd: ClassVar[bool] = True
    small_amplitude_stiffness: ClassVar[float] = 0.0
    large_amplitude_stiffness: ClassVar[float | None] = 0.0


@dataclass(frozen=True, kw_only=True)
class PolynomialSpring(_Attached):
    """Polynomial stiffness ``f = sum_{k=1}^{K} a_k r^k`` (``a = (a_1, ..., a_K)``, ``K <= 9``).

    a_k : N/m^k, finite, not all zero; ``a_1`` adds to the underlying linear stiffness. The
    cubic spring is ``a = (0, 0, -k_nl)``. parameters: ``[a_1, ..., a_K]``.
    """

    kind: ClassVar[str] = "polynomial"
    smooth: ClassVar[str] = "polynomial"
    hysteretic: ClassVar[bool] = False
    rate_dependent: ClassVar[bool] = False

    a: tuple

    def _check(self):
        if np.ndim(self.a) != 1 or not 1 <= len(self.a) <= MAX_DEGREE:
            raise InputError(f"a must be a list of 1 to {MAX_DEGREE} coefficients (a_1 .. a_K), "
                             f"got {self.a!r}")
        a = tuple(check_magnitude(f"a[{k}]", v) for k, v in enumerate(self.a))
        if not any(a):
            raise InputError("a must have a nonzero coefficient (a_1 .. a_K)")
        object.__setattr__(self, "a", a)

    @property
    def degree(self) -> int:
        return max(k + 1 for k, v in enumerate(self.a) if v != 0.0)

    @property
    def parameters(self) -> np.ndarray:
        return np.array(self.a)

    @property
    def odd(self) -> bool:
        return all(v == 0.0 for k, v in enumerate(self.a) if k % 2 == 1)   # a_2, a_4, ...

    @property
    def small_amplitude_stiffness(self) -> float:
        return self.a[0]

    large_amplitude_stiffness: ClassVar[float | None] = None


@dataclass(frozen=True, kw_only=True)
class TanhCoulomb(_Attached):
    """Regularized Coulomb friction ``f = f_s tanh(r' / v_reg)``.

    f_s : N, > 0 (the friction force at sliding). v_reg : m/s, > 0 (the velocity over which
    the force rises; ``f_s / v_reg`` is the viscous damping at rest). parameters:
    ``[f_s, v_reg]``.
    """

    kind: ClassVar[str] = "tanh_coulomb"
    smooth: ClassVar[str] = "C1"
    hysteretic: ClassVar[bool] = False
    rate_dependent: ClassVar[bool] = True

    f_s: float
    v_reg: float

    def _check(self):
        _positive(self, "f_s", "v_reg")

    @property
    def parameters(self) -> np.ndarray:
        return np.array([self.f_s, self.v_reg])

    odd: ClassVar[bool] = True
    small_amplitude_stiffness: ClassVar[float] = 0.0
    large_amplitude_stiffness: ClassVar[float | None] = 0.0


@dataclass(frozen=True, kw_only=True)
class IwanJoint(_Attached):
    """Discretized four-parameter Iwan joint (Segalman 2005): ``n_sliders`` Jenkins sliders in
    parallel on one displacement, ``f = sum_i k_i (r - w_i)`` with ``|k_i (r - w_i)| <= k_i phi_i``.

    Segalman's density of slip displacements ``phi`` (unit-stiffness sliders) is
    ``rho(phi) = R phi^chi [H(phi) - H(phi - phi_max)] + S delta(phi - phi_max)``, given here by
    its four physical parameters:

    k_T : N/m, > 0, the stiffness at rest ``int rho``.  f_s : N, > 0, the macroslip force
    ``int phi rho``.  chi : -, in (-1, 0], the exponent (dissipation per cycle at small
    amplitude ``X`` is ``4 R X^(chi+3) / ((chi+2)(chi+3))``).  beta : -, >= 0, the ratio of the
    macroslip slider's stiffness ``S`` to the power-law part's.  n_sliders : 2 .. 200.

    Discretization: the power-law part is cut into ``n_c`` intervals, ``[0, 1e-3 phi_max]`` and
    ``n_c - 1`` geometric ones up to ``phi_max`` (one more slider at ``phi_max`` carries ``S``
    when ``beta > 0``); each interval becomes one slider with the interval's stiffness and slip
    force, so that ``k_T`` and ``f_s`` are exact. The dissipation then follows the power law
    within 5 % for ``1e-2 phi_max <= X <= phi_max`` at 20 sliders (``tests/test_elements.py``).
    parameters:
    ``[k_1 .. k_N, k_1 phi_1 .. k_N phi_N]`` (stiffness and slip force of each slider).
    """

    kind: ClassVar[str] = "iwan"
    smooth: ClassVar[str] = "switching"
    hysteretic: ClassVar[bool] = True
    rate_dependent: ClassVar[bool] = False

    k_T: float
    f_s: float
    chi: float = -0.5
    beta: float = 1.0
    n_sliders: int = 20

    def _check(self):
        _positive(self, "k_T", "f_s")
        chi = check_finite("chi", self.chi)
        if not -1.0 < chi <= 0.0:
            raise InputError(f"chi must be in (-1, 0], got {chi!r}")
        object.__setattr__(self, "chi", chi)
        object.__setattr__(self, "beta", check_magnitude("beta", check_nonnegative("beta", self.beta)))
        object.__setattr__(self, "n_sliders", check_int("n_sliders", self.n_sliders, 2, MAX_SLIDERS))

    @property
    def phi_max(self) -> float:
        """m: the largest slip displacement, ``f_s (1 + beta) / (k_T (beta + (chi+1)/(chi+2)))``."""
        chi, beta = self.chi, self.beta
        return self.f_s * (1.0 + beta) / (self.k_T * (beta + (chi + 1.0) / (chi + 2.0)))

    @property
    def R(self) -> float:
        """N/m^(chi+2): the power-law coefficient, ``k_T (chi+1) / ((1+beta) phi_max^(chi+1))``."""
        return self.k_T * (self.chi + 1.0) / ((1.0 + self.beta) * self.phi_max ** (self.chi + 1.0))

    @property
    def S(self) -> float:
        """N/m: the macroslip slider's stiffness, ``k_T beta / (1 + beta)``."""
        return self.k_T * self.beta / (1.0 + self.beta)

    def sliders(self) -> tuple[np.ndarray, np.ndarray]:
        """(stiffness k_i in N/m, slip force k_i phi_i in N) of the discrete sliders."""
        n_c = self.n_sliders - (1 if self.beta > 0.0 else 0)
        a1, a2 = self.chi + 1.0, self.chi + 2.0
        edges = np.concatenate([[0.0], self.phi_max * np.logspace(-SLIP_DECADES, 0.0, n_c)])
        k = self.R * np.diff(edges**a1) / a1
        f = self.R * np.diff(edges**a2) / a2
        if self.beta > 0.0:
            k = np.append(k, self.S)
            f = np.append(f, self.S * self.phi_max)
        return k, f

    def dissipation_small_amplitude(self, X) -> np.ndarray:
        """J per cycle of the continuous model at displacement amplitude ``X < phi_max`` (m)."""
        X = np.asarray(X, dtype=float)
        chi = self.chi
        return 4.0 * self.R * X ** (chi + 3.0) / ((chi + 2.0) * (chi + 3.0))

    @property
    def parameters(self) -> np.ndarray:
        return np.concatenate(self.sliders())

    odd: ClassVar[bool] = True

    @property
    def small_amplitude_stiffness(self) -> float:
        return self.k_T

    large_amplitude_stiffness: ClassVar[float | None] = 0.0


ELEMENT_TYPES: dict[str, type] = {cls.kind: cls for cls in (
    CubicSpring, ContactSpring, JenkinsElement, QuadraticDamper, PolynomialSpring, TanhCoulomb, IwanJoint)}
Element = (CubicSpring | ContactSpring | JenkinsElement | QuadraticDamper | PolynomialSpring | TanhCoulomb
           | IwanJoint)


def check_element(e) -> None:
    """An element of the kit (``ELEMENT_TYPES``), else ``InputError``."""
    if ELEMENT_TYPES.get(getattr(type(e), "kind", None)) is not type(e):
        raise InputError(f"elements must be of the element kit ({', '.join(ELEMENT_TYPES)}), got {e!r}")


def check_known(e, known, solver: str) -> None:
    """A solver's guard before any kernel runs: ``e.kind`` must be one it implements."""
    if e.kind not in known:
        raise InputError(f"{solver} does not implement element type {e.kind!r} (it implements "
                         f"{', '.join(sorted(known))})")
