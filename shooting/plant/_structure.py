"""numba kernels of the structural model in normalized time ``tau = omega t`` (one period is
``tau in [0, 2 pi]``), for ``shooting.engine.integrator``.

State ``u = [x (n), v (n), w (n_j), S (n_y n_p)]`` with ``v = dx/dt`` in m/s:

    x' = v / omega,   v' = M^-1 (f(tau) - C v - K x - sum_e f_e u_{dof_e}) / omega,
    w_e' = (v_{dof_e} if slipping else 0) / omega,          f(tau) = sum_k F_k cos(h_k tau) u_d

(' = d/dtau; paper Eq. 1 with the elements of Table 1; Jenkins Eqs. 34-35 with the slider
position ``w`` as a state). ``S`` (``n_b = n_y = 2n + n_j`` rows, row-major) holds the
sensitivities of ``y`` to the ``n_p = 2n + n_j + 1 + n_F`` parameters ``[y(0), omega,
F_1..F_nF]`` (the variational equations; ``S(0) = [I 0]``). The Fourier coefficients of ``x``
and of its sensitivity rows are quadratures of the dense output done by the integrator
(``shooting.engine._rk.integrate_fourier``), not states: they stay out of the step-size control.

Element laws in the element's displacement ``x`` (``x_dof``, or ``x_dof - x_dof2`` for an element
between two DOFs; its force acts on ``dof`` and, opposite, on ``dof2``) and velocity ``v``
(restoring force ``f_e``), with the discrete mode fixed inside a step:

- cubic (``p = [k_nl]``): ``f = -k_nl x^3``; no events.
- contact (``p = [k_p, x_g]``): mode 1 (closed) ``f = k_p (x - x_g)``, mode 0 ``f = 0``;
  switching function ``g = x_g - x`` (open) or ``x - x_g`` (closed).
- Jenkins (``p = [k_T, F_s]``): stick (mode 0) ``f = k_T (x - w)``, ``w' = 0``,
  ``g = F_s - |k_T (x - w)|``; slip (mode +-1) ``f = +-F_s``, ``w' = x'``, ``g = +-v``.

An event switches the mode and, with sensitivities, applies the saltation matrix
``S+ = S- + (f+ - f-) (grad g . S-) / (grad g . f-)`` (the vector field jumps at stick -> slip,
where ``w'`` jumps from 0 to ``x'``; it is continuous at the other switches).

Parameter layout (``fp`` float, ``ip`` int): ``shooting.plant._layout``. ``modes`` has ``n_el``
entries (the element modes) or ``2 n_el``: then ``apply_event`` also counts each element's events
in the second half.
"""
import numpy as np
from numba import njit

from ._layout import (CONTACT, CUBIC, EL_PARAMS, FP_MINV, FP_OMEGA, IP_DRIVE, IP_NDOF, IP_NEL,
                      IP_NFORCE, IP_NJEN, IP_NPAR, IP_STATE_MODES, JENKINS, fp_damping,
                      fp_elements, fp_forces, fp_stiffness, ip_element, ip_harmonics)
from ..engine._rk import APPLY_SIG, RHS_SIG


@njit(cache=True)
def layout(ip):
    """``(n, n_el, n_j, n_y, n_b, n_p)``: DOFs, elements, sliders, dynamic states, rows of the
    sensitivity matrix (``n_b = n_y``), sensitivity columns."""
    n, ne, nj = ip[IP_NDOF], ip[IP_NEL], ip[IP_NJEN]
    ny = 2 * n + nj
    return n, ne, nj, ny, ny, ip[IP_NPAR]


@njit(inline="always")
def rel(u, row, d, d2):
    """``u[row + d] - u[row + d2]`` (``d2 < 0``: grounded, ``u[row + d]``): an element's
    displacement (row 0), velocity (row n) or, with ``row`` a sensitivity row offset and
    ``d, d2`` scaled to rows, its sensitivity."""
    return u[row + d] - u[row + d2] if d2 >= 0 else u[row + d]


@njit(cache=True)
def element_force(et, p0, p1, x, w, mode):
    """Restoring force (N) of one element at its DOF displacement ``x`` and slider ``w``."""
    if et == CUBIC:
        return -p0 * x * x * x
    if et == CONTACT:
        return p0 * (x - p1) if mode == 1 else 0.0
    if mode == 0:
        return p0 * (x - w)
    return mode * p1


@njit(cache=True)
def element_tangent(et, p0, p1, x, w, mode):
    """``(df/dx, df/dw)`` of :func:`element_force`."""
    if et == CUBIC:
        return -3.0 * p0 * x * x, 0.0
    if et == CONTACT:
        return (p0, 0.0) if mode == 1 else (0.0, 0.0)
    if mode == 0:
        return p0, -p0
    return 0.0, 0.0


@njit(cache=True)
def element_event(et, p0, p1, x, v, w, mode):
    """Switching function of the element's current mode; positive inside the mode."""
    if et == CUBIC:
        return 1.0
    if et == CONTACT:
        return p1 - x if mode == 0 else x - p1
    if mode == 0:
        return p1 - abs(p0 * (x - w))
    return mode * v


@njit(cache=True)
def element_event_grad(et, p0, p1, x, v, w, mode):
    """``(dg/dx, dg/dv, dg/dw)`` of :func:`element_event`."""
    if et == CONTACT:
        return (-1.0, 0.0, 0.0) if mode == 0 else (1.0, 0.0, 0.0)
    if et == JENKINS:
        if mode == 0:
            sg = 1.0 if x - w >= 0.0 else -1.0
            return -sg * p0, 0.0, sg * p0
        return 0.0, float(mode), 0.0
    return 0.0, 0.0, 0.0


@njit(cache=True)
def element_next_mode(et, x, w, mode):
    """Mode after the element's event: contact toggles; Jenkins stick -> slip in the direction
    of the spring force, slip -> stick."""
    if et == CONTACT:
        return 1 - mode
    if mode == 0:
        return 1 if x - w >= 0.0 else -1
    return 0


@njit(cache=True)
def element_state_mode(et, p0, p1, x, v, w):
    """The mode implied by the state alone: contact closed iff ``x >= x_g``; Jenkins slipping
    iff ``|k_T (x - w)| >= F_s`` and the mass moves away from the slider."""
    if et == CONTACT:
        return 1 if x >= p1 else 0
    if et == JENKINS:
        f = p0 * (x - w)
        if abs(f) >= p1 and v * f > 0.0:
            return 1 if f > 0.0 else -1
    return 0


@njit(inline="always")
def restoring_force(u, fp, ip, modes, out):
    """``out[:n]`` = ``-(C x' + K x) - sum_e f_e`` (N, the structure's own forces, external
    forces not included) and the slider rates ``out[2n + slot]``. Shared by every plant built on
    the structure (ideal exciter, shaker in the loop)."""
    n, ne = ip[IP_NDOF], ip[IP_NEL]
    om = fp[FP_OMEGA]
    co, ko = fp_damping(n), fp_stiffness(n)
    mo = fp_elements(n)
    for i in range(n):
        acc = 0.0
        for k in range(n):
            acc -= fp[co + i * n + k] * u[n + k] + fp[ko + i * n + k] * u[k]
        out[i] = acc
    derive = ip[IP_STATE_MODES] != 0
    for e in range(ne):
        et, dof, slot, dof2 = ip_element(ip, ne, e)
        p0, p1 = fp[mo + EL_PARAMS * e], fp[mo + EL_PARAMS * e + 1]
        w = u[2 * n + slot] if slot >= 0 else 0.0
        x, v = rel(u, 0, dof, dof2), rel(u, n, dof, dof2)
        mode = element_state_mode(et, p0, p1, x, v, w) if derive else modes[e]
        f = element_force(et, p0, p1, x, w, mode)
        out[dof] -= f
        if dof2 >= 0:
            out[dof2] += f
        if slot >= 0:
            out[2 * n + slot] = (v if mode != 0 else 0.0) / om


@njit(inline="always")
def accelerate(u, fp, ip, out):
    """From the net force in ``out[:n]``: ``out[n:2n] = M^-1 force / omega`` and
    ``out[:n] = x' / omega`` (time in units of the phase ``tau``)."""
    n = ip[IP_NDOF]
    om = fp[FP_OMEGA]
    mi = FP_MINV
    for i in range(n):
        acc = 0.0
        for k in range(n):
            acc += fp[mi + i * n + k] * out[k]
        out[n + i] = acc / om
    for i in range(n):
        out[i] = u[n + i] / om


@njit(inline="always")
def base_rhs(tau, u, fp, ip, modes, out):
    """``out[:n_y]``: the equations of motion (module docstring). ``out[:n]`` serves as scratch
    for the net force before ``M^-1`` is applied (no allocation in the hot loop)."""
    n, ne = ip[IP_NDOF], ip[IP_NEL]
    nf, d = ip[IP_NFORCE], ip[IP_DRIVE]
    fo = fp_forces(n, ne)
    ho = ip_harmonics(ne)
    restoring_force(u, fp, ip, modes, out)
    for k in range(nf):
        ph = ip[ho + k] * tau
        out[d] += fp[fo + k] * np.cos(ph)
        if fp[fo + nf + k] != 0.0:  # phase resonance drives with cosines only: no sine to pay
            out[d] += fp[fo + nf + k] * np.sin(ph)
    accelerate(u, fp, ip, out)


@njit(inline="always")
def tangent_rhs(tau, u, fp, ip, modes, out):
    """``out[n_y:]``: the variational equations; needs ``out[:n_y]`` from :func:`base_rhs`.
    The x-rows hold the net force variation until ``M^-1`` is applied. Rows are contiguous in
    the columns (the parameters), so every inner loop runs over the columns and each element's
    tangent is evaluated once."""
    n, ne, nj, ny, nb, npar = layout(ip)
    om = fp[FP_OMEGA]
    d = ip[IP_DRIVE]
    mi, co, ko = FP_MINV, fp_damping(n), fp_stiffness(n)
    mo = fp_elements(n)
    # force variation: -(C dv + K dx), plus the drive's cos(h_k tau) in the F_k columns
    for i in range(n):
        row = nb + i * npar
        for j in range(npar):
            out[row + j] = 0.0
        for k in range(n):
            c_ik, k_ik = fp[co + i * n + k], fp[ko + i * n + k]
            rx, rv = nb + k * npar, nb + (n + k) * npar
            for j in range(npar):
                out[row + j] -= c_ik * u[rv + j] + k_ik * u[rx + j]
    ho = ip_harmonics(ne)
    for k in range(npar - ny - 1):
        out[nb + d * npar + ny + 1 + k] += np.cos(ip[ho + k] * tau)
    for e in range(ne):
        et, dof, slot, dof2 = ip_element(ip, ne, e)
        w = u[2 * n + slot] if slot >= 0 else 0.0
        fx, fw = element_tangent(et, fp[mo + EL_PARAMS * e], fp[mo + EL_PARAMS * e + 1],
                                 rel(u, 0, dof, dof2), w, modes[e])
        rx = nb + dof * npar
        if dof2 < 0 and slot < 0:     # the common grounded smooth element: one row, no pairs
            for j in range(npar):
                out[rx + j] -= fx * u[rx + j]
            continue
        # sensitivity rows as offsets from row 0 of S: rel() then differences dof and dof2
        sx, sx2 = dof * npar, dof2 * npar if dof2 >= 0 else -1
        sv, sv2 = (n + dof) * npar, (n + dof2) * npar if dof2 >= 0 else -1
        rw = nb + (2 * n + slot) * npar
        slips = slot >= 0 and modes[e] != 0
        for j in range(npar):
            df = fx * rel(u, nb + j, sx, sx2)
            if slot >= 0:
                df += fw * u[rw + j]
                out[rw + j] = (rel(u, nb + j, sv, sv2) if slips else 0.0) / om
            out[rx + j] -= df
            if dof2 >= 0:
                out[nb + dof2 * npar + j] += df
        if slot >= 0:
            out[rw + ny] -= out[2 * n + slot] / om  # d/domega of the 1/omega time scale
    # v-rows: M^-1 force variation / omega; x-rows: dv / omega (minus the omega derivative of
    # the time scale in the omega column)
    for i in range(n):
        row = nb + (n + i) * npar
        for j in range(npar):
            acc = 0.0
            for k in range(n):
                acc += fp[mi + i * n + k] * out[nb + k * npar + j]
            out[row + j] = acc / om
        out[row + ny] -= out[n + i] / om
    for i in range(n):
        row = nb + i * npar
        for j in range(npar):
            out[row + j] = u[nb + (n + i) * npar + j] / om
        out[row + ny] -= out[i] / om


# rhs and events run without reference counting (see shooting.engine._rk.hot): they allocate nothing
@njit(RHS_SIG, cache=True, _nrt=False)
def rhs(tau, u, fp, ip, modes, out):
    """Equations of motion and (when ``n_p > 0``) variational equations; with
    ``ip[IP_STATE_MODES]`` set, the equations of motion with the modes re-derived from the state
    at every evaluation (:func:`element_state_mode`; no event location: the vector field is
    non-smooth inside steps; ``modes`` is not read)."""
    base_rhs(tau, u, fp, ip, modes, out)
    if ip[IP_NPAR] > 0 and ip[IP_STATE_MODES] == 0:
        tangent_rhs(tau, u, fp, ip, modes, out)


@njit(RHS_SIG, cache=True, _nrt=False)
def events(tau, u, fp, ip, modes, g):
    """``g[e]``: switching function of element ``e`` in its current mode."""
    n, ne = ip[IP_NDOF], ip[IP_NEL]
    mo = fp_elements(n)
    for e in range(ne):
        et, dof, slot, dof2 = ip_element(ip, ne, e)
        w = u[2 * n + slot] if slot >= 0 else 0.0
        g[e] = element_event(et, fp[mo + EL_PARAMS * e], fp[mo + EL_PARAMS * e + 1],
                             rel(u, 0, dof, dof2), rel(u, n, dof, dof2), w, modes[e])


@njit(APPLY_SIG, cache=True)
def apply_event(tau, u, fp, ip, modes, k):
    """Switch element ``k``; with sensitivities, apply the saltation matrix (module docstring)."""
    n, ne, nj, ny, nb, npar = layout(ip)
    mo = fp_elements(n)
    et, dof, slot, dof2 = ip_element(ip, ne, k)
    w = u[2 * n + slot] if slot >= 0 else 0.0
    x, v = rel(u, 0, dof, dof2), rel(u, n, dof, dof2)
    old = modes[k]
    new = element_next_mode(et, x, w, old)
    if modes.shape[0] >= 2 * ne:  # callers with n_el modes only (no counters) are allowed
        modes[ne + k] += 1
    if npar == 0:
        modes[k] = new
        return
    gx, gv, gw = element_event_grad(et, fp[mo + EL_PARAMS * k], fp[mo + EL_PARAMS * k + 1], x, v,
                                    w, old)
    f_minus = np.empty(nb)
    f_plus = np.empty(nb)
    base_rhs(tau, u, fp, ip, modes, f_minus)
    modes[k] = new
    base_rhs(tau, u, fp, ip, modes, f_plus)
    den = gx * rel(f_minus, 0, dof, dof2) + gv * rel(f_minus, n, dof, dof2)
    if slot >= 0:
        den += gw * f_minus[2 * n + slot]
    if den == 0.0:
        return  # grazing contact: no transversal crossing, the jump term is undefined
    sx, sx2 = dof * npar, dof2 * npar if dof2 >= 0 else -1
    sv, sv2 = (n + dof) * npar, (n + dof2) * npar if dof2 >= 0 else -1
    for j in range(npar):
        dh = gx * rel(u, nb + j, sx, sx2) + gv * rel(u, nb + j, sv, sv2)
        if slot >= 0:
            dh += gw * u[nb + (2 * n + slot) * npar + j]
        fac = dh / den
        for r in range(nb):
            u[nb + r * npar + j] += (f_plus[r] - f_minus[r]) * fac

