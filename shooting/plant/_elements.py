"""numba laws of the element kit (``systems.elements``) for the structure kernels: one function
per question, one branch per element code in each, and a last branch that fails loudly for a
code the kernels do not know (a NaN force, tangent and switching function: the integrator's
error norm is then NaN, it rejects the step down to ``STATUS_STEP_TOO_SMALL`` and the orbit
solver reports ``NOT_FINITE``; never another element's physics).

The hot laws are inlined into the kernels of ``shooting.plant._structure`` (and through them the PLL's
and the shaker's): numba's cache keys a kernel on its own file only, so a change here needs a
fresh cache (delete the ``__pycache__/*.nbi`` of those modules) until their files change too.

Arguments: ``et`` the code (``CODES``), ``fp[po:]`` the element's parameter vector
(``systems.elements``, its ``parameters``), ``cnt`` its count (``_layout``), ``x`` and ``v``
its displacement (m) and velocity (m/s), ``i`` a switching unit of the element (a slider of a
slider bank), ``w`` that unit's slider position (m), ``mode`` its mode.

- cubic ``[k_nl]``: ``f = -k_nl x^3``.
- polynomial ``[a_1..a_K]``: ``f = sum_k a_k x^k`` (Horner).
- quadratic damper ``[c_q]``: ``f = c_q |v| v``, ``df/dv = 2 c_q |v|`` (rate dependent).
- tanh Coulomb ``[f_s, v_reg]``: ``f = f_s tanh(v / v_reg)``, ``df/dv = f_s / v_reg (1 -
  tanh^2)`` (rate dependent).
- contact ``[k_p, x_g]``: unit 0, mode 1 (closed) ``f = k_p (x - x_g)``, mode 0 ``f = 0``;
  switching function ``g = x_g - x`` (open) or ``x - x_g`` (closed).
- slider bank (Jenkins ``[k_T, F_s]``, Iwan ``[k_1..k_N, F_1..F_N]``): ``f = sum_i f_i``, slider
  ``i`` stuck (mode 0) ``f_i = k_i (x - w_i)``, ``w_i' = 0``, ``g_i = F_i - |k_i (x - w_i)|``;
  slipping (mode +-1) ``f_i = +-F_i``, ``w_i' = x'``, ``g_i = +-v`` (paper Eqs. 34-35 per
  slider).
"""
import math

from numba import njit

CUBIC, CONTACT, JENKINS, QUADRATIC_DAMPER, POLYNOMIAL, TANH_COULOMB, IWAN = range(7)
# the element kinds of systems.elements that the kernels implement, by registry key: a new
# element adds its code here and a branch to each function below
CODES = {"cubic": CUBIC, "contact": CONTACT, "jenkins": JENKINS,
         "quadratic_damper": QUADRATIC_DAMPER, "polynomial": POLYNOMIAL,
         "tanh_coulomb": TANH_COULOMB, "iwan": IWAN}
# Jenkins sliders in parallel on one displacement, parameters [k_1..k_N, F_1..F_N]: the Jenkins
# element is the bank of one slider
SLIDER_BANKS = (JENKINS, IWAN)

# relative to the larger of the slider's position and slip displacement: 64 ulps, above the
# rounding of k (x - w) and 1e-14 of the smallest slider of the Iwan presets (3e-20 m)
STICK_MARGIN = 64 * 2.220446049250313e-16


@njit(cache=True)
def slider_state_mode(k, f_s, x, v, w):
    """A slider's mode from the state: slipping iff ``|k (x - w)| >= F_s`` and the mass moves
    away from the slider."""
    f = k * (x - w)
    if abs(f) >= f_s and v * f > 0.0:
        return 1 if f > 0.0 else -1
    return 0


@njit(inline="always")
def force(et, fp, po, cnt, x, v, u, ws, modes, mo, derive, out, om):
    """Restoring force (N). A slider bank reads its sliders ``w_i = u[ws + i]`` in modes
    ``modes[mo + i]`` (``derive``: from the state, :func:`state_mode`) and writes their rates
    ``out[ws + i] = (v if slipping else 0) / om``."""
    if et == CUBIC:
        return -fp[po] * x * x * x
    if et == QUADRATIC_DAMPER:
        return fp[po] * abs(v) * v
    if et == POLYNOMIAL:
        acc = 0.0
        for k in range(cnt - 1, -1, -1):
            acc = acc * x + fp[po + k]
        return acc * x
    if et == TANH_COULOMB:
        return fp[po] * math.tanh(v / fp[po + 1])
    if et == CONTACT:
        mode = (1 if x >= fp[po + 1] else 0) if derive else modes[mo]
        return fp[po] * (x - fp[po + 1]) if mode == 1 else 0.0
    if et == JENKINS or et == IWAN:
        f = 0.0
        for i in range(cnt):
            k, f_s, w = fp[po + i], fp[po + cnt + i], u[ws + i]
            mode = slider_state_mode(k, f_s, x, v, w) if derive else modes[mo + i]
            f += k * (x - w) if mode == 0 else mode * f_s
            out[ws + i] = (v if mode != 0 else 0.0) / om
        return f
    return math.nan


@njit(inline="always")
def tangent(et, fp, po, cnt, x, v, modes, mo):
    """``(df/dx, df/dv)`` of :func:`force` in the current modes (a slider bank's ``df/dw_i``:
    :func:`tangent_w`)."""
    if et == CUBIC:
        return -3.0 * fp[po] * x * x, 0.0
    if et == QUADRATIC_DAMPER:
        return 0.0, 2.0 * fp[po] * abs(v)
    if et == POLYNOMIAL:
        acc = 0.0
        for k in range(cnt - 1, 0, -1):
            acc = acc * x + (k + 1) * fp[po + k]
        return acc * x + fp[po], 0.0
    if et == TANH_COULOMB:
        th = math.tanh(v / fp[po + 1])
        return 0.0, fp[po] / fp[po + 1] * (1.0 - th * th)
    if et == CONTACT:
        return (fp[po], 0.0) if modes[mo] == 1 else (0.0, 0.0)
    if et == JENKINS or et == IWAN:
        fx = 0.0
        for i in range(cnt):
            if modes[mo + i] == 0:
                fx += fp[po + i]
        return fx, 0.0
    return math.nan, math.nan


@njit(inline="always")
def tangent_w(et, fp, po, cnt, i, mode):
    """``df/dw_i`` of slider ``i`` of a slider bank in ``mode`` (0 while it slips)."""
    if et == JENKINS or et == IWAN:
        return -fp[po + i] if mode == 0 else 0.0
    return math.nan


@njit(inline="always")
def event(et, fp, po, cnt, i, x, v, w, mode):
    """Switching function of unit ``i`` in its ``mode``; positive inside the mode."""
    if et == CONTACT:
        return fp[po + 1] - x if mode == 0 else x - fp[po + 1]
    if et == JENKINS or et == IWAN:
        if mode == 0:
            return fp[po + cnt + i] - abs(fp[po + i] * (x - w))
        return mode * v
    return math.nan


@njit(cache=True)
def event_grad(et, fp, po, cnt, i, x, v, w, mode):
    """``(dg/dx, dg/dv, dg/dw)`` of :func:`event`."""
    if et == CONTACT:
        return (-1.0, 0.0, 0.0) if mode == 0 else (1.0, 0.0, 0.0)
    if et == JENKINS or et == IWAN:
        if mode == 0:
            sg = 1.0 if x - w >= 0.0 else -1.0
            k = fp[po + i]
            return -sg * k, 0.0, sg * k
        return 0.0, float(mode), 0.0
    return math.nan, math.nan, math.nan


@njit(cache=True)
def switch(et, x, w, mode):
    """Mode after unit ``i``'s event: the contact toggles; a slider sticks -> slips in the
    direction of its spring force, slips -> sticks. An unknown code keeps its mode (its NaN
    switching function never fires)."""
    if et == CONTACT:
        return 1 - mode
    if et == JENKINS or et == IWAN:
        if mode == 0:
            return 1 if x - w >= 0.0 else -1
        return 0
    return mode


@njit(cache=True)
def inside(et, fp, po, cnt, i, x, u, ws, mode):
    """After an event (``shooting.plant._structure.apply_event``): a slider that sticks now
    (position ``u[ws]``) is put back inside its slip limit by ``STICK_MARGIN`` of its size, so
    that its switching function starts positive. At ``g = 0`` by rounding it may start at
    ``-0``, and its next crossing, which can come within the first step (the slider of a 2 um
    slip displacement on a 0.1 mm orbit), would be missed."""
    if (et == JENKINS or et == IWAN) and mode == 0:
        d = fp[po + cnt + i] / fp[po + i]
        s = 1.0 if x - u[ws] >= 0.0 else -1.0
        u[ws] = x - s * (d - STICK_MARGIN * max(abs(x), abs(u[ws]), d))


@njit(cache=True)
def consistent(et, fp, po, cnt, x, v, y, ws, modes, mo, snap):
    """Project the element's sliders ``y[ws + i]`` onto ``|k_i (x - w_i)| <= F_i`` and write
    its modes ``modes[mo + i]`` (``shooting.plant.model.StructureModel.consistent_state``): contact
    closed iff ``x >= x_g``; a slider beyond its slip force (or within ``snap`` of it, moving
    outward) is moved onto it and slips iff the mass moves away from it. False for an unknown
    code."""
    if et == CUBIC or et == QUADRATIC_DAMPER or et == POLYNOMIAL or et == TANH_COULOMB:
        return True
    if et == CONTACT:
        modes[mo] = 1 if x >= fp[po + 1] else 0
        return True
    if et == JENKINS or et == IWAN:
        for i in range(cnt):
            k, f_s = fp[po + i], fp[po + cnt + i]
            f = k * (x - y[ws + i])
            if abs(f) >= f_s or (abs(f) >= f_s * (1.0 - snap) and v * f > 0.0):
                y[ws + i] = x - (1.0 if f > 0.0 else -1.0) * f_s / k
                if v * f > 0.0:
                    modes[mo + i] = 1 if f > 0.0 else -1
        return True
    return False
