"""The period map ``y(0) -> y(2 pi)`` in normalized time ``tau = omega t``, with the Fourier
coefficients of the orbit and their sensitivities.

For a drive force ``sum_k F_k cos(h_k tau)`` at the drive DOF, one period of the equations in
``shooting.plant._structure`` gives ``y(2 pi)``, the coefficients of ``x`` (convention of
``systems.fourier``: ``x_cos[0] = (1/2pi) int x``, ``x_cos[k] = (1/pi) int x cos k tau``,
``x_sin[k] = (1/pi) int x sin k tau``), and, with the variational equations and the saltation at
switching events, the monodromy matrix ``dy(2pi)/dy(0)`` and the derivatives with respect to
omega and every ``F_k`` of ``y(2 pi)`` and of every coefficient (the same quadrature of the
sensitivity rows of ``x``). The coefficients are Gauss quadratures of the integrator's dense
output on every step (``shooting.engine._rk.integrate_fourier``): each step ends at the switching
events, so they keep the integrator's accuracy where the orbit is only piecewise smooth, and
they do not shrink the steps.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems.errors import InputError

from ..plant import _layout as L
from ..engine.integrator import (MAX_PANEL_PHASE, IntegrationStats, IntegratorOptions,
                         _entry_point, _tableau_arrays, gauss_panel, integrate)
from ..plant.model import StructureModel

TWO_PI = 2.0 * np.pi


def _kernels():
    from ..plant import _structure

    return _structure


@dataclass(frozen=True, kw_only=True)
class PeriodResult:
    """One period from a consistent initial state.

    y0, y_end : shape (n_y,).  modes0, modes_end : int (2 n_m,), the switching units' modes
    then their event counts.
    x_cos, x_sin : shape (N+1, n).
    sens : shape (n_y, n_p) or None: d y(2pi) / d[y(0), omega, F_1..F_nF] (see
    ``shooting.plant._structure``).  dx_cos, dx_sin : shape (N+1, n, n_p) or None: the same
    derivatives of the coefficients.  stats : integrator counters.
    """

    y0: np.ndarray
    y_end: np.ndarray
    modes0: np.ndarray
    modes_end: np.ndarray
    x_cos: np.ndarray
    x_sin: np.ndarray
    sens: np.ndarray | None
    dx_cos: np.ndarray | None
    dx_sin: np.ndarray | None
    stats: IntegrationStats

    @property
    def n_y(self) -> int:
        return self.y0.shape[0]

    @property
    def monodromy(self) -> np.ndarray:
        """``dy(2pi)/dy(0)``, shape (n_y, n_y)."""
        return self.sens[:, :self.n_y]

    @property
    def dy_dparams(self) -> np.ndarray:
        """``dy(2pi)/d[omega, F_1..]``, shape (n_y, 1 + n_F)."""
        return self.sens[:, self.n_y:]

    def dcoeff(self):
        """``(dx_cos, dx_sin)``, each shape (N+1, n, n_p): derivatives of the coefficients."""
        return self.dx_cos, self.dx_sin


def _stats(stats) -> IntegrationStats:
    return IntegrationStats(steps=int(stats[0]), rejected=int(stats[1]), events=int(stats[2]),
                            fev=int(stats[3]), status=int(stats[4]))


class PeriodMap:
    """The period map of one model, forced-harmonic set, number of coefficient harmonics and
    sensitivity choice, prepared once (parameter arrays, kernel addresses, work arrays) for
    repeated calls ``pm(y0, omega, f_cos) -> PeriodResult`` (a Newton iteration each).

    force_harmonics : harmonic indices ``h_k >= 1`` of the drive force.  harmonics : N of the
    coefficients (>= 0).  sensitivities : integrate the variational equations (needs
    ``options.locate_events``: the saltation is applied at events).
    """

    def __init__(self, model: StructureModel, force_harmonics, *, harmonics: int,
                 sensitivities: bool, options: IntegratorOptions):
        if not options.locate_events and sensitivities:
            raise InputError("sensitivities need locate_events=True (the saltation is applied "
                             "at events)")
        from ..engine import _rk

        k = _kernels()
        self.model = model
        self.options = options
        self.harmonics = N = int(harmonics)
        fp, ip = model.params(1.0, force_harmonics, np.zeros(len(force_harmonics)),
                              harmonics=N, sensitivities=sensitivities)
        self._fp, self._ip = fp, ip
        self._n_force = nf = int(ip[L.IP_NFORCE])
        f0 = L.fp_forces(model.n_dof, model.n_epar)
        self._f_cos = slice(f0, f0 + nf)
        ny, n = model.n_y, model.n_dof
        self.n_par = n_par = int(ip[L.IP_NPAR])
        self._u0 = np.zeros(ny + ny * n_par)
        if n_par:
            self._u0[ny:].reshape(ny, n_par)[:, :ny] = np.eye(ny)
        # x, then the x-rows of the sensitivity matrix (contiguous after y)
        self._q_index = np.concatenate([np.arange(n), ny + np.arange(n * n_par)]).astype(np.int64)
        self._coef = np.zeros((2 * N + 1, self._q_index.size))
        ip[L.IP_STATE_MODES] = 0 if options.locate_events else 1
        self._funcs = _rk.function_addresses(k.rhs, k.events, k.apply_event)
        # only elements with smooth == "switching" have switching functions to locate
        self._n_ev = model.n_modes if options.locate_events and model.switching else 0
        self._stats = np.zeros(5, dtype=np.int64)
        scale = np.full((2 * N + 1, 1), 1.0 / np.pi)
        scale[0] = 1.0 / TWO_PI
        self._scale = scale
        h0 = options.first_step if options.first_step is not None else TWO_PI / 100.0
        # every argument but the modes, in the kernel's order (prepared once)
        self._head = (self._funcs, self._n_ev, ny, 0.0, TWO_PI, self._u0, self._fp, self._ip)
        # smooth models: the steps follow the error of the orbit y only, the variational
        # equations ride along (a Newton step needs a far less accurate Jacobian than residual;
        # Duffing at 1e-12: 46 steps instead of 59). With switching elements the sensitivities
        # jump at every event and Newton's path near grazing and slip onset depends on them:
        # their error keeps its share of the step control. (A C1 element's kink is not located:
        # the quadratic damper's df/dv = 2 c_q |v| costs the riding sensitivities ~2e-6.)
        n_err = ny if model.smooth else self._u0.size
        self._tail = (*_tableau_arrays(options.tableau), options.rtol, options.atol, h0,
                      options.fixed_step or 0.0, options.max_steps, n_err, np.zeros(0),
                      np.zeros((0, 0)), self._q_index, N, *gauss_panel(), MAX_PANEL_PHASE,
                      self._coef, self._stats)
        self._kernel = _entry_point(_rk.integrate_fourier)

    def run(self, y0, omega: float, f_cos):
        """The kernel pass behind ``__call__``, without building a :class:`PeriodResult` (the
        Newton's inner loop): returns ``(y0, modes0, modes, u, c)`` with the projected start
        ``y0``, its modes ``modes0``, the modes (and event counts) at ``2 pi``, the end state
        ``u = [y(2pi), S (row-major)]`` (n_y + n_y n_p,) and the coefficients ``c`` (2N + 1,
        n + n n_p): rows ``[cos 0..N, sin 1..N]``, columns ``x`` then the x-rows of ``S``, in
        the ``systems.fourier`` convention. The integrator counters are in :attr:`stats`."""
        y0, modes = self.model.consistent_state(y0)
        modes0 = modes.copy()
        f = np.asarray(f_cos, dtype=float).reshape(-1)
        nf = self._n_force
        if not omega > 0.0 or f.shape != (nf,) or not np.isfinite(f).all():
            raise InputError(f"omega must be positive and the {nf} force amplitudes finite, "
                             f"got omega={omega!r}, f_cos={f_cos!r}")
        fp = self._fp
        fp[L.FP_OMEGA] = omega
        fp[self._f_cos] = f
        self._u0[:y0.shape[0]] = y0
        self._coef[:] = 0.0
        # the compiled entry point directly: the dispatcher would re-derive the types of the 30
        # arguments on every call, ~25 us
        u = self._kernel(*self._head, modes, *self._tail)
        return y0, modes0, modes, u, self._coef * self._scale

    @property
    def ok(self) -> bool:
        """The last pass reached ``2 pi`` (``stats.ok`` without building the stats)."""
        return self._stats[4] == 0

    @property
    def stats(self) -> IntegrationStats:
        """Counters of the last pass."""
        return _stats(self._stats)

    def __call__(self, y0, omega: float, f_cos) -> PeriodResult:
        """One period ``tau in [0, 2 pi]`` (``T = 2 pi / omega``, omega in rad/s) from ``y0``
        (n_y,), projected onto the admissible set first (``StructureModel.consistent_state``),
        at the force amplitudes ``f_cos`` (N, one per forced harmonic)."""
        return self.result(*self.run(y0, omega, f_cos))

    def result(self, y0, modes0, modes, u, c) -> PeriodResult:
        """The :class:`PeriodResult` of the output of :meth:`run` (and of :attr:`stats`)."""
        ny, n, N, n_par = self.model.n_y, self.model.n_dof, self.harmonics, self.n_par
        x_cos = c[:N + 1, :n]
        x_sin = np.concatenate([np.zeros((1, n)), c[N + 1:, :n]])
        sens = dc = ds = None
        if n_par:
            sens = u[ny:].reshape(ny, n_par)
            q = c[:, n:].reshape(2 * N + 1, n, n_par)
            dc = q[:N + 1]
            ds = np.concatenate([np.zeros_like(q[:1]), q[N + 1:]])
        return PeriodResult(y0=y0, y_end=u[:ny].copy(), modes0=modes0, modes_end=modes,
                            x_cos=x_cos, x_sin=x_sin, sens=sens, dx_cos=dc, dx_sin=ds,
                            stats=self.stats)


def period_map(model: StructureModel, y0, omega: float, force_harmonics, f_cos, *,
               harmonics: int, sensitivities: bool, options: IntegratorOptions) -> PeriodResult:
    """Integrate one period ``tau in [0, 2 pi]`` (``T = 2 pi / omega``) from ``y0`` (n_y,),
    projected onto the admissible set first (``StructureModel.consistent_state``), with the
    model's :class:`PeriodMap` for these settings (prepared on first use)."""
    return prepared_map(model, force_harmonics, harmonics=harmonics,
                        sensitivities=sensitivities, options=options)(y0, omega, f_cos)


def prepared_map(model: StructureModel, force_harmonics, *, harmonics: int, sensitivities: bool,
                 options: IntegratorOptions) -> PeriodMap:
    """The model's :class:`PeriodMap` for these settings, built on first use."""
    key = (tuple(int(h) for h in force_harmonics), int(harmonics), bool(sensitivities), options)
    pm = model.period_maps.get(key)
    if pm is None:
        pm = model.period_maps[key] = PeriodMap(model, force_harmonics, harmonics=harmonics,
                                                sensitivities=sensitivities, options=options)
    return pm


def trajectory(model: StructureModel, y0, omega: float, force_harmonics, f_cos, tau, *,
               options: IntegratorOptions):
    """States ``y(tau_j)`` (len(tau), n_y) on ``0 <= tau_0 <= ... `` from the dense output
    (physical time ``t = tau / omega``), plus the stats."""
    k = _kernels()
    tau = np.asarray(tau, dtype=float)
    y0, modes = model.consistent_state(y0)
    fp, ip = model.params(omega, force_harmonics, f_cos, harmonics=None, sensitivities=False)
    ip[L.IP_STATE_MODES] = 0 if options.locate_events else 1
    _, y, stats = integrate(k.rhs, k.events, k.apply_event, model.n_modes, model.n_y, 0.0,
                            float(tau[-1]), np.array(y0), fp, ip, modes, options=options,
                            t_out=tau, n_lead=model.n_y)
    return y, stats
