"""Exponential collocation of hb's smooth time flow: the linear part integrated exactly, the
nonlinear force as its input (the time check of :mod:`hb.timecheck` on stiff models).

An explicit step on a structure's model is fixed by its fastest mode, not by the orbit: the
Craig-Bampton model of the 40-element beam keeps modes up to ~9.7e4 rad/s for an orbit whose
harmonics reach 4.2e3 rad/s (N_h = 15), and DOP853 spends its 23 .. 78 ms per check there. Here the flow of
:mod:`hb.timeflow` without switching units,

    y' = A y + c + f(t) - sum_m col_m f_m(r_m, r_m'),     r_m = b_m . x,

is split into the exact steady response to the drive, ``y_p(t) = Re sum_k (i w_k - A)^-1
(Bc_k - i Bs_k) e^{i w_k t} - A^-1 c``, and the rest ``u = y - y_p``, driven by the smooth
forces only:

    u(t0 + tau) = e^{A tau} u(t0) - int_0^tau e^{A (tau - s)} Cols F(t0 + s) ds.

On each step of length ``h`` the force ``F`` is its interpolation polynomial through ``NODES``
Gauss-Legendre nodes ``c_j h`` (exponential collocation, Hochbruck & Ostermann, Acta Numerica
2010, Sect. 2.4), so the stiff modes see the polynomial exactly and the step is set by the
force's smoothness along the orbit alone. The node forces solve the collocation equations
``F_j = f(r(c_j h))`` by Newton (a ``NODES * units`` system). The matrices ``e^{A tau}`` and
``int e^{A (tau - s)} Cols (s/h)^k / k! ds`` come from one matrix exponential of an augmented
matrix per node (Van Loan 1978): no diagonalization, defective or rigid modes included.

Steps: ``h`` with ``N_h omega h <= STEP_PHASE`` (rad), a whole number of steps per window. The
error is the interpolation error of ``F`` over a step: measured against DOP853 (rtol 1e-13) on
the same model, 1.5e-12 .. 2.1e-12 per window (tests/unit/test_hb_expflow.py). ``ExpFlow`` raises
``numpy.linalg.LinAlgError`` when the drive has no steady response (``i w_k - A`` singular, or
``A`` with a mean force); the time check then integrates by DOP853.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from numba import njit
from scipy.linalg import expm

from .laws import smooth_unit_force

# Gauss-Legendre nodes per step and the largest phase N_h omega h of a step (rad)
NODES = 8
STEP_PHASE = 0.25
# Newton on the collocation equations: converged at this change (relative to the forces' scale)
NEWTON_TOL = 1e-14
NEWTON_MAX = 30
# outcomes of the kernel (hb.timeflow's OK and DIVERGED, and one of its own)
OK, DIVERGED, NO_CONVERGENCE = 0, 1, 5


def applies(model) -> bool:
    """Whether ``model`` (a :class:`hb.timeflow.TimeModel`) has smooth units only."""
    return len(model.switching) == 0


def steps_per_window(harmonics: int, windows: int) -> int:
    """Steps per window: ``N_h omega h <= STEP_PHASE`` over a period split into ``windows``."""
    return max(1, int(np.ceil(2.0 * np.pi * harmonics / (STEP_PHASE * windows))))


@lru_cache(maxsize=4)
def _nodes(nodes: int):
    """``(c, V^-1, X)``: the Gauss-Legendre nodes on (0, 1); the inverse of ``V_jk = c_j^k / k!``
    (the input's polynomial ``sum_k a_k (s/h)^k / k!`` has the node values ``V a``); ``X`` continues
    a step's polynomial to the next step's nodes ``c_j + 1`` (Newton's start there)."""
    x, _ = np.polynomial.legendre.leggauss(nodes)
    c = 0.5 * (x + 1.0)
    k = np.arange(nodes)
    fact = np.cumprod(np.concatenate([[1.0], k[1:]]))
    Vinv = np.linalg.inv(c[:, None] ** k[None, :] / fact[None, :])
    X = np.ascontiguousarray(((c[:, None] + 1.0) ** k[None, :] / fact[None, :]) @ Vinv)
    return c, Vinv, X


class ExpFlow:
    """The exponential-collocation map of a smooth :class:`hb.timeflow.TimeModel` over steps of
    length ``h`` (s)."""

    def __init__(self, model, h: float, nodes: int = NODES):
        n, ny = model.n, model.n_y
        self.model, self.h, self.n, self.ny = model, float(h), n, ny
        A = np.asarray(model.A0, dtype=float)
        cols = model.sm_cols                          # (ny, units)
        u = cols.shape[1]
        # the exact steady response to the drive: y_p(t) = Re(sum_k Y_k e^{i w_k t}) + y_c
        w = np.asarray(model.freqs, dtype=float)
        rhs = (np.asarray(model.Bc) - 1j * np.asarray(model.Bs)).T            # (harmonics, ny)
        self.Yk = np.linalg.solve(1j * w[:, None, None] * np.eye(ny) - A, rhs[:, :, None]).reshape(-1, ny)
        self.yc = -np.linalg.solve(A, model.c0) if np.any(model.c0 != 0.0) else np.zeros(ny)
        # the units' displacement and velocity rows: obs = R y, two rows per unit
        R = np.zeros((2 * u, ny))
        for m in range(u):
            d, d2 = model.sm_int[m, 1], model.sm_int[m, 2]
            R[2 * m, d], R[2 * m + 1, n + d] = 1.0, 1.0
            if d2 >= 0:
                R[2 * m, d2], R[2 * m + 1, n + d2] = -1.0, -1.0
        self.R = R
        c, Vinv, self.X = _nodes(nodes)
        self.c = c
        # Van Loan: expm of [[A tau, Cols tau, 0..], [0, 0, (tau/h) I, ..], ...] per node and the end
        size = ny + u * nodes
        taus = np.append(c, 1.0) * h
        big = np.zeros((taus.size, size, size))
        for i, tau in enumerate(taus):
            big[i, :ny, :ny] = A * tau
            big[i, :ny, ny:ny + u] = cols * tau
            for j in range(nodes - 1):
                r0, c0 = ny + j * u, ny + (j + 1) * u
                big[i, r0:r0 + u, c0:c0 + u] = np.eye(u) * (tau / h)
        ex = expm(big)
        E = ex[:, :ny, :ny]                                           # e^{A tau}
        G = ex[:, :ny, ny:].reshape(taus.size, ny, nodes, u)          # per coefficient k
        # per node value j: W[i] (ny, nodes * u), the response to F at the nodes (node-major)
        W = np.einsum("tykm,kj->tyjm", G, Vinv).reshape(taus.size, ny, nodes * u)
        self.OE = np.ascontiguousarray(R @ E[:-1])                    # (nodes, 2u, ny)
        self.OW = np.ascontiguousarray(R @ W[:-1])                    # (nodes, 2u, nodes * u)
        self.Eh = np.ascontiguousarray(E[-1])
        self.Wh = np.ascontiguousarray(W[-1])

    def particular(self, t, rows=None) -> np.ndarray:
        """``y_p`` at the times ``t`` (..., ny), or its rows ``rows @ y_p`` (..., rows)."""
        t = np.asarray(t, dtype=float)
        Yk, yc = (self.Yk, self.yc) if rows is None else (self.Yk @ rows.T, rows @ self.yc)
        yp = np.broadcast_to(yc, t.shape + yc.shape).copy()
        if Yk.size:
            yp += (np.exp(1j * t[..., None] * np.asarray(self.model.freqs)) @ Yk).real
        return yp

    def run(self, t0, y0, steps: int, scale, blowup: float, tangent: bool = False):
        """Integrate from each ``(t0[w], y0[w])`` over ``steps`` steps: ``(y1 (windows, ny),
        outcome)``, and with ``tangent`` the map's derivatives ``dy1 / dy0`` (windows, ny, ny)
        third (``OK``; ``DIVERGED``: a window ends with a component beyond ``blowup`` scales;
        ``NO_CONVERGENCE``: Newton on a step's collocation equations did not converge, as it does
        not on a window that escapes within)."""
        t0 = np.asarray(t0, dtype=float)
        y0 = np.atleast_2d(np.asarray(y0, dtype=float))
        tn = t0[:, None, None] + (np.arange(steps)[None, :, None] + self.c[None, None, :]) * self.h
        obs_p = self.particular(tn, self.R)                            # (windows, steps, nodes, 2u)
        u0 = y0 - self.particular(t0)
        u1 = np.empty_like(u0)
        p_end = self.particular(t0 + steps * self.h)
        m = self.model
        phi = np.empty((u0.shape[0], self.ny, self.ny) if tangent else (0, self.ny, self.ny))
        out = _run(u0, np.ascontiguousarray(obs_p), self.OE, self.OW, self.Eh, self.Wh, self.X, m.sm_int, m.sm_par,
                   np.asarray(scale, dtype=float) * blowup, p_end, u1, tangent, phi)
        return (u1 + p_end, int(out), phi) if tangent else (u1 + p_end, int(out))


# --- numba kernels ----------------------------------------------------------------------------

@njit(cache=True)
def _forces(obs, rows, par, F):
    """The smooth units' forces at the node observables ``obs`` (nodes, 2u) into ``F`` (nodes * u)."""
    u = rows.shape[0]
    for i in range(obs.shape[0]):
        for m in range(u):
            F[i * u + m] = smooth_unit_force(rows[m, 0], par[m, 0], par[m, 1], rows[m, 3],
                                             obs[i, 2 * m], obs[i, 2 * m + 1])


@njit(cache=True)
def _lu(J, piv):
    """``J`` in place into its LU factors with partial pivoting (row swaps in ``piv``)."""
    n = J.shape[0]
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(J[i, k]) > abs(J[p, k]):
                p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                J[k, j], J[p, j] = J[p, j], J[k, j]
        for i in range(k + 1, n):
            J[i, k] /= J[k, k]
            f = J[i, k]
            for j in range(k + 1, n):
                J[i, j] -= f * J[k, j]


@njit(cache=True)
def _lu_solve(J, piv, B):
    """``B`` (n, m) in place into ``J^-1 B`` from :func:`_lu`'s factors."""
    n, m = B.shape
    for k in range(n):
        p = piv[k]
        if p != k:
            for j in range(m):
                B[k, j], B[p, j] = B[p, j], B[k, j]
    for k in range(n):
        for i in range(k + 1, n):
            f = J[i, k]
            for j in range(m):
                B[i, j] -= f * B[k, j]
    for k in range(n - 1, -1, -1):
        for j in range(m):
            s = B[k, j]
            for i in range(k + 1, n):
                s -= J[k, i] * B[i, j]
            B[k, j] = s / J[k, k]


@njit(cache=True)
def _derivatives(obs, rows, par, op, fp, fm, D):
    """``D[i, r]``: the derivative of node ``i``'s force of unit ``r // 2`` by its observable
    ``r`` (a unit's force depends on its own two observables at its node only), by central
    differences with a step 1e-7 of the observable's range over the nodes."""
    nodes, nobs = obs.shape
    nu = rows.shape[0]
    for i in range(nodes):
        for rr in range(nobs):
            op[i, rr] = obs[i, rr]
    for r in range(nobs):
        m = r // 2
        d = 0.0
        for i in range(nodes):
            d = max(d, abs(obs[i, r]))
        d = 1e-7 * d if d > 0.0 else 1e-30
        for i in range(nodes):
            op[i, r] = obs[i, r] + d
        _forces(op, rows, par, fp)
        for i in range(nodes):
            op[i, r] = obs[i, r] - d
        _forces(op, rows, par, fm)
        for i in range(nodes):
            D[i, r] = (fp[i * nu + m] - fm[i * nu + m]) / (2.0 * d)
            op[i, r] = obs[i, r]


@njit(cache=True)
def _jacobian(obs, OW, rows, par, op, fp, fm, D, J):
    """``J = I + (d f / d obs) OW``: the collocation equations' Jacobian in the node forces."""
    nodes, nobs = obs.shape
    nu = rows.shape[0]
    nf = J.shape[0]
    _derivatives(obs, rows, par, op, fp, fm, D)
    for a in range(nf):
        for b in range(nf):
            J[a, b] = 1.0 if a == b else 0.0
    for i in range(nodes):
        for r in range(nobs):
            a = i * nu + r // 2
            for b in range(nf):
                J[a, b] += D[i, r] * OW[i, r, b]


@njit(cache=True)
def _step_forces(u, obs_p, OE, OW, rows, par, F, obs, J, piv, dF, D):
    """Newton on ``F = f(OE u + obs_p - OW F)`` (the collocation equations), its Jacobian taken
    at the start (``F``'s value on entry: the previous step's polynomial continued, close enough
    that the chord iteration converges at once); ``F`` returns the solution, ``J`` and ``piv``
    the start's factors. False when it did not converge."""
    nodes, nobs, ny = OE.shape
    nu = rows.shape[0]
    nf = nodes * nu
    fp = np.empty(nf)
    fm = np.empty(nf)
    op = np.empty((nodes, nobs))
    base = np.empty((nodes, nobs))
    r = dF.reshape(nf, 1)
    for i in range(nodes):                  # the part of the observables without the forces
        for q in range(nobs):
            s = obs_p[i, q]
            for j in range(ny):
                s += OE[i, q, j] * u[j]
            base[i, q] = s
    for it in range(NEWTON_MAX):
        for i in range(nodes):
            for q in range(nobs):
                s = base[i, q]
                for j in range(nf):
                    s -= OW[i, q, j] * F[j]
                obs[i, q] = s
        if it == 0:
            _jacobian(obs, OW, rows, par, op, fp, fm, D, J)
            _lu(J, piv)
        _forces(obs, rows, par, dF)
        size = 0.0
        for j in range(nf):
            dF[j] = dF[j] - F[j]                       # -(residual)
            size = max(size, abs(F[j]))
        _lu_solve(J, piv, r)
        change = 0.0
        for j in range(nf):
            F[j] += dF[j]
            change = max(change, abs(dF[j]))
        if not np.isfinite(change):
            return False
        if change <= NEWTON_TOL * max(size, 1e-300):
            return True
    return False


@njit(cache=True)
def _observe(u, obs_p, OE, OW, F, obs):
    """The node observables ``OE u + obs_p - OW F``."""
    nodes, nobs, ny = OE.shape
    for i in range(nodes):
        for r in range(nobs):
            s = obs_p[i, r]
            for j in range(ny):
                s += OE[i, r, j] * u[j]
            for j in range(F.shape[0]):
                s -= OW[i, r, j] * F[j]
            obs[i, r] = s


@njit(cache=True)
def _run(U0, OBS_P, OE, OW, Eh, Wh, X, rows, par, limit, P_END, U1, tangent, PHI):
    """Each window ``w`` from ``U0[w]`` over its steps into ``U1[w]``; with ``tangent``, the
    derivative of the discrete map into ``PHI[w]``: per step ``Eh - Wh J^-1 D OE`` (``D`` the
    forces' derivatives by the observables, ``J`` the collocation equations' Jacobian)."""
    windows, steps, nodes, nobs = OBS_P.shape
    ny = U0.shape[1]
    nf = Wh.shape[1]
    nu = rows.shape[0]
    F = np.zeros(nf)
    dF = np.empty(nf)
    obs = np.empty((nodes, nobs))
    J = np.empty((nf, nf))
    piv = np.empty(nf, dtype=np.int64)
    D = np.empty((nodes, nobs))
    op = np.empty((nodes, nobs))
    fp = np.empty(nf)
    fm = np.empty(nf)
    K = np.empty((nf, ny))
    S = np.empty((ny, ny))
    P = np.empty((ny, ny))
    u = np.empty(ny)
    unew = np.empty(ny)
    for w in range(windows):
        for j in range(ny):
            u[j] = U0[w, j]
            for i in range(ny):
                P[i, j] = 1.0 if i == j else 0.0
        F[:] = 0.0                                      # the first step starts at the linear prediction's forces
        _observe(u, OBS_P[w, 0], OE, OW, F, obs)
        _forces(obs, rows, par, F)
        for k in range(steps):
            if k > 0:                                   # start from the last step's polynomial
                for a in range(nf):
                    dF[a] = F[a]
                for i in range(nodes):
                    for m in range(nu):
                        s = 0.0
                        for j in range(nodes):
                            s += X[i, j] * dF[j * nu + m]
                        F[i * nu + m] = s
            if not _step_forces(u, OBS_P[w, k], OE, OW, rows, par, F, obs, J, piv, dF, D):
                return NO_CONVERGENCE
            if tangent:
                _observe(u, OBS_P[w, k], OE, OW, F, obs)
                _jacobian(obs, OW, rows, par, op, fp, fm, D, J)
                _lu(J, piv)
                for i in range(nodes):
                    for m in range(nu):
                        a = i * nu + m
                        for j in range(ny):
                            K[a, j] = D[i, 2 * m] * OE[i, 2 * m, j] + D[i, 2 * m + 1] * OE[i, 2 * m + 1, j]
                _lu_solve(J, piv, K)
                # S = Eh - Wh K, then P = S P; the products row by row, the inner loops over
                # contiguous columns (the same sums in the same order, 2x faster than by columns)
                for i in range(ny):
                    for j in range(ny):
                        S[i, j] = Eh[i, j]
                    for a in range(nf):
                        f = Wh[i, a]
                        for j in range(ny):
                            S[i, j] -= f * K[a, j]
                for i in range(ny):
                    for j in range(ny):
                        PHI[w, i, j] = 0.0
                    for a in range(ny):
                        f = S[i, a]
                        for j in range(ny):
                            PHI[w, i, j] += f * P[a, j]
                for i in range(ny):
                    for j in range(ny):
                        P[i, j] = PHI[w, i, j]
            for i in range(ny):
                s = 0.0
                for j in range(ny):
                    s += Eh[i, j] * u[j]
                for j in range(nf):
                    s -= Wh[i, j] * F[j]
                unew[i] = s
            for i in range(ny):
                u[i] = unew[i]
        for j in range(ny):
            U1[w, j] = u[j]
            if not abs(u[j] + P_END[w, j]) <= limit[j]:
                return DIVERGED
    return OK
