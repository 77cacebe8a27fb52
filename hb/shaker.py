"""Harmonic-balance residuals of the experimental-conditions (EC) case, paper Section 6.

The structure is driven through a stinger by a voltage-driven electrodynamic shaker
(``systems.shaker``; ``../shared/reference/shaker.md``)::

    M x'' + C x' + K x + f_nl = u_d f_st                            structure (Eq. 1)
    f_st = k_s2 (x_a - x_d) + c_s2 (x_a' - x_d')                    stinger force
    m_a x_a'' + c_s1 x_a' + k_s1 x_a = G i - f_st                   armature
    L i' + R i + G x_a' = G_A v,   v = V_c cos(theta) + V_s sin(theta)    coil

Phase resonance is imposed on the *stinger force* at the fundamental (Eq. 4 in the suite's
monophase form): ``X_{1,c} = 0`` at the drive DOF (the time origin) and ``F_{st,1,s} = 0``; the
inputs are the voltage amplitudes ``V_c, V_s`` and every higher force harmonic is a response.

:class:`ECResidual` carries the shaker's harmonics as unknowns. The armature is represented by the
stinger deflection ``u = x_a - x_d``: ``f_st = k_s2 u + c_s2 u'`` is then evaluated without the
cancellation of ``k_s2 (x_a - x_d)`` (``k_s2 ~ 4e6`` N/m against a structure force ~0.05 A,
which would cost 8 digits). Unknowns and equations::

    z = [x without the drive-DOF X_{1,c} (n_x - 1); u (n_coef); i (n_coef); V_c, V_s; omega]
    R = [structure (n_x); armature (n_coef); coil (n_coef); F_{st,1,s}]

:class:`CondensedECResidual` eliminates ``u`` and ``i`` exactly, harmonic by harmonic at
``w = n omega`` (complex amplitudes ``X = c - i s``)::

    S = k_s2 + i w c_s2,   D_a = -w^2 m_a + i w c_s1 + k_s1 + i w G^2 / (R + i w L)
    Z = S D_a / (S + D_a),   T = S G G_A / ((R + i w L)(S + D_a))
    F_st = T V - Z X_d                     (V only at n = 1)

    z = [x without X_{1,c} (n_x - 1); V_c, V_s; omega],   R = [structure (n_x); F_{st,1,s}]

Both are built independently (real-basis operators against complex closed forms), so their
agreement checks each. Both have one more unknown than equations (a backbone).
"""
from __future__ import annotations

import numpy as np

from systems.errors import InputError
from systems.oscillators import System
from systems.shaker import ShakerParams

from .basis import HBBasis
from .residual import PhaseResonanceResidual


def _check(system, basis, shaker):
    if not isinstance(shaker, ShakerParams):
        raise InputError(f"shaker must be a systems.ShakerParams, got {type(shaker).__name__}")
    if basis.n_dof != system.n_dof:
        raise InputError(f"basis has {basis.n_dof} DOFs, system {system.n_dof}")


class ECResidual:
    """EC residual with explicit stinger-deflection and current harmonics (module docstring).

    ``__call__(z)`` returns ``R`` (n_equations,) and ``J = dR/dz`` (n_equations, n_unknowns).
    Units of the rows: N (structure, armature, quadrature), V (coil).
    """

    def __init__(self, system: System, basis: HBBasis, shaker: ShakerParams):
        _check(system, basis, shaker)
        self.system, self.basis, self.shaker = system, basis, shaker
        # the structure part without forcing: the baseline residual's operator and AFT
        self.structure = PhaseResonanceResidual(system, basis, (1,))
        nc, nd, d = basis.n_coef, system.n_dof, system.drive_dof
        self.nc = nc
        self.n_free = self.structure.n_free
        self.n_x = basis.n_x
        self._free = self.structure._free
        self._drive_rows = np.arange(nc) * nd + d      # x_d = x[_drive_rows]
        self.i_u = self.n_free
        self.i_i = self.n_free + nc
        self.i_v = self.n_free + 2 * nc                 # V_c, V_s
        self.n_unknowns = self.i_v + 3
        self.n_equations = self.n_x + 2 * nc + 1
        self.D = basis.derivative_matrix()
        self.N2 = np.diag(basis.order_vector() ** 2)
        self.c1, self.s1 = basis.cos_index(1), basis.sin_index(1)

    # --- layout -------------------------------------------------------------------------------
    @property
    def omega_index(self) -> int:
        return self.n_unknowns - 1

    def amplitude_index(self) -> int:
        return self.structure.amplitude_index()

    def unpack(self, z):
        """``z`` -> ``(q (n_coef, n_dof), u (n_coef,), i (n_coef,), (V_c, V_s), omega)``."""
        z = np.asarray(z, dtype=float)
        x = np.zeros(self.n_x)
        x[self._free] = z[: self.n_free]
        q = x.reshape(self.nc, self.system.n_dof)
        return (q, z[self.i_u:self.i_u + self.nc], z[self.i_i:self.i_i + self.nc],
                z[self.i_v:self.i_v + 2], float(z[-1]))

    def pack(self, q, u, i, v, omega) -> np.ndarray:
        x = np.asarray(q, dtype=float).ravel()
        return np.concatenate([x[self._free], u, i, v, [omega]])

    def stinger(self, u, omega: float) -> np.ndarray:
        """Stinger force coefficients (n_coef,), N: ``(k_s2 + c_s2 omega D) u``."""
        sh = self.shaker
        return sh.k_s2 * u + omega * sh.c_s2 * (self.D @ u)

    # --- evaluation ---------------------------------------------------------------------------
    def __call__(self, z):
        sh = self.shaker
        q, u, cur, v, w = self.unpack(z)
        x = q.ravel()
        nc, I, D, N2 = self.nc, np.eye(self.nc), self.D, self.N2
        Lx = self.structure.linear_operator(w)
        Fnl, Jnl, dFw = self.structure.nonlinear(q, w)
        S = sh.k_s2 * I + w * sh.c_s2 * D                        # stinger operator
        A = sh.k_s1 * I + w * sh.c_s1 * D - w**2 * sh.m_a * N2    # armature on its suspension
        E = sh.R * I + w * sh.L * D                               # coil
        xa = x[self._drive_rows] + u
        f = S @ u
        vv = np.zeros(nc)
        vv[self.c1], vv[self.s1] = v

        R = np.empty(self.n_equations)
        rs = R[: self.n_x]
        rs[:] = Lx @ x + Fnl
        rs[self._drive_rows] -= f
        ra = slice(self.n_x, self.n_x + nc)
        rc = slice(self.n_x + nc, self.n_x + 2 * nc)
        R[ra] = A @ xa - sh.G * cur + f
        R[rc] = E @ cur + w * sh.G * (D @ xa) - sh.G_A * vv
        R[-1] = f[self.s1]

        # Jacobian in the full displacement vector x, then its free columns
        J = np.zeros((self.n_equations, self.n_unknowns))
        Jx = np.zeros((self.n_equations, self.n_x))
        Jx[: self.n_x] = Lx + Jnl
        Jx[ra, self._drive_rows] = A
        Jx[rc, self._drive_rows] = w * sh.G * D
        J[:, : self.n_free] = Jx[:, self._free]
        iu = slice(self.i_u, self.i_u + nc)
        ii = slice(self.i_i, self.i_i + nc)
        J[self._drive_rows, iu] = -S
        J[ra, iu] = A + S
        J[rc, iu] = w * sh.G * D
        J[-1, iu] = S[self.s1]
        J[ra, ii] = -sh.G * I
        J[rc, ii] = E
        J[self.n_x + nc + self.c1, self.i_v] = -sh.G_A
        J[self.n_x + nc + self.s1, self.i_v + 1] = -sh.G_A
        dS = sh.c_s2 * D
        df = dS @ u
        col = np.empty(self.n_equations)
        col[: self.n_x] = self.structure._L1 @ x + 2.0 * w * self.structure._L2 @ x + dFw
        col[self._drive_rows] -= df
        col[ra] = (sh.c_s1 * D - 2.0 * w * sh.m_a * N2) @ xa + df
        col[rc] = sh.L * (D @ cur) + sh.G * (D @ xa)
        col[-1] = df[self.s1]
        J[:, -1] = col
        return R, J


def impedances(shaker: ShakerParams, w):
    """Complex ``(S, D_a, Z, T)`` at angular frequencies ``w`` (rad/s, any shape); see the module
    docstring. Units: N/m (S, D_a, Z), N/V (T)."""
    sh = shaker
    w = np.asarray(w, dtype=float)
    S = sh.k_s2 + 1j * w * sh.c_s2
    E = sh.R + 1j * w * sh.L
    Da = -w**2 * sh.m_a + 1j * w * sh.c_s1 + sh.k_s1 + 1j * w * sh.G**2 / E
    return S, Da, S * Da / (S + Da), S * sh.G * sh.G_A / (E * (S + Da))


def _impedance_derivatives(shaker: ShakerParams, w):
    """``(dZ/dw, dT/dw)`` of :func:`impedances`."""
    sh = shaker
    S, Da, Z, T = impedances(sh, w)
    E = sh.R + 1j * w * sh.L
    dS = 1j * sh.c_s2 + 0.0 * w
    dDa = -2.0 * w * sh.m_a + 1j * sh.c_s1 + 1j * sh.G**2 * sh.R / E**2
    dZ = (dS * Da**2 + S**2 * dDa) / (S + Da) ** 2
    dT = T * (dS / S - 1j * sh.L / E - (dS + dDa) / (S + Da))
    return dZ, dT


def _blocks(basis: HBBasis, c) -> np.ndarray:
    """Real (n_coef, n_coef) operator of complex factors ``c`` per coefficient pair: ``c[0]`` the
    mean (real part only) when the basis has one, then one per order; ``Z X`` with ``X = c - i s``
    maps ``(c, s)`` to ``(Zr c + Zi s, Zr s - Zi c)``."""
    B = np.zeros((basis.n_coef, basis.n_coef))
    off = int(basis.dc)
    if basis.dc:
        B[0, 0] = c[0].real
    for k, zk in enumerate(c[off:]):
        i = off + 2 * k
        B[i, i], B[i, i + 1] = zk.real, zk.imag
        B[i + 1, i], B[i + 1, i + 1] = -zk.imag, zk.real
    return B


class CondensedECResidual:
    """EC residual with the shaker condensed onto the drive DOF (module docstring)."""

    def __init__(self, system: System, basis: HBBasis, shaker: ShakerParams):
        _check(system, basis, shaker)
        self.system, self.basis, self.shaker = system, basis, shaker
        self.structure = PhaseResonanceResidual(system, basis, (1,))
        nc, nd, d = basis.n_coef, system.n_dof, system.drive_dof
        self.nc, self.n_x, self.n_free = nc, basis.n_x, self.structure.n_free
        self._free = self.structure._free
        self._drive_rows = np.arange(nc) * nd + d
        self.i_v = self.n_free
        self.n_unknowns = self.n_free + 3
        self.n_equations = self.n_x + 1
        self.c1, self.s1 = basis.cos_index(1), basis.sin_index(1)
        # harmonic order of each coefficient pair: the mean (0) first when present
        self._orders = np.concatenate([[0.0] if basis.dc else [], basis.orders.astype(float)])

    @property
    def omega_index(self) -> int:
        return self.n_unknowns - 1

    def amplitude_index(self) -> int:
        return self.structure.amplitude_index()

    def unpack(self, z):
        """``z`` -> ``(q (n_coef, n_dof), (V_c, V_s), omega)``."""
        z = np.asarray(z, dtype=float)
        x = np.zeros(self.n_x)
        x[self._free] = z[: self.n_free]
        return x.reshape(self.nc, self.system.n_dof), z[self.i_v:self.i_v + 2], float(z[-1])

    def operators(self, omega: float):
        """Real ``(Z, T)`` (n_coef, n_coef): ``f_st = T v - Z x_d`` in coefficients."""
        _, _, Z, T = impedances(self.shaker, self._orders * omega)
        return _blocks(self.basis, Z), _blocks(self.basis, T)

    def stinger(self, q, v, omega: float) -> np.ndarray:
        """Stinger force coefficients (n_coef,), N."""
        Zb, Tb = self.operators(omega)
        vv = np.zeros(self.nc)
        vv[self.c1], vv[self.s1] = v
        return Tb @ vv - Zb @ q.ravel()[self._drive_rows]

    def __call__(self, z):
        q, v, w = self.unpack(z)
        x = q.ravel()
        Zb, Tb = self.operators(w)
        n = self._orders
        dZ, dT = _impedance_derivatives(self.shaker, n * w)
        dZb, dTb = _blocks(self.basis, n * dZ), _blocks(self.basis, n * dT)   # d/d omega = n d/dw
        vv = np.zeros(self.nc)
        vv[self.c1], vv[self.s1] = v
        xd = x[self._drive_rows]
        f = Tb @ vv - Zb @ xd
        df = dTb @ vv - dZb @ xd
        Fnl, Jnl, dFw = self.structure.nonlinear(q, w)
        Lx = self.structure.linear_operator(w)
        R = np.empty(self.n_equations)
        R[: self.n_x] = Lx @ x + Fnl
        R[self._drive_rows] -= f
        R[-1] = f[self.s1]
        Jx = np.zeros((self.n_equations, self.n_x))
        Jx[: self.n_x] = Lx + Jnl
        Jx[np.ix_(self._drive_rows, self._drive_rows)] += Zb
        Jx[-1, self._drive_rows] = -Zb[self.s1]
        J = np.zeros((self.n_equations, self.n_unknowns))
        J[:, : self.n_free] = Jx[:, self._free]
        Tv = Tb[:, [self.c1, self.s1]]
        J[self._drive_rows, self.i_v:self.i_v + 2] = -Tv
        J[-1, self.i_v:self.i_v + 2] = Tv[self.s1]
        col = np.empty(self.n_equations)
        col[: self.n_x] = self.structure._L1 @ x + 2.0 * w * self.structure._L2 @ x + dFw
        col[self._drive_rows] -= df
        col[-1] = df[self.s1]
        J[:, -1] = col
        return R, J
