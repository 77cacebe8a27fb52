"""Phase-resonant periodic orbits by Newton shooting (paper Section 2, Eq. 4 in monophase form).

The drive force is ``f(tau) = sum_{h in R} F_h cos(h tau)`` at the drive DOF ``d`` over the
resonant set ``R`` (``(1,)`` in the baseline scenario, more harmonics for MPPR). Unknowns
``z = [y(0) (free components), omega, F_h ...]``; equations

    y(2 pi) - y(0) = 0                   (periodicity, free components)
    X_{h,c} = 0 for every h in R          (quadrature: x_d lags F_h cos(h tau) by pi/2, Eq. 4)
    X_{1,s} = X                           (amplitude form only)

with ``F_1`` prescribed in the force form and unknown in the amplitude form; in the frequency
form (used by continuation past folds in the amplitude) ``omega`` is prescribed and every
``F_h`` unknown. The Fourier coefficients are integrated alongside the orbit; the Jacobian comes
from the monodromy matrix and the parameter sensitivities (``shooting.period``). A slipping
Jenkins slider at ``tau = 0`` has ``w = x -+ F_s/k_T``, and one stuck all period has a neutral
``w``: neither ``w`` is an unknown (``StructureModel.free_mask``).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from systems.solution import Status

from . import _layout as L
from .integrator import IntegratorOptions
from .model import StructureModel
from .period import PeriodMap, PeriodResult, prepared_map

# largest relative change of omega in one Newton step
MAX_OMEGA_CHANGE = 0.25
# Inexact Newton: while the update is above LOOSE_UPDATE (relative, as newton_tol) the period
# is integrated at rtol = atol = LOOSE_TOL unless the requested tolerance is looser. An 8th-order
# step count scales as tol^(-1/8): 1e-8 takes a third of the steps of 1e-12 (Duffing: 20 against
# 59); its error, ~1e-6 in the iterate, is below the update where the passes switch, so the
# iterations at the requested tolerance start inside Newton's quadratic range.
# Only for smooth models (cubic elements): with switching elements the loose error moves the
# switching pattern near grazing and slip onset, where arc continuation relies on how Newton fails.
LOOSE_TOL = 1e-8
LOOSE_UPDATE = 1e-4
# ... or as soon as an update is not below LOOSE_RATE times the previous one (a kink of the
# period map at slip onset, or the loose integration's noise): no loose iterations wasted there
LOOSE_RATE = 0.5
# Smooth models: once an update at the requested tolerance has size^2 <= VERIFY_FACTOR newton_tol
# (Newton's next update is then below newton_tol for a quadratic constant up to 1 / VERIFY_FACTOR;
# Duffing: 0.75), the new point is checked by the record pass itself (no sensitivities): the
# chord update from its residual and the last Jacobian decides convergence, and that pass is the
# returned record; one Jacobian pass fewer than converging on a Jacobian pass first.
VERIFY_FACTOR = 0.1


@dataclass(frozen=True, kw_only=True)
class OrbitGuess:
    """A point of the unknown space: y0 (n_y,), omega (rad/s), forces (len(R),) in N."""

    y0: np.ndarray
    omega: float
    forces: np.ndarray

    def vector(self) -> np.ndarray:
        return np.concatenate([self.y0, [self.omega], self.forces])

    @classmethod
    def from_vector(cls, v, n_y: int) -> "OrbitGuess":
        v = np.asarray(v, dtype=float)
        return cls(y0=v[:n_y].copy(), omega=float(v[n_y]), forces=v[n_y + 1:].copy())


@dataclass(frozen=True, kw_only=True)
class NewtonResult:
    """Outcome of :func:`phase_resonance`: the solution point, its status, the residual max-norm
    at the returned point, the Newton updates applied, the period integrated at the returned
    point (``harmonics`` quadratures, no sensitivities, the requested tolerances) and the
    monodromy matrix in free coordinates (n_free, n_free) of the last Newton iterate."""

    point: OrbitGuess
    status: Status
    residual: float
    iterations: int
    period: PeriodResult | None
    reduced_monodromy: np.ndarray | None


def _period_map(model, resonant, harmonics: int, sens: bool, opts) -> PeriodMap:
    return prepared_map(model, resonant, harmonics=harmonics, sensitivities=sens, options=opts)


class _Equations:
    """The phase-resonance equations (module docstring) of one form, assembled from the raw
    output of :meth:`PeriodMap.run` with index arrays prepared once."""

    def __init__(self, model: StructureModel, resonant, amplitude, fixed_omega: bool):
        self.model = model
        self.amplitude = amplitude
        n, ny, d = model.n_dof, model.n_y, model.drive_dof
        self.rows = np.array(resonant, dtype=np.int64)
        self.n_par = n_par = model.n_par(len(resonant))
        self.sens_cols = slice(n + d * n_par, n + (d + 1) * n_par)
        # the parameter columns [omega, F_h (h in R)] that are unknowns
        cols = np.arange(ny, n_par)
        if fixed_omega:
            cols = cols[1:]  # omega is prescribed, every F_h unknown
        elif amplitude is None:
            cols = np.delete(cols, 1)  # F_1 is prescribed
        self.par_cols = cols
        self._all_free = np.ones(ny, dtype=bool)
        self._identity = np.eye(ny)

    def free(self, modes0, modes_end):
        """``(free, E)``: ``StructureModel.free_mask`` and ``free_to_full`` of a pass."""
        model = self.model
        if model.n_jenkins == 0:
            return self._all_free, self._identity
        return model.free_mask(modes0, modes_end), model.free_to_full(modes0, modes_end)

    def residual(self, y0, u, c, N: int, free):
        """``R`` of a pass from ``y0`` with end state ``u`` and ``N``-harmonic coefficients
        ``c`` (``PeriodMap.run``)."""
        ny, d = self.model.n_y, self.model.drive_dof
        parts = [u[:ny][free] - y0[free], c[self.rows, d]]
        if self.amplitude is not None:
            parts.append([c[N + 1, d] - self.amplitude])
        return np.concatenate(parts)

    def jacobian(self, u, c, N: int, free, E):
        """``dR/dz`` (n_R, n_z) of a pass with sensitivities."""
        ny = self.model.n_y
        S = u[ny:].reshape(ny, self.n_par)
        rows = [S[free], c[self.rows, self.sens_cols]]
        if self.amplitude is not None:
            rows.append(c[N + 1:N + 2, self.sens_cols])
        Jy = np.concatenate(rows)
        Jz = Jy[:, :ny] @ E
        Jz[:int(free.sum())] -= E[free]
        return np.concatenate([Jz, Jy[:, self.par_cols]], axis=1)


def _update(dz, nf: int, y_free, point: OrbitGuess, amplitude, fixed_omega: bool):
    """``(dz, df, size)``: the solution ``dz`` of ``J dz = -R`` with omega's entry (0 when
    it is prescribed) at ``nf``, the force update ``df`` (len(R), 0 for a prescribed F_1) and the
    update's size ``max |dz_i| / (1 + |z_i|)``."""
    if fixed_omega:
        dz = np.concatenate([dz[:nf], [0.0], dz[nf:]])
    df = dz[nf + 1:]
    if amplitude is None and not fixed_omega:
        df = np.concatenate([[0.0], df])  # F_1 is prescribed
    step = np.concatenate([dz[:nf + 1], df])
    z = np.concatenate([y_free, [point.omega], point.forces])
    return dz, df, float(np.max(np.abs(step) / (1.0 + np.abs(z))))


def phase_resonance(model: StructureModel, resonant, start: OrbitGuess, *, amplitude=None,
                    integrator: IntegratorOptions, newton_tol: float, max_iterations: int,
                    harmonics: int, fixed_omega: bool = False) -> NewtonResult:
    """Newton on the phase-resonance equations (module docstring) from ``start``.

    amplitude : X (m) for the amplitude form, else ``start.forces[0]`` is the prescribed F_1.
    fixed_omega : the frequency form: ``start.omega`` is prescribed and every F_h is unknown
    (``amplitude`` must then be None).
    newton_tol : converged when an update computed from a period integrated at the
    ``integrator`` tolerances has ``|dz_i| <= newton_tol (1 + |z_i|)`` for all i; the update is
    applied and the record (``harmonics`` coefficients, the residual) integrated at the new point.
    For smooth models the record pass at a point Newton expects converged (``VERIFY_FACTOR``)
    comes first: when the chord update from its residual and the last Jacobian is below
    ``newton_tol``, that point is returned unchanged with that record (its residual from the same
    pass), else Newton goes on from it.
    max_iterations : cap on the updates.

    Inexact Newton (the converged point does not depend on how it was reached): while the
    updates are above ``LOOSE_UPDATE`` and contract by ``LOOSE_RATE`` the period and its
    sensitivities of a smooth model are integrated at the looser of the requested tolerances and
    ``LOOSE_TOL``, then at the requested ones.
    """
    resonant = tuple(int(h) for h in resonant)
    n_h = max(resonant)
    eq = _Equations(model, resonant, amplitude, fixed_omega)
    loose = integrator
    smooth = bool(np.all(model.etype == L.CUBIC))
    if smooth:
        loose = replace(integrator, rtol=max(integrator.rtol, LOOSE_TOL),
                        atol=max(integrator.atol, LOOSE_TOL))
    pm = _period_map(model, resonant, n_h, True, loose)
    record = _period_map(model, resonant, max(harmonics, n_h), False, integrator)
    point = start
    status = Status.MAX_ITERATIONS
    reduced = None
    final = None
    it = 0
    last = np.inf
    for it in range(1, max_iterations + 1):
        y0, modes0, modes, u, c = pm.run(point.y0, point.omega, point.forces)
        free, E = eq.free(modes0, modes)
        R = eq.residual(y0, u, c, n_h, free)
        J = eq.jacobian(u, c, n_h, free, E)
        # the last iterate's monodromy, in free coordinates, gives the Floquet multipliers;
        # the final update moves the point by less than newton_tol (sqrt(VERIFY_FACTOR
        # newton_tol) when the record pass verified the point)
        reduced = u[model.n_y:].reshape(model.n_y, -1)[free, :model.n_y] @ E
        if not pm.stats.ok or not (np.all(np.isfinite(R)) and np.all(np.isfinite(J))):
            status = Status.NOT_FINITE
            break
        try:
            dz = np.linalg.solve(J, -R)
        except np.linalg.LinAlgError:
            status = Status.SINGULAR
            break
        if not np.all(np.isfinite(dz)):
            status = Status.SINGULAR
            break
        nf = int(free.sum())
        dz, df, size = _update(dz, nf, y0[free], point, amplitude, fixed_omega)
        # far from the orbit a full step can throw omega across zero: cap its relative change
        cap = min(1.0, MAX_OMEGA_CHANGE * point.omega / max(abs(dz[nf]), 1e-300))
        point = OrbitGuess(y0=y0 + cap * (E @ dz[:nf]), omega=point.omega + cap * dz[nf],
                           forces=point.forces + cap * df)
        if not point.omega > 0.0:
            status = Status.NOT_FINITE
            break
        if pm.options == integrator and size <= newton_tol:
            status = Status.CONVERGED
            break
        if smooth and pm.options == integrator and size * size <= VERIFY_FACTOR * newton_tol:
            out = record.run(point.y0, point.omega, point.forces)
            Rv = eq.residual(out[0], out[3], out[4], record.harmonics, free)
            if record.stats.ok and np.all(np.isfinite(Rv)):
                chord = _update(np.linalg.solve(J, -Rv), nf, out[0][free], point, amplitude,
                                fixed_omega)[2]
                if chord <= newton_tol:
                    final = record.result(*out)
                    residual = float(np.max(np.abs(Rv)))
                    status = Status.CONVERGED
                    break
        if size <= LOOSE_UPDATE or size > LOOSE_RATE * last:
            pm = _period_map(model, resonant, n_h, True, integrator)
        last = size
    if final is not None:
        point = OrbitGuess(y0=final.y0, omega=point.omega, forces=point.forces)
        return NewtonResult(point=point, status=status, residual=residual, iterations=it,
                            period=final, reduced_monodromy=reduced)
    # the record pass at the returned point: its residual says how well it solves the equations
    residual = float("nan")
    if point.omega > 0.0 and np.all(np.isfinite(point.vector())):
        out = record.run(point.y0, point.omega, point.forces)
        final = record.result(*out)
        free, _ = eq.free(final.modes0, final.modes_end)
        R = eq.residual(out[0], out[3], out[4], record.harmonics, free)
        residual = float(np.max(np.abs(R)))  # max norm: no overflow on a diverged iterate
        point = OrbitGuess(y0=final.y0, omega=point.omega, forces=point.forces)
        if not final.stats.ok:
            status = Status.NOT_FINITE
    return NewtonResult(point=point, status=status, residual=residual, iterations=it,
                        period=final, reduced_monodromy=reduced)
