"""njit kernels of the closed-loop PLL with the electrodynamic shaker in the loop (paper
Section 6, "experimental conditions").

The loop of ``shooting.pll._kernels`` (adaptive filters, phase error, PI on ``Omega``, level
ramps or the amplitude PI loop) with two differences:

- the plant is the coupled structure-stinger-shaker system of ``shooting.plant._shaker_kernels``
  (the same equations, force laws and switching events as the EC shooting solver), driven by
  the DAQ voltage ``v = V cos tau``: the level ``V`` is a voltage amplitude (V);
- the measured force is the stinger force ``f_st = k_s2 s + c_s2 s_v`` (the force gauge), not
  the command: phase resonance is enforced between ``f_st`` and the drive-point displacement.

State ``u = [x (n), x' (n), w (n_j), s, s_v, i | t | c_f | c_x | z | z_a]`` (the plant of
``shooting.plant._shaker_kernels``, then the loop as in ``shooting.pll._kernels``).
``fp = [EC plant fp (structure without forces, 11 shaker values) | loop params | noise]``;
``ip = [structure ip (no forces) | loop layout (N_LAYOUT) | -1]``: the trailing ``-1`` tells
the plant kernel to accumulate no Fourier quadratures, so the layout is found after the
structure's element arrays. The layout's force slot ``L_FORCE`` points at ``V_c`` in ``fp``.
"""
from __future__ import annotations

from numba import njit

from ..plant._layout import (FP_OMEGA, IP_NDOF, IP_NEL, IP_NEPAR, IP_NFORCE, IP_NJEN, SH_C_S2,
                             SH_K_S2, fp_shaker, ip_end)
from ._kernels import (L_FORCE, L_FP0, L_NNOISE, L_NOISE, L_RESP, L_T, N_LAYOUT, N_PARAMS,
                           P_STEP, control_rates, frequency, level, noise_value, record_row)
from ..engine._rk import RHS_SIG
from ..plant._shaker_kernels import _ec_rhs


# Nothing here allocates: every kernel compiles without reference counting (``_nrt=False``,
# see shooting.engine._rk.hot), which the integrator calls ~15 times per step.
@njit(cache=True, _nrt=False)
def _views(fp, ip):
    off = ip_end(ip[IP_NEL], ip[IP_NFORCE])
    lay = ip[off:off + N_LAYOUT]
    fp0 = lay[L_FP0]
    return lay, fp[fp0:fp0 + N_PARAMS]


@njit(cache=True, _nrt=False)
def stinger_force(u, fp, ip):
    """``f_st = k_s2 s + c_s2 s_v`` (N), the force gauge reading."""
    n, nj = ip[IP_NDOF], ip[IP_NJEN]
    so = fp_shaker(n, ip[IP_NEPAR])
    ny = 2 * n + nj
    return fp[so + SH_K_S2] * u[ny] + fp[so + SH_C_S2] * u[ny + 1]


@njit(RHS_SIG, cache=True, _nrt=False)
def ec_loop_rhs(tau, u, fp, ip, modes, out):
    """Closed-loop ``du/dtau``: the plant rows from ``shooting.plant._shaker_kernels`` with the
    current ``Omega`` and voltage ``(V, 0)`` written into its slots of ``fp``."""
    lay, p = _views(fp, ip)
    om = frequency(u, lay, p)
    inv_om = 1.0 / om
    fp[FP_OMEGA] = om
    fp[lay[L_FORCE]] = level(u, lay, p)
    fp[lay[L_FORCE] + 1] = 0.0
    _ec_rhs(tau, u, fp, ip, modes, out)
    out[lay[L_T]] = inv_om
    step = p[P_STEP]
    fm = stinger_force(u, fp, ip) + noise_value(tau, fp, lay[L_NOISE], lay[L_NNOISE], step, 0)
    xm = u[lay[L_RESP]] + noise_value(tau, fp, lay[L_NOISE], lay[L_NNOISE], step, 1)
    control_rates(tau, u, out, lay, p, fm, xm, inv_om)


@njit(cache=True, _nrt=False)
def ec_signals(tau, U, fp, ip, rec):
    """Per-sample records (``shooting.pll._kernels.R_*``) from sampled states ``U`` (n_s, n_u)
    at phases ``tau`` (n_s,); the force columns hold the stinger force, the level the voltage."""
    lay, p = _views(fp, ip)
    for j in range(U.shape[0]):
        record_row(rec, j, tau[j], U[j], stinger_force(U[j], fp, ip), level(U[j], lay, p),
                   fp, lay, p)
