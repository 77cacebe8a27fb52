"""Newton's method for a square system ``z -> (R, dR/dz)`` with scaled convergence tests.

Converged when the scaled residual ``max |R_i / r_scale_i| <= tol`` and the last scaled step
``max |dz_i / z_scale_i| <= step_tol`` (or the starting point already satisfies the residual
test). The scales make one tolerance mean the same for amplitudes of 1e-3 m and of 3 m.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems.solution import Status


@dataclass(frozen=True, kw_only=True)
class NewtonResult:
    """z : final iterate (n,).  status : CONVERGED or why not.  iterations : Jacobian solves.
    residual : final scaled residual (max norm).  jacobian : dR/dz at ``z`` (n, n)."""

    z: np.ndarray
    status: Status
    iterations: int
    residual: float
    jacobian: np.ndarray


def newton(fun, z0, *, z_scale, r_scale, tol: float, step_tol: float, max_iter: int) -> NewtonResult:
    """Solve ``fun(z)[0] = 0`` from ``z0``; ``fun`` returns ``(R (n,), J (n, n))``."""
    z = np.array(z0, dtype=float)
    step = np.inf
    for it in range(max_iter + 1):
        R, J = fun(z)
        if not (np.all(np.isfinite(R)) and np.all(np.isfinite(J))):
            return NewtonResult(z=z, status=Status.NOT_FINITE, iterations=it, residual=np.inf, jacobian=J)
        res = float(np.max(np.abs(R / r_scale)))
        if res <= tol and (it == 0 or step <= step_tol):
            return NewtonResult(z=z, status=Status.CONVERGED, iterations=it, residual=res, jacobian=J)
        if it == max_iter:
            break
        try:
            dz = np.linalg.solve(J, -R)
        except np.linalg.LinAlgError:
            return NewtonResult(z=z, status=Status.SINGULAR, iterations=it, residual=res, jacobian=J)
        if not np.all(np.isfinite(dz)):
            return NewtonResult(z=z, status=Status.SINGULAR, iterations=it, residual=res, jacobian=J)
        z = z + dz
        step = float(np.max(np.abs(dz / z_scale)))
    return NewtonResult(z=z, status=Status.MAX_ITERATIONS, iterations=max_iter, residual=res, jacobian=J)


def solve_at(res, z0, index: int, value: float, *, z_scale, r_scale, options) -> NewtonResult:
    """Newton on ``[R(z); z[index] - value] = 0``: residual ``res`` (``z -> (R, dR/dz)``, one
    unknown more than equations) with the unknown ``index`` held at ``value``. ``z_scale(z)``,
    ``r_scale(z)`` give the scales at the start; ``options`` has ``tol``, ``step_tol`` and
    ``max_iterations`` (``hb.HBOptions``)."""
    row = np.zeros(res.n_unknowns)
    row[index] = 1.0

    def fun(z):
        R, J = res(z)
        return np.append(R, z[index] - value), np.vstack([J, row])

    z0 = np.array(z0, dtype=float)
    z0[index] = value
    s = z_scale(z0)
    rs = np.append(r_scale(z0), s[index])
    return newton(fun, z0, z_scale=s, r_scale=rs, tol=options.tol, step_tol=options.step_tol,
                  max_iter=options.max_iterations)
