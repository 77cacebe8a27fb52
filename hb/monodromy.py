"""Stability of hb's orbits from the monodromy of hb's own time flow (issue 13, item 4): the
Floquet multipliers where Hill's method (:mod:`hb.hill`) is not defined (hysteretic elements)
or too large, independent of ``shooting``.

The flow is :mod:`hb.timeflow` (hb's pointwise laws, the flow of its time check), driven by the
force harmonics of hb's record, on the structure or, for a large linear part, its Craig-Bampton
model (:func:`hb.timecheck.check_model`, the fixed-interface modes below ``BAND`` times the
highest harmonic frequency).

**The physical state.** The flow's state ``y = [x, v, w]`` holds the slider positions ``w``.
A stuck slider's ``w`` is a coordinate of its own; a slipping slider's ``w = r -+ F_s / k``
follows its element's displacement ``r`` (a state off that manifold is not admissible). At a
state of hb's orbit in mode ``m`` the coordinates ``z`` are ``x``, ``v`` and the stuck sliders'
``w``, embedded by ``dy = E_m dz`` (a slipping ``w``'s row repeats ``r``'s, :func:`embedding`)
and read back by dropping the slipping sliders' rows: shooting's choice of unknowns
(``StructureModel.free_mask``), made here from hb's own state.

**The map.** ``Phi = dz(T) / dz(0)`` by central differences (step ``EPS`` of each coordinate's
scale, integrated at ``RTOL``) of one period of the flow started on hb's state at a sample
``j0``. The differences must not straddle a kink of the map, so ``j0`` is clear of every switch
(a gap at its clearance, a stuck slider at its slip force, a slipping one at its velocity
reversal) by ``MARGIN`` scales; among the clear samples, one with the fewest coordinates (the
most sliders slipping), the nearest to sample 0 (shooting's ``tau = 0``) among those. One period
from hb's state follows a trajectory of the flow, which a dissipative orbit attracts: on the
Jenkins curve the multipliers are then closer to shooting's than a product of window Jacobians
restarted on hb's orbit (X1 = 0.36 m, N_h = 15: the smaller multiplier 0.07490 in one window,
0.0546 in 64, shooting 0.07482; restarted, the sliders' event times follow hb's truncated
states). Where the flow grows a perturbation by more than ``GROWTH`` within a window (the
softening Duffing near its separatrix: ~1e4 in one period, beyond the differences' linear
range), the window is split at a clear sample near its middle, down to single samples.

**Neutral and erased sliders.** A slider that never slips over the period carries an exact
multiplier 1 (its ``w`` shifts the whole stuck orbit: the neutral mean-offset family); it is
left out, as shooting leaves it out: a slider hb's march never moves is no coordinate when every
run of the flow leaves it in place too (else the map is redone with it), and a stuck slider
whose row of ``Phi`` is its unit row (to ``NEUTRAL``) is dropped. A slider stuck at ``j0`` that
slips within the period carries a multiplier 0 (the slip erases its ``w``); the non-zero
multipliers do not depend on ``j0`` (``AB`` and ``BA`` share them), so records may differ from
shooting's (taken at ``tau = 0``) by such zeros only.

The multipliers are the eigenvalues of ``Phi``, sorted by decreasing modulus; the verdict is the
rule of :func:`hb.hill.verdict` (shooting's: every ``|mu| <= 1 + STABLE_TOL``).

**EC and EPMC orbits.** An EC orbit's flow is the closed loop of :mod:`hb.closedloop` (structure,
stinger deflection, coil charge; the charge's exact multiplier 1 left out, as shooting's state has
no charge), with a scale per coordinate (:func:`_loop_model`). An EPMC orbit's flow is the
autonomous one with damping ``C - xi M`` (:class:`hb.epmc.Autonomous`); its time shift's exact
multiplier 1 is deflated (:func:`deflated`), and it is stable when every ``|mu| <= 1 +
AUTONOMOUS_TOL``. Measured against shooting (tests/unit/test_hb_loop_stability.py): EC
multipliers above 1e-3 equal to 1e-6; EPMC on duffing2dof to 1e-6, on Jenkins to hb's
truncation (0.01 m, N_h = 15: 0.36507 against 0.36471; N_h = 63: 1.4e-5 apart).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems.solution import PeriodicSolution

from systems.shaker import ShakerParams

from .basis import HBBasis
from .closedloop import ClosedLoop
from .epmc import Autonomous
from .hill import verdict
from .expflow import ExpFlow, steps_per_window
from .timecheck import (ATOL_FRACTION, BLOWUP, DOP853_NAME, check_model, fastest_mode, forced_flow,
                        integrator_for, sampled_states)
from .timeflow import OK, TimeModel

# The Craig-Bampton model of a large linear part keeps the fixed-interface modes below BAND x the
# highest harmonic frequency (the time check keeps 20x): beam_cubic at X1 = 5 mm, N_h = 15, 14
# modes instead of 26, 1.0 s instead of 11 s, the multipliers within 3e-4 of the 26-mode model's
BAND = 5.0
# Central-difference step relative to each coordinate's scale (peak displacement, velocity); the
# differences' integration noise is ~ RTOL / EPS, their truncation ~ EPS^2
EPS = 1e-5
RTOL = 1e-12
# A start sample is clear of the switches when it is this far from them (in scales)
MARGIN = 1e-2
# A window whose Jacobian (scaled) has an entry beyond this is split
GROWTH = 30.0
# A stuck slider whose row of the one-period Jacobian is its unit row to this never slipped
# (measured: round-off, ~1e-11; a slip makes the row's own entry 0)
NEUTRAL = 1e-8
# Steps per window at least (a contact closed for less than a step would go unseen)
STEPS_PER_WINDOW = 16
# How Phi was made (MonodromyResult.method): the module docstring's differences, or on a stiff
# smooth model (hb.timecheck.integrator_for) the exact derivative of hb.expflow's one-period map
DIFFERENCES = f"central differences of {DOP853_NAME}"
TANGENT = "the derivative of the exponential collocation's one-period map"
# The differences are not integrated when one period would take more than MAX_EXPLICIT_STEPS
# DOP853 steps (the fastest mode's rate times the period over DOP853_BOUND: DOP853 is stable for
# |h lambda| up to ~DOP853_BOUND on the real axis): 2 * coordinates runs of it. The EC closed loop of contact with the sandia_50lbf shaker
# needs ~1e4 (its fastest mode 9.4e3 1/s); a shaker with a 0.2 mg armature (its fastest mode at
# 4.4e7 1/s) 3.5e7, minutes per run
MAX_EXPLICIT_STEPS = 2e5
DOP853_BOUND = 6.0
# The largest step |h lambda_max| the differences' integrations take (inside DOP853_BOUND)
STIFF_STEP = 4.0
# An autonomous orbit's time-shift multiplier 1 (MonodromyResult.time_shift)
DEFLATED = "deflated: the multipliers of the Poincare map (hb.monodromy.deflated)"
# An autonomous orbit is stable when every |mu| <= 1 + AUTONOMOUS_TOL. The conservative EPMC
# orbits (SDOF, viscous damping: xi = c / m exactly) have the family's exact multiplier 1; along
# hb's truncated orbit the deflated differences give it to 1.8e-8 at Duffing X1 = 1 m, 7.4e-7 at
# 1.3 m (the top of the preset range; contact within 7.7e-8 over its range), 2.2e-6 at 1.4 m;
# near the separatrix the truncation shows (1.5 m: 1 + 2.9e-4 at N_h = 15), the start state's
# error amplified by the map (|Phi| ~ 474 there)
AUTONOMOUS_TOL = 1e-4


@dataclass(frozen=True)
class MonodromyResult:
    """``multipliers`` sorted by decreasing modulus; ``stable``; ``matrix`` the one-period
    Jacobian in the physical coordinates at sample ``start``; ``windows`` how many windows the
    period took; ``margin`` the smallest clearance of a window start (scales); ``dropped`` the
    sliders (indices among the flow's) that never slip, their multiplier 1 left out; ``model``
    what was integrated."""

    multipliers: np.ndarray
    stable: bool
    matrix: np.ndarray
    start: int
    windows: int
    margin: float
    dropped: tuple
    model: str
    method: str = DIFFERENCES
    time_shift: str | None = None

    def settings(self) -> dict:
        """The record's ``settings["monodromy"]`` (JSON-serializable)."""
        out = dict(start_sample=self.start, windows=self.windows,
                   clearance=self.margin if np.isfinite(self.margin) else None,
                   neutral_sliders=list(self.dropped), model=self.model, method=self.method)
        if self.time_shift is not None:
            out["time_shift"] = self.time_shift
        return out


def _directions(model: TimeModel):
    """``(unit, b, slider state index)`` per switching unit (``r = b . x``)."""
    return [(u, model._direction(e), int(model.slider[k])) for k, (e, u) in enumerate(model.switching)]


def clearance(model: TimeModel, Y, scale, modes) -> np.ndarray:
    """Scaled distance of each state ``Y[j]`` in ``modes[j]`` to its units' switches (inf: no
    switching unit): a gap's ``|r - x_g| / X``; a stuck slider's ``(F_s - |f|) / (k X)``, a
    slipping one's ``|r'| / V``."""
    n = model.n
    X, V = scale[0], scale[n]
    out = np.full(Y.shape[0], np.inf)
    for k, (u, b, s) in enumerate(_directions(model)):
        r, dr = Y[:, :n] @ b, Y[:, n:2 * n] @ b
        if u[0] == "gap":
            d = np.abs(r - u[2]) / X
        else:
            d = np.where(modes[:, k] == 0, (u[2] - np.abs(u[1] * (r - Y[:, s]))) / (u[1] * X), np.abs(dr) / V)
        out = np.minimum(out, d)
    return out


def embedding(model: TimeModel, mode, fixed=()) -> tuple[np.ndarray, np.ndarray]:
    """``(E, keep)``: ``dy = E dz`` and the mask of the state rows that are coordinates ``z`` in
    ``mode`` (module docstring); the sliders at the state indices ``fixed`` (stuck: never
    slipping) are no coordinates."""
    n = model.n
    keep = np.ones(model.n_y, dtype=bool)
    slaved = [(s, b) for (u, b, s), m in zip(_directions(model), mode) if u[0] == "slider" and m != 0]
    for s, _ in slaved:
        keep[s] = False
    keep[list(fixed)] = False
    E = np.eye(model.n_y)[:, keep]
    for s, b in slaved:
        E[s] = b @ E[:n]
    return E, keep


def _model(system, sol: PeriodicSolution):
    """hb's time model of ``sol``, its states at the samples, their scales and the model's
    description."""
    basis = _record_basis(system.n_dof, sol)
    q = basis.from_record(sol.x_cos, sol.x_sin)
    force = basis.from_record(sol.f_cos, sol.f_sin)
    model, Y, scale, what, _ = forced_flow(system, basis, q, force, float(sol.omega), band=BAND, error=False)
    return model, Y, scale, what


class _Flow:
    """hb's orbit in the time flow: the samples' modes and clearances, and window Jacobians."""

    def __init__(self, model, Y, scale, period: float, eps: float, ignored=(), rate: float = 0.0):
        self.model, self.Y, self.scale, self.period, self.eps = model, Y, scale, period, eps
        self.ignored = tuple(ignored)
        # steps kept inside DOP853's stability region at the fastest rate ``rate`` (1/s;
        # STIFF_STEP): where a stiff mode sets the step, error control at its edge rejects most
        # steps (the EC closed loop of contact at X1 = 0.5 m: one period in 2.2 s, 0.09 s with the
        # bound, the same end state to 3e-14)
        self.stiff_step = STIFF_STEP / rate if rate > 0.0 else np.inf
        self.S = Y.shape[0]
        self.modes = model.modes_at(Y)
        self.clear = clearance(model, Y, scale, self.modes)
        self.atol = ATOL_FRACTION * RTOL * scale

    def near(self, j: int, lo: int, hi: int) -> int:
        """The clear sample nearest ``j`` strictly inside ``(lo, hi)`` (indices unwrapped), else
        the clearest there."""
        best = None
        for d in range(hi - lo):
            for c in ((j,) if d == 0 else (j + d, j - d)):
                if lo < c < hi:
                    if self.clear[c % self.S] >= MARGIN:
                        return c
                    if best is None or self.clear[c % self.S] > self.clear[best % self.S]:
                        best = c
        return j if best is None else best

    def start(self, fixed) -> int:
        """The clear sample with the fewest coordinates, the nearest to sample 0 among them
        (module docstring); else the clearest."""
        clear = np.flatnonzero(self.clear >= MARGIN)
        if clear.size == 0:
            return int(np.argmax(self.clear))
        free = [k for k, (u, _, s) in enumerate(_directions(self.model)) if u[0] == "slider" and s not in fixed]
        count = np.sum(self.modes[np.ix_(clear, free)] == 0, axis=1)    # the stuck sliders'
        best = clear[count == count.min()]
        return int(best[np.argmin(np.minimum(best, self.S - best))])

    def jacobian(self, a: int, b: int, fixed):
        """``(J, growth, still)``: the Jacobian of the flow from sample ``a`` to sample ``b``
        (unwrapped, ``b > a``) in the coordinates of their modes, its largest scaled entry, and
        whether every run left the ``fixed`` sliders where they were; ``J`` None when a run
        fails."""
        m, S = self.model, self.S
        ja, jb = a % S, b % S
        E, keep_a = embedding(m, self.modes[ja], tuple(fixed) + self.ignored)
        _, keep_b = embedding(m, self.modes[jb], tuple(fixed) + self.ignored)
        t0, t1 = a * self.period / S, b * self.period / S
        h = self.eps * self.scale[keep_a]
        J = np.empty((int(keep_b.sum()), E.shape[1]))
        fixed = list(fixed)
        still = True
        for c in range(E.shape[1]):
            ends = []
            for sgn in (1.0, -1.0):
                y1, outcome = m.integrate(t0, t1, self.Y[ja] + sgn * h[c] * E[:, c], self.scale, rtol=RTOL,
                                          atol=self.atol, blowup=BLOWUP, max_step=self.max_step(t0, t1))
                if outcome != OK:
                    return None, np.inf, still
                still = still and bool(np.all(y1[fixed] == self.Y[ja][fixed]))
                ends.append(y1[keep_b])
            J[:, c] = (ends[0] - ends[1]) / (2.0 * h[c])
        growth = float(np.max(np.abs(J * self.scale[keep_a][None, :] / self.scale[keep_b][:, None]), initial=0.0))
        return J, growth, still

    def max_step(self, t0: float, t1: float) -> float:
        return min((t1 - t0) / STEPS_PER_WINDOW, self.stiff_step)

    def ends(self, j0: int, last: int, rows):
        """The flow's directions (its ``rows``) at hb's state at sample ``j0`` and where the
        window from sample ``last`` to ``j0 + S`` ends (the product's last window)."""
        m, S = self.model, self.S
        t0, t1 = last * self.period / S, (j0 + S) * self.period / S
        y1, _ = m.integrate(t0, t1, self.Y[last % S], self.scale, rtol=RTOL, atol=self.atol, blowup=BLOWUP,
                            max_step=self.max_step(t0, t1))
        return m.rhs(j0 * self.period / S, self.Y[j0])[rows], m.rhs(t1, y1)[rows]

    def product(self, j0: int, fixed):
        """``(Phi, windows, still)`` over the period from ``j0``, windows split where the flow
        grows a perturbation beyond ``GROWTH``; Phi None when a run fails."""
        pending, done, still = [(j0, j0 + self.S)], [], True
        while pending:
            a, b = pending.pop()
            J, growth, ok = self.jacobian(a, b, fixed)
            if (J is None or growth > GROWTH) and b - a >= 2:
                c = self.near((a + b) // 2, a, b)
                pending += [(c, b), (a, c)]          # (a, c) on top: the windows in order
                continue
            if J is None:
                return None, len(done), still
            still = still and ok
            done.append((a, J))
        Phi = done[0][1]
        for _, J in done[1:]:
            Phi = J @ Phi
        return Phi, [a for a, _ in done], still


def monodromy(system, sol: PeriodicSolution, *, eps: float = EPS) -> MonodromyResult | None:
    """Floquet multipliers of hb's forced orbit ``sol`` of ``system`` (module docstring); None
    when an integration of the flow fails."""
    model, Y, scale, what = _model(system, sol)
    return _floquet(model, Y, scale, float(sol.omega), sol.harmonics, what, eps=eps)


def monodromy_ec(system, sol: PeriodicSolution, *, eps: float = EPS) -> MonodromyResult | None:
    """Floquet multipliers of hb's EC orbit ``sol``: the monodromy of the closed loop of
    :mod:`hb.closedloop` (structure, stinger, armature, coil), the coil's charge left out (its
    exact multiplier 1); None when an integration fails."""
    model, Y, scale, what, charge = _loop_model(system, sol)
    return _floquet(model, Y, scale, float(sol.omega), sol.harmonics, what, eps=eps,
                    ignored=() if charge is None else (charge,))


def monodromy_epmc(system, sol: PeriodicSolution, *, eps: float = EPS) -> MonodromyResult | None:
    """Floquet multipliers of hb's EPMC orbit ``sol``: the monodromy of its autonomous flow
    (damping ``C - xi M``, no force; :class:`hb.epmc.Autonomous`), the time shift's multiplier 1
    deflated (:func:`deflated`); None when an integration fails."""
    basis = _record_basis(system.n_dof, sol)
    q = basis.from_record(sol.x_cos, sol.x_sin)
    flow = Autonomous.of(system, float(sol.settings["xi"]))
    model, Y, scale, what, _ = forced_flow(flow, basis, q, np.zeros_like(q), float(sol.omega), band=BAND,
                                           error=False)
    return _floquet(model, Y, scale, float(sol.omega), sol.harmonics, what, eps=eps, autonomous=True)


def deflated(Phi, scale, start, end) -> np.ndarray:
    """The Jacobian of the Poincare map of an autonomous orbit from its monodromy ``Phi``
    (coordinates of scales ``scale``) and the flow directions ``start`` and ``end`` at the ends of
    the integrated period: the return map to the section through the start normal to ``start``,
    ``(I - end start^T / (start^T end)) Phi`` on that section (scaled coordinates). Its
    eigenvalues are the multipliers without the time shift's exact 1.

    Why not the eigenvalues of ``Phi`` without the one nearest 1: on a conservative orbit (an
    EPMC with ``xi`` balancing a viscous damping exactly) the amplitude family makes 1 a Jordan
    block of size 2, whose perturbed eigenvalues split as ``1 +- sqrt(noise)``. Why the flow at
    both ends rather than an eigenvector of ``Phi``: hb's truncated orbit is not exactly periodic
    in the flow, so one period from it does not close; the return map projects along the flow
    where the trajectory ends (for a conservative 2-DOF flow it is exactly 1 however far the
    start is from the orbit; Duffing X1 = 1.3 m, N_h = 15: 1 + 2.3e-6 by ``Phi``'s null vector)."""
    D = np.asarray(scale, dtype=float)
    P = Phi * D[None, :] / D[:, None]            # D^-1 Phi D
    a, b = np.asarray(start) / D, np.asarray(end) / D
    P = P - np.outer(b, a @ P) / (a @ b)
    k = P.shape[0]
    Q = np.linalg.qr(np.column_stack([a, np.eye(k)]))[0]
    Q2 = Q[:, 1:k]
    return Q2.T @ P @ Q2


def _record_basis(n_dof: int, sol: PeriodicSolution) -> HBBasis:
    return HBBasis(n_dof, sol.harmonics, int(sol.settings["n_samples"]), bool(sol.settings.get("odd_only", False)))


def _loop_model(system, sol: PeriodicSolution):
    """``(model, Y, scale, description, charge)``: the closed loop of EC orbit ``sol`` in hb's
    time flow (on the structure's Craig-Bampton model when :func:`hb.timecheck.check_model`
    reduces it), hb's states at the samples, a scale per coordinate, and the charge's state
    index (None without inductance).

    The stinger deflection's scales are those of the stinger mode under the armature's largest
    force term ``F`` (the coil's ``G i`` and the suspension's ``k_s1 x_a``, 1156 N each for
    contact at X1 = 0.5 m, against a stinger force of 0.025 N): ``F / k_s2`` and
    ``F / sqrt(k_s2 m_a)``, not the orbit's own ``u`` (6e-9 m there). A perturbation of the
    structure by ``EPS`` of its scale rings the stinger mode at ~1e3 times the orbit's ``u'``,
    which the orbit's scale would take for a blow-up (and for growth to split windows at); and
    ``u''`` is the small difference of those forces, whose round-off (~``eps F / k_s2`` in
    ``u``, 6e-20 m) DOP853's error estimate cannot go below: at ``1e-14`` of the orbit's ``u``
    its steps shrink without end (2e6 steps for 1/16 of the period). At ``F / k_s2`` one period
    takes 0.17 s."""
    omega = float(sol.omega)
    basis = _record_basis(system.n_dof, sol)
    q = basis.from_record(sol.x_cos, sol.x_sin)
    red, structure, what, _ = check_model(system, basis, q, omega, band=BAND, error=False)
    xs = q if red is None else red.project(q)
    loop = ClosedLoop.of(structure, ShakerParams(**sol.settings["shaker"]))
    n = structure.n_dof
    signal = {k: basis.from_record(c[:, None], s[:, None])[:, 0] for k, (c, s) in sol.signals.items()}
    cols = [xs, (signal["armature"] - q[:, system.drive_dof])[:, None]]
    if loop.charge is not None:         # q: the integral of the current, mean 0 (least squares)
        cols.append(np.linalg.lstsq(omega * basis.derivative_matrix(), signal["current"], rcond=None)[0][:, None])
    lb = HBBasis(loop.n_dof, basis.harmonics, basis.n_samples, basis.odd_only)
    vq, orders = signal["voltage"], basis.orders
    vc = np.array([vq[basis.cos_index(int(k))] for k in orders])
    vs = np.array([vq[basis.sin_index(int(k))] for k in orders])
    keep = (vc != 0.0) | (vs != 0.0)
    model = TimeModel(loop, omega, orders[keep], vc[keep], vs[keep], drive=loop.drive)
    Y, scale = sampled_states(model, lb, np.hstack(cols), omega)
    m, s = loop.n_dof, loop.shaker
    peak = np.max(np.abs(Y), axis=0)
    x, v = np.max(peak[:n]), np.max(peak[m:m + n])
    scale[:n], scale[m:m + n], scale[2 * m:] = x, v, x        # the structure's (and sliders')
    force = np.abs(loop.K[n]) @ peak[:m] + np.abs(loop.C[n]) @ peak[m:2 * m]
    scale[n], scale[m + n] = force / s.k_s2, force / np.sqrt(s.k_s2 * s.m_a)
    for k in range(n + 1, m):                                  # the charge and current: their own
        scale[k], scale[m + k] = peak[k], peak[m + k]
    scale = np.where(scale > 0.0, scale, 1.0)
    what = f"{what} closed by the shaker (stinger deflection{', coil charge' if loop.charge is not None else ''})"
    return model, Y, scale, what, (None if loop.charge is None else int(loop.charge))


def _floquet(model, Y, scale, omega: float, harmonics: int, what: str, *, eps: float = EPS, ignored=(),
             autonomous: bool = False) -> MonodromyResult | None:
    """The multipliers of hb's orbit ``Y`` in ``model``: the tangent of :mod:`hb.expflow` on a
    stiff smooth model, else the central differences of the module docstring; the state indices
    ``ignored`` (neutral coordinates) are no coordinates; ``autonomous``: the time shift deflated."""
    if integrator_for(model, harmonics, omega) != DOP853_NAME:
        tangent = _tangent(model, Y, scale, omega, harmonics, what, ignored, autonomous)
        if tangent is not None:
            return tangent
    rate = fastest_rate(model)
    if rate * 2.0 * np.pi / omega / DOP853_BOUND > MAX_EXPLICIT_STEPS:    # steps a period takes at least
        return None
    ignored = tuple(int(i) for i in ignored)
    flow = _Flow(model, Y, scale, 2.0 * np.pi / omega, eps, ignored, rate)
    # sliders hb's march never moves: no coordinates, if the flow keeps them stuck too
    fixed = [s for u, _, s in _directions(model) if u[0] == "slider" and np.ptp(Y[:, s]) == 0.0
             and not np.any(flow.modes[:, model.slider.tolist().index(s)])]
    j0 = flow.start(fixed)
    Phi, starts, still = flow.product(j0, fixed)
    if Phi is not None and fixed and not still:
        fixed = []
        j0 = flow.start(fixed)
        Phi, starts, still = flow.product(j0, fixed)
    if Phi is None:
        return None
    _, keep0 = embedding(model, flow.modes[j0], tuple(fixed) + ignored)
    rows = np.flatnonzero(keep0)
    dropped = [s - model.i_w for s in fixed]
    # a slider the march moved but the flow kept stuck: its row of Phi is its unit row
    cut = []
    for u, _, s in _directions(model):
        if u[0] == "slider" and keep0[s]:
            c = int(np.flatnonzero(rows == s)[0])
            unit = np.zeros(Phi.shape[1])
            unit[c] = 1.0
            if np.max(np.abs(Phi[c] - unit)) <= NEUTRAL:
                dropped.append(s - model.i_w)
                cut.append(c)
    keep = np.setdiff1d(np.arange(Phi.shape[0]), cut)
    Phi = Phi[np.ix_(keep, keep)]
    ends = flow.ends(j0, starts[-1], rows[keep]) if autonomous else None
    mu = _eigenvalues(Phi, scale[rows[keep]], ends)
    margin = float(min(flow.clear[a % flow.S] for a in starts))
    return MonodromyResult(multipliers=mu, stable=_verdict(mu, autonomous), matrix=Phi, start=int(j0), windows=len(starts),
                           margin=margin, dropped=tuple(sorted(dropped)), model=what,
                           time_shift=DEFLATED if autonomous else None)


def fastest_rate(model) -> float:
    """The largest ``|lambda|`` (1/s) of ``model``'s linear modes, every switching unit off and
    every one on."""
    n = model.n
    return max(fastest_mode(np.ascontiguousarray(A[:2 * n, :2 * n]))
               for A in (model.A0, model.A0 + model.dA.sum(axis=0)))


def _verdict(mu, autonomous: bool) -> bool:
    return verdict(mu, AUTONOMOUS_TOL) if autonomous else verdict(mu)


def _eigenvalues(Phi, scale, ends=None) -> np.ndarray:
    """The multipliers of ``Phi`` sorted by decreasing modulus; with the flow directions
    ``ends = (start, end)`` of an autonomous orbit, of its :func:`deflated` map."""
    A = deflated(Phi, scale, *ends) if ends is not None and Phi.size else Phi
    mu = np.linalg.eigvals(A) if A.size else np.zeros(0, dtype=complex)
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def _tangent(model, Y, scale, omega: float, harmonics: int, what: str, ignored=(),
             autonomous: bool = False) -> MonodromyResult | None:
    """The monodromy of a smooth model from sample 0 (shooting's ``tau = 0``): the derivative of
    :mod:`hb.expflow`'s map over one period (its steps as the time check's), no switches to
    straddle and no sliders, the ``ignored`` state indices left out; None (the differences of
    DOP853 then) when a step's collocation does not converge or the drive has no steady
    response."""
    steps = steps_per_window(harmonics, 1)
    try:
        y1, outcome, phi = ExpFlow(model, 2.0 * np.pi / (omega * steps)).run([0.0], Y[:1], steps, scale, BLOWUP,
                                                                             tangent=True)
    except np.linalg.LinAlgError:             # no steady response to the drive
        return None
    if outcome != OK:
        return None
    keep = np.setdiff1d(np.arange(model.n_y), np.asarray(ignored, dtype=int))
    Phi = phi[0][np.ix_(keep, keep)]
    ends = (model.rhs(0.0, Y[0])[keep], model.rhs(2.0 * np.pi / omega, y1[0])[keep]) if autonomous else None
    mu = _eigenvalues(Phi, scale[keep], ends)
    return MonodromyResult(multipliers=mu, stable=_verdict(mu, autonomous), matrix=Phi, start=0, windows=1, margin=np.inf,
                           dropped=(), model=what, method=TANGENT, time_shift=DEFLATED if autonomous else None)
