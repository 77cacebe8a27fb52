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
from the monodromy matrix and the parameter sensitivities (``shooting.orbit.period``). A Jenkins
slider slipping the same way at ``tau = 0`` and ``2 pi`` has ``w = x -+ F_s/k_T`` at both ends,
and one stuck all period has a neutral ``w``: neither ``w`` is an unknown, nor its periodicity
an equation (``StructureModel.free_mask``). Every converged orbit is checked on its whole state
(``shooting.orbit.periodicity``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from scipy.linalg.lapack import dgesv, dgetrs

from systems.solution import Status

from ..engine.integrator import IntegratorOptions
from ..plant.model import StructureModel
from .period import PeriodMap, PeriodResult, prepared_map
from ..plant.distance import defect
from .periodicity import size_floor, structure_scales, tolerance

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
    """Outcome of :func:`phase_resonance`: the solution point, its status, the residual at the
    returned point (relative, ``_Equations.verify``), the Newton updates applied, the period integrated at the returned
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


_ALL = slice(None)  # every component of y(0) free (no Jenkins slider)


class _Equations:
    """The phase-resonance equations (module docstring) of one form, assembled from the raw
    output of :meth:`PeriodMap.run` with index arrays prepared once. The unknowns are
    ``z = [y(0) (free components), p[unknown]]`` with the parameters ``p = [omega, F_h (h in
    R)]``."""

    def __init__(self, model: StructureModel, resonant, amplitude, fixed_omega: bool):
        self.model = model
        self.amplitude = amplitude
        n, ny, d = model.n_dof, model.n_y, model.drive_dof
        self.rows = np.array(resonant, dtype=np.int64)
        self._resonant = tuple(int(h) for h in resonant)
        self.n_par = n_par = model.n_par(len(resonant))
        self.sens_cols = slice(n + d * n_par, n + (d + 1) * n_par)
        # the parameters p = [omega, F_h (h in R)] that are unknowns
        unknown = list(range(n_par - ny))
        if fixed_omega:
            del unknown[0]  # omega is prescribed, every F_h unknown
        elif amplitude is None:
            del unknown[1]  # F_1 is prescribed
        self.unknown = unknown = np.array(unknown, dtype=np.int64)
        self.omega_unknown = not fixed_omega
        self.par_cols = ny + unknown
        # every component free: J = dR/d[y(0), p] at the unknown columns, minus the identity of
        # d(y(2pi) - y(0))/dy(0) in the periodicity rows
        self._all_cols = np.concatenate([np.arange(ny), self.par_cols])
        self._identity_pad = np.zeros((ny + len(resonant) + (amplitude is not None),
                                       ny + unknown.size))
        self._identity_pad[:ny, :ny] = np.eye(ny)

    def free(self, modes0, modes_end):
        """``(free, E)``: ``StructureModel.free_mask`` and ``free_to_full`` of a pass; without a
        Jenkins slider every component is free: ``(slice(None), None)`` (views, no copies)."""
        model = self.model
        if model.n_sliders == 0:
            return _ALL, None
        return model.free_mask(modes0, modes_end), model.free_to_full(modes0, modes_end)

    def residual(self, y0, u, c, N: int, free):
        """``R`` of a pass from ``y0`` with end state ``u`` and ``N``-harmonic coefficients
        ``c`` (``PeriodMap.run``)."""
        ny, d = self.model.n_y, self.model.drive_dof
        parts = [u[:ny][free] - y0[free], c[self.rows, d]]
        if self.amplitude is not None:
            parts.append([c[N + 1, d] - self.amplitude])
        return np.concatenate(parts)

    def verify(self, y0, u, c, N: int, omega: float, floor: float):
        """``(residual, defect)`` of a record pass (``shooting.orbit.periodicity``): ``defect`` the
        periodicity of the whole state, every component relative to its size plus ``floor``
        (``periodicity.size_floor``); ``residual`` the larger of it and the phase / level
        conditions relative to the drive DOF's amplitude."""
        model = self.model
        n, ny, d = model.n_dof, model.n_y, model.drive_dof
        scale = structure_scales(model, c[1:N + 1, :n], c[N + 1:, :n], omega)
        dy, _ = defect(y0, u[:ny], scale, floor)
        cond = max(abs(float(c[h, d])) for h in self._resonant)
        if self.amplitude is not None:
            cond = max(cond, abs(float(c[N + 1, d]) - self.amplitude))
        cond /= float(scale[d]) + floor
        if not (math.isfinite(dy) and math.isfinite(cond)):
            return math.nan, math.nan
        return max(dy, cond), dy

    def jacobian(self, u, c, N: int, free, E):
        """``dR/dz`` (n_R, n_z) of a pass with sensitivities."""
        ny = self.model.n_y
        S = u[ny:].reshape(ny, self.n_par)
        rows = [S[free], c[self.rows, self.sens_cols]]
        if self.amplitude is not None:
            rows.append(c[N + 1:N + 2, self.sens_cols])
        Jy = np.concatenate(rows)
        if E is None:
            return Jy[:, self._all_cols] - self._identity_pad
        Jz = Jy[:, :ny] @ E
        Jz[:int(free.sum())] -= E[free]
        return np.concatenate([Jz, Jy[:, self.par_cols]], axis=1)

    def size(self, dz, y0, free, p) -> float:
        """``max |dz_i| / (1 + |z_i|)``: the update's size relative to the unknowns ``z`` (a
        handful of numbers: Python floats beat four numpy calls)."""
        z = y0[free].tolist() + p[self.unknown].tolist()
        return max(abs(d) / (1.0 + abs(x)) for d, x in zip(dz.tolist(), z))

    def state_step(self, dz, nf: int, E):
        """The step of the full ``y(0)`` from the free components of ``dz``."""
        return dz[:nf] if E is None else E @ dz[:nf]


@lru_cache(maxsize=64)
def _looser(options: IntegratorOptions, tol: float) -> IntegratorOptions:
    return replace(options, rtol=max(options.rtol, tol), atol=max(options.atol, tol))


def _finite(a) -> bool:
    if a.size <= 64:  # the Newton's vectors and matrices: Python floats beat numpy's reduction
        return all(map(math.isfinite, a.ravel().tolist()))
    return bool(np.isfinite(a).all())


# LAPACK directly: numpy's solve / inv on a 3 x 3 system cost ~4 us of wrapping for ~0.1 us of
# arithmetic, several times per Newton iteration
def _factor_solve(J, R):
    """``(LU factors of J, dz)`` with ``J dz = -R`` (``dgesv``); ``dz`` None when ``J`` is
    singular or the solution is not finite."""
    if not _finite(J):
        return None, None
    lu, piv, dz, info = dgesv(J, R)
    if info != 0 or not _finite(dz):
        return None, None
    return (lu, piv), -dz


def _solve(lu, R):
    """``dz`` with ``J dz = -R`` from :func:`_factor_solve`'s factors; None when there are none
    or the solution is not finite."""
    if lu is None:
        return None
    dz, info = dgetrs(lu[0], lu[1], R)
    if info != 0 or not _finite(dz):
        return None
    return -dz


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
    ``newton_tol`` and the pass is periodic, that point is returned unchanged with that record
    (its residual from the same pass), else Newton goes on from it.
    max_iterations : cap on the updates.

    Every converged point is verified on the record pass (``shooting.orbit.periodicity``): the whole
    state, every component, returns to itself within ``periodicity.tolerance``, else the status
    is ``NOT_PERIODIC``. The returned residual is that pass's (``_Equations.verify``): the
    full-state defect or the phase / level conditions, relative to the orbit's sizes.

    Inexact Newton (the converged point does not depend on how it was reached): while the
    updates are above ``LOOSE_UPDATE`` and contract by ``LOOSE_RATE`` the period and its
    sensitivities of a smooth model are integrated at the looser of the requested tolerances and
    ``LOOSE_TOL``, then at the requested ones.
    """
    resonant = tuple(int(h) for h in resonant)
    n_h = max(resonant)
    eq = _Equations(model, resonant, amplitude, fixed_omega)
    smooth = model.smooth
    loose = _looser(integrator, LOOSE_TOL) if smooth else integrator
    pm = _period_map(model, resonant, n_h, True, loose)
    record = _period_map(model, resonant, max(harmonics, n_h), False, integrator)
    floor = size_floor(integrator.atol, newton_tol)    # added to each size in eq.verify
    periodic_tol = tolerance(integrator.rtol, integrator.atol, newton_tol)
    y0 = start.y0
    p = np.concatenate([[start.omega], start.forces])  # [omega, F_h]
    status = Status.MAX_ITERATIONS
    reduced = None
    it = 0
    last = np.inf
    for it in range(1, max_iterations + 1):
        y0, modes0, modes, u, c = pm.run(y0, p[0], p[1:])
        free, E = eq.free(modes0, modes)
        R = eq.residual(y0, u, c, n_h, free)
        J = eq.jacobian(u, c, n_h, free, E)
        # the last iterate's monodromy, in free coordinates, gives the Floquet multipliers;
        # the final update moves the point by less than newton_tol (sqrt(VERIFY_FACTOR
        # newton_tol) when the record pass verified the point)
        S = u[model.n_y:].reshape(model.n_y, -1)[free, :model.n_y]
        reduced = S if E is None else S @ E
        if not pm.ok:
            status = Status.NOT_FINITE
            break
        # factored once: solved for this residual and, when it verifies, the record's
        lu, dz = _factor_solve(J, R)
        if dz is None:  # a non-finite residual or Jacobian, or a singular Jacobian
            status = Status.SINGULAR if _finite(R) and _finite(J) else Status.NOT_FINITE
            break
        nf = dz.shape[0] - eq.unknown.shape[0]
        size = eq.size(dz, y0, free, p)
        y0, p = _step(eq, y0, p, dz, nf, E)
        if not p[0] > 0.0:
            status = Status.NOT_FINITE
            break
        full = pm.options == integrator
        if full and size <= newton_tol:
            status = Status.CONVERGED
            break
        if smooth and full and size * size <= VERIFY_FACTOR * newton_tol:
            out = record.run(y0, p[0], p[1:])
            Rv = eq.residual(out[0], out[3], out[4], record.harmonics, free)
            dv = _solve(lu, Rv)
            if record.ok and dv is not None and eq.size(dv, out[0], free, p) <= newton_tol:
                residual, dy = eq.verify(out[0], out[3], out[4], record.harmonics, p[0], floor)
                if dy <= periodic_tol:
                    point = OrbitGuess(y0=out[0], omega=float(p[0]), forces=p[1:].copy())
                    return NewtonResult(point=point, status=Status.CONVERGED, residual=residual,
                                        iterations=it, period=record.result(*out),
                                        reduced_monodromy=reduced)
        if not full and (size <= LOOSE_UPDATE or size > LOOSE_RATE * last):
            pm = _period_map(model, resonant, n_h, True, integrator)
        last = size
    # the record pass at the returned point: its residual says how well it solves the equations,
    # and a converged point whose whole state is not periodic is no orbit
    residual = float("nan")
    final = None
    if p[0] > 0.0 and _finite(y0) and _finite(p):
        out = record.run(y0, p[0], p[1:])
        final = record.result(*out)
        residual, dy = eq.verify(out[0], out[3], out[4], record.harmonics, p[0], floor)
        y0 = final.y0
        if not final.stats.ok:
            status = Status.NOT_FINITE
        elif status is Status.CONVERGED and not dy <= periodic_tol:
            status = Status.NOT_PERIODIC
    point = OrbitGuess(y0=y0, omega=float(p[0]), forces=p[1:].copy())
    return NewtonResult(point=point, status=status, residual=residual, iterations=it,
                        period=final, reduced_monodromy=reduced)


def _step(eq: _Equations, y0, p, dz, nf: int, E):
    """``(y0, p)`` after the update ``dz``; far from the orbit a full step can throw omega across
    zero, so omega's relative change is capped at ``MAX_OMEGA_CHANGE``."""
    d_omega = float(dz[nf]) if eq.omega_unknown else 0.0
    cap = min(1.0, MAX_OMEGA_CHANGE * float(p[0]) / max(abs(d_omega), 1e-300))
    p = p.copy()
    for k, i in enumerate(eq.unknown.tolist()):
        p[i] += cap * dz[nf + k]
    return y0 + cap * eq.state_step(dz, nf, E), p
