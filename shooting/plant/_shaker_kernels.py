"""numba right-hand side of the structure driven by the electrodynamic shaker (paper Section 6),
in normalized time ``tau = omega t``, for ``shooting.engine.integrator``.

State ``u = [x (n), v (n), w (n_j), s, s_v, i, Q ((2N+1) (n+3))]``: the structure's
displacements, velocities (m/s) and sliders as in ``shooting.plant._structure``, then the stinger
deflection ``s = x_a - x_d`` (m), its rate ``s_v = x_a' - x_d'`` (m/s) and the coil current
``i`` (A). ``[x, x', x_a, x_a', i]`` of the reference model is an invertible linear change of
these; the deflection is the state because ``f_st = k_s2 s + c_s2 s_v`` then carries no
cancellation (``k_s2 (x_a - x_d)`` with ``k_s2 = 4e6`` N/m loses ~8 digits of a 0.05 N force).
With ``' = d/dtau``::

    x' = v / omega,    v' = M^-1 (u_d f_st - C v - K x - sum_e f_e u_{dof_e}) / omega
    f_st = k_s2 s + c_s2 s_v
    a_a = (G i - f_st - c_s1 (s_v + v_d) - k_s1 (s + x_d)) / m_a       armature acceleration
    s' = s_v / omega,  s_v' = (a_a - v_d') ,  i' = (G_A e(tau) - R i - G (s_v + v_d)) / (L omega)
    e(tau) = V_c cos(tau) + V_s sin(tau)                                  DAQ voltage, V

For ``L = 0`` (a coil without inductance) ``i = (G_A e - G x_a') / R`` is algebraic and the
third shaker state is constant (not an unknown). ``Q`` accumulates the Fourier coefficients
(``systems.fourier``) of the signals ``[x (n), f_st, x_a, i]`` as in ``shooting.plant._structure``.

Parameters: ``fp = [structure fp of shooting.plant._layout without forces, m_a, k_s1, c_s1, R, L, G,
k_s2, c_s2, G_A, V_c, V_s]`` (offsets ``_layout.fp_shaker`` and ``SH_*``); ``ip = [structure ip (no forces, N = -1, no sensitivities), N]``.
The switching functions and the event handler are those of ``shooting.plant._structure`` (they read
only ``x, v, w`` at the same positions).
"""
import numpy as np
from numba import njit

from ._layout import (FP_OMEGA, IP_DRIVE, IP_NDOF, IP_NEPAR, IP_NJEN, SH_C_S1, SH_C_S2, SH_G, SH_G_A,
                      SH_K_S1, SH_K_S2, SH_L, SH_M_A, SH_R, SH_V_C, SH_V_S, fp_shaker)
from ..engine._rk import RHS_SIG
from ._structure import accelerate, restoring_force

_TWO_PI = 2.0 * np.pi


# no allocation: compiled without reference counting, as shooting.plant._structure.rhs
@njit(cache=True, _nrt=False)
def _ec_rhs(tau, u, fp, ip, modes, out):
    n, nj = ip[IP_NDOF], ip[IP_NJEN]
    nh = ip[ip.shape[0] - 1]
    d = ip[IP_DRIVE]
    om = fp[FP_OMEGA]
    so = fp_shaker(n, ip[IP_NEPAR])
    m_a, k_s1, c_s1 = fp[so + SH_M_A], fp[so + SH_K_S1], fp[so + SH_C_S1]
    R, L, G = fp[so + SH_R], fp[so + SH_L], fp[so + SH_G]
    k_s2, c_s2, G_A = fp[so + SH_K_S2], fp[so + SH_C_S2], fp[so + SH_G_A]
    volt = fp[so + SH_V_C] * np.cos(tau) + fp[so + SH_V_S] * np.sin(tau)
    ny = 2 * n + nj
    s, sv = u[ny], u[ny + 1]
    f_st = k_s2 * s + c_s2 * sv
    restoring_force(u, fp, ip, modes, out)
    out[d] += f_st
    accelerate(u, fp, ip, out)
    acc_d = out[n + d] * om   # the drive point's acceleration (m/s^2)
    xa = s + u[d]
    va = sv + u[n + d]
    if L > 0.0:
        cur = u[ny + 2]
        out[ny + 2] = (G_A * volt - R * cur - G * va) / (L * om)
    else:
        cur = (G_A * volt - G * va) / R
        out[ny + 2] = 0.0
    a_a = (G * cur - f_st - c_s1 * va - k_s1 * xa) / m_a
    out[ny] = sv / om
    out[ny + 1] = (a_a - acc_d) / om
    if nh >= 0:
        ns = n + 3
        q0 = ny + 3
        c1, s1 = np.cos(tau), np.sin(tau)
        # the signals [x (n), f_st, x_a, i], written first as the mean's rates
        for i in range(n):
            out[q0 + i] = u[i]
        out[q0 + n], out[q0 + n + 1], out[q0 + n + 2] = f_st, xa, cur
        ck, sk = 1.0, 0.0
        for k in range(1, nh + 1):
            ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
            for j in range(ns):
                out[q0 + k * ns + j] = out[q0 + j] * ck / np.pi
                out[q0 + (nh + k) * ns + j] = out[q0 + j] * sk / np.pi
        for j in range(ns):
            out[q0 + j] /= _TWO_PI


@njit(RHS_SIG, cache=True, _nrt=False)
def ec_rhs(tau, u, fp, ip, modes, out):
    """The coupled equations and the quadratures (module docstring)."""
    _ec_rhs(tau, u, fp, ip, modes, out)

