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
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems.solution import PeriodicSolution

from .basis import HBBasis
from .hill import verdict
from .expflow import ExpFlow, steps_per_window
from .timecheck import ATOL_FRACTION, BLOWUP, DOP853_NAME, forced_flow, integrator_for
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

    def settings(self) -> dict:
        """The record's ``settings["monodromy"]`` (JSON-serializable)."""
        return dict(start_sample=self.start, windows=self.windows,
                    clearance=self.margin if np.isfinite(self.margin) else None,
                    neutral_sliders=list(self.dropped), model=self.model, method=self.method)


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
    N = sol.harmonics
    S = int(sol.settings["n_samples"])
    basis = HBBasis(system.n_dof, N, S, bool(sol.settings.get("odd_only", False)))
    q = basis.from_record(sol.x_cos, sol.x_sin)
    force = basis.from_record(sol.f_cos, sol.f_sin)
    model, Y, scale, what, _ = forced_flow(system, basis, q, force, float(sol.omega), band=BAND, error=False)
    return model, Y, scale, what


class _Flow:
    """hb's orbit in the time flow: the samples' modes and clearances, and window Jacobians."""

    def __init__(self, model, Y, scale, period: float, eps: float):
        self.model, self.Y, self.scale, self.period, self.eps = model, Y, scale, period, eps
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
        E, keep_a = embedding(m, self.modes[ja], fixed)
        _, keep_b = embedding(m, self.modes[jb], fixed)
        t0, t1 = a * self.period / S, b * self.period / S
        h = self.eps * self.scale[keep_a]
        J = np.empty((int(keep_b.sum()), E.shape[1]))
        fixed = list(fixed)
        still = True
        for c in range(E.shape[1]):
            ends = []
            for sgn in (1.0, -1.0):
                y1, outcome = m.integrate(t0, t1, self.Y[ja] + sgn * h[c] * E[:, c], self.scale, rtol=RTOL,
                                          atol=self.atol, blowup=BLOWUP, max_step=(t1 - t0) / STEPS_PER_WINDOW)
                if outcome != OK:
                    return None, np.inf, still
                still = still and bool(np.all(y1[fixed] == self.Y[ja][fixed]))
                ends.append(y1[keep_b])
            J[:, c] = (ends[0] - ends[1]) / (2.0 * h[c])
        growth = float(np.max(np.abs(J * self.scale[keep_a][None, :] / self.scale[keep_b][:, None]), initial=0.0))
        return J, growth, still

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
    if integrator_for(model, sol.harmonics, float(sol.omega)) != DOP853_NAME:
        tangent = _tangent(model, Y, scale, float(sol.omega), sol.harmonics, what)
        if tangent is not None:
            return tangent
    flow = _Flow(model, Y, scale, 2.0 * np.pi / float(sol.omega), eps)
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
    _, keep0 = embedding(model, flow.modes[j0], fixed)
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
    mu = np.linalg.eigvals(Phi) if Phi.size else np.zeros(0, dtype=complex)
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    margin = float(min(flow.clear[a % flow.S] for a in starts))
    return MonodromyResult(multipliers=mu, stable=verdict(mu), matrix=Phi, start=int(j0), windows=len(starts),
                           margin=margin, dropped=tuple(sorted(dropped)), model=what)


def _tangent(model, Y, scale, omega: float, harmonics: int, what: str) -> MonodromyResult | None:
    """The monodromy of a smooth model from sample 0 (shooting's ``tau = 0``): the derivative of
    :mod:`hb.expflow`'s map over one period (its steps as the time check's), no switches to
    straddle and no sliders; None (the differences of DOP853 then) when a step's collocation
    does not converge or the drive has no steady response."""
    steps = steps_per_window(harmonics, 1)
    try:
        _, outcome, phi = ExpFlow(model, 2.0 * np.pi / (omega * steps)).run([0.0], Y[:1], steps, scale, BLOWUP,
                                                                            tangent=True)
    except np.linalg.LinAlgError:             # no steady response to the drive
        return None
    if outcome != OK:
        return None
    Phi = phi[0]
    mu = np.linalg.eigvals(Phi)
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    return MonodromyResult(multipliers=mu, stable=verdict(mu), matrix=Phi, start=0, windows=1, margin=np.inf,
                           dropped=(), model=what, method=TANGENT)
