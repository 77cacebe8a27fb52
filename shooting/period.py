"""The period map ``y(0) -> y(2 pi)`` in normalized time ``tau = omega t``, with the Fourier
coefficients of the orbit and their sensitivities.

For a drive force ``sum_k F_k cos(h_k tau)`` at the drive DOF, one period of the equations in
``shooting._structure`` gives ``y(2 pi)``, the coefficients of ``x`` (convention of
``systems.fourier``, integrated alongside the orbit, so they carry the integrator's accuracy
even where the orbit is only piecewise smooth), and, with the variational equations and the
saltation at switching events, the monodromy matrix ``dy(2pi)/dy(0)`` and the derivatives with
respect to omega and every ``F_k`` of ``y(2 pi)`` and of every coefficient.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems.errors import InputError

from .integrator import IntegrationStats, IntegratorOptions, integrate
from .model import StructureModel

TWO_PI = 2.0 * np.pi


def _kernels():
    from . import _structure

    return _structure


@dataclass(frozen=True, kw_only=True)
class PeriodResult:
    """One period from a consistent initial state.

    y0, y_end : shape (n_y,).  modes0, modes_end : int (2 n_el,), modes then event counts.
    x_cos, x_sin : shape (N+1, n).
    sens : shape (n_b, n_p) or None: d[y(2pi), Q] / d[y(0), omega, F_1..F_nF] (see
    ``shooting._structure``).  stats : integrator counters.
    """

    y0: np.ndarray
    y_end: np.ndarray
    modes0: np.ndarray
    modes_end: np.ndarray
    x_cos: np.ndarray
    x_sin: np.ndarray
    sens: np.ndarray | None
    stats: IntegrationStats

    @property
    def n_y(self) -> int:
        return self.y0.shape[0]

    @property
    def monodromy(self) -> np.ndarray:
        """``dy(2pi)/dy(0)``, shape (n_y, n_y)."""
        return self.sens[:self.n_y, :self.n_y]

    @property
    def dy_dparams(self) -> np.ndarray:
        """``dy(2pi)/d[omega, F_1..]``, shape (n_y, 1 + n_F)."""
        return self.sens[:self.n_y, self.n_y:]

    def dcoeff(self):
        """``(dx_cos, dx_sin)``, each shape (N+1, n, n_p): derivatives of the coefficients."""
        N = self.x_cos.shape[0] - 1
        n = self.x_cos.shape[1]
        q = self.sens[self.n_y:].reshape(2 * N + 1, n, -1)
        dsin = np.concatenate([np.zeros_like(q[:1]), q[N + 1:]])
        return q[:N + 1], dsin


def _initial_u(model: StructureModel, y0, harmonics: int, n_par: int):
    nb = model.n_base(harmonics)
    u0 = np.zeros(nb + nb * n_par)
    u0[:model.n_y] = y0
    if n_par:
        S0 = np.zeros((nb, n_par))
        S0[:model.n_y, :model.n_y] = np.eye(model.n_y)
        u0[nb:] = S0.ravel()
    return u0


def period_map(model: StructureModel, y0, omega: float, force_harmonics, f_cos, *,
               harmonics: int, sensitivities: bool, options: IntegratorOptions) -> PeriodResult:
    """Integrate one period ``tau in [0, 2 pi]`` (``T = 2 pi / omega``) from ``y0`` (n_y,),
    projected onto the admissible set first (``StructureModel.consistent_state``)."""
    k = _kernels()
    y0, modes = model.consistent_state(y0)
    modes0 = modes.copy()
    fp, ip = model.params(omega, force_harmonics, f_cos, harmonics=harmonics,
                          sensitivities=sensitivities)
    n_par = int(ip[6])
    u0 = _initial_u(model, y0, harmonics, n_par)
    rhs = k.rhs if options.locate_events else k.rhs_state_modes
    if not options.locate_events and sensitivities:
        raise InputError("sensitivities need locate_events=True (the saltation is applied at events)")
    u, _, stats = integrate(rhs, k.events, k.apply_event, model.n_el, model.n_y, 0.0, TWO_PI,
                            u0, fp, ip, modes, options=options)
    ny, n, N = model.n_y, model.n_dof, harmonics
    nb = model.n_base(N)
    q = u[ny:nb].reshape(2 * N + 1, n)
    x_sin = np.concatenate([np.zeros((1, n)), q[N + 1:]])
    sens = u[nb:].reshape(nb, n_par) if n_par else None
    return PeriodResult(y0=y0, y_end=u[:ny].copy(), modes0=modes0, modes_end=modes,
                        x_cos=q[:N + 1].copy(), x_sin=x_sin, sens=sens, stats=stats)


def trajectory(model: StructureModel, y0, omega: float, force_harmonics, f_cos, tau, *,
               options: IntegratorOptions):
    """States ``y(tau_j)`` (len(tau), n_y) on ``0 <= tau_0 <= ... `` from the dense output
    (physical time ``t = tau / omega``), plus the stats."""
    k = _kernels()
    tau = np.asarray(tau, dtype=float)
    y0, modes = model.consistent_state(y0)
    fp, ip = model.params(omega, force_harmonics, f_cos, harmonics=None, sensitivities=False)
    u0 = np.array(y0)
    rhs = k.rhs if options.locate_events else k.rhs_state_modes
    _, y, stats = integrate(rhs, k.events, k.apply_event, model.n_el, model.n_y, 0.0,
                            float(tau[-1]), u0, fp, ip, modes, options=options, t_out=tau,
                            n_lead=model.n_y)
    return y, stats
