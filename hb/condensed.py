"""The phase-resonance balance condensed exactly onto the DOFs that carry nonlinear elements and
the drive and response DOFs (issue 14: the Newton system must not grow with the linear DOFs).

Per harmonic order ``n`` the balance of the linear DOFs ``E`` (no element, no force) is
``D_EE psi_E + D_ER psi_R = 0`` with the complex dynamic stiffness
``D(Omega) = K - Omega^2 M + i Omega C`` at ``Omega = n omega`` and ``psi = c - i s`` (so
``x = Re(psi e^{i n theta})``); the retained DOFs ``R`` then see the Schur complement

    D_c(Omega) = D_RR - D_RE D_EE^-1 D_ER,      dD_c/domega = dD_RR - dD_RE X - Y dD_ER + Y dD_EE X

(``X = D_EE^-1 D_ER``, ``Y = D_RE D_EE^-1 = X^T`` for symmetric ``M, C, K``,
``dD/domega = n (-2 Omega M + i C)``) and the mean ``K_c =
K_RR - K_RE K_EE^-1 K_ER``. Nothing is approximated: the condensed residual equals the full one
at ``psi_E = -X psi_R`` (tests/unit/test_hb_condensed.py). A complex ``n_R x n_R`` block
``G = Gr + i Gi`` acts on ``(c, s)`` as ``[[Gr, Gi], [-Gi, Gr]]`` (the cos row is ``Re(G psi)``,
the sin row ``-Im(G psi)``), as in :mod:`hb.residual`.

The nonlinear forces, the layout of the unknowns and the phase-resonance conditions are those
of :class:`hb.residual.PhaseResonanceResidual` on the retained DOFs (a system of the ``R``
principal blocks of ``M``, ``C``, ``K`` and the elements renumbered).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from systems.oscillators import System

from .basis import HBBasis
from .residual import PhaseResonanceResidual


def retained_dofs(system: System) -> np.ndarray:
    """The DOFs the condensed balance keeps: every element's DOFs, the drive and the response."""
    return system.interface_dofs


def _real_times(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B`` for a real matrix ``A`` (m, k) and a stack of complex ``B`` (orders, k, r), as
    one real BLAS product (numpy's broadcast matmul of mixed types loops in C without BLAS:
    120 ms instead of 50 us for k = 79)."""
    o, k, r = B.shape
    flat = np.moveaxis(B, 0, 1).reshape(k, o * r)
    out = (A @ flat.real) + 1j * (A @ flat.imag)
    return np.moveaxis(out.reshape(A.shape[0], o, r), 1, 0)


def _reduced_system(system: System, R: np.ndarray) -> System:
    local = {int(d): i for i, d in enumerate(R)}
    els = tuple(replace(e, dof=local[e.dof], dof2=None if e.dof2 is None else local[e.dof2])
                for e in system.elements)
    sub = np.ix_(R, R)
    return System(name=system.name, M=system.M[sub], C=system.C[sub], K=system.K[sub], elements=els,
                  drive_dof=local[system.drive_dof], response_dof=local[system.response_dof])


class CondensedResidual:
    """The residual of :class:`hb.residual.PhaseResonanceResidual` for ``system`` with the linear
    DOFs condensed out (module docstring); same interface: ``z`` holds the retained DOFs'
    unknowns, ``unpack`` returns the full displacement coefficients (n_coef, n_dof)."""

    def __init__(self, system: System, basis: HBBasis, resonant):
        self.system, self.full_basis = system, basis
        self.R = retained_dofs(system)
        self.E = np.setdiff1d(np.arange(system.n_dof), self.R)
        self.reduced = _reduced_system(system, self.R)
        rb = HBBasis(len(self.R), basis.harmonics, basis.n_samples, basis.odd_only)
        self.inner = PhaseResonanceResidual(self.reduced, rb, resonant)
        self.basis, self.resonant = rb, self.inner.resonant
        self.n_free, self.n_unknowns, self.n_equations = (self.inner.n_free, self.inner.n_unknowns,
                                                          self.inner.n_equations)
        M, C, K = (np.asarray(a, dtype=float) for a in (system.M, system.C, system.K))
        R, E = self.R, self.E
        self._blocks = {name: (a[np.ix_(R, R)], a[np.ix_(R, E)], a[np.ix_(E, R)], a[np.ix_(E, E)])
                        for name, a in (("M", M), ("C", C), ("K", K))}
        self._cache = (None, None)

    # --- layout (the retained DOFs') ------------------------------------------------------------
    @property
    def omega_index(self) -> int:
        return self.inner.omega_index

    def force_index(self, n: int = 1) -> int:
        return self.inner.force_index(n)

    def amplitude_index(self) -> int:
        return self.inner.amplitude_index()

    def pack(self, q, omega, force=None) -> np.ndarray:
        """Full coefficients ``q`` (n_coef, n_dof) -> ``z``: the eliminated DOFs are dropped."""
        return self.inner.pack(np.asarray(q, dtype=float)[:, self.R], omega, force)

    def unpack(self, z):
        """``z`` -> ``(q, fq, omega)`` with ``q`` the full coefficients: the eliminated DOFs are
        ``psi_E = -D_EE^-1 D_ER psi_R``, harmonic by harmonic."""
        qR, fR, omega = self.inner.unpack(z)
        nd = self.system.n_dof
        q = np.zeros((self.basis.n_coef, nd))
        fq = np.zeros_like(q)
        q[:, self.R], fq[:, self.R] = qR, fR
        if self.E.size:
            for i0, n, X, *_ in self._orders(omega, derivative=False):
                if n == 0:
                    q[0, self.E] = -(X.real @ qR[0])
                else:
                    psi = -(X @ (qR[i0] - 1j * qR[i0 + 1]))
                    q[i0, self.E], q[i0 + 1, self.E] = psi.real, -psi.imag
        return q, fq, omega

    # --- the condensed linear operator -------------------------------------------------------------
    def _orders(self, omega: float, derivative: bool = True):
        """Per order of the basis: ``(coefficient index, n, X, D_c, dD_c/domega)`` (complex
        ``n_E x n_R``, ``n_R x n_R``, ``n_R x n_R``; the mean's imaginary parts are 0). All
        orders in one batched solve."""
        cached_omega, cached_derivative = self._cache[0] or (None, False)
        if cached_omega == omega and (cached_derivative or not derivative):
            return self._cache[1]   # unpack after a residual at the same omega reuses its solves
        key = (omega, derivative)
        orders = np.array(([0] if self.basis.dc else []) + [int(n) for n in self.basis.orders])
        W = (orders * omega)[:, None, None]

        def stiffness(block):   # D = K - W^2 M + i W C of one block, stacked over the orders
            Mb, Cb, Kb = (self._blocks[name][block] for name in ("M", "C", "K"))
            return Kb - W * W * Mb + 1j * W * Cb

        DRR, DRE, DER, DEE = (stiffness(b) for b in range(4))
        X = np.linalg.solve(DEE, DER)
        Dc = DRR - DRE @ X
        dDc = [None] * orders.size
        if derivative:
            # M, C, K are symmetric, so D_RE = D_ER^T and Y = D_RE D_EE^-1 = X^T; with
            # dD = -2 n W M + i n C per block: dD_c = dD_RR - P - P^T + X^T (dD_EE X), P = dD_RE X
            n = orders[:, None, None]
            Xt = np.swapaxes(X, 1, 2)

            def slope_times(block, right):
                Mb, Cb = self._blocks["M"][block], self._blocks["C"][block]
                return n * (-2.0 * W * _real_times(Mb, right) + 1j * _real_times(Cb, right))

            P = slope_times(1, X)
            dRR = n * (-2.0 * W * self._blocks["M"][0] + 1j * self._blocks["C"][0])
            dDc = dRR - P - np.swapaxes(P, 1, 2) + Xt @ slope_times(3, X)
        idx = [0 if n == 0 else self.basis.cos_index(int(n)) for n in orders]
        out = [(i0, int(n), X[k], Dc[k], dDc[k]) for k, (i0, n) in enumerate(zip(idx, orders))]
        self._cache = (key, out)
        return out

    def _real(self, blocks) -> np.ndarray:
        """The (n_x, n_x) real operator of per-order complex blocks (module docstring)."""
        nR, b = self.R.size, self.basis
        L = np.zeros((b.n_x, b.n_x))
        for i0, n, G in blocks:
            if n == 0:
                L[:nR, :nR] = G.real
                continue
            c, s = slice(i0 * nR, (i0 + 1) * nR), slice((i0 + 1) * nR, (i0 + 2) * nR)
            L[c, c], L[c, s], L[s, c], L[s, s] = G.real, G.imag, -G.imag, G.real
        return L

    def linear_operator(self, omega: float) -> np.ndarray:
        """``L_c(omega)`` (n_x, n_x) on the retained DOFs' coefficients."""
        return self._real([(i0, n, Dc) for i0, n, _, Dc, _ in self._orders(omega, derivative=False)])

    def nonlinear(self, q, omega: float):
        """Element forces, their Jacobian and omega derivative in the retained DOFs'
        coefficients ``q`` (n_coef, n_R)."""
        return self.inner.nonlinear(q, omega)

    def __call__(self, z):
        z = np.asarray(z, dtype=float)
        q, fq, omega = self.inner.unpack(z)
        x = q.ravel()
        orders = self._orders(omega)
        L = self._real([(i0, n, Dc) for i0, n, _, Dc, _ in orders])
        dL = self._real([(i0, n, dDc) for i0, n, _, _, dDc in orders])
        Fnl, Jnl, dFw = self.inner.nonlinear(q, omega)
        R = L @ x + Fnl - fq.ravel()
        Jx = L + Jnl
        inner = self.inner
        J = np.empty((self.n_equations, self.n_unknowns))
        J[:, : self.n_free] = Jx[:, inner._free]
        J[:, self.n_free: -1] = 0.0
        J[inner._force_rows, np.arange(self.n_free, self.n_unknowns - 1)] = -1.0
        J[:, -1] = dL @ x + dFw
        return R, J
