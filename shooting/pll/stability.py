"""Will a PLL hold it? Floquet multipliers of the closed loop about its locked periodic state.

Open-loop stability (``shooting.orbit.floquet``: the plant at a fixed frequency and force) is
not what a PLL test sees: the phase loop moves the frequency, the amplitude loop the force, and
they stabilize orbits that are unstable open loop (and can destabilize stable ones). The closed
loop of ``shooting.pll.loop`` (plant, the two adaptive filters, the phase integrator ``z`` and,
holding an amplitude, the amplitude integrator ``z_a``) is autonomous: its independent variable
is the excitation phase ``tau`` (``dt/dtau = 1/Omega``), and a locked state is a fixed point of
the period map ``P: u(0) -> u(2 pi)`` on the section ``tau = 0 mod 2 pi`` (the phase direction
is removed by the section, so no multiplier is trivially 1). The time ``t`` is not a state of
the map: once the level ramp has ended it acts on nothing.

:func:`closed_loop_floquet` finds the fixed point by Newton on ``P(u) - u`` (Broyden updates
between central-difference Jacobians) from the plant orbit of a solver's record, made periodic
with the loops held (``_polish``), the filters holding its Fourier coefficients and the
integrators the values that give its frequency and force, and returns the eigenvalues of
``dP/du`` there, computed by central differences of the compiled loop
kernels (``shooting.pll._kernels.loop_rhs`` through ``shooting.engine.integrator`` with the
experiment's own fixed steps and event location: the same discrete map a simulated test
iterates). The locked state is a ripple orbit (the filters' coefficients and ``Omega`` move
within a period), not the constant-frequency orbit of the record.

Coordinates. A Jenkins slider slipping the same way at ``tau = 0`` and ``2 pi`` is slaved to
its displacement and one stuck for the whole period is a neutral direction of the structure
itself (``StructureModel.free_mask``, as the shooting solver's multipliers): neither is a
coordinate. Controller states with an identically zero rate are left out too: ``z_a`` when the
level is a force, ``z`` when ``k_i = 0``, and the filter slots synchronous demodulation does not
use. Every coordinate is scaled by its size at the lock (``X1`` for displacements and the
response filter, ``omega X1`` for velocities, ``F1`` for the force filter, ``omega / k_i`` for
``z``, ``F1 / k_ia`` for ``z_a``) before the differences are taken.

Gains. :func:`locked_gains` gives those a stepped test would use at the orbit: the linear design
(``shooting.pll.design``) while the orbit's measured plant is within ``RETUNE_RATIO`` of the
linear design point, else the gains scheduled for it (``shooting.pll.schedule``) with the
incremental amplitude rate from the local slope ``dF1/dX1`` of the locked state (the
sensitivity of the fixed point to the force, one more pair of periods). A simulated run's own
gains (``LevelResult.gains``) reproduce its loop exactly.

The ideal exciter only: the shaker-in-the-loop PLL (``shooting.pll.ec_loop``) is refused.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from systems import InputError, PeriodicSolution, System
from systems.errors import check_positive
from systems.fourier import from_samples

from ..engine.integrator import integrate
from .design import PLLGains
from .loop import ClosedLoop, PLLOptions, fixed_steps, stop_reason
from .schedule import DELTA_INC_FLOOR, linear_design_point, measure, scheduled_gains

MODES = ("force", "amplitude")
# Central-difference step in the scaled coordinates: truncation ~STEP^2, round-off ~1e-16/STEP;
# the multipliers of a Jenkins stick-slip lock move by 2e-9 to STEP = 1e-5 and 2e-8 to 1e-7, and
# agree with the variational equations of a linear loop to 1e-8 (tests/unit/test_pll_stability.py).
STEP = 1e-6
# Newton on P(u) - u stops when the scaled update is below this
NEWTON_TOL = 1e-11
RESIDUAL_TOL = 1e-13
MAX_ITERATIONS = 20
# Broyden updates while each is below this fraction of the previous one, else new differences
CHORD_RATE = 0.3
# The Jacobian of the last refresh is the monodromy when Newton moved the state by less than this
# (scaled) since: its error, ~this times the map's curvature, is below the differences' own
REUSE_MOVE = 1e-8
# A multiplier modulus up to 1 + STABILITY_TOL is stable (the differences' error is ~1e-8)
STABILITY_TOL = 1e-6
# The fixed point must stay on the record's orbit: relative change of omega and X1 at most this
# (another sheet is further; synchronous demodulation's 2 Omega ripple modulates Omega and moves
# X1 of a linear SDOF lock by 0.8 %)
LOCK_MATCH = 1e-2
# follow_lock: largest step and smallest step in ln(level); Jacobians a step may take
FOLLOW_STEP = 0.05
FOLLOW_MIN_STEP = 1e-3
FOLLOW_JACOBIANS = 1
# ... and the largest corrector (scaled: relative to X1, F1, ...) a step may take
FOLLOW_CORRECTION = 0.02
# Jacobians a Newton may take
MAX_JACOBIANS = 4
# Newton updates of the plant alone (loops held) before the closed-loop Newton, the scaled
# residual they aim at, and the periods of the held simulation where Newton does not get there
POLISH_ITERATIONS = 4
POLISH_TOL = 1e-11
POLISH_PERIODS = 300
# Step refinement of the differences on a strongly non-normal map (_jacobian): an entry above
# NON_NORMAL (scaled) triggers it; cuts by STEP_CUT until the eigenvalues move by less than FD_TOL
NON_NORMAL = 30.0
STEP_CUT = 10.0
MAX_CUTS = 3
FD_TOL = 1e-6


@dataclass(frozen=True, kw_only=True)
class ClosedLoopFloquet:
    """The closed-loop multipliers at a locked state.

    multipliers : eigenvalues of the period map's Jacobian (complex, decreasing modulus).
    stable : every ``|mu| <= 1 + STABILITY_TOL`` (None when no fixed point was found).
    mode : ``"force"`` or ``"amplitude"`` (the level the loop holds).  gains : the loop's.
    level : the held force (N) or amplitude set point (m).
    omega : the period-mean ``Omega`` of the lock (rad/s).  force, amplitude : the period mean
    of ``F1`` (N) and the response's fundamental ``|X_1|`` (m) over the locked period.
    residual : ``max |P(u) - u|`` (scaled) at the returned state.  iterations : Newton
    updates.  periods : one-period integrations spent.  kinks : difference columns whose passes ended in another switching
    pattern than the lock (the map is not smooth within the step there; 0 on smooth orbits).
    fd_step, fd_error : the difference step of the multipliers and, where it was refined (a
    strongly non-normal map, ``_jacobian``), their change at the last refinement (else 0).
    amplification : the largest singular value of the scaled monodromy, the most a small
    offset (relative to X1, F1, ...) can grow in one period. The multipliers say whether
    offsets die out, not how far they go first: Duffing held at X1 = 1.45 m is stable (0.982)
    with an amplification of 78 (3 .. 25 on the Jenkins acceptance levels), a 1e-3 offset of
    its plant state dies out, a 1e-2 one leaves the lock within two periods, and the run that
    ramps there from 1.3 m diverges.
    seconds : wall time.  state : the locked closed-loop state at ``tau = 0`` (``ClosedLoop``
    layout).  message : why no fixed point was found, or "".
    """

    multipliers: np.ndarray | None
    stable: bool | None
    mode: str
    gains: PLLGains
    level: float
    omega: float
    force: float
    amplitude: float
    residual: float
    iterations: int
    periods: int
    kinks: int
    fd_step: float
    fd_error: float
    amplification: float
    seconds: float
    state: np.ndarray
    message: str = ""

    @property
    def spectral_radius(self) -> float:
        return float("nan") if self.multipliers is None else float(np.abs(self.multipliers).max())

    def periods_to_decay(self, factor: float) -> float:
        """Periods the slowest mode of a stable lock takes to shrink by ``factor`` (< 1):
        ``ln(factor) / ln(max |mu|)`` (inf when not stable)."""
        rho = self.spectral_radius
        return math.log(factor) / math.log(rho) if self.stable and 0.0 < rho < 1.0 else math.inf

    def summary(self) -> dict:
        """JSON-serializable provenance for a record's settings (multipliers excluded: they are
        the record's ``pll_floquet``)."""
        return dict(mode=self.mode, gains=dict(self.gains.__dict__), level=self.level,
                    omega=self.omega, force=self.force, amplitude=self.amplitude,
                    residual=self.residual, spectral_radius=self.spectral_radius,
                    stable=self.stable, iterations=self.iterations, periods=self.periods,
                    kinks=self.kinks, fd_step=self.fd_step, fd_error=self.fd_error,
                    amplification=self.amplification, seconds=self.seconds, message=self.message, stability_tol=STABILITY_TOL)


class _PeriodMap:
    """The closed loop of ``system`` holding ``mode`` at ``level`` with ``gains``, as a map of
    the full state ``u`` over one period of ``tau``; the reduced, scaled coordinates
    (module docstring) are set by :meth:`coordinates`."""

    def __init__(self, system: System, gains: PLLGains, mode: str, level: float,
                 options: PLLOptions):
        from ..plant._structure import apply_event, events

        cl = ClosedLoop(system, options)
        K, p = cl._K, cl.p
        p[K.P_KP], p[K.P_KI] = gains.kp, gains.ki
        p[K.P_MU], p[K.P_OMEGA_LP] = 2.0 * gains.omega_lp, gains.omega_lp
        p[K.P_KPA], p[K.P_KIA] = gains.kp_amp, gains.ki_amp
        p[K.P_AMP_MODE] = 1.0 if mode == "amplitude" else 0.0
        # the ramp has ended (a constant level, set_level), the loops are closed
        p[K.P_T0], p[K.P_TR], p[K.P_HOLD], p[K.P_CLOSE_AT] = 0.0, 1.0, 0.0, 0.0
        cl.gains = gains
        self.cl, self.K, self.mode, self.gains = cl, K, mode, gains
        self.model = cl.model
        self._rk = (K.loop_rhs, events, apply_event)
        self.opts = fixed_steps(options.tableau, float(p[K.P_STEP]), 2.0 * math.pi)
        self.periods = self.kinks = 0
        self.fd_error, self.fd_step = 0.0, STEP
        self.set_level(level)

    def set_level(self, level: float) -> None:
        """Hold ``level`` (N, or m in amplitude mode) from now on."""
        K, cl = self.K, self.cl
        cl.p[K.P_L0] = cl.p[K.P_L1] = self.level = float(level)
        self.fp, _ = cl._segment(1, 1, None, 0)

    def __call__(self, u, samples: int = 0):
        """``(u(2 pi), modes at 0, modes at 2 pi)`` from the state ``u`` at ``tau = 0`` (the
        plant projected onto its admissible set, ``StructureModel.consistent_state``); with
        ``samples`` > 0 also the states at ``tau = 2 pi j / samples``, j = 1..samples."""
        m, cl = self.model, self.cl
        u = np.array(u, dtype=float)
        u[cl.i_t] = 0.0
        if not np.all(np.isfinite(u)):
            raise _Failed("the closed-loop state is not finite")
        y, modes0 = m.consistent_state(u[:m.n_y])
        u[:m.n_y] = y
        modes = modes0.copy()
        rhs, ev, app = self._rk
        t_out = None if not samples else np.arange(1, samples + 1) * (2.0 * math.pi / samples)
        if t_out is not None:
            t_out[-1] = 2.0 * math.pi
        end, U, stats = integrate(rhs, ev, app, m.n_modes, m.n_y, 0.0, 2.0 * math.pi, u,
                                  self.fp, cl.ip, modes, options=self.opts, t_out=t_out,
                                  n_lead=cl.n_u if samples else 0)
        self.periods += 1
        if not stats.ok:
            raise _Failed(stop_reason(stats))
        return (end, modes0, modes, U) if samples else (end, modes0, modes)

    def controller_rows(self) -> np.ndarray:
        """Indices of the controller states with a rate that is not identically zero."""
        cl, K, p = self.cl, self.K, self.cl.p
        H, nc = cl.H, 2 * cl.H + 1
        slots = np.arange(nc) if p[K.P_DEMOD] == 0.0 else np.array([1, 1 + H])
        rows = [cl.i_cf + slots, cl.i_cx + slots]
        if p[K.P_KI] > 0.0:
            rows.append([cl.i_z])
        if self.mode == "amplitude" and p[K.P_KIA] > 0.0:
            rows.append([cl.i_za])
        return np.concatenate(rows).astype(np.int64)

    def coordinates(self, modes0, modes_end, scale):
        """``(T, rows, s)``: ``u = u* + T xi`` (n_u, m), the map's output rows that are
        equations (m,), and the row scales ``s`` (m,) so that ``(P(u) - u)[rows] / s`` is the
        scaled residual. ``scale`` : ``(x, v, w, c_f, c_x, z, z_a)`` sizes."""
        m, cl = self.model, self.cl
        n, ny = m.n_dof, m.n_y
        free = m.free_mask(modes0, modes_end)
        E = m.free_to_full(modes0, modes_end)           # (n_y, n_free)
        ctl = self.controller_rows()
        sx, sv, sw, scf, scx, sz, sza = scale
        ps = np.concatenate([np.full(n, sx), np.full(n, sv), np.full(ny - 2 * n, sw)])
        cs = np.empty(ctl.size)
        for j, r in enumerate(ctl):
            cs[j] = (scf if r < cl.i_cx else scx if r < cl.i_z else sz if r == cl.i_z else sza)
        nf = E.shape[1]
        T = np.zeros((cl.n_u, nf + ctl.size))
        T[:ny, :nf] = E * ps[free][None, :]
        T[ctl, nf + np.arange(ctl.size)] = cs
        rows = np.concatenate([np.flatnonzero(free), ctl])
        return T, rows, np.concatenate([ps[free], cs])


class _Failed(Exception):
    pass


def _initial_state(pm: _PeriodMap, sol: PeriodicSolution, gains: PLLGains) -> np.ndarray:
    """The closed-loop state at ``tau = 0`` consistent with the record ``sol`` (module
    docstring): plant from its harmonics, filters holding its Fourier coefficients (the
    response's up to ``H``, the force's fundamental), ``z`` and ``z_a`` giving its frequency
    and force at zero phase and amplitude error."""
    cl, m = pm.cl, pm.model
    u = np.zeros(cl.n_u)
    u[:m.n_y] = m.state_from_harmonics(sol.omega, sol.x_cos, sol.x_sin)
    H, r, d = cl.H, sol.response_dof, sol.drive_dof
    N = min(H, sol.harmonics)
    cx = np.zeros(2 * H + 1)
    cx[0] = sol.x_cos[0, r]
    cx[1:1 + N] = sol.x_cos[1:1 + N, r]
    cx[1 + H:1 + H + N] = sol.x_sin[1:1 + N, r]
    u[cl.i_cx:cl.i_cx + 2 * H + 1] = cx
    u[cl.i_cf + 1] = sol.f_cos[1, d]
    u[cl.i_cf + 1 + H] = sol.f_sin[1, d]
    if gains.ki > 0.0:
        u[cl.i_z] = (sol.omega - cl.omega0) / gains.ki
    if pm.mode == "amplitude" and gains.ki_amp > 0.0:
        u[cl.i_za] = sol.force_amplitude / gains.ki_amp
    return u


def _scales(sol: PeriodicSolution, gains: PLLGains):
    X = max(float(np.abs(np.concatenate([sol.x_cos.ravel(), sol.x_sin.ravel()])).max()),
            sol.amplitude, 1e-300)
    F = max(sol.force_amplitude, 1e-300)
    sz = sol.omega / gains.ki if gains.ki > 0.0 else 1.0
    sza = F / gains.ki_amp if gains.ki_amp > 0.0 else 1.0
    return (X, sol.omega * X, X, F, X, sz, sza)


def _differences(pm: _PeriodMap, u, T, rows, s, h, base_end_modes=None):
    """Central differences ``(P(u + h T_j) - P(u - h T_j))[rows] / (2 h s)`` (m, m). Columns
    whose two passes end in another switching pattern (modes and event counts) than
    ``base_end_modes`` are counted in ``pm.kinks`` (the map is not smooth there)."""
    J = np.empty((rows.size, T.shape[1]))
    for j in range(T.shape[1]):
        up, _, mp = pm(u + h * T[:, j])
        dn, _, mn = pm(u - h * T[:, j])
        J[:, j] = (up[rows] - dn[rows]) / (2.0 * h * s)
        if base_end_modes is not None and not (np.array_equal(mp, base_end_modes)
                                               and np.array_equal(mn, base_end_modes)):
            pm.kinks += 1
    return J


def _eig_distance(a, b) -> float:
    """Largest distance from an eigenvalue of ``a`` to the nearest of ``b``."""
    ea, eb = np.linalg.eigvals(a), np.linalg.eigvals(b)
    return float(max(np.abs(eb - x).min() for x in ea))


def _jacobian(pm: _PeriodMap, u, T, rows, s, h, base_end_modes=None):
    """:func:`_differences` at ``h``; where the map is strongly non-normal (an entry above
    ``NON_NORMAL``: its eigenvalues are then a small difference of large products, and the
    differences' error of order ``h^2`` times large third derivatives reaches them; Duffing at
    X1 = 1.6 m: entries of 1e3 and multipliers of 0.66, garbage at ``h = 1e-6``) the step is
    cut by ``STEP_CUT`` until the eigenvalues move by less than ``FD_TOL`` (at most
    ``MAX_CUTS`` times). ``pm.fd_error`` keeps the last such move (0 without refinement) and
    ``pm.fd_step`` the step used."""
    J = _differences(pm, u, T, rows, s, h, base_end_modes)
    pm.fd_error, pm.fd_step = 0.0, h
    if not np.abs(J).max() > NON_NORMAL:
        return J
    for _ in range(MAX_CUTS):
        h /= STEP_CUT
        J2 = _differences(pm, u, T, rows, s, h)
        pm.fd_error, pm.fd_step = _eig_distance(J2, J), h
        J = J2
        if pm.fd_error < FD_TOL:
            break
    return J


@dataclass
class _Lock:
    """Newton's outcome: the state, the Jacobian at it (None: not converged), the scaled
    residual, the updates, and a Jacobian to start the next Newton from."""

    u: np.ndarray
    J: np.ndarray | None
    residual: float
    iterations: int
    last_J: np.ndarray | None
    coords: tuple | None
    converged: bool = True


def _newton(pm: _PeriodMap, u, scale, h, J0=None, coords0=None, final=True,
            max_jacobians=MAX_JACOBIANS) -> _Lock:
    """Newton on the scaled ``g = (P(u) - u)[rows]`` with Broyden's updates of ``dg/dxi``,
    starting from a central-difference Jacobian (or ``J0`` in the coordinates ``coords0``, e.g.
    of the previous continuation step), which is computed anew when an update is not below
    ``CHORD_RATE`` times the previous one or the switching pattern at the section changed,
    until an update is below ``NEWTON_TOL`` or ``|g| <= RESIDUAL_TOL``; then (``final``) a
    central-difference Jacobian at the converged state: the monodromy. More than
    ``max_jacobians`` differences is a failure (a fold ahead: a continuation step is cheaper
    halved). A pass that fails (the integrator stops) raises ``_Failed``."""
    end, m0, me = pm(u)
    coords = pm.coordinates(m0, me, scale)
    T, rows, s = coords
    eye = np.eye(rows.size)
    A = J_fd = None            # Broyden's dg/dxi; the last central-difference Jacobian
    moved = last = math.inf    # scaled distance from where J_fd was taken; the last update
    if J0 is not None and coords0 is not None and np.array_equal(coords0[1], rows):
        A = J0 - eye
    n_m = pm.model.n_modes
    res, jacobians = math.inf, 0
    g = (end[rows] - u[rows]) / s
    for it in range(MAX_ITERATIONS + 1):
        res = float(np.abs(g).max())
        if not np.isfinite(res):
            raise _Failed("the closed-loop state is not finite")
        if res <= RESIDUAL_TOL or last < NEWTON_TOL:
            if final and not moved <= REUSE_MOVE:
                J_fd, moved = _jacobian(pm, u, T, rows, s, h, me), 0.0
            return _Lock(u=u, J=J_fd if moved <= REUSE_MOVE else None, residual=res,
                         iterations=it, last_J=A + eye if A is not None else J_fd, coords=coords)
        if it == MAX_ITERATIONS:
            break
        dxi = None if A is None else -np.linalg.solve(A, g)
        if dxi is None or (moved > 0.0 and float(np.abs(dxi).max()) > CHORD_RATE * last):
            if jacobians >= max_jacobians:
                break
            J_fd, jacobians, moved = _jacobian(pm, u, T, rows, s, h), jacobians + 1, 0.0
            A = J_fd - eye
            dxi = -np.linalg.solve(A, g)
        last = float(np.abs(dxi).max())
        moved += last
        u = u + T @ dxi
        end, m0n, men = pm(u)
        if not (np.array_equal(m0n[:n_m], m0[:n_m]) and np.array_equal(men[:n_m], me[:n_m])):
            # the switching pattern at the section changed: new coordinates and Jacobian
            coords = pm.coordinates(m0n, men, scale)
            T, rows, s = coords
            eye, A, moved, last = np.eye(rows.size), None, math.inf, math.inf
            m0, me = m0n, men
            g = (end[rows] - u[rows]) / s
            continue
        m0, me = m0n, men
        g_new = (end[rows] - u[rows]) / s
        A += np.outer(g_new - g - A @ dxi, dxi) / (dxi @ dxi)
        g = g_new
    return _Lock(u=u, J=None, residual=res, iterations=it,
                 last_J=A + eye if A is not None else None, coords=coords, converged=False)


def _check_record(system, sol):
    if not isinstance(sol, PeriodicSolution):
        raise InputError(f"sol must be a PeriodicSolution, got {type(sol).__name__}")
    if sol.scenario != "baseline":
        raise InputError(f"the closed-loop multipliers are for the ideal exciter (scenario "
                         f"'baseline'), got scenario {sol.scenario!r}")
    if sol.n_dof != system.n_dof:
        raise InputError(f"the record has {sol.n_dof} DOFs, the system {system.n_dof}")
    if not (sol.status.ok and np.isfinite(sol.omega) and sol.omega > 0.0
            and sol.amplitude > 0.0 and sol.force_amplitude > 0.0):
        raise InputError("the closed-loop multipliers need a converged orbit with a positive "
                         "frequency, amplitude and force")


def _check_mode(mode):
    if mode not in MODES:
        raise InputError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")


def _result(pm: _PeriodMap, lock: _Lock | None, u, t0, message="") -> ClosedLoopFloquet:
    """The record of a Newton outcome ``lock`` (None: it failed at ``u``)."""
    from scipy.linalg import eigvals

    cl, K = pm.cl, pm.K
    mu = stable = None
    amplification = float("nan")
    res, it = (float("nan"), 0) if lock is None else (lock.residual, lock.iterations)
    if lock is not None:
        u = lock.u
        if lock.J is not None:
            amplification = float(np.linalg.norm(lock.J, 2))
            mu = eigvals(lock.J)
            mu = mu[np.argsort(-np.abs(mu), kind="stable")]
            stable = bool(np.abs(mu).max() <= 1.0 + STABILITY_TOL)
        elif not lock.converged and not message:
            message = (f"the closed-loop Newton did not converge ({it} iterations, scaled "
                       f"residual {res:.3g})")
    omega = force = amp = float("nan")
    if np.all(np.isfinite(u)):
        try:
            S = pm.cl.options.steps_per_period
            end, _, _, U = pm(u, samples=S)
            omega = 2.0 * math.pi / end[cl.i_t]
            c, s = from_samples(np.roll(U[:, pm.model.response_dof], 1), 1)
            amp = float(math.hypot(c[1], s[1]))
            force = float(np.mean([K.level(U[j], cl._lay, cl.p) for j in range(S)]))
        except _Failed:
            pass
    return ClosedLoopFloquet(multipliers=mu, stable=stable, mode=pm.mode, gains=pm.gains,
                             level=pm.level, omega=omega, force=force, amplitude=amp,
                             residual=res, iterations=it, periods=pm.periods, kinks=pm.kinks,
                             fd_step=pm.fd_step, fd_error=pm.fd_error,
                             amplification=amplification,
                             seconds=time.perf_counter() - t0, state=u, message=message)


def closed_loop_floquet(system: System, sol: PeriodicSolution, *, mode: str = "force",
                        gains: PLLGains | None = None, options: PLLOptions | None = None,
                        step: float = STEP) -> ClosedLoopFloquet:
    """The multipliers of the closed PLL loop holding ``sol``'s force (``mode="force"``) or
    amplitude (``"amplitude"``) at its locked state near ``sol`` (a converged phase-resonant
    orbit of any solver, baseline scenario). ``gains`` default to :func:`locked_gains`;
    ``options`` are the loop's (``PLLOptions``: filter harmonics, detector, steps). ``step``:
    the central-difference step in scaled coordinates.

    A Newton that does not converge, or converges away from ``sol`` (omega or X1 by more than
    ``LOCK_MATCH`` relative), returns ``stable=None`` and says why in ``message``.

    Raises
    ------
    InputError
        An unknown mode, a record that is not a converged baseline orbit with a force and an
        amplitude, the shaker-in-the-loop scenario.
    """
    t0 = time.perf_counter()
    _check_mode(mode)
    _check_record(system, sol)
    step = check_positive("step", step)
    options = options or PLLOptions()
    if gains is None:
        gains = locked_gains(system, sol, mode=mode, options=options)
    pm = _PeriodMap(system, gains, mode, sol.force_amplitude if mode == "force" else sol.amplitude,
                    options)
    r, _ = _lock_from(pm, sol, step, t0)
    return r


def _plant_residual(pm: _PeriodMap, u, sc):
    """``(scaled plant residual, end state, free rows, T)`` of one held pass from ``u``."""
    m, cl = pm.model, pm.cl
    end, m0, me = pm(u)
    free = m.free_mask(m0, me)
    E = m.free_to_full(m0, me)
    T = np.zeros((cl.n_u, E.shape[1]))
    T[:m.n_y] = E * sc[free][None, :]
    rows = np.flatnonzero(free)
    return float(np.abs((end[rows] - u[rows]) / sc[rows]).max()), end, rows, T


def _polish(pm: _PeriodMap, u, sol: PeriodicSolution, step: float):
    """``u`` with the plant on its periodic orbit at ``sol``'s frequency and force with the
    loops held and the response filter holding that orbit's harmonics up to ``H`` (exact where
    the response has none above). A record's truncated harmonics put ``y(0)`` off by their
    remainder, which a strongly non-normal monodromy amplifies 1e3x in a period (Duffing at
    X1 = 1.6 m, N = 15: 1e-5 in v(0) is 2e-2 in x(2 pi); its differences are then no guide for
    Newton either): Newton on the plant's own period map, and where that does not reach
    ``POLISH_TOL``, the held plant simulated for up to ``POLISH_PERIODS`` periods (an orbit
    that is stable open loop, as a shooting record is where it says so, is reached)."""
    cl, K, m = pm.cl, pm.K, pm.model
    p = cl.p
    p[K.P_HOLD], p[K.P_OMEGA_HOLD], p[K.P_F_HOLD] = 1.0, sol.omega, sol.force_amplitude
    pm.set_level(pm.level)
    start = u
    try:
        X, nv = _scales(sol, pm.gains)[:2]
        sc = np.concatenate([np.full(m.n_dof, X), np.full(m.n_dof, nv), np.full(m.n_y - 2 * m.n_dof, X)])
        u = u.copy()
        res, end, rows, T = _plant_residual(pm, u, sc)
        best = (res, u)
        try:
            for _ in range(POLISH_ITERATIONS):
                if res <= POLISH_TOL:
                    break
                J = _differences(pm, u, T, rows, sc[rows], step)
                u = u + T @ -np.linalg.solve(J - np.eye(rows.size), (end[rows] - u[rows]) / sc[rows])
                res, end, rows, T = _plant_residual(pm, u, sc)
                best = min(best, (res, u), key=lambda b: b[0])
        except (_Failed, np.linalg.LinAlgError, InputError):
            pass
        res, u = best
        if res > POLISH_TOL:
            u = start.copy()
            for _ in range(POLISH_PERIODS):
                res, end, rows, T = _plant_residual(pm, u, sc)
                u[:m.n_y] = end[:m.n_y]
                if res <= POLISH_TOL:
                    break
            if res > best[0]:
                u = best[1]
        S = cl.options.steps_per_period
        _, _, _, U = pm(u, samples=S)
        c, s = from_samples(np.roll(U[:, m.response_dof], 1), min(cl.H, S // 2 - 1))
        H = cl.H
        u[cl.i_cx:cl.i_cx + 2 * H + 1] = 0.0
        u[cl.i_cx] = c[0]
        u[cl.i_cx + 1:cl.i_cx + 1 + c.size - 1] = c[1:]
        u[cl.i_cx + 1 + H:cl.i_cx + H + c.size] = s[1:]
    except (_Failed, np.linalg.LinAlgError, InputError):
        u = start
    finally:
        p[K.P_HOLD] = 0.0
        pm.set_level(pm.level)
    return u


def _lock_from(pm: _PeriodMap, sol: PeriodicSolution, step: float, t0: float, final=True):
    """The lock near the record ``sol`` on ``pm``'s loop: ``(ClosedLoopFloquet, _Lock | None)``."""
    u = _polish(pm, _initial_state(pm, sol, pm.gains), sol, step)
    try:
        lock = _newton(pm, u, _scales(sol, pm.gains), step, final=final)
    except _Failed as exc:
        return _result(pm, None, u, t0, message=str(exc)), None
    r = _result(pm, lock, u, t0)
    if not lock.converged:
        return r, None
    if (abs(r.omega / sol.omega - 1.0) > LOCK_MATCH
            or abs(r.amplitude / sol.amplitude - 1.0) > LOCK_MATCH):
        return replace(r, multipliers=None, stable=None,
                       message=f"the closed loop locked on another orbit (omega {r.omega:.8g} "
                               f"rad/s, X1 {r.amplitude:.8g} m; the record has {sol.omega:.8g}, "
                               f"{sol.amplitude:.8g})"), None
    return r, lock


def follow_lock(system: System, sol: PeriodicSolution, level: float, *, mode: str = "force",
                gains: PLLGains, options: PLLOptions | None = None, step: float = STEP,
                first_step: float = FOLLOW_STEP, min_step: float = FOLLOW_MIN_STEP
                ) -> ClosedLoopFloquet:
    """The lock near ``sol`` followed in the level (force N or amplitude m, geometric steps of
    at most ``first_step`` in ``ln level``, halved down to ``min_step`` where Newton fails) to
    ``level``, with the loop at ``gains``: what a PLL ramping from the lock of ``sol`` can hold
    at ``level`` and whether that is stable. Where the steps collapse (a fold of the level on
    this sheet: the locked state ends there) the result has ``stable=None`` and its ``message``
    and ``level`` say where the lock was last found."""
    t0 = time.perf_counter()
    _check_mode(mode)
    _check_record(system, sol)
    level = check_positive("level", level)
    options = options or PLLOptions()
    start = sol.force_amplitude if mode == "force" else sol.amplitude
    pm = _PeriodMap(system, gains, mode, start, options)
    r, lock = _lock_from(pm, sol, step, t0, final=False)
    if lock is None:
        return r
    scale = _scales(sol, gains)
    span = math.log(level / start)
    s, ds, u_prev, s_prev = 0.0, first_step / max(abs(span), 1e-300), None, None
    J, coords = lock.last_J, lock.coords
    u = lock.u
    while s < 1.0:
        s_new = min(1.0, s + ds)
        pm.set_level(start * math.exp(s_new * span))
        guess = u if u_prev is None else u + (u - u_prev) * ((s_new - s) / (s - s_prev))
        try:
            new = _newton(pm, guess, scale, step, J0=J, coords0=coords, final=s_new == 1.0,
                          max_jacobians=FOLLOW_JACOBIANS)
            rows, sc = new.coords[1], new.coords[2]
            # a corrector far from the predictor has left the sheet (a fold ahead); the first
            # step's predictor is the start itself, off by the step
            bound = FOLLOW_CORRECTION + (abs(span) * (s_new - s) if u_prev is None else 0.0)
            ok = new.converged and np.abs((new.u - guess)[rows] / sc).max() <= bound
        except _Failed:
            ok = False
        if not ok:
            ds *= 0.5
            if ds * abs(span) < min_step:
                pm.set_level(start * math.exp(s * span))
                last = _result(pm, None, u, t0, message="-")
                return replace(last, message=(
                    f"the lock followed from {start:.6g} ends near {pm.level:.6g} "
                    f"{'N' if mode == 'force' else 'm'} (a fold of the level on this sheet: "
                    f"no locked state beyond)"))
            continue
        u_prev, s_prev, u, s = u, s, new.u, s_new
        J, coords = new.last_J, new.coords
        ds = min(2.0 * ds, first_step / max(abs(span), 1e-300))
    return _result(pm, new, u, t0)


def locked_gains(system: System, sol: PeriodicSolution, *, mode: str = "force",
                 options: PLLOptions | None = None, slope: float | None = None) -> PLLGains:
    """The gains a stepped test would hold ``sol`` with (module docstring): the linear design
    unless the orbit's measured plant left its design point, then ``scheduled_gains`` of it.
    ``slope`` : ``dF1/dX1`` along the curve at ``sol`` for the amplitude loop's incremental rate
    (None: computed from the locked state in force mode, when the amplitude loop is scheduled)."""
    _check_mode(mode)
    options = options or PLLOptions()
    cl = ClosedLoop(system, options)
    plant, linear = cl.plant, cl.gains
    if linear.design == "override":
        return linear
    m = measure(plant, sol.omega, sol.force_amplitude, sol.amplitude, None)
    if m is None or not m.far_from(linear_design_point(plant), amplitude_loop=mode == "amplitude"):
        return linear
    if mode == "amplitude":
        if slope is None:
            slope = locked_slope(system, sol, scheduled_gains(plant, m, options.design), options)
        b = plant.phi_p ** 2 / (2.0 * sol.omega)
        if np.isfinite(slope):
            m = replace(m, delta_inc=min(max(b * slope, DELTA_INC_FLOOR * m.delta), m.delta))
        if not m.far_from(linear_design_point(plant), amplitude_loop=True):
            return linear
    return scheduled_gains(plant, m, options.design)


def locked_slope(system: System, sol: PeriodicSolution, gains: PLLGains,
                 options: PLLOptions | None = None) -> float:
    """``dF1/dX1`` of the locked state near ``sol`` in force mode at ``gains``: ``1 /
    (dX1/dF1)`` from the fixed point's sensitivity ``(I - dP/du)^-1 dP/dF1`` (the response
    filter's ``|X_1|``); NaN when the lock is not found."""
    t0 = time.perf_counter()
    options = options or PLLOptions()
    F = sol.force_amplitude
    pm = _PeriodMap(system, gains, "force", F, options)
    r, lock = _lock_from(pm, sol, STEP, t0)
    if lock is None or lock.J is None:
        return float("nan")
    u, (T, rows, s) = lock.u, lock.coords
    dF = STEP * F
    try:
        ends = []
        for sign in (1.0, -1.0):
            pm.set_level(F + sign * dF)
            ends.append(pm(u)[0])
        dxi = np.linalg.solve(np.eye(rows.size) - lock.J, (ends[0][rows] - ends[1][rows]) / (2.0 * dF * s))
    except (_Failed, np.linalg.LinAlgError):
        return float("nan")
    du = T @ dxi
    cl, H = pm.cl, pm.cl.H
    a, b = u[cl.i_cx + 1], u[cl.i_cx + 1 + H]
    dX = (a * du[cl.i_cx + 1] + b * du[cl.i_cx + 1 + H]) / math.hypot(a, b)
    return float(1.0 / dX) if dX != 0.0 else float("inf")


def with_pll_stability(system: System, sol: PeriodicSolution, *, mode: str = "force",
                       gains: PLLGains | None = None, options: PLLOptions | None = None
                       ) -> PeriodicSolution:
    """``sol`` with ``pll_stable``, ``pll_floquet`` and ``settings["pll_stability"]`` (the
    :meth:`ClosedLoopFloquet.summary`) of :func:`closed_loop_floquet`; a record that is not a
    converged baseline orbit is returned unchanged, and one of a system no PLL can be designed
    for (an undamped linear mode) gets ``settings["pll_stability"] = {"mode", "stable": None,
    "message"}``."""
    try:
        _check_record(system, sol)
    except InputError:
        return sol
    try:
        r = closed_loop_floquet(system, sol, mode=mode, gains=gains, options=options)
    except InputError as exc:
        return replace(sol, settings=dict(sol.settings, pll_stability=dict(
            mode=mode, stable=None, message=f"no PLL design: {exc}")))
    return replace(sol, pll_stable=r.stable, pll_floquet=r.multipliers,
                   settings=dict(sol.settings, pll_stability=r.summary()))
