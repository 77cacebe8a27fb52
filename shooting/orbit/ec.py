"""Shooting for the experimental-conditions (EC) case, paper Section 6: the structure driven by a
voltage-driven electrodynamic shaker through a stinger (equations and state in
``shooting.plant._shaker_kernels``; parameters ``systems.ShakerParams``).

Unknowns ``z = [y(0) (free components), omega, V_c, V_s]``, equations

    y(2 pi) - y(0) = 0                 periodicity (structure, sliders, stinger, current)
    X_{1,c} = 0                        time origin at the drive DOF
    F_{st,1,s} = 0                     phase resonance on the measured stinger force (Eq. 4)
    X_{1,s} = X | F_{st,1,c} = F | hypot(V_c, V_s) = V      the level

The Jacobian is a forward finite difference of the period map (one period per unknown; step
``FD_STEP`` times each unknown's natural size): the coupled saltation would otherwise be needed
for every event type, and Newton's quadratic rate is not needed at these sizes (the
``~1e-8``-accurate Jacobian gives a contraction ~1e-7 per iteration).

Step control: fixed steps sized from the coupled system's fastest eigenvalue
(``ShakerModel.fixed_step``, ``shooting.plant.shaker``). A step-halving check is in the tests.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems.errors import InputError
from systems.solution import Status

from .floquet import is_stable, multipliers
from ..engine.integrator import IntegrationStats, IntegratorOptions, integrate
from ..plant.shaker import ShakerModel
from ..plant.distance import defect
from .periodicity import structure_scales, tolerance
from .solve import OrbitGuess

FD_STEP = 1e-7               # relative to each unknown's natural size (forward differences)
LEVELS = ("amplitude", "force", "voltage")


def _kernels():
    from ..plant import _shaker_kernels, _structure

    return _shaker_kernels, _structure


@dataclass(frozen=True, kw_only=True)
class ECPeriod:
    """One period. y0, y_end : (n_y,).  modes0, modes_end : int (2 n_m,).  x_cos, x_sin :
    (N+1, n).  sig_cos, sig_sin : (N+1, 3), the stinger force (N), armature (m), current (A).
    stats : integrator counters."""

    y0: np.ndarray
    y_end: np.ndarray
    modes0: np.ndarray
    modes_end: np.ndarray
    x_cos: np.ndarray
    x_sin: np.ndarray
    sig_cos: np.ndarray
    sig_sin: np.ndarray
    stats: IntegrationStats


def ec_period(model: ShakerModel, y0, omega: float, v, *, harmonics: int,
              options: IntegratorOptions) -> ECPeriod:
    """One period ``tau in [0, 2 pi]`` from ``y0`` (projected onto the admissible set) with the
    voltage ``v = (V_c, V_s)``; ``options.fixed_step`` (tau) or adaptive steps."""
    kk, ks = _kernels()
    y0, modes = model.consistent_state(y0)
    modes0 = modes.copy()
    fp, ip = model.params(omega, v, harmonics)
    N, n, ny = harmonics, model.n_dof, model.n_y
    ns = n + 3
    u0 = np.zeros(ny + (2 * N + 1) * ns)
    u0[:ny] = y0
    u, _, stats = integrate(kk.ec_rhs, ks.events, ks.apply_event, model.structure.n_modes,
                            model.structure.n_y, 0.0, 2.0 * np.pi, u0, fp, ip, modes,
                            options=options)
    q = u[ny:].reshape(2 * N + 1, ns)
    cos = q[:N + 1]
    sin = np.concatenate([np.zeros((1, ns)), q[N + 1:]])
    return ECPeriod(y0=y0, y_end=u[:ny].copy(), modes0=modes0, modes_end=modes,
                    x_cos=cos[:, :n].copy(), x_sin=sin[:, :n].copy(), sig_cos=cos[:, n:].copy(),
                    sig_sin=sin[:, n:].copy(), stats=stats)


@dataclass(frozen=True, kw_only=True)
class ECResult:
    """Outcome of :func:`solve_ec`: ``point`` (an ``OrbitGuess`` whose ``forces`` are
    ``[V_c, V_s]``), status, residual (relative, ``_verify``), iterations, the period at the
    point, the Floquet multipliers (free coordinates, from the finite-difference monodromy), the
    stability flag and the fixed step used (tau)."""

    point: OrbitGuess
    status: Status
    residual: float
    iterations: int
    period: ECPeriod | None
    floquet: np.ndarray | None
    stable: bool | None
    step: float


def _integrator(model, omega, options):
    """Fixed stability-sized steps for ``options.tableau`` (module docstring)."""
    h = model.fixed_step(omega, options.tableau)
    return IntegratorOptions(rtol=options.rtol, atol=options.atol, tableau=options.tableau,
                             fixed_step=h, max_steps=int(4 * 2 * np.pi / h) + 10_000), h


def _scales(model, per: ECPeriod, omega, v, amplitude_ref):
    """Natural sizes of ``[y (n_y), omega, V_c, V_s]`` at the current orbit."""
    st, sh = model.structure, model.shaker
    n = st.n_dof
    A = max(float(np.hypot(per.x_cos[1:], per.x_sin[1:]).max()), amplitude_ref, 1e-12)
    F = max(float(np.hypot(per.sig_cos[1:, 0], per.sig_sin[1:, 0]).max()), 1e-12)
    # the shaker states are measured by the armature's force balance, whose terms are
    # |D_m| A + F (N): the fast states carry the round-off of that sum, ~1e-16 of it
    f_arm = abs(sh.k_s1 - omega**2 * sh.m_a + 1j * omega * sh.c_s1) * A + F
    s_st = f_arm / abs(sh.k_s2 + 1j * omega * sh.c_s2)
    y = np.concatenate([np.full(n, A), np.full(n, A * omega), np.full(st.n_sliders, A),
                        [s_st, s_st * omega, f_arm / sh.G]])
    return np.concatenate([y, [omega], np.full(2, max(float(np.hypot(*v)), 1e-12))])


def _equations(model, per: ECPeriod, v, free, level, value):
    d = model.drive_dof
    if level == "amplitude":
        lv = per.x_sin[1, d]
    elif level == "force":
        lv = per.sig_cos[1, 0]
    else:
        lv = float(np.hypot(*v))
    return np.concatenate([per.y_end[free] - per.y0[free],
                           [per.x_cos[1, d], per.sig_sin[1, 0], lv - value]])


def _verify(model: ShakerModel, per: ECPeriod, point: OrbitGuess, level, value, atol):
    """``(residual, defect)`` of the record pass ``per`` at ``point`` (``shooting.orbit.periodicity``):
    ``defect`` the periodicity of the whole state (structure, sliders, stinger, current), every
    component relative to its size (the structure's orbit amplitudes, the shaker states' natural
    sizes of ``_scales``) plus ``atol``; ``residual`` the larger of it and the phase and level
    conditions relative to the amplitude, the stinger force and the level."""
    st = model.structure
    sc = _scales(model, per, point.omega, point.forces, value if level == "amplitude" else 0.0)
    scale = np.concatenate([structure_scales(st, per.x_cos[1:], per.x_sin[1:], point.omega),
                            sc[st.n_y:model.n_y]])
    dy, _ = defect(per.y0, per.y_end, scale, atol)
    R = _equations(model, per, point.forces, slice(0, 0), level, value)
    F1 = max(abs(per.sig_cos[1, 0]), 1e-12)
    cond = np.abs(R) / np.array([scale[st.drive_dof] + atol, F1, abs(value)])
    if not (np.isfinite(dy) and np.all(np.isfinite(cond))):
        return float("nan"), float("nan")
    return max(dy, float(cond.max())), dy


def solve_ec(model: ShakerModel, start: OrbitGuess, *, level: str, value: float, harmonics: int,
             options, newton_tol: float, max_iterations: int, stability_tol: float) -> ECResult:
    """Newton with a finite-difference Jacobian on the EC equations (module docstring).

    start.forces : ``[V_c, V_s]`` (V).  level, value : the level condition (m, N or V).
    options : ``ShootingOptions`` (its tableau; tolerances enter only an adaptive run and the
    periodicity tolerance). Convergence when every update is below ``newton_tol`` times its
    unknown's natural size and the record pass at the point is periodic in its whole state
    (``_verify``, ``shooting.orbit.periodicity``; else ``NOT_PERIODIC``).
    """
    if level not in LEVELS:
        raise InputError(f"level must be one of {', '.join(LEVELS)}, got {level!r}")
    point = start
    status, it, floq, step = Status.MAX_ITERATIONS, 0, None, float("nan")
    for it in range(1, max_iterations + 1):
        integ, step = _integrator(model, point.omega, options)
        v = np.asarray(point.forces, dtype=float)
        per = ec_period(model, point.y0, point.omega, v, harmonics=1, options=integ)
        if not per.stats.ok:
            status = Status.NOT_FINITE
            break
        E = model.free_to_full(per.modes0, per.modes_end)
        free = model.free_mask(per.modes0, per.modes_end)
        R0 = _equations(model, per, v, free, level, value)
        ref = value if level == "amplitude" else 0.0
        sc_y = _scales(model, per, point.omega, v, ref)
        sc = np.concatenate([E.T @ sc_y[:model.n_y] / np.maximum(E.sum(axis=0), 1), sc_y[model.n_y:]])
        nz = E.shape[1]
        J = np.empty((R0.size, nz + 3))
        for k in range(nz + 3):
            h = FD_STEP * sc[k]
            y0, om, vk = per.y0.copy(), point.omega, v.copy()
            if k < nz:
                y0 = y0 + h * E[:, k]
            elif k == nz:
                om = om + h
            else:
                vk[k - nz - 1] += h
            pk = ec_period(model, y0, om, vk, harmonics=1, options=integ)
            J[:, k] = (_equations(model, pk, vk, free, level, value) - R0) / h
        if not (np.all(np.isfinite(R0)) and np.all(np.isfinite(J))):
            status = Status.NOT_FINITE
            break
        mono = J[:nz, :nz] + np.eye(nz)
        try:
            dz = np.linalg.solve(J, -R0)
        except np.linalg.LinAlgError:
            status = Status.SINGULAR
            break
        if abs(dz[nz]) > 0.25 * point.omega:   # far from the orbit: cap the frequency change
            dz *= 0.25 * point.omega / abs(dz[nz])
        point = OrbitGuess(y0=per.y0 + E @ dz[:nz], omega=point.omega + dz[nz], forces=v + dz[nz + 1:])
        if not point.omega > 0.0:
            status = Status.NOT_FINITE
            break
        if np.max(np.abs(dz / sc)) <= newton_tol:
            status = Status.CONVERGED
            floq = multipliers(mono)
            break
    final, residual = None, float("nan")
    if point.omega > 0.0 and np.all(np.isfinite(point.vector())):
        integ, step = _integrator(model, point.omega, options)
        final = ec_period(model, point.y0, point.omega, point.forces, harmonics=harmonics,
                          options=integ)
        point = OrbitGuess(y0=final.y0, omega=point.omega, forces=np.asarray(point.forces))
        residual, dy = _verify(model, final, point, level, value, options.atol)
        if not final.stats.ok:
            status = Status.NOT_FINITE
        elif status is Status.CONVERGED and not dy <= tolerance(options.rtol, options.atol,
                                                                newton_tol):
            status = Status.NOT_PERIODIC
    stable = None if floq is None else is_stable(floq, stability_tol)
    return ECResult(point=point, status=status, residual=residual, iterations=it, period=final,
                    floquet=floq, stable=stable, step=step)
