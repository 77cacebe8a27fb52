"""The closed-loop PLL with the electrodynamic shaker in the loop (paper Section 6).

The plant is the structure + stinger + shaker of the EC shooting solver (``shooting.orbit.ec``,
``shooting.plant._shaker_kernels``), driven by the DAQ voltage ``v = V cos tau``, ``tau' = Omega``; the
phase detector's LMS filters work on the measured stinger force and the drive-point
displacement, the PI loop sets ``Omega`` as in ``shooting.pll.loop``; the level is the voltage
amplitude ``V`` (V), or the amplitude loop sets ``V`` to reach a prescribed ``X_1`` (kernels:
``shooting.pll._ec_kernels``). Gains from the closed-form design of the voltage-to-response
plant (``shooting.pll.design.shaker_plant``).

Steps. The shaker's electrical pole and stinger mode are 3-4 decades faster than the structure,
so the steps are fixed and sized from the stability function at the fastest eigenvalue, as in
``shooting.plant.shaker`` (``ShakerModel.fixed_step``): the stable time step ``h_t`` does not depend on
``Omega``, the number of steps per period does. :meth:`ShakerClosedLoop.advance` integrates
each period in ``CHUNKS_PER_PERIOD`` chunks of ``S / CHUNKS_PER_PERIOD`` steps, with
``S = ceil(2 pi / (Omega_low h_t))`` rounded up to a multiple of ``PLLOptions.steps_per_period``
(so every sample grid of the experiment falls on steps) and ``Omega_low = (1 -
FREQUENCY_MARGIN) Omega`` at the chunk's start, leaving room for the frequency to fall during
the chunk. The phase loop is open for the first ``OPEN_START / omega_LP`` seconds
(``shooting.pll._kernels``, ``P_CLOSE_AT``): empty filters have no phase, and the swings of
``Omega`` they cause would leave the stability region. Measurement noise keeps its grid of
``steps_per_period`` values a period.

While the loops are held (the hold test and the capture) the steps are ``CAPTURE_REFINEMENT``
times finer: the captured samples are step-end values, which for the stiff shaker states are
accurate only well inside the stability region.

Gain scheduling. The linear design has the structure's linear rate ``delta_s`` (0.005 1/s for
the stuck Jenkins oscillator); once the element slips the measured rate grows by two to three
orders of magnitude within one voltage step (0.21 1/s at 1.0 V, 1.8 1/s at 2.3 V) and the
stuck gains slew far too slowly to follow. After the first settled level, each period of a
transition the loop measures the plant from its filters
(:meth:`ShakerClosedLoop.measured_plant`: ``omega`` the period-mean frequency, ``delta_s =
phi^2 F_1 sin(theta) / (2 omega X_1) - X_1'/X_1`` from the slow flow of the fundamental:
steady, the equivalent viscous damping, at the 90 degree lock
``shooting.pll.schedule.measure``'s secant rate; the growth term matters while the level
ramps, when the stinger force leads the response), and when ``omega`` or ``delta_s`` left the design point by more than ``schedule.RETUNE_RATIO`` it redesigns
(:meth:`ShakerClosedLoop.scheduled_gains`): the coupled plant of the single-mode equivalent
linear structure (``design.equivalent_shaker_plant``: modal stiffness ``omega^2``, damping
``2 delta_s``) on the shaker gives ``delta_p`` and the amplitude input gain, the filter cut-off
is ``DEFAULT_LP_RATIO omega`` and the gains are the linear design's
(``design.shaker_gains``: ``delta_p`` capped at ``DBAR_MAX omega_LP``, conservative where
the optimal ``lambda_I`` does not exist), so at the linear mode they are the linear gains. The
switch is bumpless (:meth:`ShakerClosedLoop.retune`) and the experiment restarts the level's
ramp. From rest the filters are empty and measure nothing, so the first level keeps the linear
design.

Records. The captured orbit is shifted in time so that the stinger-force fundamental is a
positive cosine (the record convention of ``docs/dev/solver-api.md``); ``signals`` carries
``"voltage"``, ``"armature"`` (``x_a``, m) and ``"current"`` (A) sampled with the orbit.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from systems import InputError, System
from systems.fourier import time_shift
from systems.shaker import ShakerParams

from ..engine.integrator import integrate
from ..plant import _layout as SL
from ..plant.shaker import ShakerModel
from .loop import ClosedLoop, PLLOptions, fixed_steps, loop_parameters, stop_reason
from .design import (DEFAULT_LP_RATIO, equivalent_shaker_plant, override_gains, shaker_gains,
                         shaker_plant)
from .design import PLLGains
from .schedule import MeasuredPlant

# The frequency may fall by this fraction within one chunk before the fixed step leaves the
# stability region (ShakerModel.fixed_step already keeps a 0.8 safety factor).
FREQUENCY_MARGIN = 0.2
# Chunks a period is integrated in, each with the step count of the frequency at its start.
CHUNKS_PER_PERIOD = 8
# Steps are this many times finer while the loops are held (hold test and capture): at the
# stability-sized step the step-end values of the stiff states (stinger deflection, current)
# are off by ~2e-6 of the stinger force (measured: Duffing, 10 V, sandia_50lbf), while
# the quadratures inside the steps that the filters and the shooting solver see are exact;
# refined 2x and 4x the error falls to 1e-8 and 4e-10.
CAPTURE_REFINEMENT = 4
# The phase loop stays open for this many filter time constants 1/omega_LP after the start:
# the phase of nearly empty filters swings over +-pi, which would drive Omega far below the
# frequency the steps are sized for.
OPEN_START = 3.0


class ShakerClosedLoop(ClosedLoop):
    """State and parameters of one closed-loop simulation of ``system`` on ``shaker`` (at rest,
    filters empty, ``Omega = omega_0``, voltage 0). Same controls as :class:`ClosedLoop`; the
    level is the voltage amplitude (V), the amplitude gains are in V/m.

    The gains are designed for ``shooting.pll.design.design_plant(plant)`` (the coupled plant
    decays 30 to 1000 times faster than the filter cut-off for the public shakers; the design
    caps that); ``options.design = "optimal"`` falls back to ``"conservative"`` when the optimal
    ``lambda_I`` does not exist, as there; ``gains.design`` records the one used.
    """

    scenario = "ec"

    def __init__(self, system: System, shaker: ShakerParams, options: PLLOptions | None = None):
        from . import _ec_kernels as E
        from . import _kernels as K

        if not isinstance(shaker, ShakerParams):
            raise InputError(f"shaker must be a systems.ShakerParams, got {type(shaker).__name__}")
        self._K, self._E = K, E
        self.system, self.shaker = system, shaker
        self.options = o = options or PLLOptions()
        self.plant = shaker_plant(system, shaker)
        g = shaker_gains(self.plant, omega_lp=o.omega_lp, design=o.design)
        self.gains = override_gains(g, kp=o.kp, ki=o.ki, kp_amp=o.kp_amp, ki_amp=o.ki_amp)
        self.omega0 = self.plant.omega_s
        self.ec_model = ShakerModel.from_system(system, shaker)
        self.model = self.ec_model.structure
        fp_s, ip_s = self.ec_model.params(self.omega0, (0.0, 0.0), None)
        n_y, H = self.ec_model.n_y, o.filter_harmonics
        nc = 2 * H + 1
        self.i_t, self.i_cf, self.i_cx = n_y, n_y + 1, n_y + 1 + nc
        self.i_z, self.i_za = n_y + 1 + 2 * nc, n_y + 2 + 2 * nc
        self.n_u = n_y + 3 + 2 * nc
        self.H = H
        self._fp_plant, self._fp0 = fp_s, fp_s.size
        st = self.model
        lay = np.zeros(K.N_LAYOUT, dtype=np.int64)
        lay[K.L_FP0], lay[K.L_NPLANT], lay[K.L_RESP], lay[K.L_H] = fp_s.size, n_y, st.response_dof, H
        lay[K.L_T], lay[K.L_CF], lay[K.L_CX] = self.i_t, self.i_cf, self.i_cx
        lay[K.L_Z], lay[K.L_ZA], lay[K.L_NOISE], lay[K.L_NNOISE] = self.i_z, self.i_za, -1, 0
        lay[K.L_FORCE] = SL.fp_shaker(st.n_dof, st.n_epar) + SL.SH_V_C
        self._lay = lay
        # ip_s ends with the EC kernel's harmonics count (-1, no quadratures): keep it last
        self.ip = np.concatenate([ip_s[:-1], lay, ip_s[-1:]]).astype(np.int64)
        self.p = loop_parameters(K, self.gains, self.omega0, o)
        self.p[K.P_CLOSE_AT] = OPEN_START / self.gains.omega_lp
        self.u = np.zeros(self.n_u)
        self.modes = np.zeros(st.n_modes, dtype=np.int64)
        self.failure: str | None = None
        self.time_step = self.ec_model.fixed_step(1.0, o.tableau)
        self.last_steps = 0

    # --- what the experiment needs to know about the plant -------------------------------
    def design_point(self) -> MeasuredPlant:
        """The measured plant the linear gains are designed for: the structure's linear mode
        (``shooting.pll.schedule.measure`` gives the *structural* rate from the stinger force)."""
        p = self.plant
        return MeasuredPlant(omega=p.omega_s, delta=p.delta_s, delta_inc=p.delta_s)

    def scheduled_gains(self, m: MeasuredPlant) -> PLLGains:
        """Gains for the plant ``m`` measured at a locked orbit (module docstring, Gain
        scheduling): :func:`shaker_gains` of the coupled plant of the equivalent linear
        structure (``omega = m.omega``, ``delta_s = m.delta``) with the filter cut-off
        ``DEFAULT_LP_RATIO m.omega``, as the linear design at the linear mode."""
        plant = equivalent_shaker_plant(self.shaker, omega=m.omega, delta_s=m.delta,
                                        phi=self.plant.phi_ex)
        g = shaker_gains(plant, omega_lp=DEFAULT_LP_RATIO * m.omega, design=self.options.design)
        return replace(g, design="scheduled")

    def measured_plant(self, omega: float, growth: float = 0.0) -> MeasuredPlant | None:
        """The plant from the filters now, locked or not: the structural rate from the slow
        flow of the fundamental, ``2 omega (X_1' + delta_s X_1) = phi^2 F_1 sin(theta)``, i.e.
        ``delta_s = phi^2 F_1 sin(theta) / (2 omega X_1) - growth`` with ``growth = X_1'/X_1``
        (1/s; the stinger force leads the response while it grows). Steady, it is the
        fundamental's equivalent viscous damping, and at the 90 degree lock
        ``shooting.pll.schedule.measure``'s secant rate. ``omega`` (rad/s) the period-mean
        frequency. None while the filters give no positive rate (empty, lag outside (0, pi))."""
        F1, X1 = self.measured_force_amplitude(), self.amplitude_estimate()
        lag = self.p[self._K.P_THETA_REF] - self.phase_error()
        d = self.plant.phi_ex ** 2 * F1 * math.sin(lag) / (2.0 * omega * X1) if X1 > 0.0 else 0.0
        d -= growth
        if not (d > 0.0 and omega > 0.0):
            return None
        return MeasuredPlant(omega=omega, delta=d, delta_inc=d)

    def retune(self, m: MeasuredPlant) -> None:
        """Switch to :meth:`scheduled_gains` of ``m`` while running, without a bump in
        ``Omega`` (the loops are held at the current frequency and level for the switch; the
        caller restarts a ramp of the level)."""
        self.hold(self.frequency(), self.level())
        self.set_gains(self.scheduled_gains(m))
        self.release()

    @property
    def rate(self) -> float:
        """The slower of the coupled plant's decay rate and the filter cut-off (1/s): the
        shaker makes the plant faster than the filter, which then sets the time scales."""
        return min(self.plant.delta_p, self.gains.omega_lp)

    def measured_force_amplitude(self) -> float:
        """Fundamental stinger-force amplitude (N) of the force filter."""
        h = self.H
        return float(math.hypot(self.u[self.i_cf + 1], self.u[self.i_cf + 1 + h]))

    def steps_per_period(self, omega: float) -> int:
        """Fixed steps a period at ``omega`` (module docstring)."""
        S0 = self.options.steps_per_period
        n = 2.0 * np.pi / ((1.0 - FREQUENCY_MARGIN) * omega * self.time_step)
        if self.p[self._K.P_HOLD] > 0.0:
            n *= CAPTURE_REFINEMENT
        return S0 * max(1, math.ceil(n / S0))

    def capture_samples(self) -> int:
        """Every step end of a held period (the refined step count at the held frequency):
        the stinger force of a non-smooth structure carries harmonics far beyond the 64 that
        ``steps_per_period`` samples resolve (contact at 150 V: a 5.6e-4 rad lag error from
        aliasing at 128 samples)."""
        return self.steps_per_period(self.frequency())

    def capture_channels(self, U, rec) -> dict:
        """``voltage`` (V), ``armature`` (m) and ``current`` (A) samples of one period."""
        from ._kernels import R_LEVEL

        st, sh = self.model, self.shaker
        n, d, ny = st.n_dof, st.drive_dof, st.n_y
        S = U.shape[0]
        tau = np.arange(1, S + 1) * (2.0 * np.pi / S)
        volt = rec[:, R_LEVEL] * np.cos(tau)
        x_a = U[:, ny] + U[:, d]
        if sh.L > 0.0:
            cur = U[:, ny + 2]
        else:
            cur = (sh.G_A * volt - sh.G * (U[:, ny + 1] + U[:, n + d])) / sh.R
        return {"voltage": volt, "armature": x_a, "current": cur}

    def finish_capture(self, x, f, channels):
        """Shift the time origin so that the stinger-force fundamental is a positive cosine."""
        d = self.model.drive_dof
        om = self.p[self._K.P_OMEGA_HOLD]
        t0 = math.atan2(f[1][1, d], f[0][1, d]) / om
        x, f = time_shift(*x, om, t0), time_shift(*f, om, t0)
        return x, f, {k: time_shift(*v, om, t0) for k, v in channels.items()}

    # --- integration ----------------------------------------------------------------------
    def advance(self, n_periods: int, samples_per_period: int, noise=None):
        """Integrate ``n_periods`` periods of ``tau``; return ``(tau, U, rec)`` as
        :meth:`ClosedLoop.advance` does (``rec`` force columns: the stinger force, N; level:
        the voltage, V). noise : None or (2, n_periods steps_per_period + 2) on the measured
        force (N) and displacement (m), on the grid of ``PLLOptions.steps_per_period``."""
        from ..plant._structure import apply_event, events

        K, E = self._K, self._E
        S0 = self.options.steps_per_period
        if S0 % samples_per_period and samples_per_period != self.steps_per_period(self.frequency()):
            raise InputError(f"samples_per_period must divide steps_per_period={S0} or be the "
                             f"current step count, got {samples_per_period}")
        lay = self._lay
        fp, tau = self._segment(n_periods, samples_per_period, noise, n_periods * S0)
        U = np.zeros((tau.size, self.n_u))
        tau1 = tau[-1]
        u = np.ascontiguousarray(self.u)
        steps = 0
        for k in range(n_periods * CHUNKS_PER_PERIOD):
            t0, t1 = (2.0 * np.pi / CHUNKS_PER_PERIOD) * np.array([k, k + 1])
            if not np.all(np.isfinite(u)):   # diverged: the experiment reports NOT_FINITE
                U[tau > t0] = np.nan
                break
            if k == n_periods * CHUNKS_PER_PERIOD - 1:
                t1 = tau1
            rows = np.flatnonzero((tau > t0) & (tau <= t1))
            S = self.steps_per_period(float(self._K.frequency(u, lay, self.p)))
            h = 2.0 * np.pi / S
            u, U[rows], stats = integrate(E.ec_loop_rhs, events, apply_event, self.model.n_modes,
                                          self.model.n_y, t0, t1, u, fp, self.ip, self.modes,
                                          options=fixed_steps(self.options.tableau, h, t1 - t0),
                                          t_out=tau[rows], n_lead=self.n_u)
            if not stats.ok:
                self.failure = stop_reason(stats)
                u[:], U[rows] = np.nan, np.nan
            steps += stats.steps
        self.last_steps = steps
        self.u = u
        rec = np.zeros((tau.size, K.N_RECORD))
        E.ec_signals(tau, U, fp, self.ip, rec)
        return tau, U, rec
