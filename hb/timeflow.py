"""The equations of motion in the time domain, for the a-posteriori check of :mod:`hb.timecheck`.

hb's own, pointwise representation of the physics (independent of ``shooting``). Each element
enters through the *units* of its law (:mod:`hb.laws`): smooth terms and switching ones (gaps,
Jenkins sliders; a Jenkins element is one slider, an Iwan joint ``n``). The state
``y = [x (n), v (n), w (one per slider)]`` holds displacements, velocities and slider positions.
Within a *mode* (gap open / closed; slider stuck / slipping up / down) the flow is

    y' = A(mode) y + c(mode) + f(t) - sum_s col_s f_s(r_s, r_s'),
    f(t) = u_d M^-1 (F_0 + sum_k Fc_k cos(w_k t) + Fs_k sin(w_k t))   (the drive DOF's force)

with ``col_s = M^-1 b_s`` and, in the unit's displacement ``r`` (``x_dof``, or ``x_dof - x_dof2``
between two DOFs; the force acts on ``dof`` and, opposite, on ``dof2``), the smooth terms
``f = a r^k`` (a power: the cubic spring is ``-k_nl r^3``, a polynomial one power per nonzero
coefficient), ``c_q |r'| r'`` (quadratic damper) and ``f_s tanh(r' / v_reg)``, all in the
pointwise sum; a gap
``k_p (r - x_g)`` when closed; a slider ``k (r - w)`` in both modes, with ``w' = 0`` stuck and
``w' = r'`` slipping (so ``r - w = +-F_s / k`` holds while slipping), both in ``A(mode)``.
Switches: a gap at ``r = x_g``; stick to slip when ``k (r - w)`` reaches ``+-F_s``; slip to stick
when the velocity reverses. A code the kernels do not implement ends the integration
(``UNKNOWN_LAW``; the Python side refuses it first), never another unit's physics.

The integrator (:func:`_integrate`) is DOP853 (the tableau of ``scipy.integrate.DOP853``, with
scipy's error norm and step control) compiled with numba: switches are located by re-taking the
step with a shortened length (Illinois false position on the switching function), so every
segment between switches is integrated at the method's order.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.integrate import DOP853

from systems.errors import InputError
from systems.oscillators import System

from .laws import SMOOTH_UNITS, law_of, smooth_unit_force

_A, _B, _C = DOP853.A, DOP853.B, DOP853.C
_E3, _E5 = DOP853.E3, DOP853.E5
_STAGES = DOP853.n_stages
_EXPONENT = -1.0 / (DOP853.error_estimator_order + 1)

# integration outcomes
OK, DIVERGED, STEP_UNDERFLOW, TOO_MANY_STEPS, UNKNOWN_LAW = 0, 1, 2, 3, 4
MAX_STEPS = 2_000_000
# the kernels' switching unit codes (the smooth ones are hb.laws.SMOOTH_UNITS)
SWITCHING = {"gap": 0, "slider": 1}
MAX_PARAMETERS = 2              # a smooth unit's parameters at most


@dataclass(frozen=True)
class Flow:
    """What :class:`TimeModel` reads of a :class:`systems.System`, for flows that are no
    structure (a damping matrix a System refuses): the EPMC's ``C - xi M``
    (:class:`hb.epmc.Autonomous`), the shaker's closed loop (:class:`hb.closedloop.ClosedLoop`)."""

    name: str
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    elements: tuple
    drive_dof: int

    @property
    def n_dof(self) -> int:
        return self.M.shape[0]


class TimeModel:
    """The flow of ``system`` driven on its drive DOF by the force
    ``mean + sum_k cos_k cos(orders_k omega t) + sin_k sin(orders_k omega t)`` (N), or along the
    generalized force direction ``drive`` (n_dof,) when given (the shaker's voltage in
    :mod:`hb.closedloop` acts on more than one coordinate).

    Each element enters through the units of its law (:func:`hb.laws.Law.units`): smooth terms
    evaluated pointwise, gaps and Jenkins sliders switching between modes."""

    def __init__(self, system: System, omega: float, orders, cos, sin, mean: float = 0.0, drive=None):
        n = system.n_dof
        self.n, self.system = n, system
        units = [(e, u) for e in system.elements for u in law_of(e).units(e.parameters)]
        for _, u in units:
            if u[0] not in SMOOTH_UNITS and u[0] not in SWITCHING:
                raise InputError(f"hb's time model has no unit {u[0]!r}")
        smooth = [(e, u) for e, u in units if u[0] in SMOOTH_UNITS]
        self.switching = [(e, u) for e, u in units if u[0] in SWITCHING]
        # the elements with sliders, in the order of their positions in the state
        self.hysteretic = [e for e in system.elements if e.hysteretic]
        self.i_w = 2 * n
        self.n_y = 2 * n + sum(u[0] == "slider" for _, u in self.switching)
        self.Minv = np.linalg.inv(np.asarray(system.M, dtype=float))
        drive = (self._force_column(system.drive_dof) if drive is None
                 else self._image(np.asarray(drive, dtype=float)))
        self.freqs = np.asarray(orders, dtype=float) * omega
        self.Bc = np.outer(drive, np.asarray(cos, dtype=float))
        self.Bs = np.outer(drive, np.asarray(sin, dtype=float))
        # smooth terms for the kernel: their force columns, rows [code, dof, dof2 (-1: ground),
        # power k (a power's; else 0)] and parameters (a power's coefficient; padded)
        self.sm_cols = np.array([self._element_column(e) for e, _ in smooth]).reshape(-1, self.n_y).T.copy()
        self.sm_int = np.array([[SMOOTH_UNITS[u[0]], e.dof, -1 if e.dof2 is None else e.dof2,
                                 u[2] if u[0] == "power" else 0] for e, u in smooth], dtype=np.int64).reshape(-1, 4)
        self.sm_par = np.zeros((len(smooth), MAX_PARAMETERS))
        for m, (_, u) in enumerate(smooth):
            par = u[1:2] if u[0] == "power" else u[1:]
            self.sm_par[m, :len(par)] = par
        # A(mode) is affine in the activations: A0 plus dA[e] per active (closed / slipping) unit
        ne = len(self.switching)
        self.A0, c0 = self._matrices((0,) * ne)
        self.c0 = c0 + drive * mean
        self.dA = np.zeros((ne, self.n_y, self.n_y))
        self.dc = np.zeros((ne, self.n_y))
        for k in range(ne):
            Ak, ck = self._matrices(tuple(int(i == k) for i in range(ne)))
            self.dA[k], self.dc[k] = Ak - self.A0, ck - c0
        # the switching units for the kernel: kind (0 gap, 1 slider), DOF, slider index, x_g or
        # the slider's k, and its F_s
        self.kind = np.array([SWITCHING[u[0]] for _, u in self.switching], dtype=np.int64)
        self.dof = np.array([e.dof for e, _ in self.switching], dtype=np.int64)
        self.dof2 = _second_dofs([e for e, _ in self.switching])
        sliders = np.cumsum(self.kind == 1) - 1 + self.i_w
        self.slider = np.where(self.kind == 1, sliders, -1).astype(np.int64)
        self.par_a = np.array([u[1] if u[0] == "slider" else u[2] for _, u in self.switching])
        self.par_b = np.array([u[2] if u[0] == "slider" else 0.0 for _, u in self.switching])

    def _image(self, force) -> np.ndarray:
        """State-space image of the generalized force ``force`` (n,)."""
        col = np.zeros(self.n_y)
        col[self.n:2 * self.n] = self.Minv @ force
        return col

    def _force_column(self, dof: int) -> np.ndarray:
        """State-space image of a unit force on DOF ``dof``."""
        return self._image(np.eye(self.n)[dof])

    def _direction(self, e) -> np.ndarray:
        """``b_e`` (n,): the element's displacement is ``b_e . x``, its force acts along ``b_e``."""
        b = np.zeros(self.n)
        b[e.dof] = 1.0
        if e.dof2 is not None:
            b[e.dof2] = -1.0
        return b

    def _element_column(self, e) -> np.ndarray:
        """State-space image of a unit force of element ``e`` (``+1`` on dof, ``-1`` on dof2)."""
        return self._image(self._direction(e))

    def _matrices(self, active):
        """``(A, c)`` with the switching units ``active`` (closed / slipping) flagged 1."""
        n, system = self.n, self.system
        F = np.zeros((n, self.n_y))           # structural force on each DOF: F @ y + f0
        f0 = np.zeros(n)
        F[:, :n] = -np.asarray(system.K)
        F[:, n:2 * n] = -np.asarray(system.C)
        A = np.zeros((self.n_y, self.n_y))
        j = 0
        for (e, u), on in zip(self.switching, active):
            b = self._direction(e)
            if u[0] == "gap":
                _, k_p, x_g = u
                if on:
                    F[:, :n] -= k_p * np.outer(b, b)
                    f0 += k_p * x_g * b
            else:
                k = u[1]
                F[:, :n] -= k * np.outer(b, b)
                F[:, self.i_w + j] += k * b
                if on:
                    A[self.i_w + j, n:2 * n] = b
                j += 1
        A[:n, n:2 * n] = np.eye(n)
        A[n:2 * n] = self.Minv @ F
        c = np.zeros(self.n_y)
        c[n:2 * n] = self.Minv @ f0
        return A, c

    def mode_at(self, y, tol: float = 1e-9) -> np.ndarray:
        """The mode of state ``y``: a contact is closed beyond its gap; a slider slips when its
        spring force is at the slip force (to ``tol``) and the velocity drives it on."""
        return self.modes_at(np.asarray(y, dtype=float)[None, :], tol)[0]

    def modes_at(self, Y, tol: float = 1e-9) -> np.ndarray:
        """:meth:`mode_at` of each row of ``Y`` (m, n_y): (m, switching units)."""
        n = self.n
        m = np.zeros((Y.shape[0], len(self.switching)), dtype=np.int64)
        for k, (e, u) in enumerate(self.switching):
            b = self._direction(e)
            r, dr = Y[:, :n] @ b, Y[:, n:2 * n] @ b
            if u[0] == "gap":
                m[:, k] = r > u[2]
            else:
                f = u[1] * (r - Y[:, self.slider[k]])
                m[:, k] = np.where((np.abs(f) >= u[2] * (1.0 - tol)) & (f * dr > 0.0), np.sign(f), 0)
        return m

    def rhs(self, t: float, y) -> np.ndarray:
        """``y'`` at ``(t, y)`` in the mode of ``y`` (:meth:`mode_at`): the kernels' right-hand side."""
        y = np.array(y, dtype=float)
        A, c, out = np.empty((self.n_y, self.n_y)), np.empty(self.n_y), np.empty(self.n_y)
        _assemble(self.mode_at(y), self.A0, self.c0, self.dA, self.dc, A, c)
        _rhs(float(t), y, A, c, self.Bc, self.Bs, self.freqs, (self.sm_cols, self.sm_int, self.sm_par, self.n), out)
        return out

    def integrate(self, t0: float, t1: float, y0, scale, *, rtol: float, atol, blowup: float, max_step: float):
        """Integrate from ``(t0, y0)`` to ``t1``. Returns ``(y1, outcome)`` (``OK``, ``DIVERGED``:
        a component beyond ``blowup`` scales, ``STEP_UNDERFLOW``, ``TOO_MANY_STEPS``)."""
        y0 = np.array(y0, dtype=float)
        mode = self.mode_at(y0)
        y1 = np.empty_like(y0)
        outcome = _integrate(t0, t1, y0, mode, y1, self.A0, self.c0, self.dA, self.dc, self.Bc, self.Bs,
                             self.freqs, self.sm_cols, self.sm_int, self.sm_par, self.kind, self.dof, self.dof2, self.slider, self.par_a,
                             self.par_b, self.n, np.asarray(scale, dtype=float), float(rtol),
                             np.asarray(atol, dtype=float), float(blowup), float(max_step),
                             _A, _B, _C, _E3, _E5)
        if outcome == UNKNOWN_LAW:
            raise RuntimeError("hb's time kernel met a unit code it does not implement")
        return y1, int(outcome)


def _second_dofs(elements) -> np.ndarray:
    """Each element's ``dof2`` for the kernels, -1 for a grounded element."""
    return np.array([-1 if e.dof2 is None else e.dof2 for e in elements], dtype=np.int64)


# --- numba kernels ----------------------------------------------------------------------------

@njit(cache=True)
def _rel(y, off, d, d2):
    """``y[off + d] - y[off + d2]`` (``d2 < 0``: ground): an element's displacement (off 0) or
    velocity (off n)."""
    return y[off + d] - y[off + d2] if d2 >= 0 else y[off + d]


@njit(cache=True)
def _copy(src, dst):
    for i in range(src.shape[0]):
        dst[i] = src[i]


@njit(cache=True)
def _assemble(mode, A0, c0, dA, dc, A, c):
    """``A = A0 + sum dA[e]``, ``c = c0 + sum dc[e]`` over the active elements (explicit loops:
    array expressions cost seconds of compilation)."""
    ny = c0.shape[0]
    for i in range(ny):
        c[i] = c0[i]
        for j in range(ny):
            A[i, j] = A0[i, j]
    for e in range(mode.shape[0]):
        if mode[e] != 0:
            for i in range(ny):
                c[i] += dc[e, i]
                for j in range(ny):
                    A[i, j] += dA[e, i, j]


@njit(cache=True, inline="always")
def _smooth_force(y, n, rows, par, m):
    """The force of smooth unit ``m`` at state ``y`` (:func:`hb.laws.smooth_unit_force`)."""
    d, d2 = rows[m, 1], rows[m, 2]
    return smooth_unit_force(rows[m, 0], par[m, 0], par[m, 1], rows[m, 3],
                             _rel(y, 0, d, d2), _rel(y, n, d, d2))


@njit(cache=True, inline="always")
def _rhs(t, y, A, c, Bc, Bs, freqs, sm, out):
    cols, rows, par, n = sm
    ny = y.shape[0]
    for i in range(ny):
        s = c[i]
        for j in range(ny):
            s += A[i, j] * y[j]
        out[i] = s
    for k in range(freqs.shape[0]):
        co, si = np.cos(freqs[k] * t), np.sin(freqs[k] * t)
        for i in range(ny):
            out[i] += Bc[i, k] * co + Bs[i, k] * si
    for m in range(rows.shape[0]):
        f = _smooth_force(y, n, rows, par, m)
        for i in range(ny):
            out[i] -= cols[i, m] * f


@njit(cache=True)
def _step(t, y, f0, h, A, c, Bc, Bs, freqs, sm, TA, TB, TC, K, ynew, fnew, tmp):
    """One DOP853 step of length ``h``: ``ynew``, ``fnew = f(t + h, ynew)``, stages in ``K``."""
    ny = y.shape[0]
    ns = TB.shape[0]
    for i in range(ny):
        K[0, i] = f0[i]
    for s in range(1, ns):
        for i in range(ny):
            acc = 0.0
            for r in range(s):
                acc += TA[s, r] * K[r, i]
            tmp[i] = y[i] + h * acc
        _rhs(t + TC[s] * h, tmp, A, c, Bc, Bs, freqs, sm, K[s])
    for i in range(ny):
        acc = 0.0
        for r in range(ns):
            acc += TB[r] * K[r, i]
        ynew[i] = y[i] + h * acc
    _rhs(t + h, ynew, A, c, Bc, Bs, freqs, sm, fnew)
    for i in range(ny):
        K[ns, i] = fnew[i]


@njit(cache=True)
def _error_norm(K, h, y, ynew, rtol, atol, E3, E5):
    """scipy's DOP853 error norm."""
    ny = y.shape[0]
    e5 = 0.0
    e3 = 0.0
    for i in range(ny):
        sc = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
        a5 = 0.0
        a3 = 0.0
        for r in range(K.shape[0]):
            a5 += E5[r] * K[r, i]
            a3 += E3[r] * K[r, i]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / np.sqrt((e5 + 0.01 * e3) * ny)


@njit(cache=True)
def _switch(y, mode, kind, dof, dof2, slider, pa, pb, n, g, direction):
    """Switching functions of ``mode`` (two slots per element) and their active directions
    (+1 rising, -1 falling, 0 unused)."""
    for e in range(kind.shape[0]):
        d, d2 = dof[e], dof2[e]
        direction[2 * e + 1] = 0.0
        g[2 * e + 1] = 0.0
        if kind[e] == 0:                      # gap
            g[2 * e] = _rel(y, 0, d, d2) - pa[e]
            direction[2 * e] = -1.0 if mode[e] != 0 else 1.0
        elif kind[e] == 1 and mode[e] == 0:   # slider stuck: the spring force reaches +F_s or -F_s
            f = pa[e] * (_rel(y, 0, d, d2) - y[slider[e]])
            g[2 * e], direction[2 * e] = f - pb[e], 1.0
            g[2 * e + 1], direction[2 * e + 1] = f + pb[e], -1.0
        elif kind[e] == 1:                    # slider slipping: the velocity reverses
            g[2 * e] = _rel(y, n, d, d2)
            direction[2 * e] = -1.0 if mode[e] > 0 else 1.0
        else:                                 # not a unit of SWITCHING (refused by _integrate)
            g[2 * e], direction[2 * e] = np.nan, 0.0


@njit(cache=True)
def _locate(s, glo, ghi, t, y, f, h, span, A, c, Bc, Bs, freqs, sm, TA, TB, TC, K, ytry, ftry, tmp,
            mode, kind, dof, dof2, slider, pa, pb, n, gt, dirs):
    """The fraction of the step ``h`` from ``(t, y)`` at which switching function ``s`` changes
    sign (from ``glo`` at 0 to ``ghi`` at 1): Illinois false position, each trial a full DOP853
    step of that length; returns the end of the final bracket past the switch, or the trial where
    the function is exactly 0 (returning the bracket's end there left the switch up to the whole
    bracket late: a slider then slipped with its force past ``F_s`` by ~1e-7 relative, noise that
    a finite difference of the flow, :mod:`hb.monodromy`, turned into O(1) errors)."""
    lo, hi = 0.0, 1.0
    side = 0
    for _ in range(60):
        th = (lo * ghi - hi * glo) / (ghi - glo)
        _step(t, y, f, th * h, A, c, Bc, Bs, freqs, sm, TA, TB, TC, K, ytry, ftry, tmp)
        _switch(ytry, mode, kind, dof, dof2, slider, pa, pb, n, gt, dirs)
        gm = gt[s]
        if gm == 0.0:
            return th
        if (gm < 0.0) == (glo < 0.0):
            lo, glo = th, gm
            if side == -1:
                ghi *= 0.5
            side = -1
        else:
            hi, ghi = th, gm
            if side == 1:
                glo *= 0.5
            side = 1
        if (hi - lo) * h <= 1e-15 * span:
            break
    return hi


@njit(cache=True)
def _integrate(t0, t1, y0, mode, y1, A0, c0, dA, dc, Bc, Bs, freqs, sm_cols, sm_int, sm_par, kind, dof, dof2,
               slider, pa, pb, n, scale, rtol, atol, blowup, max_step, TA, TB, TC, E3, E5):
    for e in range(kind.shape[0]):
        if kind[e] != 0 and kind[e] != 1:
            return UNKNOWN_LAW
    for m in range(sm_int.shape[0]):
        if sm_int[m, 0] < 0 or sm_int[m, 0] > 2:
            return UNKNOWN_LAW
    sm = (sm_cols, sm_int, sm_par, n)         # the smooth units, passed on as one
    ny = y0.shape[0]
    ns = TB.shape[0]
    ng = 2 * kind.shape[0]
    A = np.empty((ny, ny))
    c = np.empty(ny)
    _assemble(mode, A0, c0, dA, dc, A, c)
    K = np.empty((ns + 1, ny))
    y = np.empty(ny)
    _copy(y0, y)
    f = np.empty(ny)
    ynew = np.empty(ny)
    fnew = np.empty(ny)
    ytry = np.empty(ny)
    ftry = np.empty(ny)
    tmp = np.empty(ny)
    g0 = np.empty(ng)
    g1 = np.empty(ng)
    gt = np.empty(ng)
    dirs = np.empty(ng)
    _rhs(t0, y, A, c, Bc, Bs, freqs, sm, f)
    t = t0
    span = t1 - t0
    h = min(max_step, span)
    for _ in range(MAX_STEPS):
        if t >= t1:
            _copy(y, y1)
            return OK
        last = t + h >= t1 - 1e-12 * span       # land on t1 exactly, without a round-off sliver
        if last:
            h = t1 - t
        if h < 1e-14 * span:
            _copy(y, y1)
            return STEP_UNDERFLOW
        _step(t, y, f, h, A, c, Bc, Bs, freqs, sm, TA, TB, TC, K, ynew, fnew, tmp)
        err = _error_norm(K, h, y, ynew, rtol, atol, E3, E5)
        if not err <= 1.0:                    # rejected (or NaN): shorten and retry
            h *= max(0.2, 0.9 * err ** _EXPONENT) if np.isfinite(err) else 0.2
            continue
        # switches inside the step: the earliest crossing, located by re-stepping
        _switch(y, mode, kind, dof, dof2, slider, pa, pb, n, g0, dirs)
        _switch(ynew, mode, kind, dof, dof2, slider, pa, pb, n, g1, dirs)
        first, theta = -1, 2.0
        for s in range(ng):
            if (dirs[s] > 0.0 and g0[s] < 0.0 <= g1[s]) or (dirs[s] < 0.0 and g0[s] > 0.0 >= g1[s]):
                # the same function as one located already (the sliders of an Iwan joint share
                # the velocity while slipping): the same root
                seen = False
                for r in range(s):
                    if dirs[r] == dirs[s] and g0[r] == g0[s] and g1[r] == g1[s]:
                        seen = True
                        break
                if seen:
                    continue
                th = _locate(s, g0[s], g1[s], t, y, f, h, span, A, c, Bc, Bs, freqs, sm, TA, TB, TC,
                             K, ytry, ftry, tmp, mode, kind, dof, dof2, slider, pa, pb, n, gt, dirs)
                if th < theta:
                    first, theta = s, th
        if first >= 0:
            _step(t, y, f, theta * h, A, c, Bc, Bs, freqs, sm, TA, TB, TC, K, ynew, fnew, tmp)
            t += theta * h
            # every unit whose function crossed by the located point switches with the first:
            # the sliders of an Iwan joint share one function while slipping (the velocity)
            _switch(ynew, mode, kind, dof, dof2, slider, pa, pb, n, g1, dirs)
            for s in range(ng):
                if s == first or (dirs[s] > 0.0 and g0[s] < 0.0 <= g1[s]) or (dirs[s] < 0.0 and g0[s] > 0.0 >= g1[s]):
                    e = s // 2
                    if kind[e] == 0:
                        mode[e] = 1 - mode[e]
                    elif mode[e] == 0:        # kind 1, the only other (checked on entry)
                        sgn = 1 if s % 2 == 0 else -1
                        mode[e] = sgn if sgn * _rel(ynew, n, dof[e], dof2[e]) > 0.0 else 0  # a grazing slip stays stuck
                    else:
                        mode[e] = 0
            _assemble(mode, A0, c0, dA, dc, A, c)
            _copy(ynew, y)
            _rhs(t, y, A, c, Bc, Bs, freqs, sm, f)
        else:
            t = t1 if last else t + h
            _copy(ynew, y)
            _copy(fnew, f)
            h = min(max_step, h * min(10.0, 0.9 * err ** _EXPONENT) if err > 0.0 else 10.0 * h)
        for i in range(ny):
            if not abs(y[i]) <= blowup * scale[i]:
                _copy(y, y1)
                return DIVERGED
    _copy(y, y1)
    return TOO_MANY_STEPS
