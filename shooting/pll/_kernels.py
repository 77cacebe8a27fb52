"""njit kernels of the closed-loop PLL simulation (plant + adaptive filter + PI loops).

The phase ``tau`` of the excitation is the independent variable (``dt/dtau = 1/Omega``), so a
period is exactly ``2 pi`` and a fixed step ``2 pi / S`` puts S samples per period at uniform
phase. The state ``u`` is laid out as (see ``shooting.pll.loop.Layout``)

    [plant (n_plant) | t | c_f (2H+1) | c_x (2H+1) | z | z_a]

with the plant ``[x (n), x' (n), extra]``. Everything below is the right-hand side divided by
``Omega``:

- excitation ``f = F cos tau`` at the drive DOF (ideal exciter);
- LMS filter (Hippold et al. 2024): ``phi = [1, cos tau..cos H tau, sin tau..sin H tau]``,
  ``c' = mu (y_meas - phi^T c) phi``, ``mu = 2 omega_LP``; synchronous demodulation instead
  low-passes ``2 y cos tau`` and ``2 y sin tau`` at ``omega_LP`` (fundamental slots only);
- phase error ``eps = wrap(theta_ref - (phi_x - phi_f))``, ``phi = atan2(c_sin1, c_cos1)``
  (the lag of the response behind the force in the ``systems.fourier`` convention);
- PI on the frequency ``Omega = Omega_0 + k_p eps + k_i z``, ``z' = eps``, clipped to the band;
- level ``F``: a half-cosine ramp ``U_s + (U_e - U_s)(1 - cos(pi (t - t_0)/T_r))/2`` of the force
  or, in amplitude mode, ``F = k_pa e_a + k_ia z_a``, ``e_a = X_ref(t) - |c_x1|``, ``z_a' = e_a``
  with the ramp as ``X_ref``; ``hold`` freezes ``Omega`` and ``F`` (capture);
- before the time ``P_CLOSE_AT`` (s; 0 by default) the phase loop is open: ``Omega = Omega_0 +
  k_i z`` with ``z`` frozen, while the filters fill (their phase is meaningless when empty).

Measurement noise enters as a zero-order hold: one value per step per channel, from Python.
"""
from __future__ import annotations

import math

from numba import njit

from ..engine._rk import RHS_SIG
from ..plant._layout import FP_OMEGA
from ..plant._structure import base_rhs

# --- parameter vector indices (mirrored by shooting.pll.loop.Params) ---
P_OMEGA0, P_KP, P_KI, P_MU, P_THETA_REF, P_OMEGA_MIN, P_OMEGA_MAX = 0, 1, 2, 3, 4, 5, 6
P_AMP_MODE, P_L0, P_L1, P_T0, P_TR, P_KPA, P_KIA = 7, 8, 9, 10, 11, 12, 13
P_HOLD, P_OMEGA_HOLD, P_F_HOLD, P_DEMOD, P_OMEGA_LP, P_STEP, P_CLOSE_AT = 14, 15, 16, 17, 18, 19, 20
N_PARAMS = 21

# --- integer layout indices: ``lay = ip[ip[-1]:]`` ---
(L_FP0, L_NPLANT, L_RESP, L_H, L_T, L_CF, L_CX, L_Z, L_ZA, L_NOISE, L_NNOISE, L_FORCE) = range(12)
N_LAYOUT = 12

# --- per-step record columns ---
R_X, R_F, R_XM, R_FM, R_OMEGA, R_EPS, R_LEVEL, R_XEST, R_T = range(9)
N_RECORD = 9


# Nothing here allocates: every kernel compiles without reference counting (``_nrt=False``,
# see shooting.engine._rk.hot), which the integrator calls ~15 times per step.
@njit(cache=True, _nrt=False)
def ramp(t, p):
    """Half-cosine ramp from ``p[P_L0]`` to ``p[P_L1]`` starting at ``p[P_T0]`` over ``p[P_TR]``."""
    s = (t - p[P_T0]) / p[P_TR]
    if s <= 0.0:
        return p[P_L0]
    if s >= 1.0:
        return p[P_L1]
    return p[P_L0] + (p[P_L1] - p[P_L0]) * 0.5 * (1.0 - math.cos(math.pi * s))


@njit(cache=True, _nrt=False)
def wrap(a):
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True, _nrt=False)
def phase_error(u, lay, p):
    """``eps = wrap(theta_ref - (phi_x - phi_f))`` from the fundamental filter coefficients."""
    h = lay[L_H]
    cf, cx = lay[L_CF], lay[L_CX]
    phf = math.atan2(u[cf + 1 + h], u[cf + 1])
    phx = math.atan2(u[cx + 1 + h], u[cx + 1])
    return wrap(p[P_THETA_REF] - (phx - phf))


@njit(cache=True, _nrt=False)
def amplitude_estimate(u, lay):
    """``|X_1|`` of the response filter, m."""
    h = lay[L_H]
    cx = lay[L_CX]
    return math.hypot(u[cx + 1], u[cx + 1 + h])


@njit(cache=True, _nrt=False)
def loop_open(u, lay, p):
    """True before the phase loop closes (``P_CLOSE_AT``)."""
    return u[lay[L_T]] < p[P_CLOSE_AT]


@njit(cache=True, _nrt=False)
def frequency(u, lay, p):
    """``Omega`` (rad/s): held, open (``Omega_0 + k_i z``), or the PI law clipped to
    ``[Omega_min, Omega_max]``."""
    if p[P_HOLD] > 0.0:
        return p[P_OMEGA_HOLD]
    if loop_open(u, lay, p):
        return min(max(p[P_OMEGA0] + p[P_KI] * u[lay[L_Z]], p[P_OMEGA_MIN]), p[P_OMEGA_MAX])
    om = p[P_OMEGA0] + p[P_KP] * phase_error(u, lay, p) + p[P_KI] * u[lay[L_Z]]
    return min(max(om, p[P_OMEGA_MIN]), p[P_OMEGA_MAX])


@njit(cache=True, _nrt=False)
def level(u, lay, p):
    """Force amplitude ``F`` (N): held, ramped, or from the amplitude PI loop (>= 0)."""
    if p[P_HOLD] > 0.0:
        return p[P_F_HOLD]
    r = ramp(u[lay[L_T]], p)
    if p[P_AMP_MODE] > 0.0:
        e = r - amplitude_estimate(u, lay)
        return max(p[P_KPA] * e + p[P_KIA] * u[lay[L_ZA]], 0.0)
    return r


@njit(cache=True, _nrt=False)
def _filter_rhs(u, du, c0, y, ct, st, h, mu, wl, demod, inv_om):
    """Rates of one filter's coefficients ``u[c0:c0 + 2h + 1]`` for the measurement ``y``."""
    if demod > 0.0:
        for k in range(2 * h + 1):
            du[c0 + k] = 0.0
        du[c0 + 1] = wl * (2.0 * y * ct - u[c0 + 1]) * inv_om
        du[c0 + 1 + h] = wl * (2.0 * y * st - u[c0 + 1 + h]) * inv_om
        return
    # harmonics by the angle-addition recurrence (two trig calls per evaluation)
    e = y - u[c0]
    ck, sk = 1.0, 0.0
    for k in range(h):
        ck, sk = ck * ct - sk * st, sk * ct + ck * st
        e -= u[c0 + 1 + k] * ck + u[c0 + 1 + h + k] * sk
    g = mu * e * inv_om
    du[c0] = g
    ck, sk = 1.0, 0.0
    for k in range(h):
        ck, sk = ck * ct - sk * st, sk * ct + ck * st
        du[c0 + 1 + k] = g * ck
        du[c0 + 1 + h + k] = g * sk


@njit(cache=True, _nrt=False)
def noise_value(tau, fp, off, n, h, ch):
    """First-order hold of the noise samples ``fp[off + ch*(n+2) + k]`` at ``tau = k h``: linear
    inside each fixed step, so every RK step sees a smooth input."""
    if off < 0:
        return 0.0
    s = tau / h
    k = int(math.floor(s))
    if k < 0:
        k = 0
    if k > n:
        k = n
    w = s - k
    base = off + ch * (n + 2)
    return fp[base + k] + (fp[base + k + 1] - fp[base + k]) * w




@njit(cache=True, _nrt=False)
def _views(fp, ip):
    lay = ip[ip[ip.shape[0] - 1]:]
    fp0 = lay[L_FP0]
    return lay, fp[fp0:fp0 + N_PARAMS]


@njit(cache=True, _nrt=False)
def control_rates(tau, u, out, lay, p, fm, xm, inv_om):
    """Rates of the filters (measured force ``fm`` N and response ``xm`` m), the phase
    integrator ``z`` and the amplitude integrator ``z_a``, divided by ``Omega``; shared by
    every plant."""
    h = lay[L_H]
    ct, st = math.cos(tau), math.sin(tau)
    _filter_rhs(u, out, lay[L_CF], fm, ct, st, h, p[P_MU], p[P_OMEGA_LP], p[P_DEMOD], inv_om)
    _filter_rhs(u, out, lay[L_CX], xm, ct, st, h, p[P_MU], p[P_OMEGA_LP], p[P_DEMOD], inv_om)
    if p[P_HOLD] > 0.0:
        out[lay[L_Z]] = 0.0
        out[lay[L_ZA]] = 0.0
    else:
        out[lay[L_Z]] = 0.0 if loop_open(u, lay, p) else phase_error(u, lay, p) * inv_om
        if p[P_AMP_MODE] > 0.0:
            out[lay[L_ZA]] = (ramp(u[lay[L_T]], p) - amplitude_estimate(u, lay)) * inv_om
        else:
            out[lay[L_ZA]] = 0.0


@njit(RHS_SIG, cache=True, _nrt=False)
def loop_rhs(tau, u, fp, ip, modes, out):
    """Closed-loop ``du/dtau``. The plant rows come from ``shooting.plant._structure.base_rhs``
    (the same element laws as shooting, ``shooting.plant._elements``; numba's cache does not see
    a change of these inlined kernels: a change of their layout must touch this file too) with
    the current ``Omega`` and ``F`` written into its slots of
    ``fp`` (the frequency and the first-harmonic cosine force)."""
    lay, p = _views(fp, ip)
    om = frequency(u, lay, p)
    inv_om = 1.0 / om
    F = level(u, lay, p)
    fp[FP_OMEGA] = om
    fp[lay[L_FORCE]] = F
    base_rhs(tau, u, fp, ip, modes, out)
    out[lay[L_T]] = inv_om
    step = p[P_STEP]
    fm = F * math.cos(tau) + noise_value(tau, fp, lay[L_NOISE], lay[L_NNOISE], step, 0)
    xm = u[lay[L_RESP]] + noise_value(tau, fp, lay[L_NOISE], lay[L_NNOISE], step, 1)
    control_rates(tau, u, out, lay, p, fm, xm, inv_om)


@njit(cache=True, _nrt=False)
def record_row(rec, j, tau, u, f, level_value, fp, lay, p):
    """Row ``j`` of the per-sample records (``R_*``) at phase ``tau``, state ``u``, true force
    ``f`` (N) and level ``level_value``."""
    step = p[P_STEP]
    rec[j, R_X] = u[lay[L_RESP]]
    rec[j, R_F] = f
    rec[j, R_XM] = u[lay[L_RESP]] + noise_value(tau, fp, lay[L_NOISE], lay[L_NNOISE], step, 1)
    rec[j, R_FM] = f + noise_value(tau, fp, lay[L_NOISE], lay[L_NNOISE], step, 0)
    rec[j, R_OMEGA] = frequency(u, lay, p)
    rec[j, R_EPS] = phase_error(u, lay, p)
    rec[j, R_LEVEL] = level_value
    rec[j, R_XEST] = amplitude_estimate(u, lay)
    rec[j, R_T] = u[lay[L_T]]


@njit(cache=True, _nrt=False)
def signals(tau, U, fp, ip, rec):
    """Per-sample records (``R_*`` columns of ``rec``) from sampled states ``U`` (n_s, n_u) at
    phases ``tau`` (n_s,): true and measured response and force, Omega, eps, F, |X_1| estimate,
    time."""
    lay, p = _views(fp, ip)
    for j in range(U.shape[0]):
        F = level(U[j], lay, p)
        record_row(rec, j, tau[j], U[j], F * math.cos(tau[j]), F, fp, lay, p)
