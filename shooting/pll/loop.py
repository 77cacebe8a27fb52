"""The closed-loop PLL simulator: plant, adaptive filter and PI loops integrated as one ODE.

The equations are stated in ``shooting.pll._kernels`` (reference ``shared/reference/pll.md``;
Hippold et al., MSSP 220 (2024) 111670). The plant is the shooting structure model
(``shooting.plant.model``, ``shooting.plant._structure``: the same force laws, switching events and slider
states as the shooting solver); the integrator is ``shooting.engine.integrator`` with fixed
steps of ``2 pi / S`` in the excitation phase ``tau``, with events located inside the steps.

:class:`ClosedLoop` advances the loop by whole periods of ``tau`` and returns sampled records;
the experiment logic (levels, settling, capture) is ``shooting.pll.experiment``.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from systems import InputError, System
from systems.errors import check_finite, check_int, check_positive
from systems.limits import check_samples

from ..engine.integrator import IntegrationStats, IntegratorOptions, integrate
from ..engine.tableaux import TABLEAUX
from ..plant import _layout as SL
from ..plant.model import StructureModel
from .design import DESIGNS, PLLGains, design_gains, linear_plant, override_gains

DETECTORS = ("lms", "demod")
# A fixed step is split at every event inside it; more attempts than this per step is
# chattering: the integrator stops with its step-limit status (the level reports it).
MAX_ATTEMPTS_PER_STEP = 8
TARGETS = {"displacement": np.pi / 2, "velocity": 0.0, "acceleration": -np.pi / 2}


@dataclass(frozen=True, kw_only=True)
class PLLOptions:
    """Controller and integration settings of a simulated PLL.

    filter_harmonics : H of the LMS regressor (>= 3: with H = 1 higher harmonics leak into the
    fundamental; at H = 9 the harmonics above 9 of the Jenkins stick-slip orbits still bias the
    locked lag by up to 1.6e-6 rad, at H = 15 by 2e-8).  detector : ``"lms"`` or ``"demod"``
    (synchronous demodulation).
    omega_lp : filter cut-off, rad/s (None: ``omega_0 / 10``).  design : gain design
    (``shooting.pll.design.DESIGNS``).  kp, ki, kp_amp, ki_amp : gain overrides (None: designed).
    target : measured quantity whose 90-degree (or 0, -90) lag is the set point; the simulation
    measures displacement, so only ``"displacement"`` is implemented.
    steps_per_period : S fixed RK steps per period (uniform phase samples).  tableau : RK pair.
    band : allowed ``Omega / omega_0`` range; leaving it ends a level as out of band.
    """

    filter_harmonics: int = 15
    detector: str = "lms"
    omega_lp: float | None = None
    design: str = "optimal"
    kp: float | None = None
    ki: float | None = None
    kp_amp: float | None = None
    ki_amp: float | None = None
    target: str = "displacement"
    steps_per_period: int = 128
    tableau: str = "DOP853"
    band: tuple = (0.05, 3.0)

    def __post_init__(self):
        check_int("filter_harmonics", self.filter_harmonics, 1, 64)
        if self.detector not in DETECTORS:
            raise InputError(f"detector must be one of {', '.join(DETECTORS)}, got {self.detector!r}")
        if self.omega_lp is not None:
            check_positive("omega_lp", self.omega_lp)
        if self.design not in DESIGNS:
            raise InputError(f"design must be one of {', '.join(DESIGNS)}, got {self.design!r}")
        for name in ("kp", "ki", "kp_amp", "ki_amp"):
            v = getattr(self, name)
            if v is not None and check_finite(name, v) < 0.0:
                raise InputError(f"{name} must be non-negative, got {v!r}")
        if self.target != "displacement":
            raise InputError(f"target must be 'displacement' (the simulated sensor), got {self.target!r}")
        check_samples("steps_per_period", self.steps_per_period, 16)
        if self.tableau not in TABLEAUX:
            raise InputError(f"tableau must be one of {', '.join(TABLEAUX)}, got {self.tableau!r}")
        lo, hi = (check_positive("band low", self.band[0]), check_positive("band high", self.band[1]))
        if not lo < 1.0 < hi:
            raise InputError(f"band must bracket 1 (Omega / omega_0), got {self.band!r}")

    def as_dict(self) -> dict:
        d = asdict(self)
        d["band"] = list(self.band)
        return d


def loop_parameters(K, gains: PLLGains, omega0: float, o: PLLOptions) -> np.ndarray:
    """The loop's parameter vector (``shooting.pll._kernels.P_*``) at rest, level 0."""
    p = np.zeros(K.N_PARAMS)
    p[K.P_OMEGA0], p[K.P_KP], p[K.P_KI] = omega0, gains.kp, gains.ki
    p[K.P_MU], p[K.P_OMEGA_LP] = 2.0 * gains.omega_lp, gains.omega_lp
    p[K.P_THETA_REF] = TARGETS[o.target]
    p[K.P_OMEGA_MIN], p[K.P_OMEGA_MAX] = o.band[0] * omega0, o.band[1] * omega0
    p[K.P_KPA], p[K.P_KIA] = gains.kp_amp, gains.ki_amp
    p[K.P_DEMOD] = 1.0 if o.detector == "demod" else 0.0
    p[K.P_STEP] = 2.0 * np.pi / o.steps_per_period
    p[K.P_TR] = 1.0
    return p


def fixed_steps(tableau: str, h: float, interval: float) -> IntegratorOptions:
    """Fixed steps ``h`` over ``interval`` (both in tau) with ``MAX_ATTEMPTS_PER_STEP`` attempts
    a step; the tolerances do not enter fixed steps."""
    return IntegratorOptions(tableau=tableau, fixed_step=h,
                             max_steps=MAX_ATTEMPTS_PER_STEP * (int(interval / h) + 2))


def stop_reason(stats: IntegrationStats) -> str:
    """What stopped an integration early (``IntegrationStats.status``)."""
    return ("the integrator reached its step limit (events chattering)" if stats.status == 1
            else "the integrator's step size underflowed")


class ClosedLoop:
    """State and parameters of one closed-loop simulation of ``system`` (plant at rest, filter
    empty, ``Omega = omega_0``, level 0).

    Attributes: ``gains`` (:class:`PLLGains`), ``plant`` (linear modal parameters),
    ``omega0`` (rad/s), ``u`` (current state), ``modes`` (element modes), ``tau_steps`` (S).
    """

    def __init__(self, system: System, options: PLLOptions | None = None):
        from . import _kernels as K

        self._K = K
        self.system = system
        self.options = options or PLLOptions()
        o = self.options
        self.plant = linear_plant(system)
        g = design_gains(self.plant, omega_lp=o.omega_lp, design=o.design)
        self.gains: PLLGains = override_gains(g, kp=o.kp, ki=o.ki, kp_amp=o.kp_amp, ki_amp=o.ki_amp)
        self.omega0 = self.plant.omega_s
        self.model = StructureModel.from_system(system)
        fp_s, ip_s = self.model.params(self.omega0, [1], [0.0], harmonics=0, sensitivities=False)
        ip_s[SL.IP_NHARM] = -1  # no Fourier quadratures: the filter is the detector
        m = self.model
        n_y, H = m.n_y, o.filter_harmonics
        nc = 2 * H + 1
        self.i_t, self.i_cf, self.i_cx = n_y, n_y + 1, n_y + 1 + nc
        self.i_z, self.i_za = n_y + 1 + 2 * nc, n_y + 2 + 2 * nc
        self.n_u = n_y + 3 + 2 * nc
        self.H = H
        self._fp_plant = fp_s
        self._fp0 = fp_s.size
        lay = np.zeros(K.N_LAYOUT, dtype=np.int64)
        lay[K.L_FP0], lay[K.L_NPLANT], lay[K.L_RESP], lay[K.L_H] = fp_s.size, n_y, m.response_dof, H
        lay[K.L_T], lay[K.L_CF], lay[K.L_CX] = self.i_t, self.i_cf, self.i_cx
        lay[K.L_Z], lay[K.L_ZA], lay[K.L_NOISE], lay[K.L_NNOISE] = self.i_z, self.i_za, -1, 0
        lay[K.L_FORCE] = SL.fp_forces(m.n_dof, m.n_epar)
        self._lay = lay
        self.ip = np.concatenate([ip_s, lay, [ip_s.size]]).astype(np.int64)
        self.p = loop_parameters(K, self.gains, self.omega0, o)
        self.u = np.zeros(self.n_u)
        self.modes = np.zeros(m.n_modes, dtype=np.int64)
        self.failure: str | None = None  # why an integration stopped early (the state is NaN)

    # --- what the experiment needs to know about the plant -------------------------------
    scenario = "baseline"

    @property
    def n_plant(self) -> int:
        """Plant states, the first of ``u``: the structure's ``[x, v, w]`` (and the shaker's)."""
        return int(self._lay[self._K.L_NPLANT])

    @property
    def rate(self) -> float:
        """Rate (1/s) that scales the experiment's ramps, time budgets and hold test: the
        plant's decay rate ``delta_p``."""
        return self.plant.delta_p

    def measured_force_amplitude(self) -> float:
        """Fundamental force amplitude (N), the reference of the force noise: the command."""
        return self.level()

    def capture_samples(self) -> int:
        """Uniform samples a captured period: the step grid ``steps_per_period``."""
        return self.options.steps_per_period

    def capture_channels(self, U, rec) -> dict:
        """Further measured channels ``{name: samples (S,)}`` of one captured period (states
        ``U`` and records ``rec`` of :meth:`advance`); none for the ideal exciter."""
        return {}

    def finish_capture(self, x, f, channels):
        """The captured ``(cos, sin)`` of displacement, force and channels -> ``(x, f,
        signals)`` of the record; the ideal exciter's force is already ``F cos(tau)``."""
        return x, f, {}

    # --- controls -------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Simulated time, s."""
        return float(self.u[self.i_t])

    def phase_error(self) -> float:
        return float(self._K.phase_error(self.u, self._lay, self.p))

    def frequency(self) -> float:
        return float(self._K.frequency(self.u, self._lay, self.p))

    def level(self) -> float:
        return float(self._K.level(self.u, self._lay, self.p))

    def amplitude_estimate(self) -> float:
        return float(self._K.amplitude_estimate(self.u, self._lay))

    def ramp_to(self, target: float, duration: float, *, amplitude_mode: bool) -> None:
        """Half-cosine ramp of the force (N) or, in amplitude mode, of the amplitude set point
        (m) from its current value to ``target`` over ``duration`` s, starting now. Entering
        amplitude mode initializes its integrator so that the force does not jump."""
        K, p = self._K, self.p
        if not amplitude_mode:
            start = self.level()
        elif p[K.P_AMP_MODE] > 0.0:
            start = K.ramp(self.t, p)
        else:
            start = self.amplitude_estimate()
            self.u[self.i_za] = self.level() / p[K.P_KIA] if p[K.P_KIA] > 0.0 else 0.0
        p[K.P_AMP_MODE] = 1.0 if amplitude_mode else 0.0
        p[K.P_L0], p[K.P_L1] = float(start), float(target)
        p[K.P_T0], p[K.P_TR] = self.t, float(duration)

    def hold(self, omega: float, force: float) -> None:
        """Freeze ``Omega`` (rad/s) and ``F`` (N): the open-loop forced response (capture)."""
        K, p = self._K, self.p
        p[K.P_HOLD], p[K.P_OMEGA_HOLD], p[K.P_F_HOLD] = 1.0, float(omega), float(force)

    def release(self) -> None:
        """Close the loops again without a jump: the PI integrators are set so that the
        controllers' outputs equal the held values."""
        K, p = self._K, self.p
        om, F = p[K.P_OMEGA_HOLD], p[K.P_F_HOLD]
        p[K.P_HOLD] = 0.0
        if p[K.P_KI] > 0.0:
            self.u[self.i_z] = (om - p[K.P_OMEGA0] - p[K.P_KP] * self.phase_error()) / p[K.P_KI]
        if p[K.P_AMP_MODE] > 0.0 and p[K.P_KIA] > 0.0:
            e = K.ramp(self.t, p) - self.amplitude_estimate()
            self.u[self.i_za] = (F - p[K.P_KPA] * e) / p[K.P_KIA]
        elif p[K.P_AMP_MODE] == 0.0:
            p[K.P_L0] = p[K.P_L1] = F

    def set_gains(self, gains: PLLGains) -> None:
        """Replace both loops' gains and the filter cut-off while the loops are held (capture);
        :meth:`release` then sets the integrators for the new gains without a bump."""
        K, p = self._K, self.p
        if not p[K.P_HOLD] > 0.0:
            raise InputError("set_gains needs held loops (call hold first): the integrators "
                             "are set for the new gains on release")
        p[K.P_KP], p[K.P_KI] = gains.kp, gains.ki
        p[K.P_MU], p[K.P_OMEGA_LP] = 2.0 * gains.omega_lp, gains.omega_lp
        p[K.P_KPA], p[K.P_KIA] = gains.kp_amp, gains.ki_amp
        self.gains = gains

    # --- integration ----------------------------------------------------------------------
    def _segment(self, n_periods: int, samples_per_period: int, noise, n_noise: int):
        """Set up one integration segment of :meth:`advance`: the noise layout (``noise`` None or
        (2, n_noise + 2), on a grid of ``n_noise`` steps), the float parameters and the uniform
        phase samples. Returns ``(fp, tau)``."""
        K, lay = self._K, self._lay
        if noise is None:
            lay[K.L_NOISE], lay[K.L_NNOISE] = -1, 0
            extra = np.zeros(0)
        else:
            noise = np.asarray(noise, dtype=float)
            if noise.shape != (2, n_noise + 2):
                raise InputError(f"noise must have shape (2, {n_noise + 2}), got {noise.shape}")
            lay[K.L_NOISE], lay[K.L_NNOISE] = self._fp0 + K.N_PARAMS, n_noise
            extra = noise.ravel()
        off = self.ip.size - 1 - K.N_LAYOUT
        self.ip[off:off + K.N_LAYOUT] = lay
        fp = np.ascontiguousarray(np.concatenate([self._fp_plant, self.p, extra]))
        tau = np.arange(1, n_periods * samples_per_period + 1) * (2.0 * np.pi / samples_per_period)
        tau[-1] = 2.0 * np.pi * n_periods
        return fp, tau

    def advance(self, n_periods: int, samples_per_period: int, noise=None):
        """Integrate ``n_periods`` periods of ``tau``; return ``(tau, U, rec)``.

        samples_per_period : uniform phase samples per period (a divisor of S).
        noise : None or float array (2, n_periods S + 2) of additive noise on the measured
        force (N) and response (m) at the step grid (first-order hold between).
        U : (n_periods * samples_per_period, n_u) states at ``tau_j = 2 pi j / samples`` for
        j = 1..; rec : (same, N_RECORD) records (``shooting.pll._kernels.R_*``).
        """
        from ..plant._structure import apply_event, events

        K = self._K
        S = self.options.steps_per_period
        if S % samples_per_period:
            raise InputError(f"samples_per_period must divide steps_per_period={S}, got {samples_per_period}")
        fp, tau = self._segment(n_periods, samples_per_period, noise, n_periods * S)
        h = float(self.p[K.P_STEP])
        u, U, stats = integrate(K.loop_rhs, events, apply_event, self.model.n_modes, self.model.n_y,
                                0.0, tau[-1], self.u, fp, self.ip, self.modes,
                                options=fixed_steps(self.options.tableau, h, tau[-1]), t_out=tau,
                                n_lead=self.n_u)
        if not stats.ok:
            self.failure = stop_reason(stats)
            u[:], U[:] = np.nan, np.nan
        self.u = u
        rec = np.zeros((tau.size, K.N_RECORD))
        K.signals(tau, U, fp, self.ip, rec)
        return tau, U, rec
