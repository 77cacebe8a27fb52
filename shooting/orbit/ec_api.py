"""``solve_point`` / ``continuation`` of ``shooting`` for scenario ``"ec"`` (paper Section 6;
contract ``docs/dev/solver-api.md``; the solver in ``shooting.orbit.ec``).

Records: ``f_cos, f_sin`` are the stinger force on the structure at the drive DOF (every
harmonic; the fundamental in quadrature with ``x_d``), ``signals`` holds ``"voltage"`` (the
fundamental only), ``"armature"`` (m) and ``"current"`` (A), all integrated alongside the orbit.

Guesses. The shaker is linear, so for a structural orbit with drive-point harmonics ``X_h``
and force harmonics ``F_h`` (complex, ``X = c - i s``, ``w = h omega``) the shaker's follow::

    U_h = F_h / (k_s2 + i w c_s2),   Xa_h = X_h + U_h,
    G I_h = (k_s1 + i w c_s1 - w^2 m_a) Xa_h + F_h,   G_A V_1 = (R + i w L) I_1 + i w G Xa_1

from a linear forced response (no guess), a baseline record or an EC record of either solver.
"""
from __future__ import annotations

from dataclasses import asdict, replace

import numpy as np

from systems.errors import InputError
from systems.limits import check_level
from systems.scenarios import amplitude_range
from systems.shaker import ShakerParams, make_shaker
from systems.solution import Branch, PeriodicSolution, Status

from .marching import march
from .ec import ECResult, ShakerModel, solve_ec
from .solve import OrbitGuess


def _shaker_state(sh: ShakerParams, omega, X, F):
    """Complex harmonics ``X_h, F_h`` (h = 0..N) at the drive DOF -> ``(U, Xa, I, V_1)``."""
    w = np.arange(X.size) * omega
    U = F / (sh.k_s2 + 1j * w * sh.c_s2)
    Xa = X + U
    I = ((sh.k_s1 + 1j * w * sh.c_s1 - w**2 * sh.m_a) * Xa + F) / sh.G
    V1 = ((sh.R + 1j * omega * sh.L) * I[1] + 1j * omega * sh.G * Xa[1]) / sh.G_A
    return U, Xa, I, V1


def _state(structure, omega, Xs, U, I):
    """``y(0)`` from complex harmonics: ``Xs`` (N+1, n) of the structure (its sliders where the
    orbit leaves them, ``StructureModel.state_from_harmonics``), ``U``, ``I`` (N+1,)."""
    h = np.arange(Xs.shape[0])
    s0 = U.real.sum()
    sv0 = (1j * omega * h * U).real.sum()
    return np.concatenate([structure.state_from_harmonics(omega, Xs.real, -Xs.imag),
                           [s0, sv0, I.real.sum()]])


def _guess_from_record(model: ShakerModel, sol: PeriodicSolution) -> OrbitGuess:
    if not isinstance(sol, PeriodicSolution):
        raise InputError(f"guess must be a PeriodicSolution, got {type(sol).__name__}")
    if sol.n_dof != model.n_dof:
        raise InputError(f"guess has {sol.n_dof} DOFs, the system has {model.n_dof}")
    d = model.drive_dof
    Xs = sol.x_cos - 1j * sol.x_sin
    F = sol.f_cos[:, d] - 1j * sol.f_sin[:, d]
    U, _, I, V1 = _shaker_state(model.shaker, sol.omega, Xs[:, d], F)
    return OrbitGuess(y0=_state(model.structure, sol.omega, Xs, U, I), omega=sol.omega,
                      forces=np.array([V1.real, -V1.imag]))


def _linear_guess(system, model: ShakerModel, amplitude: float) -> OrbitGuess:
    """The small-amplitude structure at its first natural frequency, forced into quadrature."""
    omega = float(system.linear_modes().omega[0])
    d = model.drive_dof
    A = system.small_amplitude_stiffness() - omega**2 * system.M + 1j * omega * system.C
    H = np.linalg.solve(A, np.eye(model.n_dof)[d].astype(complex))
    F1 = amplitude / abs(H[d])
    Xs = np.zeros((2, model.n_dof), dtype=complex)
    Xs[1] = F1 * H
    F = np.array([0.0, F1], dtype=complex)
    U, _, I, V1 = _shaker_state(model.shaker, omega, Xs[:, d], F)
    return OrbitGuess(y0=_state(model.structure, omega, Xs, U, I), omega=omega,
                      forces=np.array([V1.real, -V1.imag]))


def _solve(model, guess, level, value, harmonics, options) -> ECResult:
    return solve_ec(model, guess, level=level, value=value, harmonics=harmonics, options=options,
                    newton_tol=options.newton_tol, max_iterations=options.max_iterations,
                    stability_tol=options.stability_tol)


def _record(system, model: ShakerModel, harmonics, options, res: ECResult) -> PeriodicSolution:
    n, d, N = model.n_dof, model.drive_dof, harmonics
    per = res.period
    nan = np.full((N + 1, n), np.nan)
    x_cos, x_sin = (per.x_cos, per.x_sin) if per is not None else (nan, nan)
    f_cos, f_sin = np.zeros((N + 1, n)), np.zeros((N + 1, n))
    signals = {}
    if per is not None:
        f_cos[:, d], f_sin[:, d] = per.sig_cos[:, 0], per.sig_sin[:, 0]
        vc, vs = np.zeros(N + 1), np.zeros(N + 1)
        vc[1], vs[1] = res.point.forces
        signals = {"voltage": (vc, vs), "armature": (per.sig_cos[:, 1], per.sig_sin[:, 1]),
                   "current": (per.sig_cos[:, 2], per.sig_sin[:, 2])}
    st = per.stats if per is not None else None
    settings = dict(asdict(options), harmonics=N, resonant=[1], newton_iterations=res.iterations,
                    jacobian="forward finite differences of the period map",
                    step_control="fixed steps sized from the fastest eigenvalue",
                    fixed_step=res.step, steps=st.steps if st else 0,
                    events=st.events if st else 0, rhs_evaluations=st.fev if st else 0,
                    shaker=asdict(model.shaker))
    return PeriodicSolution(system=system.name, solver="shooting", scenario="ec",
                            omega=res.point.omega, x_cos=x_cos, x_sin=x_sin, f_cos=f_cos,
                            f_sin=f_sin, drive_dof=d, response_dof=system.response_dof,
                            status=res.status, residual=res.residual, settings=settings,
                            signals=signals, stable=res.stable, floquet=res.floquet)


def _model(system, shaker) -> ShakerModel:
    shaker = make_shaker() if shaker is None else shaker
    return ShakerModel.from_system(system, shaker)


# Largest amplitude step of the EC march relative to the amplitude it starts from. The steps are
# fractions of the amplitude range (ShootingOptions.step), which spans decades: from the low end
# of Jenkins' range (X = 0.001 m) the first step of a voltage solve went to 0.101 m, and the
# solve at 1.3 V then started from between those two orbits, a slider slipping at tau = 0 where
# the orbit has it stuck (issue 11). Capped at half of X, neighbouring orbits differ by at most
# 50 % in amplitude: so does every secant prediction and every level interpolation. (A quarter
# gives the same 12 Jenkins orbits of tests/crossval/test_crossval_ec.py to 1e-15 with 1.6x the
# march points and time.)
MAX_STEP_RATIO = 0.5


def _march(system, model, harmonics, options, x_lo, x_hi, *, stop_when=None, progress=None,
           max_points=None):
    lo, hi = amplitude_range(system)
    span = max(hi - lo, abs(x_hi - x_lo), 1e-300)
    first = _solve(model, _linear_guess(system, model, x_lo), "amplitude", x_lo, harmonics, options)
    if first.status is not Status.CONVERGED:
        return None, first
    out = march(lambda X, g: _solve(model, g, "amplitude", X, harmonics, options), first, x_lo, x_hi,
                step=options.step * span, min_step=options.min_step * span,
                max_step=options.max_step * span, max_ratio=MAX_STEP_RATIO,
                max_points=max_points or options.max_points, progress=progress,
                stop_when=stop_when)
    return out, first


def solve_point_ec(system, *, amplitude, force, voltage, harmonics, shaker, guess, options):
    """One EC orbit at the level given (validated by the caller: exactly one is not None)."""
    model = _model(system, shaker)
    level, value = next((k, v) for k, v in (("amplitude", amplitude), ("force", force),
                                            ("voltage", voltage)) if v is not None)
    value = check_level(level, value)
    if guess is not None:
        res = _solve(model, _guess_from_record(model, guess), level, value, harmonics, options)
        return _record(system, model, harmonics, options, res)
    lo = amplitude_range(system)[0]
    if level == "amplitude" and value <= lo:
        res = _solve(model, _linear_guess(system, model, value), level, value, harmonics, options)
        return _record(system, model, harmonics, options, res)
    if level == "amplitude":
        out, first = _march(system, model, harmonics, options, lo, value)
        res = first if out is None else out.results[-1]
        if out is not None and out.stop is not Status.TARGET_REACHED:
            res = replace(res, status=out.stop)
        return _record(system, model, harmonics, options, res)

    def size(r):
        per = r.period
        return per.sig_cos[1, 0] if level == "force" else float(np.hypot(*r.point.forces))

    out, first = _march(system, model, harmonics, options, lo, 10.0 * amplitude_range(system)[1],
                        stop_when=lambda r: size(r) >= value)
    if out is None or size(out.results[-1]) < value or len(out.results) < 2:
        last = first if out is None else out.results[-1]
        failed = replace(last, status=Status.BOUNDARY if out else first.status)
        return _record(system, model, harmonics, options, failed)
    a, b = out.results[-2], out.results[-1]
    t = (value - size(a)) / (size(b) - size(a))
    g = OrbitGuess.from_vector(a.point.vector() + t * (b.point.vector() - a.point.vector()), model.n_y)
    return _record(system, model, harmonics, options, _solve(model, g, level, value, harmonics, options))


def continuation_ec(system, *, harmonics, shaker, x0, x1, options, progress=None, max_points=None) -> Branch:
    """The EC backbone from ``x0`` to ``x1`` (m) by amplitude marching (``shooting.continuation``)."""
    model = _model(system, shaker)
    out, first = _march(system, model, harmonics, options, x0, x1, progress=progress,
                        max_points=max_points)
    if out is None:
        return Branch(solutions=(), stop=first.status,
                      message=f"no converged start point at X = {x0:.6g} m: {first.status.value}")
    sols = tuple(_record(system, model, harmonics, options, r) for r in out.results)
    return Branch(solutions=sols, stop=out.stop, message=out.message)
