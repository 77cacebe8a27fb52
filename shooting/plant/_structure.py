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
(restoring force ``f_e(x, v)``, with the discrete modes fixed inside a step): one place per
element, ``shooting.plant._elements``. The switching elements have switching units (the contact one,
a slider bank one per slider), each with its own mode, switching function and event.

An event switches the unit's mode and, with sensitivities, applies the saltation matrix
``S+ = S- + (f+ - f-) (grad g . S-) / (grad g . f-)`` (the vector field jumps at stick -> slip,
where ``w'`` jumps from 0 to ``x'``; it is continuous at the other switches). Units whose
switching function is at or past zero after an event switch with it (with their own saltation):
the sliders of one displacement that slip together stop together at ``v = 0``, and the event
located for one of them leaves the others on the far side of their common root.

Parameter layout (``fp`` float, ``ip`` int): ``shooting.plant._layout``. ``modes`` has ``n_m``
entries (the unit modes) or ``2 n_m``: then ``apply_event`` also counts each unit's events in
the second half.
"""
import numpy as np
from numba import njit

from . import _elements as E
from ._layout import (B_MODE, B_UNITS, FP_MINV, FP_OMEGA, IP_DRIVE, IP_HDR, IP_NDOF, IP_NEL,
                      IP_NEPAR, IP_NFORCE, IP_NJEN, IP_NMODE, IP_NPAR, IP_STATE_MODES, fp_damping,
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
def element(ip, e):
    """``(code, dof, dof2, slot, first unit, parameter offset in fp, count)`` of element ``e``
    (``shooting.plant._layout``); ``slot`` is the state index ``2 n + eslot`` of its first slider."""
    n = ip[IP_NDOF]
    et, dof, slot, dof2, mode, par, count, _ = ip_element(ip, ip[IP_NEL], e)
    return (et, dof, dof2, 2 * n + slot if slot >= 0 else -1, mode, fp_elements(n) + par, count)


@njit(inline="always")
def rel(u, row, d, d2):
    """``u[row + d] - u[row + d2]`` (``d2 < 0``: grounded, ``u[row + d]``): an element's
    displacement (row 0), velocity (row n) or, with ``row`` a sensitivity row offset and
    ``d, d2`` scaled to rows, its sensitivity."""
    return u[row + d] - u[row + d2] if d2 >= 0 else u[row + d]


@njit(inline="always")
def restoring_force(u, fp, ip, modes, out):
    """``out[:n]`` = ``-(C x' + K x) - sum_e f_e`` (N, the structure's own forces, external
    forces not included) and the slider rates ``out[2n + slot]``. Shared by every plant built on
    the structure (ideal exciter, shaker in the loop)."""
    n, ne = ip[IP_NDOF], ip[IP_NEL]
    om = fp[FP_OMEGA]
    co, ko = fp_damping(n), fp_stiffness(n)
    for i in range(n):
        acc = 0.0
        for k in range(n):
            acc -= fp[co + i * n + k] * u[n + k] + fp[ko + i * n + k] * u[k]
        out[i] = acc
    derive = ip[IP_STATE_MODES] != 0
    for e in range(ne):
        et, dof, dof2, ws, mo, po, cnt = element(ip, e)
        f = E.force(et, fp, po, cnt, rel(u, 0, dof, dof2), rel(u, n, dof, dof2), u, ws, modes,
                    mo, derive, out, om)
        out[dof] -= f
        if dof2 >= 0:
            out[dof2] += f


@njit(inline="always")
def accelerate(u, fp, ip, out):
    """From the net force in ``out[:n]``: ``out[n:2n] = M^-1 force / omega`` and
    ``out[:n] = x' / omega`` (time in units of the phase ``tau``)."""
    n = ip[IP_NDOF]
    om = fp[FP_OMEGA]
    for i in range(n):
        acc = 0.0
        for k in range(n):
            acc += fp[FP_MINV + i * n + k] * out[k]
        out[n + i] = acc / om
    for i in range(n):
        out[i] = u[n + i] / om


@njit(inline="always")
def base_rhs(tau, u, fp, ip, modes, out):
    """``out[:n_y]``: the equations of motion (module docstring). ``out[:n]`` serves as scratch
    for the net force before ``M^-1`` is applied (no allocation in the hot loop)."""
    n, ne = ip[IP_NDOF], ip[IP_NEL]
    nf, d = ip[IP_NFORCE], ip[IP_DRIVE]
    fo = fp_forces(n, ip[IP_NEPAR])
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
    tangent is evaluated once. A rate-dependent element adds ``df/dv`` times the velocity rows
    (the state's v is in m/s: no omega term of its own)."""
    n, ne, nj, ny, nb, npar = layout(ip)
    om = fp[FP_OMEGA]
    d = ip[IP_DRIVE]
    mi, co, ko = FP_MINV, fp_damping(n), fp_stiffness(n)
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
        et, dof, dof2, ws, mo, po, cnt = element(ip, e)
        fx, fv = E.tangent(et, fp, po, cnt, rel(u, 0, dof, dof2), rel(u, n, dof, dof2), modes, mo)
        rx = nb + dof * npar
        if dof2 < 0 and ws < 0:     # the common grounded element without sliders: one row
            rv = nb + (n + dof) * npar
            if fv == 0.0:
                for j in range(npar):
                    out[rx + j] -= fx * u[rx + j]
            else:
                for j in range(npar):
                    out[rx + j] -= fx * u[rx + j] + fv * u[rv + j]
            continue
        # sensitivity rows as offsets from row 0 of S: rel() then differences dof and dof2
        sx, sx2 = dof * npar, dof2 * npar if dof2 >= 0 else -1
        sv, sv2 = (n + dof) * npar, (n + dof2) * npar if dof2 >= 0 else -1
        units = cnt if ws >= 0 else 0   # the sliders of a slider bank: df/dw_i, their own rows
        for j in range(npar):
            df = fx * rel(u, nb + j, sx, sx2) + fv * rel(u, nb + j, sv, sv2)
            for i in range(units):
                mode = modes[mo + i]
                rw = nb + (ws + i) * npar
                df += E.tangent_w(et, fp, po, cnt, i, mode) * u[rw + j]
                out[rw + j] = (rel(u, nb + j, sv, sv2) if mode != 0 else 0.0) / om
            out[rx + j] -= df
            if dof2 >= 0:
                out[nb + dof2 * npar + j] += df
        for i in range(units):
            out[nb + (ws + i) * npar + ny] -= out[ws + i] / om  # d/domega of the 1/omega scale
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
    at every evaluation (``shooting.plant._elements``; no event location: the vector field is
    non-smooth inside steps; ``modes`` is not read)."""
    base_rhs(tau, u, fp, ip, modes, out)
    if ip[IP_NPAR] > 0 and ip[IP_STATE_MODES] == 0:
        tangent_rhs(tau, u, fp, ip, modes, out)


@njit(RHS_SIG, cache=True, _nrt=False)
def events(tau, u, fp, ip, modes, g):
    """``g[k]``: switching function of unit ``k`` in its current mode."""
    n, ne = ip[IP_NDOF], ip[IP_NEL]
    for e in range(ne):
        et, dof, dof2, ws, mo, po, cnt = element(ip, e)
        if mo < 0:
            continue
        x, v = rel(u, 0, dof, dof2), rel(u, n, dof, dof2)
        for i in range(ip[IP_HDR + B_UNITS * ne + e]):
            w = u[ws + i] if ws >= 0 else 0.0
            g[mo + i] = E.event(et, fp, po, cnt, i, x, v, w, modes[mo + i])


# The vector field on either side of a switch, for the saltation: compiled once and called, not
# inlined twice into _switch (an event is rare; the inlined copies took half of the structure's
# numba compile time on a cold start, ~8 s)
@njit(RHS_SIG, cache=True, _nrt=False)
def _field(tau, u, fp, ip, modes, out):
    base_rhs(tau, u, fp, ip, modes, out)


@njit(cache=True)
def _switch(tau, u, fp, ip, modes, e, i, f_minus, f_plus):
    """Switch unit ``i`` of element ``e``; with sensitivities, apply the saltation matrix
    (module docstring)."""
    n, ne, nj, ny, nb, npar = layout(ip)
    et, dof, dof2, ws, mo, po, cnt = element(ip, e)
    k = mo + i
    ws = ws + i if ws >= 0 else -1    # the unit's slider
    w = u[ws] if ws >= 0 else 0.0
    x, v = rel(u, 0, dof, dof2), rel(u, n, dof, dof2)
    old = modes[k]
    nm = ip[IP_NMODE]
    if modes.shape[0] >= 2 * nm:  # callers with n_m modes only (no counters) are allowed
        modes[nm + k] += 1
    if npar == 0:
        modes[k] = E.switch(et, x, w, old)
        return
    gx, gv, gw = E.event_grad(et, fp, po, cnt, i, x, v, w, old)
    _field(tau, u, fp, ip, modes, f_minus)
    modes[k] = E.switch(et, x, w, old)
    _field(tau, u, fp, ip, modes, f_plus)
    den = gx * rel(f_minus, 0, dof, dof2) + gv * rel(f_minus, n, dof, dof2)
    if ws >= 0:
        den += gw * f_minus[ws]
    if den == 0.0:
        return  # grazing contact: no transversal crossing, the jump term is undefined
    sx, sx2 = dof * npar, dof2 * npar if dof2 >= 0 else -1
    sv, sv2 = (n + dof) * npar, (n + dof2) * npar if dof2 >= 0 else -1
    for j in range(npar):
        dh = gx * rel(u, nb + j, sx, sx2) + gv * rel(u, nb + j, sv, sv2)
        if ws >= 0:
            dh += gw * u[nb + ws * npar + j]
        fac = dh / den
        for r in range(nb):
            u[nb + r * npar + j] += (f_plus[r] - f_minus[r]) * fac


@njit(APPLY_SIG, cache=True)
def apply_event(tau, u, fp, ip, modes, k):
    """Switch unit ``k``, then every other unit whose switching function is at or past zero
    (module docstring), each with its saltation; the sliders among them that stick now start
    inside their slip limits (``shooting.plant._elements.inside``): the integrator's search for
    a rebound of the located unit's switching function from zero, over the kink of
    ``|k (x - w)|``, missed the 2 um slider of the Iwan preset, and a lone slider among six
    Jenkins elements, re-slipping inside the first step."""
    n, ne, nj, ny, nb, npar = layout(ip)
    f_minus = np.empty(nb)
    f_plus = np.empty(nb)
    switched = np.zeros(ip[IP_NMODE], dtype=np.bool_)
    switched[k] = True
    for e in range(ne):
        mo = ip[IP_HDR + B_MODE * ne + e]
        if mo >= 0 and mo <= k < mo + ip[IP_HDR + B_UNITS * ne + e]:
            _switch(tau, u, fp, ip, modes, e, k - mo, f_minus, f_plus)
    for e in range(ne):
        et, dof, dof2, ws, mo, po, cnt = element(ip, e)
        if mo < 0:
            continue
        for i in range(ip[IP_HDR + B_UNITS * ne + e]):
            if mo + i == k:
                continue
            x, v = rel(u, 0, dof, dof2), rel(u, n, dof, dof2)
            w = u[ws + i] if ws >= 0 else 0.0
            if E.event(et, fp, po, cnt, i, x, v, w, modes[mo + i]) <= 0.0:
                _switch(tau, u, fp, ip, modes, e, i, f_minus, f_plus)
                switched[mo + i] = True
    for e in range(ne):
        et, dof, dof2, ws, mo, po, cnt = element(ip, e)
        if mo < 0 or ws < 0:
            continue
        x = rel(u, 0, dof, dof2)
        for i in range(cnt):
            if switched[mo + i]:
                E.inside(et, fp, po, cnt, i, x, u, ws + i, modes[mo + i])


@njit(cache=True)
def consistent(y, fp, ip, modes, snap):
    """:func:`shooting.plant._elements.consistent` of every element on the state ``y`` (n_y,) in
    place, the unit modes into ``modes``; the first element of an unknown code, or -1."""
    n, ne = ip[IP_NDOF], ip[IP_NEL]
    for e in range(ne):
        et, dof, dof2, ws, mo, po, cnt = element(ip, e)
        if not E.consistent(et, fp, po, cnt, rel(y, 0, dof, dof2), rel(y, n, dof, dof2), y, ws,
                            modes, mo, snap):
            return e
    return -1
