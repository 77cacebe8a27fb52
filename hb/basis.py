"""Harmonic basis, unknown layout and the real-FFT alternating frequency-time (AFT) transforms.

A DOF's displacement over one period is the truncated series of paper Eqs. 2-3, written in the
suite's convention (:mod:`systems.fourier`, ``cos[0]`` is the plain mean, not ``X_0/sqrt 2``)::

    x(theta) = c_0 + sum_{n in H} c_n cos(n theta) + s_n sin(n theta),    theta = omega t

``H`` is ``1..N`` (with the mean ``c_0``) for a system whose elements are not all odd, and the
odd harmonics ``1, 3, .., <= N`` (no mean) for an odd system, whose orbits carry no even content.
One DOF's coefficient vector is ``q = [c_0?, c_h1, s_h1, c_h2, s_h2, ...]`` (``n_coef`` entries)
and all DOFs are stored coefficient-major, ``x[k * n_dof + dof] = q[k, dof]``.

Samples are ``theta_j = 2 pi j / S``, ``j = 0..S-1``; :meth:`HBBasis.to_samples` and
:meth:`HBBasis.from_samples` are ``irfft`` / ``rfft``; the latter is exact for content below
``S/2`` harmonics. A cubic term of an ``N``-harmonic signal holds up to ``3N`` harmonics, which
do not alias onto ``0..N`` when ``S >= 4N + 1`` (NLvib ``HB_residual.m``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from systems.errors import InputError, check_int

from .laws import polynomial_degree


def default_samples(harmonics: int, smooth: bool, degree: int = 3) -> int:
    """Power of two ``>= (K + 1) N + 1`` for a polynomial force of degree ``K`` (alias-free:
    ``4N + 1`` for the cubic), and ``>= 64 (N+1)`` when a non-polynomial element is present: its
    switches fall between samples and its ``n^-2`` coefficient tail aliases, an error measured to
    fall like ``S^-1.5 .. S^-2``; at N = 15 and S = 1024 it is ~1e-5 relative in the force and
    ~1e-6 in omega (contact, Jenkins)."""
    need = (degree + 1) * harmonics + 1 if smooth else 64 * (harmonics + 1)
    return int(2 ** int(np.ceil(np.log2(need))))


@lru_cache(maxsize=16)
def _tables(harmonics: int, n_samples: int, odd_only: bool):
    """``(orders, E, index)`` of a basis, computed once per size: a continuation builds the same
    basis at every point, and ``E`` (the samples of every basis function, read-only) costs
    ~10 ms at N = 63, S = 16384. ``index[n]`` is the position of ``c_n`` (``n >= 1``)."""
    step = 2 if odd_only else 1
    orders = np.arange(1, harmonics + 1, step)
    orders.setflags(write=False)
    theta = 2.0 * np.pi * np.arange(n_samples) / n_samples
    cols = [] if odd_only else [np.ones_like(theta)]
    for n in orders:
        cols += [np.cos(n * theta), np.sin(n * theta)]
    E = np.column_stack(cols)
    E.setflags(write=False)
    index = {int(n): int(not odd_only) + 2 * k for k, n in enumerate(orders)}
    return orders, E, index


@dataclass(frozen=True)
class HBBasis:
    """Fourier basis of ``n_dof`` signals with harmonic orders ``orders`` and an optional mean.

    n_dof : number of DOFs.  harmonics : N, the highest order.  n_samples : S >= 2 N + 1.
    odd_only : True keeps the odd orders only and drops the mean.
    """

    n_dof: int
    harmonics: int
    n_samples: int
    odd_only: bool
    orders: np.ndarray = field(init=False, repr=False)
    E: np.ndarray = field(init=False, repr=False)
    _index: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        check_int("n_dof", self.n_dof, 1)
        check_int("harmonics", self.harmonics, 1)
        check_int("n_samples", self.n_samples, 2 * self.harmonics + 1)
        orders, E, index = _tables(self.harmonics, self.n_samples, self.odd_only)
        object.__setattr__(self, "orders", orders)
        object.__setattr__(self, "E", E)
        object.__setattr__(self, "_index", index)

    @property
    def dc(self) -> bool:
        return not self.odd_only

    @property
    def n_coef(self) -> int:
        """Coefficients per DOF."""
        return int(self.dc) + 2 * len(self.orders)

    @property
    def n_x(self) -> int:
        return self.n_coef * self.n_dof

    def cos_index(self, n: int) -> int:
        """Position of ``c_n`` in one DOF's coefficient vector (``n = 0``: the mean)."""
        if n == 0:
            if not self.dc:
                raise InputError("harmonic 0 (the mean) is not in an odd-only basis")
            return 0
        if n not in self._index:
            raise InputError(f"harmonic {n} is not in the basis (orders {self.orders.tolist()})")
        return self._index[n]

    def sin_index(self, n: int) -> int:
        """Position of ``s_n`` (``n >= 1``)."""
        return self.cos_index(n) + 1

    def order_vector(self) -> np.ndarray:
        """Harmonic order of each coefficient, shape (n_coef,)."""
        return np.concatenate([[0] if self.dc else [], np.repeat(self.orders, 2)]).astype(float)

    def derivative_matrix(self) -> np.ndarray:
        """``D`` with ``d/dtheta q = D q`` (so ``x' = omega D q``), shape (n_coef, n_coef)."""
        D = np.zeros((self.n_coef, self.n_coef))
        for n in self.orders:
            i = self.cos_index(int(n))
            D[i, i + 1] = n       # (s_n sin)' = n s_n cos
            D[i + 1, i] = -n      # (c_n cos)' = -n c_n sin
        return D

    def _spectrum(self, q: np.ndarray) -> np.ndarray:
        S = self.n_samples
        spec = np.zeros((S // 2 + 1,) + q.shape[1:], dtype=complex)
        off = int(self.dc)
        if self.dc:
            spec[0] = S * q[0]
        spec[self.orders] = 0.5 * S * (q[off::2] - 1j * q[off + 1::2])
        return spec

    def to_samples(self, q: np.ndarray) -> np.ndarray:
        """Coefficients ``(n_coef, ...)`` -> samples ``(S, ...)`` (irfft)."""
        return np.fft.irfft(self._spectrum(q), n=self.n_samples, axis=0)

    def from_samples(self, f: np.ndarray) -> np.ndarray:
        """Samples ``(S, ...)`` -> coefficients ``(n_coef, ...)`` (rfft, the Galerkin projection
        onto the basis; content outside it is dropped)."""
        S = self.n_samples
        spec = np.fft.rfft(f, axis=0)
        out = np.empty((self.n_coef,) + f.shape[1:])
        off = int(self.dc)
        if self.dc:
            out[0] = spec[0].real / S
        sel = spec[self.orders]
        out[off::2] = 2.0 * sel.real / S
        out[off + 1::2] = -2.0 * sel.imag / S
        return out

    def to_record(self, q: np.ndarray, harmonics: int):
        """Coefficients ``(n_coef, n_dof)`` -> ``(cos, sin)``, each ``(harmonics + 1, n_dof)``
        in the :mod:`systems.fourier` convention (orders above ``harmonics`` are dropped)."""
        cos = np.zeros((harmonics + 1, q.shape[1]))
        sin = np.zeros_like(cos)
        if self.dc:
            cos[0] = q[0]
        for n in self.orders:
            if n <= harmonics:
                i = self.cos_index(int(n))
                cos[n], sin[n] = q[i], q[i + 1]
        return cos, sin

    def from_record(self, cos, sin) -> np.ndarray:
        """``(cos, sin)`` of shape ``(M + 1, n_dof)`` -> coefficients ``(n_coef, n_dof)``; orders
        the record lacks are zero and orders outside the basis are dropped."""
        cos = np.asarray(cos, dtype=float)
        sin = np.asarray(sin, dtype=float)
        q = np.zeros((self.n_coef, cos.shape[1]))
        if self.dc:
            q[0] = cos[0]
        for n in self.orders:
            if n < cos.shape[0]:
                i = self.cos_index(int(n))
                q[i], q[i + 1] = cos[n], sin[n]
        return q


def problem_basis(system, harmonics: int, options) -> HBBasis:
    """The basis of a solve of ``system`` (``options``: ``hb.HBOptions``): odd harmonics only
    for an odd system unless ``odd_only`` says otherwise, ``n_samples`` or the default for the
    elements' smoothness (:func:`hb.laws.polynomial_degree`); ``InputError`` for too few samples,
    a ``mode`` beyond the DOFs or an element type hb does not implement (:func:`hb.laws.law_of`)."""
    odd = system.odd if options.odd_only is None else bool(options.odd_only)
    degree = polynomial_degree(system)
    S = options.n_samples if options.n_samples is not None else \
        default_samples(harmonics, degree is not None, degree or 3)
    if S < 2 * harmonics + 1:
        raise InputError(f"n_samples must be >= 2 harmonics + 1 = {2 * harmonics + 1}, got {S}")
    if options.mode >= system.n_dof:
        raise InputError(f"mode must be in [0, {system.n_dof - 1}], got {options.mode}")
    return HBBasis(system.n_dof, harmonics, S, odd)
