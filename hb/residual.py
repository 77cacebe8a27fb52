"""Harmonic-balance residuals: one class per formulation, each a map ``z -> (R, dR/dz)``.

:class:`PhaseResonanceResidual` (paper Section 2, baseline and MPPR of Section 6). Inserting the
series of Eqs. 2-3 (basis in :mod:`hb.basis`) into ``M x'' + C x' + K x + f_nl = f`` and
balancing harmonics gives, per order ``n`` and with ``x = c cos + s sin``,

    cos:  (K - n^2 w^2 M) c_n + n w C s_n + F^nl_{n,c} = F_{n,c}
    sin:  (K - n^2 w^2 M) s_n - n w C c_n + F^nl_{n,s} = F_{n,s}
    mean: K c_0 + F^nl_0 = F_0,

with ``F^nl`` from the AFT of the element laws (:mod:`hb.laws`), which see the displacement
samples ``r = E q`` and the velocity samples ``v = omega E D q`` of each element: a
rate-dependent law (``dfdv``) adds ``omega dfdv E D`` to the force's Jacobian in ``q`` and
``FFT(dfdv E D q)`` to its derivative in omega. Phase resonance at each order ``n`` of the
resonant set, in the suite's quadrature convention (``x = X sin``, ``f = F cos``, the monophase
form of Eq. 4 used in the paper's Section 6, Eqs. 55-60): ``X_{n,c} = F_{n,s} = 0`` at the drive
DOF; every other force coefficient is zero. ``X_{n,c}`` is eliminated, so the unknowns are

    z = [x without the drive-DOF X_{n,c} (n in set) ; F_{n,c} (n in set) ; omega]

and there is one more unknown than equations: the solutions form a curve (the phase-resonance
backbone), fixed by an amplitude or force condition or followed by continuation.
"""
from __future__ import annotations

import numpy as np

from systems.errors import InputError
from systems.oscillators import System

from .basis import HBBasis
from .laws import law_of


class PhaseResonanceResidual:
    """Phase-resonance residual of ``system`` in ``basis`` with resonant orders ``resonant``.

    ``__call__(z)`` returns ``R`` of shape (n_x,) in N and ``J = dR/dz`` of shape
    (n_x, n_x + 1); see the module docstring for the layout of ``z``.
    """

    def __init__(self, system: System, basis: HBBasis, resonant):
        if basis.n_dof != system.n_dof:
            raise InputError(f"basis has {basis.n_dof} DOFs, system {system.n_dof}")
        resonant = tuple(int(n) for n in resonant)
        if len(resonant) == 0 or len(set(resonant)) != len(resonant) or resonant[0] != 1:
            raise InputError(f"resonant must be distinct harmonic orders starting with 1, got {resonant}")
        for n in resonant:
            if n < 1 or n > basis.harmonics or n not in basis.orders:
                raise InputError(f"resonant harmonic {n} is not in the basis "
                                 f"(orders {basis.orders.tolist()})")
        self.system, self.basis, self.resonant = system, basis, resonant
        nd, d = system.n_dof, system.drive_dof
        I = np.eye(basis.n_coef)
        nsq = basis.order_vector() ** 2
        self._L0 = np.kron(I, system.K)
        self._L1 = np.kron(basis.derivative_matrix(), system.C)
        self._L2 = -np.kron(np.diag(nsq), system.M)
        # drive-DOF X_{n,c} are held at zero: the free displacement unknowns are the others
        self._fixed = np.array([basis.cos_index(n) * nd + d for n in resonant])
        self._free = np.setdiff1d(np.arange(basis.n_x), self._fixed)
        self._force_rows = self._fixed.copy()   # F_{n,c} enters the cos row of the drive DOF
        self._groups = {}
        for e in system.elements:   # grouped by the DOF pair the law acts on (None: ground)
            self._groups.setdefault((e.dof, e.dof2), []).append(
                (law_of(e).force, e.parameters, e.rate_dependent))
        # the samples of d/dtheta of the basis, for the velocity of rate-dependent laws
        self._rate = any(e.rate_dependent for e in system.elements)
        self._D = basis.derivative_matrix()
        self._ED = basis.E @ self._D if self._rate else None   # samples of d/dtheta

        self.n_free = self._free.size
        self.n_unknowns = self.n_free + len(resonant) + 1
        self.n_equations = basis.n_x

    # --- layout -------------------------------------------------------------------------------
    @property
    def omega_index(self) -> int:
        return self.n_unknowns - 1

    def force_index(self, n: int = 1) -> int:
        """Position of ``F_{n,c}`` in ``z``."""
        return self.n_free + self.resonant.index(n)

    def amplitude_index(self) -> int:
        """Position of the drive-DOF ``X_{1,s}`` in ``z`` (the fundamental amplitude)."""
        full = self.basis.sin_index(1) * self.system.n_dof + self.system.drive_dof
        return int(np.searchsorted(self._free, full))

    def unpack(self, z):
        """``z`` -> ``(q, fq, omega)``: displacement and force coefficients (n_coef, n_dof)."""
        x = np.zeros(self.basis.n_x)
        x[self._free] = z[: self.n_free]
        fvec = np.zeros(self.basis.n_x)
        fvec[self._force_rows] = z[self.n_free: self.n_free + len(self.resonant)]
        shape = (self.basis.n_coef, self.system.n_dof)
        return x.reshape(shape), fvec.reshape(shape), float(z[-1])

    def pack(self, q, omega, force=None) -> np.ndarray:
        """``(q, omega[, F_{n,c} per resonant order])`` -> ``z``; the eliminated ``X_{n,c}`` are
        dropped (a guess that violates quadrature is thereby projected onto it)."""
        x = np.asarray(q, dtype=float).ravel()
        if force is None:
            force = np.zeros(len(self.resonant))
        return np.concatenate([x[self._free], np.asarray(force, dtype=float), [omega]])

    # --- evaluation ---------------------------------------------------------------------------
    def linear_operator(self, omega: float) -> np.ndarray:
        """``L(omega)`` (n_x, n_x): the linear part of the balance, ``L0 + w L1 + w^2 L2``."""
        return self._L0 + omega * self._L1 + omega**2 * self._L2

    def nonlinear(self, q: np.ndarray, omega: float):
        """Element force coefficients ``(n_x,)``, their Jacobian ``(n_x, n_x)`` in ``q`` and
        their derivative ``(n_x,)`` in omega (zero unless a law is rate dependent)."""
        Fnl, J, _, dFw = self.tangents(q, omega)
        return Fnl, J, dFw

    def tangents(self, q: np.ndarray, omega: float, velocity: bool = False):
        """``(F, J, J_v, dF/domega)``: the force coefficients, their Jacobian in ``q`` (through
        the displacement and, ``v = omega E D q``, the velocity), the coefficient operator of
        ``df/dv`` when ``velocity`` and a law is rate dependent (a velocity perturbation with
        coefficients ``u`` gives ``J_v u``; else None: :mod:`hb.hill` needs it apart) and the
        omega derivative."""
        b, nd = self.basis, self.system.n_dof
        Fnl = np.zeros((b.n_coef, nd))
        Jx = np.zeros((b.n_coef, nd, b.n_coef, nd))
        Jv = np.zeros_like(Jx) if self._rate and velocity else None
        dFw = np.zeros((b.n_coef, nd))

        def scatter(J, Gc, i, j):
            J[:, i, :, i] += Gc
            if j is not None:   # the force -f on dof2, and r = x_i - x_j: dr/dq_j = -1
                J[:, i, :, j] -= Gc
                J[:, j, :, i] -= Gc
                J[:, j, :, j] += Gc

        if self._groups:
            samples = b.to_samples(q)
            rates = b.to_samples(self._D @ q) if self._rate else None   # dx/dtheta
            for (i, j), laws in self._groups.items():
                r = samples[:, i] if j is None else samples[:, i] - samples[:, j]
                dr = None if rates is None else (rates[:, i] if j is None else rates[:, i] - rates[:, j])
                for force, p, rate_dependent in laws:
                    f, G, dfdv = force(p, r, omega * dr if rate_dependent else None, b.E)
                    if dfdv is not None:
                        Gv = (omega * dfdv)[:, None] * self._ED
                        G = Gv if G is None else G + Gv
                        if Jv is not None:
                            scatter(Jv, b.from_samples(dfdv[:, None] * b.E), i, j)
                        dfw = b.from_samples(dfdv * dr)
                        dFw[:, i] += dfw
                        if j is not None:
                            dFw[:, j] -= dfw
                    fc = b.from_samples(f)
                    Fnl[:, i] += fc
                    if j is not None:
                        Fnl[:, j] -= fc
                    if G is not None:
                        scatter(Jx, b.from_samples(G), i, j)
        shape = (b.n_x, b.n_x)
        return Fnl.ravel(), Jx.reshape(shape), None if Jv is None else Jv.reshape(shape), dFw.ravel()

    def __call__(self, z):
        z = np.asarray(z, dtype=float)
        q, fq, omega = self.unpack(z)
        x = q.ravel()
        L = self.linear_operator(omega)
        Fnl, Jnl, dFw = self.nonlinear(q, omega)
        R = L @ x + Fnl - fq.ravel()
        Jx = L + Jnl
        J = np.empty((self.n_equations, self.n_unknowns))
        J[:, : self.n_free] = Jx[:, self._free]
        J[:, self.n_free: -1] = 0.0
        J[self._force_rows, np.arange(self.n_free, self.n_unknowns - 1)] = -1.0
        J[:, -1] = (self._L1 + 2.0 * omega * self._L2) @ x + dFw
        return R, J
