"""``solve_point`` and ``continuation`` of ``shooting`` for scenario ``"epmc"`` (the autonomous
nonlinear mode, :mod:`shooting.orbit.epmc`), behind :mod:`shooting.orbit.api`.

Records: ``solver="shooting"``, ``scenario="epmc"``, zero force (``force_amplitude = 0``),
``settings["xi"]`` (1/s) and ``settings["zeta_epmc_mode"] = xi / (2 omega)``, the drive-DOF
``x_cos[1] = 0``, ``x_sin[1] = X`` (the normalization of :mod:`hb.epmc`); ``floquet`` and
``stable`` of a converged record are those of the autonomous orbit (:mod:`shooting.orbit.epmc`,
``settings["stability"]``), by ``options.stability_tol``. Without a guess a point is reached by
continuation in ``ln X`` from the low end of ``systems.scenarios.amplitude_range``, starting
from the linear mode there.
"""
from __future__ import annotations

import numpy as np

from systems.errors import InputError
from systems.scenarios import amplitude_range
from systems.solution import Branch, PeriodicSolution, Status

from .epmc import FD_STEP, EPMCResult, linear_start, march, solve, start_from
from .floquet import is_stable
from ..plant.model import model_of


def check_inputs(resonant, shaker, voltage, force=None):
    """Bad input of the EPMC scenario: a resonant set, a force, voltage or shaker."""
    if resonant is not None:
        raise InputError(f"scenario 'epmc' is autonomous (no force, no resonant set); resonant must "
                         f"be None, got {resonant!r}")
    if force is not None or voltage is not None or shaker is not None:
        raise InputError("scenario 'epmc' is autonomous (no force): give amplitude only, not force, "
                         "voltage or shaker")


STABILITY = ("Floquet multipliers of the EPMC's autonomous flow at its xi (the last Newton "
             "iterate's monodromy, free coordinates), the time-shift multiplier deflated")


def _record(system, harmonics, settings, options, res: EPMCResult) -> PeriodicSolution:
    n = system.n_dof
    nan = np.full((harmonics + 1, n), np.nan)
    xc = res.x_cos if res.x_cos is not None else nan
    xs = res.x_sin if res.x_sin is not None else nan
    p = res.point
    s = dict(settings, harmonics=harmonics, resonant=[], newton_iterations=res.iterations,
             xi=p.xi, zeta_epmc_mode=p.xi / (2.0 * p.omega), periodicity_defect=res.periodicity,
             xi_derivative=f"central finite difference, step {FD_STEP:g} relative",
             initial_state=[float(v) for v in p.y0],
             normalization="drive-DOF X_1s", stability=STABILITY)
    stable = None if res.floquet is None else is_stable(res.floquet, options.stability_tol)
    zeros = np.zeros((harmonics + 1, n))
    return PeriodicSolution(system=system.name, solver="shooting", scenario="epmc", omega=p.omega,
                            x_cos=xc, x_sin=xs, f_cos=zeros, f_sin=zeros, drive_dof=system.drive_dof,
                            response_dof=system.response_dof, status=res.status, residual=res.residual,
                            settings=s, stable=stable, floquet=res.floquet)


def _solver(model, options, harmonics):
    def solve_at(X, start):
        return solve(model, X, start, integrator=options.integrator, newton_tol=options.newton_tol,
                     max_iterations=options.max_iterations, harmonics=harmonics)
    return solve_at


def _march(model, options, harmonics, x0, x1, start, progress=None, max_points=None):
    return march(_solver(model, options, harmonics), start, x0, x1, step=options.arc_step,
                 min_step=options.arc_min_step, max_step=options.arc_max_step,
                 max_points=max_points or options.max_points, progress=progress)


def solve_point_epmc(system, *, amplitude, harmonics, guess, options, settings) -> PeriodicSolution:
    """One EPMC orbit at the drive-DOF fundamental amplitude ``amplitude`` (m)."""
    model = model_of(system)
    solve_at = _solver(model, options, harmonics)
    if guess is not None:
        return _record(system, harmonics, settings, options, solve_at(amplitude, start_from(guess, model)))
    lo = amplitude_range(system)[0]
    if amplitude <= lo:
        return _record(system, harmonics, settings, options,
                       solve_at(amplitude, linear_start(system, model, amplitude)))
    out, status, _ = _march(model, options, harmonics, lo, amplitude, linear_start(system, model, lo))
    res = out[-1]
    if status is not Status.TARGET_REACHED and res.status is Status.CONVERGED:
        res = solve_at(amplitude, res.point)     # the march stopped short: a last try at the target
    return _record(system, harmonics, settings, options, res)


def continuation_epmc(system, *, harmonics, x0, x1, guess, options, settings, progress=None,
                      max_points=None) -> Branch:
    """The EPMC backbone from ``x0`` to ``x1`` (m) by :func:`shooting.orbit.epmc.march`."""
    model = model_of(system)
    start = linear_start(system, model, x0) if guess is None else start_from(guess, model)
    out, status, message = _march(model, options, harmonics, x0, x1, start, progress, max_points)
    if out[0].status is not Status.CONVERGED:
        return Branch(solutions=(), stop=status, message=message)
    return Branch(solutions=tuple(_record(system, harmonics, settings, options, r) for r in out),
                  stop=status, message=message)
