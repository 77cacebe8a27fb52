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

from dataclasses import dataclass

import numpy as np

from systems.solution import Status

from .integrator import IntegratorOptions
from .model import StructureModel
from .period import PeriodResult, period_map

# largest relative change of omega in one Newton step
MAX_OMEGA_CHANGE = 0.25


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
    at the returned point, the Newton iterations, the period integrated at the returned point
    (``harmonics`` quadratures, no sensitivities) and the monodromy matrix in free coordinates
    (n_free, n_free) of the last Newton iterate."""

    point: OrbitGuess
    status: Status
    residual: float
    iterations: int
    period: PeriodResult | None
    reduced_monodromy: np.ndarray | None


def _residual(model, res: PeriodResult, resonant, d, amplitude, E, free, jac: bool,
              fixed_omega: bool = False):
    ny = model.n_y
    rows = [res.y_end[free] - res.y0[free]]
    rows += [np.array([res.x_cos[h, d] for h in resonant])]
    if amplitude is not None:
        rows.append(np.array([res.x_sin[1, d] - amplitude]))
    R = np.concatenate(rows)
    if not jac:
        return R, None
    S = res.sens
    dc, ds = res.dcoeff()
    # columns of the period sensitivities: [y0 (n_y), omega, F_h (h in R)]
    Jy = np.vstack([S[:ny][free], np.array([dc[h, d] for h in resonant])]
                   + ([ds[1, d][None, :]] if amplitude is not None else []))
    Jz = Jy[:, :ny] @ E
    Jz[:free.sum(), :] -= np.eye(ny)[free] @ E
    Jp = Jy[:, ny:]
    if fixed_omega:
        Jp = Jp[:, 1:]  # omega is prescribed, every F_h unknown
    elif amplitude is None:
        Jp = np.delete(Jp, 1, axis=1)  # F_1 is prescribed
    return R, np.hstack([Jz, Jp])


def _evaluate(model, point: OrbitGuess, resonant, harmonics, opts, sens):
    return period_map(model, point.y0, point.omega, resonant, point.forces, harmonics=harmonics,
                      sensitivities=sens, options=opts)


def phase_resonance(model: StructureModel, resonant, start: OrbitGuess, *, amplitude=None,
                    integrator: IntegratorOptions, newton_tol: float, max_iterations: int,
                    harmonics: int, fixed_omega: bool = False) -> NewtonResult:
    """Newton on the phase-resonance equations (module docstring) from ``start``.

    amplitude : X (m) for the amplitude form, else ``start.forces[0]`` is the prescribed F_1.
    fixed_omega : the frequency form: ``start.omega`` is prescribed and every F_h is unknown
    (``amplitude`` must then be None).
    newton_tol : convergence when ``|dz_i| <= newton_tol (1 + |z_i|)`` for all i.
    harmonics : N of the record's coefficients (the Newton itself integrates max(R)).
    """
    resonant = tuple(int(h) for h in resonant)
    d = model.drive_dof
    ny = model.n_y
    n_h = max(resonant)
    point = start
    status = Status.MAX_ITERATIONS
    it = 0
    reduced = None
    for it in range(1, max_iterations + 1):
        res = _evaluate(model, point, resonant, n_h, integrator, True)
        y0 = res.y0
        E = model.free_to_full(res.modes0, res.modes_end)
        free = model.free_mask(res.modes0, res.modes_end)
        R, J = _residual(model, res, resonant, d, amplitude, E, free, True, fixed_omega)
        # the last iterate's monodromy, in free coordinates, gives the Floquet multipliers;
        # the final update moves the point by less than newton_tol
        reduced = res.monodromy[free] @ E
        if not res.stats.ok or not (np.all(np.isfinite(R)) and np.all(np.isfinite(J))):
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
        if fixed_omega:
            dz = np.concatenate([dz[:nf], [0.0], dz[nf:]])
        # far from the orbit a full step can throw omega across zero: cap its relative change
        cap = MAX_OMEGA_CHANGE * point.omega / max(abs(dz[nf]), 1e-300)
        if cap < 1.0:
            dz = dz * cap
        y_new = y0 + E @ dz[:nf]
        omega = point.omega + dz[nf]
        forces = np.array(point.forces, dtype=float)
        if amplitude is None and not fixed_omega:
            forces[1:] += dz[nf + 1:]
        else:
            forces += dz[nf + 1:]
        z_old = np.concatenate([y0[free], [point.omega], point.forces])
        step = np.concatenate([dz[:nf], [dz[nf]], forces - point.forces])
        point = OrbitGuess(y0=y_new, omega=omega, forces=forces)
        if not omega > 0.0:
            status = Status.NOT_FINITE
            break
        if np.all(np.abs(step) <= newton_tol * (1.0 + np.abs(z_old[:step.size]))):
            status = Status.CONVERGED
            break
    residual = float("nan")
    final = None
    if point.omega > 0.0 and np.all(np.isfinite(point.vector())):
        final = _evaluate(model, point, resonant, max(harmonics, n_h), integrator, False)
        point = OrbitGuess(y0=final.y0, omega=point.omega, forces=point.forces)
        R, _ = _residual(model, final, resonant, d, amplitude, None,
                         model.free_mask(final.modes0, final.modes_end), False)
        residual = float(np.max(np.abs(R)))  # max norm: no overflow on a diverged iterate
        if not final.stats.ok:
            status = Status.NOT_FINITE
    return NewtonResult(point=point, status=status, residual=residual, iterations=it,
                        period=final, reduced_monodromy=reduced)
