"""A-posteriori check of a harmonic-balance orbit against the equations of motion (issue 11).

A converged balance has zero residual by construction, so the residual cannot tell an orbit of the
equations of motion from an artifact of the truncation (the softening Duffing oscillator at
X1 = 1.65 m: Newton from the first-order guess converges to "omega = 0.045 rad/s, zeta = 12",
whose spectrum does not decay and which changes with every N_h). Three numbers from outside the
Newton solve decide:

``sample_check``
    the scaled residual of the same unknowns with twice the AFT samples (the sampling of the
    non-smooth laws has converged when it is small);

``time_defect``
    one period of time integration of the equations of motion (:mod:`hb.timeflow`: hb's own
    pointwise force laws, not the AFT of :mod:`hb.laws`), driven by the force harmonics of
    hb's record (in the EC scenario the stinger force, see below). The period is split into ``K``
    equal windows (``K`` the largest power of two up to ``WINDOWS`` dividing the sample count);
    each starts on hb's state at its first sample (displacements, velocities and the slider
    position hb's own march gives there) and ends at the next window's first sample, where it is
    compared with hb's state::

        time_defect = max_k max_i |y_i(t_k+1) - y_hb,i(t_k+1)| / scale_i

    (displacements and sliders scaled by the peak displacement of hb's orbit, velocities by the
    peak velocity). The first window starts at t = 0 from hb's state there. Splitting the period
    is what makes the number a property of the orbit rather than of the flow's sensitivity:
    unsplit, the one-period map multiplies hb's state error by up to 1e3 .. 1e4 near the Duffing
    separatrix, on orbits that are real and resolved (X1 = 1.6 m, N_h = 15: state error 1.3e-5
    against N_h = 127, unsplit defect 1.6e-2, 16 windows 1.1e-5). A periodic chain of windows
    with small defects is shadowed by a periodic orbit of the equations within a few defects (the
    multiple-shooting argument), away from bifurcations.

    EC: the structure is driven by hb's stinger-force harmonics. The shaker is linear and its
    balance per harmonic is exact, so a truncation artifact lives in the structure; integrating
    the shaker along (driven by the voltage) was measured to give the same structural defects,
    but its stiff modes (-9.4e3, -1.5e3 +- 4.9e3i 1/s for the default shaker, 4e6 rad/s in the
    soft-shaker limit) cost 0.1 .. 0.3 s per point explicitly and did not finish implicitly;

``truncation_estimate``
    hb's own error estimate, the first step of refining N_h: the displacement harmonics above
    N_h that the nonlinear force of hb's orbit drives, ``dX_n = D(n w)^-1 F_n`` with
    ``D = K - (n w)^2 M + i n w C`` (the structure the check integrates), summed into a bound of
    their scaled sup norm in displacement and velocity,
    ``max(sum |dX_n| / scale_x, sum n w |dX_n| / scale_v)``.

Large linear parts (:func:`check_model`): an explicit step on a finite-element model is set by
its highest mode (a 40-element beam: 4e6 rad/s, 30-45 s per point). When the structure has
fixed-interface modes above ``CHECK_BAND`` times its highest harmonic frequency, the windows
integrate its Craig-Bampton model (:mod:`systems.reduction`, the modes below that band kept)
from hb's orbit projected onto it. The model's own error, ``model_error``, is computed exactly
per harmonic: the reduced model's response to the forces of hb's orbit, ``D_r(n w)^-1 T^T
D(n w) psi_n``, against the projection of ``psi_n`` (scaled and summed as the estimate below).
It is added to the floor, with ``MODEL_MARGIN`` of itself to spare, and recorded, so the check is
as sharp as the model is exact.

Stiff smooth models (:func:`integrator_for`): the model of a large linear part is still stiff
(the 40-element beam's keeps modes up to 9.7e4 rad/s), so without switching elements its windows
are integrated by exponential collocation (:mod:`hb.expflow`: the linear part exact, the elements'
forces through 8 Gauss nodes per step), which agrees with DOP853 to ~2e-12 per window and costs
3 .. 6 ms per check instead of 23 .. 78 ms; ``TimeCheck.integrator`` records which.

The rule (:func:`verdict`): a point is not CONVERGED when omega is not a positive finite
frequency, when ``sample_check > SAMPLE_LIMIT``, when the integration diverges, or when
``time_defect > min(MARGIN * truncation_estimate + floor, CEILING)``, ``floor = FLOOR +
N_h * step_tol + (1 + MODEL_MARGIN) model_error``.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import gcd

import numpy as np

from systems.errors import InputError
from systems.memo import by_content
from systems.oscillators import System
from systems.reduction import craig_bampton
from systems.solution import Status

from . import expflow
from .expflow import ExpFlow
from .laws import element_force, slider_positions
from .timeflow import DIVERGED, OK, TimeModel

# DOP853 tolerances: rtol, and atol = ATOL_FRACTION * rtol * scale per component. Measured at
# these: 5e-16 .. 3e-14 on orbits hb resolves to round-off (linear, stuck, below the gap), and
# 4e-14 .. 2e-12 against closed forms with switches (tests/unit/test_hb_timecheck.py).
RTOL = 1e-10
ATOL_FRACTION = 1e-2
# Windows per period (at most; a power of two dividing the AFT sample count).
WINDOWS = 16
# A defect above MARGIN * estimate + floor is not a truncation error. Measured on resolved orbits
# of the paper's systems (N_h = 1 .. 15, baseline, MPPR and EC; docs/theory.md): defect / estimate
# = 0.2 .. 1.6, up to 6 where the Duffing branch loses resolution at N_h = 15 (X1 = 1.77 m). The
# artifacts diverge or have omega <= 0.
MARGIN = 100.0
# ... but never above CEILING: a window that departs from hb's orbit by half its size integrates a
# different motion, whatever the truncation (largest defect measured on a resolved orbit: 0.31,
# the first-order balance N_h = 1 of Duffing at X1 = 1.3 m; the Duffing branch past X1 = 1.78 m,
# where the N_h = 15 balance no longer resolves the near-separatrix orbits: 1 .. 3).
CEILING = 0.5
# floor = FLOOR + N_h * step_tol: the integrator (above, with a factor 5e3 to spare) plus what
# Newton's step tolerance may leave in N_h harmonics, velocity-weighted.
FLOOR = 1e-8
# The model error is that of the reduced model's steady linear response to hb's forces; the
# windows integrate the reduced model with the elements' forces, so their defect differs from it
# by more than the floor: beam_cubic EPMC, defect - model_error from -7.4e-6 (3 mm, model error
# 1.16e-4) to +1.6e-7 (0.774 mm, model error 3.0e-5, where the continuation stopped as "not an
# orbit" at a defect 3.5e-9 over the limit). The floor takes this fraction of it to spare.
MODEL_MARGIN = 0.1
# Residual at twice the AFT samples above which the sampling has not converged: measured at
# most 1.4e-4 (contact, N_h = 1) and 3e-8 .. 5e-6 at N_h = 15; round-off for the cubic law.
SAMPLE_LIMIT = 1e-3
# A component beyond this many scales is a divergence (the softening cubic escapes in finite time).
BLOWUP = 1e3
# Fixed-interface modes above CHECK_BAND x the highest harmonic frequency are left out of the
# model the check integrates (module docstring). The 20-element beam_cubic at X1 = 2 mm, N_h = 15:
# 13 of 39 modes kept, model error 1.40e-5 against a defect of 1.39e-5 (the whole structure's
# defect: 4.9e-8, in 1.3 s instead of 0.1 s); with the band 10 / 40: 2.17e-4 / 2.76e-6 against
# 2.18e-4 / 2.73e-6. Only structures with at least REDUCE_MIN DOFs without elements, drive or
# response are reduced.
CHECK_BAND = 20.0
REDUCE_MIN = 4
# The integrators of the windows (TimeCheck.integrator); the exponential one on a smooth model
# whose fastest mode is above STIFF x its highest harmonic frequency (hb.expflow: measured on the
# 40-element beam's Craig-Bampton models at X1 = 2 mm, N_h = 15 and 31, within 2.1e-12 of DOP853
# at rtol 1e-13 per window and state; 3 .. 6 ms per check instead of 23 .. 77 ms)
DOP853_NAME = "DOP853"
EXP_NAME = (f"exponential collocation ({expflow.NODES} Gauss nodes, N_h omega h <= "
            f"{expflow.STEP_PHASE:g} rad)")
STIFF = 4.0
# Steps per window at least: a contact closed for less than one step (T / 64) would go unseen,
# as it does in an N_h = 15 series.
STEPS_PER_WINDOW = 4


@dataclass(frozen=True)
class TimeCheck:
    """Outcome of the check: ``defect`` and ``estimate`` scaled as in the module docstring,
    ``limit`` the largest defect accepted, ``sample_check`` the residual at twice the samples,
    ``reason`` why the orbit was rejected (None: accepted)."""

    defect: float
    estimate: float
    limit: float
    sample_check: float
    reason: str | None
    model: str = "the structure"
    model_error: float = 0.0
    integrator: str = "DOP853"

    @property
    def passed(self) -> bool:
        return self.reason is None

    def settings(self) -> dict:
        """The entries of the record's ``settings``."""
        return dict(sample_check=self.sample_check, sample_check_limit=SAMPLE_LIMIT,
                    time_defect=self.defect, truncation_estimate=self.estimate,
                    time_defect_limit=self.limit, time_check=self.reason or "passed",
                    time_check_model=self.model, time_check_model_error=self.model_error,
                    time_check_integrator=self.integrator)


def _relative(x, e):
    """Samples of element ``e``'s displacement: ``x[dof]``, or ``x[dof] - x[dof2]``."""
    return x[:, e.dof] if e.dof2 is None else x[:, e.dof] - x[:, e.dof2]


def sampled_states(model: TimeModel, basis, q, omega: float):
    """hb's state at every AFT sample, (S, n_y), and the scale of each component (n_y,). The
    slider positions at a sample are those hb's march (:func:`hb.laws.slider_positions`) gives
    there."""
    x = basis.to_samples(q)
    v = omega * basis.to_samples(basis.derivative_matrix() @ q)
    X, V = np.max(np.abs(x)), np.max(np.abs(v))
    cols = [x, v] + [slider_positions(e, _relative(x, e)) for e in model.hysteretic]
    n_w = model.n_y - 2 * model.n
    scale = np.concatenate([np.full(model.n, X), np.full(model.n, V), np.full(n_w, X)])
    return np.hstack(cols), np.where(scale > 0.0, scale, 1.0)


def truncation_estimate(system: System, basis, q, omega: float, response=None) -> float:
    """The scaled bound of the displacement harmonics above N_h that the nonlinear force of
    hb's orbit ``q`` drives (module docstring). ``basis`` must resolve the force's spectrum above
    N_h: the record's check basis (twice the solve's samples). ``response(w, f)``: ``D(w)^-1 f``
    for forces on the elements' DOFs when known otherwise (the modes of a condensed residual,
    :meth:`hb.condensed.CondensedResidual.response`; None: solved densely)."""
    x = basis.to_samples(q)
    rate = any(e.rate_dependent for e in system.elements)
    v = omega * basis.to_samples(basis.derivative_matrix() @ q) if rate else None
    f = np.zeros_like(x)
    for e in system.elements:
        fe = element_force(e, _relative(x, e), None if v is None else _relative(v, e))
        f[:, e.dof] += fe
        if e.dof2 is not None:
            f[:, e.dof2] -= fe
    spec = np.fft.rfft(f, axis=0) * (2.0 / basis.n_samples)     # c_n - i s_n per order
    n = np.arange(basis.harmonics + 1, spec.shape[0])
    n = n[np.any(spec[n] != 0.0, axis=1)]
    x_peak = np.max(np.abs(x))
    if n.size == 0 or x_peak == 0.0:
        return 0.0
    w = n * omega
    dx = None if response is None else response(w, spec[n])
    if dx is None:
        M, C, K = (np.asarray(a, dtype=float) for a in (system.M, system.C, system.K))
        D = K - w[:, None, None] ** 2 * M + 1j * w[:, None, None] * C
        dx = np.linalg.solve(D, spec[n][..., None])[..., 0]
    dx = np.abs(dx)                                                  # (orders, n_dof)
    v_peak = np.max(np.abs(omega * basis.to_samples(basis.derivative_matrix() @ q)))
    return float(max(np.max(dx.sum(axis=0)) / x_peak, np.max((w[:, None] * dx).sum(axis=0)) / v_peak))


def verdict(*, omega: float, sample_check: float, defect: float, estimate: float, floor: float,
            model: str = "the structure", model_error: float = 0.0, integrator: str = "DOP853") -> TimeCheck:
    """The rule of the module docstring (``floor`` includes ``model_error``)."""
    limit = min(MARGIN * estimate + floor, CEILING)
    reason = None
    if not (np.isfinite(omega) and omega > 0.0):
        reason = f"omega = {omega:.6g} rad/s is not a positive frequency"
    elif not sample_check <= SAMPLE_LIMIT:
        reason = (f"the residual at twice the AFT samples, {sample_check:.2e}, exceeds "
                  f"{SAMPLE_LIMIT:.0e}: the sampling has not converged")
    elif np.isnan(defect):
        reason = "the time integration from hb's orbit could not complete (its step size collapsed)"
    elif not np.isfinite(defect):
        reason = f"the time integration from hb's orbit diverged (beyond {BLOWUP:g} x the orbit's size)"
    elif defect > limit:
        reason = (f"time defect {defect:.2e} exceeds the limit {limit:.2e} = min({MARGIN:g} x the "
                  f"truncation estimate {estimate:.2e} + {floor:.1e}, {CEILING:g})")
    return TimeCheck(defect=float(defect), estimate=float(estimate), limit=float(limit),
                     sample_check=float(sample_check), reason=reason, model=model,
                     model_error=float(model_error), integrator=integrator)


def time_defect(model: TimeModel, Y, scale, omega: float, windows: int, harmonics: int | None = None):
    """The windowed defect of the module docstring: inf when a window diverges, NaN when its
    integration cannot complete; ``Y`` holds hb's state at the S samples of one period,
    ``windows`` divides S. With ``harmonics`` (N_h), returns ``(defect, integrator)``: a stiff
    smooth model (:func:`integrator_for`) is integrated by exponential collocation
    (:mod:`hb.expflow`), DOP853 when that fails or does not apply."""
    S = Y.shape[0]
    T = 2.0 * np.pi / omega
    if harmonics is not None:
        if integrator_for(model, harmonics, omega) != DOP853_NAME:
            steps = expflow.steps_per_window(harmonics, windows)
            j0 = np.arange(windows) * S // windows
            try:
                y1, outcome = ExpFlow(model, T / (windows * steps)).run(j0 * T / S, Y[j0], steps, scale, BLOWUP)
            except np.linalg.LinAlgError:     # no steady response to the drive: DOP853 below
                outcome = expflow.NO_CONVERGENCE
            if outcome == expflow.DIVERGED:
                return np.inf, EXP_NAME
            if outcome == expflow.OK:
                return float(np.max(np.abs(y1 - Y[(j0 + S // windows) % S]) / scale)), EXP_NAME
        return time_defect(model, Y, scale, omega, windows), DOP853_NAME
    atol = ATOL_FRACTION * RTOL * scale
    defect = 0.0
    for k in range(windows):
        j0, j1 = k * S // windows, ((k + 1) * S // windows) % S
        y1, outcome = model.integrate(k * T / windows, (k + 1) * T / windows, Y[j0], scale, rtol=RTOL,
                                      atol=atol, blowup=BLOWUP, max_step=T / (windows * STEPS_PER_WINDOW))
        if outcome != OK:
            return np.inf if outcome == DIVERGED else np.nan
        defect = max(defect, float(np.max(np.abs(y1 - Y[j1]) / scale)))
    return defect


def integrator_for(model: TimeModel, harmonics: int, omega: float) -> str:
    """``EXP_NAME`` for a model without switching units whose fastest linear mode exceeds
    ``STIFF`` times its highest harmonic frequency (explicit steps would be set by that mode,
    not by the orbit), else ``DOP853_NAME``."""
    if not expflow.applies(model):
        return DOP853_NAME
    fastest = fastest_mode(np.ascontiguousarray(model.A0[:2 * model.n, :2 * model.n]))
    return EXP_NAME if fastest > STIFF * harmonics * omega else DOP853_NAME


@by_content
def fastest_mode(A: np.ndarray) -> float:
    """The largest eigenvalue modulus of ``A`` (1/s): a model's linear part, which does not
    depend on omega (memoized by content: a point's check and monodromy, a backbone's points)."""
    return float(np.max(np.abs(np.linalg.eigvals(A)), initial=0.0))


def _psi(basis, q) -> tuple[np.ndarray, np.ndarray]:
    """Orders (the mean first) and ``psi_n = c_n - i s_n`` (orders, n_dof) of coefficients ``q``."""
    orders = np.array(([0] if basis.dc else []) + [int(n) for n in basis.orders])
    psi = np.array([q[0] + 0j if n == 0 else q[basis.cos_index(int(n))] - 1j * q[basis.sin_index(int(n))]
                    for n in orders])
    return orders, psi


def forced_flow(system, basis, q, force, omega: float, band: float | None = None, error: bool = True):
    """``(model, Y, scale, description, model_error)``: the time model of hb's forced orbit
    ``q`` (the drive DOF's harmonics of ``force``; on :func:`check_model`'s flow, ``band`` and
    ``error`` as there), its states at the samples and their scales."""
    red, flow, what, model_error = check_model(system, basis, q, omega, band=band, error=error)
    if red is not None:       # hb's orbit and force in the model's coordinates
        q, force = red.project(q), force @ red.T
    d, orders = flow.drive_dof, basis.orders
    fc = np.array([force[basis.cos_index(int(n)), d] for n in orders])
    fs = np.array([force[basis.sin_index(int(n)), d] for n in orders])
    keep = (fc != 0.0) | (fs != 0.0)
    model = TimeModel(flow, omega, orders[keep], fc[keep], fs[keep], force[0, d] if basis.dc else 0.0)
    Y, scale = sampled_states(model, basis, q, omega)
    return model, Y, scale, what, model_error


def check_model(system, basis, q, omega: float, band: float | None = None, error: bool = True):
    """``(reduction, flow, description, model_error)``: ``(None, system, ...)`` to integrate the
    structure itself (error 0), or its Craig-Bampton model and that model's flow when modes above
    ``band`` (default ``CHECK_BAND``) times the highest harmonic frequency exist (module
    docstring; without ``error`` the model's error is not computed and NaN). ``system``: a
    :class:`System`, or a flow made of one (``structure``) that makes its reduced counterpart
    (``reduced``): hb.epmc's autonomous flow."""
    itself = None, system, "the structure", 0.0
    structure = system if isinstance(system, System) else system.structure
    if structure.n_dof - structure.interface_dofs.size < REDUCE_MIN:
        return itself
    try:
        band = CHECK_BAND if band is None else band
        red = craig_bampton(structure, cutoff=band * basis.harmonics * omega)
    except InputError:        # K_EE singular: no fixed-interface modes to drop
        return itself
    if not np.isfinite(red.omega_dropped):
        return itself
    flow = red.system if structure is system else system.reduced(red.system)
    if not error:
        return red, flow, _description(red, structure), np.nan
    orders, psi = _psi(basis, q)
    M, C, K = (np.asarray(a, dtype=float) for a in (system.M, system.C, system.K))
    Mr, Cr, Kr = (np.asarray(a, dtype=float) for a in (flow.M, flow.C, flow.K))
    W = (orders * omega)[:, None, None]
    w = W[:, :, 0]
    f = psi @ K - w * w * (psi @ M) + 1j * w * (psi @ C)                   # the forces of hb's orbit (symmetric M, C, K)
    u = np.linalg.solve(Kr - W * W * Mr + 1j * W * Cr, (f @ red.T)[:, :, None])[:, :, 0]
    d = u - red.project(psi.real) - 1j * red.project(psi.imag)            # (orders, n_reduced)
    error = _windowed_model_defect(flow, orders, d, basis, red.project(q), omega)
    return red, flow, _description(red, structure), error


def _description(red, system) -> str:
    return (f"its Craig-Bampton model: {red.modes} fixed-interface modes below "
            f"{red.omega_dropped:.4g} rad/s of {system.n_dof - red.interface.size}")


def _windowed_model_defect(model: System, orders, d, basis, q, omega: float) -> float:
    """What the model's own error ``d_n`` (its steady response to the forces of hb's orbit
    minus hb's projected orbit, per order) does to the windowed defect, exactly on the linear part:
    a window from hb's state ends at ``d(t_k+1) - exp(A h) d(t_k)`` from hb's next state
    (``A`` the model's linear flow, ``h`` a window), scaled as the defect is."""
    from scipy.linalg import expm

    n = model.n_dof
    windows = gcd(basis.n_samples, WINDOWS)
    T = 2.0 * np.pi / omega
    t = np.arange(windows + 1) * T / windows
    rot = np.exp(1j * np.outer(t, orders * omega))                          # (times, orders)
    dx, dv = (rot @ d).real, (rot @ (1j * (orders * omega)[:, None] * d)).real
    Minv = np.linalg.inv(np.asarray(model.M, dtype=float))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ model.K, -Minv @ model.C]])
    step = expm(A * (T / windows))
    y = np.hstack([dx, dv])                                                  # (times, 2n)
    miss = np.abs(y[1:] - y[:-1] @ step.T)
    X = np.max(np.abs(basis.to_samples(q)))
    V = np.max(np.abs(omega * basis.to_samples(basis.derivative_matrix() @ q)))
    if X == 0.0:
        return 0.0
    return float(max(np.max(miss[:, :n]) / X, np.max(miss[:, n:]) / V))


def check(system: System, basis, check_basis, q, force, omega: float, *, sample_check: float,
          step_tol: float, response=None) -> TimeCheck:
    """Check one hb orbit (module docstring): displacement and force coefficients ``q``,
    ``force`` (n_coef, n_dof) in ``basis``, omega (rad/s), the residual with twice the samples
    ``sample_check`` and Newton's ``step_tol``; ``check_basis`` has twice the samples (for the
    truncation estimate); ``response`` as for :func:`truncation_estimate`."""
    floor = FLOOR + basis.harmonics * step_tol
    if not (np.isfinite(omega) and omega > 0.0):
        return verdict(omega=omega, sample_check=sample_check, defect=np.nan, estimate=np.nan, floor=floor)
    estimate = truncation_estimate(system, check_basis, q, omega, response)
    model, Y, scale, what, model_error = forced_flow(system, basis, q, force, omega)
    defect, integrator = time_defect(model, Y, scale, omega, gcd(basis.n_samples, WINDOWS), basis.harmonics)
    return verdict(omega=omega, sample_check=sample_check, defect=defect, estimate=estimate,
                   floor=floor + (1.0 + MODEL_MARGIN) * model_error, model=what, model_error=model_error,
                   integrator=integrator)


def record_entries(problem, z, status, verified: TimeCheck | None = None, reference: bool = False):
    """``(status, settings entries)`` of a record of ``problem`` (:mod:`hb.api`, :mod:`hb.ec`:
    ``verify(z)``, ``sample_check(z)``): a CONVERGED point that fails the check is
    NOT_AN_ORBIT; an unconverged one records its sample check only. ``verified``: the check of
    ``z`` when already done. ``reference``: the refined solve of an error estimate
    (:func:`hb.refine.with_estimate`), read for its omega and zeta and never returned: not
    checked (a third of a beam point's cost)."""
    if reference:
        return status, dict(time_check="not run: the reference solve of an error estimate (never returned)")
    if status is not Status.CONVERGED:
        return status, dict(sample_check=problem.sample_check(z), time_check="not run: Newton did not converge")
    verified = problem.verify(z) if verified is None else verified
    return (Status.CONVERGED if verified.passed else Status.NOT_AN_ORBIT), verified.settings()
