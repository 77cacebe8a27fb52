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

When ``C`` is diagonal in the undamped modes of ``(M, K)`` (modal, Rayleigh or no damping) and
``K`` is positive definite, the same ``D_c`` comes from the modes instead (:class:`ModalReceptance`):
the Schur complement is the inverse of the receptance's ``R`` block,

    D_c(Omega) = H_RR(Omega)^-1,   H(Omega) = Phi diag(1 / (omega_r^2 - Omega^2 + i Omega c_r)) Phi^T

(mass-normalized ``Phi``, ``c_r = phi_r^T C phi_r``), ``dD_c/domega = -D_c (dH_RR/domega) D_c`` and
``X = -H_ER D_c``: ``O(n_modes n_R)`` per order instead of a dense ``n_E`` solve, so that a point
costs about what the retained DOFs alone cost. The modes come once per residual from the Cholesky
factor of ``K`` (:func:`systems.generators.accurate_modes`, accurate on the low modes that dominate
the receptance), and the modal path is taken only where its ``D_c`` reproduces the dense one at
the lowest mode's frequency to ``MODAL_MATCH`` (at the basis's lowest and highest orders) (non-modal damping or a free mode does not); the two
paths agree to 1e-14 on chains and 1e-11 on the beam (tests/unit/test_hb_condensed.py).

The nonlinear forces, the layout of the unknowns and the phase-resonance conditions are those
of :class:`hb.residual.PhaseResonanceResidual` on the retained DOFs (a system of the ``R``
principal blocks of ``M``, ``C``, ``K`` and the elements renumbered).
"""
from __future__ import annotations

from dataclasses import replace
from functools import cached_property

import numpy as np
from numba import njit

from systems.errors import InputError
from systems.generators import accurate_modes
from systems.memo import by_content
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


# The modal receptance is used when its D_c matches the dense Schur complement's to this relative
# size at the basis orders of the lowest mode's frequency (checked once per residual). Both paths
# carry the conditioning of K: against an extended-precision refinement, on the 40- and 80-DOF
# beams, modal 1e-12 .. 4e-9 and dense 7e-13 .. 3e-9 of D_c (the first order at resonance is the
# worst); a local damper of 1e-4 N s/m on a chain misses by 2e-4, a free mode fails the Cholesky.
MODAL_MATCH = 1e-7


class ModalReceptance:
    """``D_c``, its omega derivative and ``X`` from the modes (module docstring)."""

    def __init__(self, omega2, c, phi_R, phi_E):
        self.omega2, self.c, self.phi_R, self.phi_E = omega2, c, phi_R, phi_E
        # P[m, (i, j)] = phi_R[i, m] phi_R[j, m]: H (orders, i, j) = sum_m P[m] / den_m
        nR = phi_R.shape[0]
        self._P = np.ascontiguousarray(np.einsum("im,jm->mij", phi_R, phi_R).reshape(-1, nR * nR))

    @classmethod
    def of(cls, system: System, R: np.ndarray, E: np.ndarray, orders: np.ndarray):
        """The modal receptance of ``system`` if it reproduces the dense Schur complement at the
        first and last of ``orders`` to ``MODAL_MATCH``, else None (memoized by content: it
        does not depend on omega, and a backbone's points and a point's refinement ask again)."""
        M, C, K = (np.asarray(a, dtype=float) for a in (system.M, system.C, system.K))
        return _checked_modal(M, C, K, R, E, np.asarray(orders)[[0, -1]])

    def orders(self, orders: np.ndarray, omega: float, derivative: bool):
        """``(None, D_c, dD_c/domega)`` stacked over ``orders`` (dD_c None without ``derivative``;
        ``X`` comes from :meth:`eliminated`, only when the full coefficients are asked for)."""
        nR = self.phi_R.shape[0]
        H, dH = _modal_sums(self.omega2, self.c, self._P, np.asarray(orders, dtype=float), float(omega),
                            bool(derivative))
        H, dH = H.reshape(-1, nR, nR), dH.reshape(-1, nR, nR)
        Dc = 1.0 / H if nR == 1 else np.linalg.inv(H)
        dDc = None
        if derivative:
            dDc = -(Dc * Dc) * dH if nR == 1 else -Dc @ dH @ Dc
        return None, Dc, dDc

    def eliminated(self, orders: np.ndarray, omega: float, Dc: np.ndarray) -> np.ndarray:
        """``X = -H_ER D_c`` stacked over ``orders`` (``psi_E = -X psi_R``)."""
        A = self._inv_den(orders, omega)[:, :, None] * self.phi_R.T[None]
        return -_real_times(self.phi_E, A) @ Dc

    def response(self, w: np.ndarray, f_R: np.ndarray):
        """``(H_RR f_R, H_ER f_R)`` at the frequencies ``w`` (rad/s) for the forces ``f_R``
        (len(w), n_R) on the retained DOFs (complex amplitudes)."""
        g = (f_R @ self.phi_R) / (self.omega2[None, :] - w[:, None] ** 2 + 1j * w[:, None] * self.c[None, :])
        return g @ self.phi_R.T, g @ self.phi_E.T

    def _inv_den(self, orders, omega):
        W = (orders * omega)[:, None]
        return 1.0 / (self.omega2[None, :] - W * W + 1j * W * self.c[None, :])    # (orders, modes)


@by_content
def _checked_modal(M, C, K, R, E, ends) -> ModalReceptance | None:
    """:meth:`ModalReceptance.of` for the matrices ``M, C, K`` and the orders ``ends``."""
    try:
        omega, phi = accurate_modes(M, K)
    except InputError:
        return None          # K singular: a free mode has no receptance at Omega = 0
    modal = ModalReceptance(omega**2, np.sum(phi * (C @ phi), axis=0), phi[R], phi[E])
    w1 = omega[0]            # the lowest order (at resonance: the worst) and the highest
    with np.errstate(all="ignore"):
        got = modal.orders(ends, w1, derivative=False)[1]
    want = _schur(_split(M, C, K, R, E), ends, w1, derivative=False)[1]
    scale = np.abs(want).max(axis=(1, 2))
    ok = np.all(np.isfinite(got)) and np.all(np.abs(got - want).max(axis=(1, 2)) <= MODAL_MATCH * scale)
    return modal if ok else None


@njit(cache=True)
def _modal_sums(omega2, c, P, orders, omega, derivative):
    """``H = sum_r P_r / den_r`` and (with ``derivative``) ``dH/domega = sum_r P_r d(1/den_r)/domega``
    per order, ``den_r = omega_r^2 - Omega^2 + i Omega c_r``, ``Omega = n omega``,
    ``d(1/den)/domega = -n (-2 Omega + i c_r) / den^2``; (orders, n_R^2) each (a loop: the
    numpy expression cost 80 us per residual on the 80-DOF beam, the nonlinear part 120 us)."""
    no, nm, nk = orders.shape[0], P.shape[0], P.shape[1]
    H = np.zeros((no, nk), dtype=np.complex128)
    dH = np.zeros((no, nk) if derivative else (0, nk), dtype=np.complex128)
    for o in range(no):
        W = orders[o] * omega
        for m in range(nm):
            inv = 1.0 / (omega2[m] - W * W + 1j * W * c[m])
            for k in range(nk):
                H[o, k] += P[m, k] * inv
            if derivative:
                sl = -orders[o] * (-2.0 * W + 1j * c[m]) * inv * inv
                for k in range(nk):
                    dH[o, k] += P[m, k] * sl
    return H, dH


def _split(M, C, K, R, E) -> dict:
    """The ``RR, RE, ER, EE`` blocks of ``M``, ``C``, ``K``."""
    return {name: (a[np.ix_(R, R)], a[np.ix_(R, E)], a[np.ix_(E, R)], a[np.ix_(E, E)])
            for name, a in (("M", M), ("C", C), ("K", K))}


def _schur(blocks: dict, orders: np.ndarray, omega: float, derivative: bool):
    """``(X, D_c, dD_c/domega)`` stacked over ``orders`` by the dense Schur complement of the
    blocks of :func:`_split`."""
    W = (orders * omega)[:, None, None]

    def stiffness(block):   # D = K - W^2 M + i W C of one block, stacked over the orders
        Mb, Cb, Kb = (blocks[name][block] for name in ("M", "C", "K"))
        return Kb - W * W * Mb + 1j * W * Cb

    DRR, DRE, DER, DEE = (stiffness(b) for b in range(4))
    X = np.linalg.solve(DEE, DER)
    Dc = DRR - DRE @ X
    dDc = None
    if derivative:
        # M, C, K are symmetric, so D_RE = D_ER^T and Y = D_RE D_EE^-1 = X^T; with
        # dD = -2 n W M + i n C per block: dD_c = dD_RR - P - P^T + X^T (dD_EE X), P = dD_RE X
        n = orders[:, None, None]
        Xt = np.swapaxes(X, 1, 2)

        def slope_times(block, right):
            Mb, Cb = blocks["M"][block], blocks["C"][block]
            return n * (-2.0 * W * _real_times(Mb, right) + 1j * _real_times(Cb, right))

        P = slope_times(1, X)
        dRR = n * (-2.0 * W * blocks["M"][0] + 1j * blocks["C"][0])
        dDc = dRR - P - np.swapaxes(P, 1, 2) + Xt @ slope_times(3, X)
    return X, Dc, dDc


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

    def __init__(self, system: System, basis: HBBasis, resonant, modal="compute"):
        self.system, self.full_basis = system, basis
        self.R = retained_dofs(system)
        self.E = np.setdiff1d(np.arange(system.n_dof), self.R)
        self.reduced = _reduced_system(system, self.R)
        rb = HBBasis(len(self.R), basis.harmonics, basis.n_samples, basis.odd_only)
        self.inner = PhaseResonanceResidual(self.reduced, rb, resonant)
        self.basis, self.resonant = rb, self.inner.resonant
        self.n_free, self.n_unknowns, self.n_equations = (self.inner.n_free, self.inner.n_unknowns,
                                                          self.inner.n_equations)
        R = self.R
        self._cache = (None, None)
        # row indices of each order's cos and sin blocks in x = q.ravel() (coefficient-major)
        nR = self.R.size
        self._cos = np.array([rb.cos_index(int(n)) for n in rb.orders], dtype=np.int64)
        self._cos_rows = (self._cos[:, None] * nR + np.arange(nR))[:, :, None]       # (orders, n_R, 1)
        self._sin_rows = self._cos_rows + nR
        self._mean = np.arange(nR)[:, None]
        # the same places in the flattened (n_x * n_x) operator, for _real: per order, row-major
        nx = rb.n_x
        c, sn = self._cos_rows, self._sin_rows
        self._flat_blocks = tuple((a * nx + b.transpose(0, 2, 1)).ravel() for a, b in ((c, c), (c, sn), (sn, c), (sn, sn)))
        self._flat_mean = (self._mean * nx + self._mean.T).ravel()
        # ``modal``: the ModalReceptance (or None) of a residual of the same system, which does not
        # depend on the basis; by default computed and checked here
        self.modal = (ModalReceptance.of(system, R, self.E, self._basis_orders())
                      if isinstance(modal, str) else modal)

    def response(self, w: np.ndarray, f: np.ndarray) -> np.ndarray | None:
        """The structure's steady response ``D(w)^-1 f`` (len(w), n_dof) to forces ``f`` on the
        retained DOFs only, from the modes; None off the modal path."""
        if self.modal is None:
            return None
        out = np.zeros(f.shape, dtype=complex)
        out[:, self.R], out[:, self.E] = self.modal.response(w, f[:, self.R])
        return out

    @cached_property
    def _blocks(self) -> dict:
        """The ``RR, RE, ER, EE`` blocks of ``M``, ``C``, ``K`` (the dense path's)."""
        return _split(*(np.asarray(getattr(self.system, name), dtype=float) for name in ("M", "C", "K")),
                      self.R, self.E)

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
            X, Dc, _ = self._orders(omega, derivative=False)
            if X is None:
                X = self.modal.eliminated(self._basis_orders(), omega, Dc)
            k0 = int(self.basis.dc)
            if k0:
                q[0, self.E] = -(X[0].real @ qR[0])
            psi = -(X[k0:] @ (qR[self._cos] - 1j * qR[self._cos + 1])[:, :, None])[:, :, 0]
            q[self._cos[:, None], self.E], q[self._cos[:, None] + 1, self.E] = psi.real, -psi.imag
        return q, fq, omega

    # --- the condensed linear operator -------------------------------------------------------------
    def _orders(self, omega: float, derivative: bool = True):
        """``(X, D_c, dD_c/domega)`` stacked over the orders of the basis (the mean first when
        there is one): complex ``n_E x n_R`` (None on the modal path: :meth:`ModalReceptance.eliminated`),
        ``n_R x n_R``, ``n_R x n_R`` (None without ``derivative``); the mean's imaginary parts are 0."""
        cached_omega, cached_derivative = self._cache[0] or (None, False)
        if cached_omega == omega and (cached_derivative or not derivative):
            return self._cache[1]   # unpack after a residual at the same omega reuses its solves
        path = self._schur if self.modal is None else self.modal.orders
        out = path(self._basis_orders(), omega, derivative)
        self._cache = ((omega, derivative), out)
        return out

    def _basis_orders(self) -> np.ndarray:
        return np.array(([0] if self.basis.dc else []) + [int(n) for n in self.basis.orders])

    def _schur(self, orders: np.ndarray, omega: float, derivative: bool):
        """``(X, D_c, dD_c/domega)`` stacked over ``orders`` by the dense Schur complement."""
        return _schur(self._blocks, orders, omega, derivative)

    def _real(self, G: np.ndarray) -> np.ndarray:
        """The (n_x, n_x) real operator of the per-order complex blocks ``G`` (stacked as
        :meth:`_orders` stacks them; module docstring)."""
        nx = self.basis.n_x
        L = np.zeros(nx * nx)
        k0 = int(self.basis.dc)
        if k0:
            L[self._flat_mean] = G[0].real.ravel()
        Gr, Gi = G[k0:].real.ravel(), G[k0:].imag.ravel()
        cc, cs, sc, ss = self._flat_blocks
        L[cc], L[cs], L[sc], L[ss] = Gr, Gi, -Gi, Gr
        return L.reshape(nx, nx)

    def linear_operator(self, omega: float) -> np.ndarray:
        """``L_c(omega)`` (n_x, n_x) on the retained DOFs' coefficients."""
        return self._real(self._orders(omega, derivative=False)[1])

    def nonlinear(self, q, omega: float):
        """Element forces, their Jacobian and omega derivative in the retained DOFs'
        coefficients ``q`` (n_coef, n_R)."""
        return self.inner.nonlinear(q, omega)

    def __call__(self, z):
        z = np.asarray(z, dtype=float)
        q, fq, omega = self.inner.unpack(z)
        x = q.ravel()
        _, Dc, dDc = self._orders(omega)
        L, dL = self._real(Dc), self._real(dDc)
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
