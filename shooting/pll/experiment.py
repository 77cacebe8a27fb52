"""A simulated PLL force-appropriation test: step the level, settle, hold, capture, repeat.

For each level of the list (force amplitudes in N, or response amplitudes in m in amplitude
mode) the run

1. ramps the level with a half-cosine over ``T_r = ramp_factor (-ln 0.05) / delta_p`` (the 5 %
   settling time of the linear plant, reference ``shared/reference/pll.md``);
2. waits until the period mean of the PLL's own phase error stays under ``settle_tol`` and the
   period mean of ``Omega`` drifts by less than ``drift_tol * omega_0`` per period, for
   ``settle_periods`` consecutive periods (time budget ``T_r + budget_factor / delta_p``);
3. holds ``Omega`` (its last period mean) and the force level, lets the open-loop response become
   periodic (the per-period change of its Fourier coefficients, divided by ``1 - rho``,
   ``rho = exp(-delta_p 2 pi / Omega)``, under ``hold_tol`` relative), then captures
   ``capture_periods`` periods at S uniform phase samples and takes their exact Fourier
   coefficients (measured, i.e. noisy, force and response); the capture is an orbit only if
   every plant state (structure, sliders, shaker) returns to itself over the window, within
   ``CAPTURE_FACTOR * hold_tol`` of a periodic state (``shooting.plant.distance.capture_distance``), else
   the level is ``NOT_PERIODIC`` and records nothing;
4. releases the loops without a bump and moves to the next level.

A settled level becomes a ``PeriodicSolution`` (``solver="pll"``, ``residual`` = the captured
orbit's lag error from 90 degrees, rad); one that does not settle in its budget is reported
``NOT_SETTLED``; a frequency at the band edge ends the run ``OUT_OF_BAND``. A settled level that
is not the continuation of the previous ones (the PLL lost lock on the way, or the amplitude or
frequency left the trend of the last two points by more than ``jump_ratio`` times the last
increment plus ``jump_floor`` relative) is recorded with status ``JUMPED``, as a real test shows a jump.

Lock supervisor (amplitude mode, once the run has locked): the phase loop is the fast inner loop
and the amplitude loop must not act on an unlocked phase. Past a fold in X1 the locked orbit
leaves its sheet; when a period's ``|eps|`` exceeds ``unlock_phase`` while its mean ``Omega``
moves by more than ``unlock_drift`` relative, the amplitude loop is frozen and the force of the
last locked period held; the phase loop re-acquires resonance at that force (period-mean
``|eps| < relock_tol`` for ``settle_periods`` periods), the gains are redesigned from the
re-acquired orbit, and the amplitude loop resumes towards the level (at most ``max_reacquire``
times). A level that then settles more than ``jump_floor`` relative in Omega away from where
lock was lost is ``JUMPED``; its message lists every loss and re-acquisition.

With a shaker (``run_experiment(..., shaker=ShakerParams)``, paper Section 6) the plant is the
structure on the stinger and shaker (``shooting.pll.ec_loop``): the level is the DAQ voltage
amplitude (``mode="voltage"``, V) or the amplitude loop sets it (``mode="amplitude"``), the
phase is locked on the measured stinger force, and the records are ``scenario="ec"`` with the
stinger force in ``f_*`` and the voltage, armature and current in ``signals``. The time scales
come from the slower of the coupled plant and the filter (``ShakerClosedLoop.rate``). After the
first settled level the gains follow the plant the filters measure also during a transition
(``shooting.pll.ec_loop``, Gain scheduling): slip onset changes it 40x within one voltage step.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from systems import Branch, InputError, PeriodicSolution, Status, System
from systems.errors import check_finite, check_int, check_positive
from systems.fourier import from_samples
from systems.limits import check_level

from ..plant.distance import capture_distance
from .loop import ClosedLoop, PLLOptions
from .design import LN_FIVE_PERCENT
from .schedule import DELTA_INC_FLOOR, linear_design_point, measure, scheduled_gains
from .stability import ClosedLoopFloquet, follow_lock, with_pll_stability

MODES = ("force", "amplitude", "voltage")
UNITS = {"force": "N", "amplitude": "m", "voltage": "V"}
# A captured window is a periodic orbit when every plant state's distance from periodicity
# predicted from its drift over the window (shooting.plant.distance.capture_distance) is at most
# CAPTURE_FACTOR * hold_tol: the hold test bounds the same distance for the displacement's
# coefficients by hold_tol, the check covers every plant state (velocities, sliders, shaker).
# The filters and PI integrators are not checked: held, they act on neither the plant nor the
# record (taken from the plant's samples and the measured channels).
# Measured on the PLL acceptance runs (tests/crossval/test_pll_acceptance.py,
# test_pll_ec_acceptance.py) at the default hold_tol = 1e-8: at most 1.3e-8 with the ideal
# exciter, 1.7e-7 with the shaker (the round-off of the stinger rate, a 1e-9 m/s state), 6x
# below the tolerance; a capture after a one-period hold of a loosely settled level: 5e-2.
CAPTURE_FACTOR = 100.0
# Absolute floor of a state's size (the integration tolerance of the closed loop)
CAPTURE_ATOL = 1e-12


@dataclass(frozen=True, kw_only=True)
class ExperimentOptions:
    """Experiment settings (see the module docstring for their roles).

    settle_tol : rad.  settle_periods : consecutive periods.  drift_tol : relative per period.
    ramp_factor, budget_factor : multiples of the plant's time scales.  hold_tol : relative
    predicted distance from periodicity.  max_hold_factor : hold budget in units of
    ``1/delta_p``.  capture_periods : periods averaged.  harmonics : N of the records.
    jump_phase : |eps| (rad) during a transition that counts as loss of lock.  jump_ratio,
    jump_floor : a jump leaves the trend by more than ``jump_ratio`` increments plus
    ``jump_floor`` relative.  unlock_phase, unlock_drift : |eps| (rad) and relative change of
    the period-mean Omega in one period above which the amplitude loop is frozen and the force
    held while the phase loop re-acquires (lock supervisor, module docstring).
    relock_tol : period-mean |eps| (rad) for ``settle_periods`` periods that counts as
    re-acquired.  max_reacquire : re-acquisitions a level may take.  snr_db : measurement
    signal-to-noise ratio in dB (None: no noise) on force and response, relative to their
    fundamental rms.  seed : noise seed.
    record_per_period : history samples per period (divides ``pll.steps_per_period``).
    schedule : redesign the gains from the plant measured at each settled level
    (``shooting.pll.schedule``); off when ``pll`` overrides a gain.
    closed_loop : predict each level from the closed loop's Floquet multipliers
    (``shooting.pll.stability``; ideal exciter only): a settled record gets ``pll_stable`` and
    ``pll_floquet`` at the gains that held it, and a level that did not settle on the branch of
    the previous one gets ``LevelResult.followed`` (0.4 to 1 s a level, about as many one-period
    passes as the level simulated; 2 to 10 s for a followed one).
    """

    pll: PLLOptions = field(default_factory=PLLOptions)
    settle_tol: float = 1e-6
    settle_periods: int = 20
    drift_tol: float = 1e-9
    ramp_factor: float = 1.0
    budget_factor: float = 60.0
    hold_tol: float = 1e-8
    max_hold_factor: float = 20.0
    capture_periods: int = 4
    harmonics: int = 15
    jump_phase: float = 0.5 * math.pi
    jump_ratio: float = 3.0
    jump_floor: float = 0.1
    unlock_phase: float = 0.1
    unlock_drift: float = 0.04
    relock_tol: float = 1e-3
    max_reacquire: int = 8
    snr_db: float | None = None
    seed: int = 0
    record_per_period: int = 8
    schedule: bool = True
    closed_loop: bool = False

    def __post_init__(self):
        if not isinstance(self.pll, PLLOptions):
            raise InputError(f"pll must be a PLLOptions, got {type(self.pll).__name__}")
        for name in ("settle_tol", "drift_tol", "ramp_factor", "budget_factor", "hold_tol",
                     "max_hold_factor", "jump_phase", "jump_ratio", "jump_floor",
                     "unlock_phase", "unlock_drift", "relock_tol"):
            check_positive(name, getattr(self, name))
        check_int("settle_periods", self.settle_periods, 1)
        check_int("capture_periods", self.capture_periods, 1)
        check_int("max_reacquire", self.max_reacquire, 0)
        check_int("harmonics", self.harmonics, 1, self.pll.steps_per_period // 2 - 1)
        check_int("seed", self.seed, 0)
        check_int("record_per_period", self.record_per_period, 1, self.pll.steps_per_period)
        if self.pll.steps_per_period % self.record_per_period:
            raise InputError(f"record_per_period must divide steps_per_period="
                             f"{self.pll.steps_per_period}, got {self.record_per_period}")
        if self.snr_db is not None:
            check_finite("snr_db", self.snr_db)
        for name in ("schedule", "closed_loop"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"{name} must be True or False, got {getattr(self, name)!r}")

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "pll"}
        d["pll"] = self.pll.as_dict()
        return d


@dataclass(frozen=True, kw_only=True)
class LevelResult:
    """One level of the run: the requested ``level`` (N or m), its ``status``, the captured
    ``solution`` (None unless settled), the time (s) and periods spent ramping and settling,
    holding and capturing, and the largest ``|eps|`` (rad) after the ramp started; ``gains``
    (``PLLGains`` fields) are the loops' at the end of the settling, those that held the level
    or failed to (the closed loop of ``shooting.pll.stability``). ``followed`` (with
    ``ExperimentOptions.closed_loop``, a level that did not settle on the branch of the previous
    settled one): ``shooting.pll.stability.follow_lock`` of that level's lock to this level at
    the gains the level started with: unstable, or ending at a fold, where the test lost it."""

    level: float
    status: Status
    solution: PeriodicSolution | None
    t_start: float
    t_end: float
    settle_periods: int
    hold_periods: int
    max_eps: float
    message: str = ""
    gains: dict = field(default_factory=dict)
    followed: ClosedLoopFloquet | None = None


@dataclass(frozen=True, kw_only=True)
class PLLRun:
    """A whole experiment: the settled points as a ``Branch`` (``solver="pll"``), every level's
    outcome, and the time histories ``history[name]`` (``t`` s, ``omega`` rad/s, ``eps`` rad,
    ``amplitude`` m (filter estimate), ``force`` N), sampled ``record_per_period`` times a
    period."""

    system: str
    mode: str
    branch: Branch
    levels: tuple
    history: dict
    gains: dict
    settings: dict

    @property
    def jumped(self) -> bool:
        return any(lv.status is Status.JUMPED for lv in self.levels)


def _noise(rng, n_steps, cl: ClosedLoop, snr_db):
    if snr_db is None:
        return None
    scale = 10.0 ** (-snr_db / 20.0) / math.sqrt(2.0)
    sig = np.array([cl.measured_force_amplitude(), cl.amplitude_estimate()]) * scale
    return rng.standard_normal((2, n_steps + 2)) * sig[:, None]


class _Runner:
    def __init__(self, system, mode, options, progress, shaker=None):
        self.system, self.mode, self.o = system, mode, options
        self.progress = progress
        if shaker is None:
            self.cl = ClosedLoop(system, options.pll)
        else:
            from .ec_loop import ShakerClosedLoop

            self.cl = ShakerClosedLoop(system, shaker, options.pll)
        self.delta = self.cl.rate
        self.design_point = (linear_design_point(self.cl.plant) if shaker is None
                             else self.cl.design_point())
        self.omega_lock = None
        self._amplitude_before = None   # (t s, X1 m) at the last period end, online scheduling
        self.rng = np.random.default_rng(options.seed)
        self.hist = {k: [] for k in ("t", "omega", "eps", "amplitude", "force")}
        # the lock supervisor acts once the run has locked (from rest the filters are empty)
        self.locked = False
        self.reacquired = []

    def _period(self, samples):
        from ._kernels import R_EPS, R_LEVEL, R_OMEGA, R_T, R_XEST

        cl = self.cl
        noise = _noise(self.rng, cl.options.steps_per_period, cl, self.o.snr_db)
        tau, U, rec = cl.advance(1, samples, noise)
        r = self.o.record_per_period
        sub = rec[samples // r - 1::samples // r]
        for key, col in (("t", R_T), ("omega", R_OMEGA), ("eps", R_EPS), ("amplitude", R_XEST),
                         ("force", R_LEVEL)):
            self.hist[key].append(sub[:, col])
        return U, rec

    def settle(self, target):
        """Ramp to ``target`` and wait for lock. Returns (status, periods, max_eps, message);
        ``self.reacquired`` lists the lock supervisor's re-acquisitions of this level as
        ``((X1 m, Omega rad/s, F N) where lock was lost, the same where it was re-acquired)``."""
        from ._kernels import R_EPS, R_LEVEL, R_OMEGA

        cl, o = self.cl, self.o
        supervised = self.mode == "amplitude" and self.locked
        t_r = o.ramp_factor * LN_FIVE_PERCENT / self.delta
        cl.ramp_to(target, t_r, amplitude_mode=self.mode == "amplitude")
        t_end_ramp = cl.t + t_r
        deadline = cl.t + t_r + o.budget_factor / self.delta
        lo, hi = (b * cl.omega0 for b in cl.options.band)
        count, periods, max_eps, last, eps_mean = 0, 0, 0.0, None, float("nan")
        self.reacquired, gated, state = [], False, self._state()
        while cl.t < deadline:
            t0, z0 = cl.t, cl.u[cl.i_z]
            U, rec = self._period(o.record_per_period)
            periods += 1
            if not np.all(np.isfinite(cl.u)):
                return Status.NOT_FINITE, periods, max_eps, cl.failure or "the simulation diverged"
            om = rec[:, R_OMEGA]
            eps_max = float(np.abs(rec[:, R_EPS]).max())
            max_eps = max(max_eps, eps_max)
            # exact period means from the integrated states: z' = eps, t over one 2 pi of tau
            dt = cl.t - t0
            eps_mean = (cl.u[cl.i_z] - z0) / dt
            om_mean = 2.0 * math.pi / dt
            if om.min() <= lo * (1 + 1e-12) or om.max() >= hi * (1 - 1e-12):
                return (Status.OUT_OF_BAND, periods, max_eps,
                        f"Omega reached the band edge ({om.min():.6g}..{om.max():.6g} rad/s)")
            if (supervised and not gated and eps_max > o.unlock_phase and last is not None
                    and abs(om_mean - last) > o.unlock_drift * last):
                # the phase is unlocked and Omega runs away (the orbit left its sheet: Jenkins
                # past its first fold, 9 % a period at |eps| = 0.1 rad; a normal ramp past the
                # Duffing force maximum reaches 0.29 rad but at most 2 % a period): freeze the
                # amplitude loop, hold the force of the last locked period, let the phase loop
                # re-acquire
                if len(self.reacquired) >= o.max_reacquire:
                    return (Status.NOT_SETTLED, periods, max_eps,
                            f"lost lock {len(self.reacquired) + 1} times")
                lost, gated, count, last = state, True, 0, None
                cl.ramp_to(lost[2], 1.0, amplitude_mode=False)
                deadline = cl.t + o.budget_factor / self.delta
                continue
            if gated:
                count = count + 1 if abs(eps_mean) < o.relock_tol else 0
                if count >= o.settle_periods:
                    # re-acquired at this force: gains for the new orbit, amplitude loop resumed
                    state = self._state()
                    self.reacquired.append((lost, state))
                    self._retune(om_mean, state[2], state[0])
                    cl.ramp_to(target, t_r, amplitude_mode=True)
                    t_end_ramp = cl.t + t_r
                    deadline = cl.t + t_r + o.budget_factor / self.delta
                    gated, count, last = False, 0, None
                continue
            if self._retune_online(om_mean):
                # the gains follow the plant through the transition (slip onset: the
                # structural rate grows 40x within one level); the level ramp restarts
                cl.ramp_to(target, max(t_end_ramp - cl.t, dt), amplitude_mode=self.mode == "amplitude")
                t_end_ramp = max(t_end_ramp, cl.t + dt)
                deadline = max(deadline, cl.t + o.budget_factor / self.delta)
                count, last = 0, None
                continue
            state = self._state()
            ok = (cl.t >= t_end_ramp and abs(eps_mean) < o.settle_tol
                  and last is not None and abs(om_mean - last) < o.drift_tol * cl.omega0)
            count = count + 1 if ok else 0
            last = om_mean
            if count >= o.settle_periods:
                self.omega_lock = om_mean
                self.force_lock = float(np.mean(rec[:, R_LEVEL]))
                self.locked = True
                return Status.CONVERGED, periods, max_eps, ""
        what = "re-acquiring lock" if gated else "period-mean phase error"
        return (Status.NOT_SETTLED, periods, max_eps,
                f"{what}: {eps_mean:.3g} rad after {periods} periods")

    def _retune_online(self, omega) -> bool:
        """With the shaker, once a level has settled (from rest the filters' estimates are not
        a plant yet): redesign the gains for the plant the filters measure now
        (``ShakerClosedLoop.measured_plant``, the growth of X1 over the last period) when it
        left the design point (the ideal-exciter loop reschedules at settled levels only).
        True when it did."""
        cl = self.cl
        if not (self.o.schedule and cl.gains.design != "override" and cl.scenario == "ec"
                and self.omega_lock is not None):
            return False
        now, before = (cl.t, cl.amplitude_estimate()), self._amplitude_before
        self._amplitude_before = now
        if before is None or not (now[1] > 0.0 and before[1] > 0.0):
            return False
        m = cl.measured_plant(omega, math.log(now[1] / before[1]) / (now[0] - before[0]))
        if m is None or not m.far_from(self.design_point, amplitude_loop=False):
            return False
        cl.retune(m)
        self.design_point, self.delta = m, cl.rate
        return True

    def _state(self):
        """(X1 estimate m, Omega rad/s, F N) now."""
        return (self.cl.amplitude_estimate(), self.cl.frequency(), self.cl.level())

    def _retune(self, omega, force, amplitude):
        """Gains for the plant measured at a re-acquired orbit (filter estimates) when its
        frequency or secant rate left the design point (as after a settled level); the
        amplitude loop is designed for the slowest incremental rate (``DELTA_INC_FLOOR``): there
        is no second point on this sheet yet."""
        cl = self.cl
        if not (self.o.schedule and cl.gains.design != "override" and cl.scenario == "baseline"):
            return
        m = measure(cl.plant, omega, force, amplitude, None)
        if m is None or not m.far_from(self.design_point, amplitude_loop=False):
            return
        m = replace(m, delta_inc=DELTA_INC_FLOOR * m.delta)
        cl.hold(omega, force)
        cl.set_gains(scheduled_gains(cl.plant, m, cl.options.design))
        cl.release()
        self.design_point = m

    def capture(self, target):
        """Hold, wait for periodicity, capture; returns (PeriodicSolution, hold periods, the
        captured window's distance from a periodic state, ``shooting.plant.distance.capture_distance``)."""
        from ._kernels import R_FM, R_XM

        cl, o = self.cl, self.o
        N = o.harmonics
        force = target if self.mode in ("force", "voltage") else self.force_lock
        cl.hold(self.omega_lock, force)
        S = cl.capture_samples()
        n = self.system.n_dof
        rho = math.exp(-self.delta * 2.0 * math.pi / self.omega_lock)
        prev, holds = None, 0
        max_hold = int(o.max_hold_factor / self.delta * self.omega_lock / (2.0 * math.pi)) + 1
        while holds < max_hold:
            U, rec = self._period(S)
            holds += 1
            c, s = from_samples(np.roll(U[:, :n], 1, axis=0), N)
            cur = np.concatenate([c.ravel(), s.ravel()])
            if prev is not None:
                scale = max(np.abs(cur).max(), 1e-300)
                if np.abs(cur - prev).max() / (1.0 - rho) < o.hold_tol * scale:
                    break
            prev = cur
        xs, fs, chs, ys = [], [], [], []
        n_p = cl.n_plant
        y_start = cl.u[:n_p].copy()
        for _ in range(o.capture_periods):
            U, rec = self._period(S)
            ys.append(U[:, :n_p])
            x = np.array(U[:, :n])
            x[:, self.system.response_dof] = rec[:, R_XM]
            f = np.zeros((S, n))
            f[:, self.system.drive_dof] = rec[:, R_FM]
            xs.append(from_samples(np.roll(x, 1, axis=0), N))
            fs.append(from_samples(np.roll(f, 1, axis=0), N))
            chs.append({k: from_samples(np.roll(v, 1), N) for k, v in cl.capture_channels(U, rec).items()})
        xc, xsn = (np.mean([a[i] for a in xs], axis=0) for i in (0, 1))
        fc, fsn = (np.mean([a[i] for a in fs], axis=0) for i in (0, 1))
        channels = {k: tuple(np.mean([c[k][i] for c in chs], axis=0) for i in (0, 1)) for k in chs[0]}
        (xc, xsn), (fc, fsn), signals = cl.finish_capture((xc, xsn), (fc, fsn), channels)
        sol = PeriodicSolution(system=self.system.name, solver="pll", scenario=cl.scenario,
                               omega=self.omega_lock, x_cos=xc, x_sin=xsn, f_cos=fc, f_sin=fsn,
                               drive_dof=self.system.drive_dof,
                               response_dof=self.system.response_dof, status=Status.CONVERGED,
                               signals=signals)
        distance, _ = capture_distance(cl.model, y_start, cl.u[:n_p], np.concatenate(ys),
                                       rho ** o.capture_periods, CAPTURE_ATOL)
        return sol, holds, distance

    def resume(self, sol, previous):
        """Close the loops after the capture of ``sol``, with gains redesigned from it when
        ``options.schedule`` and its measured plant left the current design point
        (``shooting.pll.schedule``). ``previous`` : ``(F1, X1)`` of the settled level before on
        the same branch, or None. After a jump the sheet's incremental rate is unknown: the
        amplitude loop is designed for the slowest one (``DELTA_INC_FLOOR``), as after a
        re-acquisition."""
        if self.o.schedule and self.cl.gains.design != "override":
            m = measure(self.cl.plant, sol.omega, sol.force_amplitude, sol.amplitude, previous)
            if m is not None and sol.status is Status.JUMPED:
                m = replace(m, delta_inc=DELTA_INC_FLOOR * m.delta)
            if m is not None and m.far_from(self.design_point,
                                            amplitude_loop=self.mode == "amplitude"):
                self.cl.set_gains(self.cl.scheduled_gains(m) if self.cl.scenario == "ec"
                                  else scheduled_gains(self.cl.plant, m, self.cl.options.design))
                self.design_point = m
                # with the shaker the filter sets the time scales, and it follows omega
                self.delta = self.cl.rate
        self._amplitude_before = None
        self.cl.release()


def closed_loop_note(stable, summary) -> str:
    """One phrase for a record's closed-loop prediction (``pll_stable`` and its
    ``settings["pll_stability"]``)."""
    if stable is None:
        return f"closed loop: not computed ({summary.get('message') or 'not a converged orbit'})"
    return (f"closed loop {'stable' if stable else 'UNSTABLE'} (max |mu| "
            f"{summary['spectral_radius']:.6g})")


def followed_note(r) -> str:
    """One phrase for ``LevelResult.followed`` (a ``shooting.pll.stability.ClosedLoopFloquet``)."""
    if r.stable is None:
        return f"closed loop: {r.message}"
    return (f"closed loop: the previous lock followed to this level is "
            f"{'stable' if r.stable else 'UNSTABLE'} (max |mu| {r.spectral_radius:.6g} at omega "
            f"{r.omega:.6g} rad/s, X1 {r.amplitude:.6g} m, F1 {r.force:.6g} N)")


def _jump_message(before, after, why) -> str:
    head = "jumped" if before is None else (f"jumped from X1 = {before.amplitude:.6g} m, omega = "
                                            f"{before.omega:.6g} rad/s")
    return (f"{head} to X1 = {after.amplitude:.6g} m, omega = {after.omega:.6g} rad/s "
            f"(F1 {after.force_amplitude:.6g} N; {why})")


def _reacquired_message(reacquired) -> str:
    """The lock supervisor's re-acquisitions ``[((X1, Omega, F) lost, (X1, Omega, F) found)]``."""
    return "; ".join(f"lost lock at X1 = {a[0]:.6g} m, Omega = {a[1]:.6g} rad/s, force held at "
                     f"{a[2]:.6g} N, re-acquired at X1 = {b[0]:.6g} m, Omega = {b[1]:.6g} rad/s"
                     for a, b in reacquired)


def _lost_message(before, hist) -> str:
    """What the response did after the last locked orbit ``before``: a lost resonance (past a
    fold or a force maximum the orbit does not exist) shows as the amplitude running away or
    collapsing while Omega drifts."""
    amp, om = hist["amplitude"][-1], hist["omega"][-1]
    ok = np.isfinite(amp) & np.isfinite(om)
    if not ok.any():
        return "no finite record"
    a, w = amp[ok][-1], om[ok][-1]
    return (f"lost the resonance: from the locked orbit X1 = {before.amplitude:.6g} m, omega = "
            f"{before.omega:.6g} rad/s the response went to X1 = {a:.6g} m at Omega = {w:.6g} "
            f"rad/s")


def _is_jump(points, new, ratio, floor):
    """True when ``new`` (level, X, Omega) leaves the linear trend of the last two settled
    points by more than ``ratio`` times the trend's increment plus ``floor`` relative."""
    if len(points) < 2:
        return False
    (l1, x1, w1), (l2, x2, w2) = points[-2], points[-1]
    l3, x3, w3 = new
    if l2 == l1:
        return False
    s = (l3 - l2) / (l2 - l1)
    for a1, a2, a3 in ((x1, x2, x3), (w1, w2, w3)):
        pred = a2 + s * (a2 - a1)
        if abs(a3 - pred) > ratio * abs(s * (a2 - a1)) + floor * abs(a2):
            return True
    return False


def run_experiment(system: System, levels, *, mode: str = "force", shaker=None,
                   options: ExperimentOptions | None = None, progress=None) -> PLLRun:
    """Simulate a stepped PLL test of ``system`` at ``levels`` (N in force mode, V in voltage
    mode, m in amplitude mode; positive, finite). ``shaker`` : a ``systems.ShakerParams`` to
    drive the structure through (module docstring), None for an ideal exciter.
    ``progress`` : optional callable taking one line per level.

    Raises
    ------
    InputError
        Unknown ``mode``, ``"voltage"`` without a shaker or ``"force"`` with one, empty or
        non-positive ``levels``, or invalid options.
    """
    if mode not in MODES:
        raise InputError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    if (mode == "voltage") != (shaker is not None) and mode != "amplitude":
        raise InputError(f"mode {mode!r} " + ("needs a shaker (the level is its voltage)" if shaker is None
                         else "is not available with a shaker: the level is the voltage, "
                              "use mode='voltage' or 'amplitude'"))
    lv = np.atleast_1d(np.asarray(levels, dtype=float))
    if lv.ndim != 1 or lv.size == 0:
        raise InputError(f"levels must be a non-empty list of numbers, got shape {lv.shape}")
    for x in lv:
        check_level("level", x)
    o = options or ExperimentOptions()
    run = _Runner(system, mode, o, progress, shaker)
    results, sols, trend = [], [], []
    predict, prev = o.closed_loop and shaker is None, None
    stop, message = Status.TARGET_REACHED, ""
    for i, target in enumerate(lv):
        t0 = run.cl.t
        gains_before = run.cl.gains
        status, periods, max_eps, msg = run.settle(float(target))
        gains = dict(run.cl.gains.__dict__)
        sol, holds = None, 0
        if status is Status.CONVERGED:
            sol, holds, distance = run.capture(float(target))
            if not distance <= CAPTURE_FACTOR * o.hold_tol:
                status, sol = Status.NOT_PERIODIC, None
                msg = (f"the captured periods are {distance:.3g} (relative) from a periodic state "
                       f"(tolerance {CAPTURE_FACTOR * o.hold_tol:.3g}): a transient had not "
                       f"decayed after {holds} hold periods")
                run.cl.release()
        if sol is not None:
            level_now = {"force": sol.force_amplitude, "amplitude": sol.amplitude,
                         "voltage": float(target)}[mode]
            point = (level_now, sol.amplitude, sol.omega)
            # the trend of the settled levels, also across a level that lost the resonance
            # re-acquired away from where lock was lost: on another sheet of the curve
            away = bool(run.reacquired) and (abs(sol.omega - run.reacquired[0][0][1])
                                             > o.jump_floor * run.reacquired[0][0][1])
            if away or (i > 0 and (max_eps > o.jump_phase
                                   or _is_jump(trend, point, o.jump_ratio, o.jump_floor))):
                status = Status.JUMPED
                why = (_reacquired_message(run.reacquired) if run.reacquired
                       else f"lost lock on the way, max |eps| {max_eps:.3g} rad" if max_eps > o.jump_phase
                       else "left the trend of the previous points")
                msg = _jump_message(sols[-1] if sols else None, sol, why)
            elif run.reacquired:
                msg = _reacquired_message(run.reacquired)
            # the incremental plant comes from two settled levels on the same branch
            same = status is Status.CONVERGED and i > 0 and results[-1].solution is not None
            previous = (sols[-1].force_amplitude, sols[-1].amplitude) if same else None
            trend.append(point)
            lag_err = sol.phase_lag - math.pi / 2
            settings = dict(o.as_dict(), mode=mode, level=float(target), gains=run.cl.gains.__dict__,
                            settle_periods=periods, hold_periods=holds, t_end=run.cl.t,
                            capture_distance=distance)
            if shaker is not None:
                settings.update(shaker=asdict(shaker), steps_last_period=run.cl.last_steps)
            sol = replace(sol, status=status, residual=abs(lag_err), settings=settings)
            if predict:
                sol = with_pll_stability(system, sol, mode=mode, gains=run.cl.gains, options=o.pll)
            sols.append(sol)
            run.resume(sol, previous)
        elif sols and status is not Status.NOT_PERIODIC:
            msg = f"{msg}; {_lost_message(sols[-1], run.hist)}"
        followed = None
        if predict and status is not Status.CONVERGED and prev is not None:
            followed = follow_lock(system, prev, float(target), mode=mode, gains=gains_before,
                                   options=o.pll)
        if sol is not None:
            prev = sol
        results.append(LevelResult(level=float(target), status=status, solution=sol, t_start=t0,
                                   t_end=run.cl.t, settle_periods=periods, hold_periods=holds,
                                   max_eps=max_eps, message=msg, gains=gains, followed=followed))
        if progress:
            unit = UNITS[mode]
            if sol is not None:
                progress(f"level {i + 1}/{lv.size} {target:.6g} {unit}: {status.value}; "
                         f"omega {sol.omega:.10g} rad/s, X1 {sol.amplitude:.8g} m, "
                         f"F1 {sol.force_amplitude:.8g} N, lag error {sol.residual:.2e} rad, "
                         f"{periods} + {holds} + {o.capture_periods} periods, max |eps| {max_eps:.2g} rad"
                         + (f"; {closed_loop_note(sol.pll_stable, sol.settings.get('pll_stability', {}))}"
                            if predict else ""))
            else:
                progress(f"level {i + 1}/{lv.size} {target:.6g} {unit}: {status.value} ({msg})")
            if followed is not None:
                progress(f"  {followed_note(followed)}")
        if status in (Status.OUT_OF_BAND, Status.NOT_FINITE):
            stop, message = status, f"level {i + 1} ({target:.6g}): {msg}"
            break
    else:
        if any(r.status is Status.NOT_SETTLED for r in results):
            message = "some levels did not settle"
        if any(r.status is Status.NOT_PERIODIC for r in results):
            message = (message + "; " if message else "") + "some captures were not periodic"
    history = {k: np.concatenate(v) if v else np.zeros(0) for k, v in run.hist.items()}
    return PLLRun(system=system.name, mode=mode, branch=Branch(solutions=tuple(sols), stop=stop,
                                                                message=message),
                  levels=tuple(results), history=history, gains=dict(run.cl.gains.__dict__),
                  settings=o.as_dict())


def solve_point(system: System, *, amplitude=None, force=None, voltage=None, scenario="baseline",
                harmonics=15, resonant=None, shaker=None, guess=None,
                options: ExperimentOptions | None = None) -> PeriodicSolution:
    """The locked orbit of a one-level PLL test, with the signature of the solver contract
    (``docs/dev/solver-api.md``): ``force`` steps the force from rest (baseline); ``voltage``
    steps the shaker voltage from rest (scenario ``"ec"``, ``shaker`` default
    ``systems.make_shaker()``); ``amplitude`` runs the amplitude loop to that X1 (either
    scenario). A level that does not lock returns a solution-less status as a
    ``PeriodicSolution`` of zeros with that status. ``guess`` is not used (a test starts from rest).

    Raises
    ------
    InputError
        Not exactly one level; ``voltage`` or a shaker outside scenario ``"ec"``, ``force`` in
        it, another scenario, or resonant harmonics other than (1,) (the PLL controls the
        fundamental).
    """
    if scenario not in ("baseline", "ec"):
        raise InputError(f"the simulated PLL runs scenario 'baseline' (ideal exciter) or 'ec' "
                         f"(shaker), got {scenario!r}")
    if scenario == "baseline" and (voltage is not None or shaker is not None):
        raise InputError("voltage and shaker are for scenario 'ec' (the baseline PLL drives an "
                         "ideal exciter)")
    if scenario == "ec" and force is not None:
        raise InputError("with the shaker the PLL steps the voltage: give voltage or amplitude")
    if resonant not in (None, (1,), [1]):
        raise InputError(f"the PLL controls the fundamental only: resonant must be (1,), got {resonant!r}")
    given = [(k, v) for k, v in (("force", force), ("voltage", voltage), ("amplitude", amplitude))
             if v is not None]
    if len(given) != 1:
        raise InputError("give exactly one of amplitude, " + ("voltage" if scenario == "ec" else "force"))
    if scenario == "ec" and shaker is None:
        from systems import make_shaker

        shaker = make_shaker()
    o = options or ExperimentOptions()
    o = replace(o, harmonics=check_int("harmonics", harmonics, 1, o.pll.steps_per_period // 2 - 1))
    (mode, level), = given
    run = run_experiment(system, [check_level(mode, level)], mode=mode, shaker=shaker, options=o)
    lv = run.levels[0]
    if lv.solution is not None:
        return lv.solution
    z = np.zeros((o.harmonics + 1, system.n_dof))
    return PeriodicSolution(system=system.name, solver="pll", scenario=scenario,
                            omega=float("nan"), x_cos=z, x_sin=z, f_cos=z, f_sin=z,
                            drive_dof=system.drive_dof, response_dof=system.response_dof,
                            status=lv.status, settings=dict(o.as_dict(), mode=mode,
                                                            level=float(level), message=lv.message))
