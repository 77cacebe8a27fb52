"""The extended periodic motion concept (EPMC, Krack 2015) by shooting: periodic orbits of the
autonomous system

    M q'' + (C - xi M) q' + K q + f_nl(q) = 0,     zeta = xi / (2 omega),

independent of ``hb`` (its own integrator and element laws, ``shooting.plant._structure``). For a
fixed ``xi`` the kernels integrate this flow unchanged: the model with damping matrix
``C - xi M`` and a zero drive force (:func:`autonomous_model`).

Unknowns ``z = [y(0) (free components), omega, xi]``; equations

    y(2 pi) - y(0) = 0      (periodicity, free components; StructureModel.free_mask)
    X_{1,c} = 0             (phase: the drive DOF's fundamental is a pure sine)
    X_{1,s} = X             (amplitude: the drive DOF's fundamental sine amplitude)

with the Fourier coefficients integrated alongside the orbit (``shooting.orbit.period``). The phase
and amplitude conditions are hb's (:mod:`hb.epmc`), so the two solvers' records compare
coefficient by coefficient, and the amplitude is the drive-DOF ``X1`` of every phase-resonance
backbone (NLvib normalizes over all harmonics instead). The phase condition removes the time
shift of the autonomous orbit, the amplitude condition fixes the member of the family; ``xi``
is the unknown that makes the damped orbit periodic.

Newton's Jacobian: the monodromy matrix and ``d/domega`` from the variational equations, and
``d/dxi`` by a central finite difference of two extra passes without sensitivities (a bordered
Newton). The kernels take ``C`` as a fixed matrix of their parameter array, so an exact
``xi`` column would need a new sensitivity column in the shared numba kernels of every
scenario; the difference column costs two passes per iteration and, at ``FD_STEP``, is exact to
~1e-6 relative (the integrator's error over the step), which leaves Newton's convergence
essentially quadratic and does not move the converged point (the residual is exact).

Every converged orbit is verified periodic in its whole state on the record pass
(``shooting.orbit.periodicity``), as every shooting orbit.

Stability: the Floquet multipliers of the periodic orbit of the self-excited autonomous flow at
its converged ``xi`` (what NNM continuation codes report for the orbits of a conservative
NNM), not of the structure under a drive: the last Newton iterate's monodromy in free
coordinates (as the forced orbits'; the final update moves the point by less than
``newton_tol``), with the time shift's multiplier 1 deflated (``shooting.orbit.floquet.deflated``).
Its eigenvector, the flow direction ``f(y(0))``, is the omega column of the same pass: in
``tau = omega t`` the state is ``y(tau) = phi_{tau / omega}(y(0))``, so
``dy(2 pi)/domega = -(2 pi / omega^2) f(y(2 pi))``, the flow direction at the end of the orbit,
at its start to the periodicity defect. Unlike the smallest singular vector of ``Phi - I`` it
stays that direction where another multiplier is near 1 (a lightly damped mode, or the linear
limit, where ``Phi -> I``). On a conservative orbit (a SDOF with viscous damping: ``xi = c/m``)
the family's multiplier is then 1 to the integration error; a naive removal of the eigenvalue
nearest 1 leaves ``1 +- 7.6e-6`` on the Duffing at X1 = 1.2 m (the Jordan block split by
``sqrt`` of the error) and a false "unstable".
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from systems.errors import InputError
from systems.solution import PeriodicSolution, Status

from ..engine.integrator import IntegratorOptions
from ..plant.model import StructureModel, check_guess
from .floquet import deflated
from .period import prepared_map
from ..plant.distance import defect
from .periodicity import size_floor, structure_scales, tolerance

# relative step of the xi difference, of max(|xi|, XI_FLOOR omega)
FD_STEP = 1e-6
XI_FLOOR = 1e-3
# largest relative change of omega in one Newton step (as shooting.orbit.solve)
MAX_OMEGA_CHANGE = 0.25
_FORCE = (1,)       # the kernels' drive force: one harmonic at zero amplitude
_ZERO = np.zeros(1)


def autonomous_model(model: StructureModel, xi: float) -> StructureModel:
    """The kernels' model of the EPMC flow at ``xi`` (1/s): damping ``C - xi M``."""
    return replace(model, C=model.C - xi * model.M)


@dataclass(frozen=True, kw_only=True)
class EPMCPoint:
    """y0 (n_y,), omega (rad/s), xi (1/s)."""

    y0: np.ndarray
    omega: float
    xi: float


@dataclass(frozen=True, kw_only=True)
class EPMCResult:
    """Outcome of :func:`solve`: the point, status, the record pass's residual (relative to the
    orbit's sizes: the full-state periodicity defect or the phase / amplitude conditions),
    Newton iterations, the recorded coefficients (N + 1, n) (None when no record pass ran), the
    record pass's whole-state periodicity defect and the Floquet multipliers with the time
    shift's deflated (n_free - 1 of them, decreasing modulus; None unless CONVERGED)."""

    point: EPMCPoint
    status: Status
    residual: float
    iterations: int
    x_cos: np.ndarray | None
    x_sin: np.ndarray | None
    periodicity: float
    floquet: np.ndarray | None


class _Flow:
    """Period maps of the EPMC flow at any xi (a model per xi; maps prepared per model)."""

    def __init__(self, model: StructureModel, harmonics: int, integrator: IntegratorOptions):
        self.model, self.harmonics, self.integrator = model, harmonics, integrator
        self._models = {}

    def _at(self, xi: float) -> StructureModel:
        m = self._models.get(xi)
        if m is None:
            if len(self._models) > 8:   # Newton visits a handful of xi at a time
                self._models.clear()
            m = self._models[xi] = autonomous_model(self.model, xi)
        return m

    def run(self, y0, omega, xi, *, sensitivities: bool, harmonics: int = 1):
        pm = prepared_map(self._at(xi), _FORCE, harmonics=harmonics, sensitivities=sensitivities,
                          options=self.integrator)
        out = pm.run(y0, omega, _ZERO)
        return out, pm.ok


def _free(model, modes0, modes_end):
    if model.n_sliders == 0:
        return slice(None), None
    return model.free_mask(modes0, modes_end), model.free_to_full(modes0, modes_end)


def solve(model: StructureModel, amplitude: float, start: EPMCPoint, *, integrator: IntegratorOptions,
          newton_tol: float, max_iterations: int, harmonics: int) -> EPMCResult:
    """Newton on the EPMC equations (module docstring) from ``start`` at the drive-DOF
    fundamental amplitude ``amplitude`` (m). Converged when an update has
    ``|dz_i| <= newton_tol (1 + |z_i|)``; then the record pass (``harmonics`` coefficients)
    checks the whole state's periodicity (else NOT_PERIODIC)."""
    flow = _Flow(model, harmonics, integrator)
    n, ny, d = model.n_dof, model.n_y, model.drive_dof
    n_par = ny + 2                                   # [y(0), omega, F_1]
    sens = slice(n + d * n_par, n + d * n_par + ny + 1)   # d X_d / d[y(0), omega]
    y0, omega, xi = np.array(start.y0, dtype=float), float(start.omega), float(start.xi)
    status = Status.MAX_ITERATIONS
    it = 0
    for it in range(1, max_iterations + 1):
        (y0, modes0, modes, u, c), ok = flow.run(y0, omega, xi, sensitivities=True)
        if not ok:
            status = Status.NOT_FINITE
            break
        free, E = _free(model, modes0, modes)
        R = np.concatenate([u[:ny][free] - y0[free], [c[1, d], c[2, d] - amplitude]])
        S = u[ny:].reshape(ny, n_par)
        Jy = np.concatenate([S[free, :ny + 1], c[[1, 2], sens]])
        # the monodromy (free coordinates) and the flow direction dy(2pi)/domega of this
        # iterate: at the converged one, the Floquet multipliers (module docstring)
        mono, flow_dir = (S[free, :ny] if E is None else S[free, :ny] @ E), S[free, ny]
        if E is None:
            Jz = Jy[:, :ny] - np.eye(Jy.shape[0], ny)
        else:
            Jz = Jy[:, :ny] @ E
            Jz[:int(free.sum())] -= E[free]
        h = FD_STEP * max(abs(xi), XI_FLOOR * omega)
        cols = []
        for sign in (1.0, -1.0):
            (_, _, _, up, cp), okp = flow.run(y0, omega, xi + sign * h, sensitivities=False)
            if not okp:
                break
            cols.append(np.concatenate([up[:ny][free], [cp[1, d], cp[2, d]]]))
        if len(cols) < 2:
            status = Status.NOT_FINITE
            break
        J = np.column_stack([Jz, Jy[:, ny], (cols[0] - cols[1]) / (2.0 * h)])
        if not (np.isfinite(R).all() and np.isfinite(J).all()):
            status = Status.NOT_FINITE
            break
        try:
            dz = np.linalg.solve(J, -R)
        except np.linalg.LinAlgError:
            status = Status.SINGULAR
            break
        zf = np.concatenate([y0[free], [omega, xi]])
        size = float(np.max(np.abs(dz) / (1.0 + np.abs(zf))))
        cap = min(1.0, MAX_OMEGA_CHANGE * omega / max(abs(dz[-2]), 1e-300))
        y0 = y0 + cap * (dz[:-2] if E is None else E @ dz[:-2])
        omega, xi = omega + cap * dz[-2], xi + cap * dz[-1]
        if not (omega > 0.0 and math.isfinite(xi)):
            status = Status.NOT_FINITE
            break
        if size <= newton_tol:
            status = Status.CONVERGED
            break
    floquet = None
    if status is Status.CONVERGED:
        try:
            floquet = deflated(mono, flow_dir)
        except np.linalg.LinAlgError:
            status = Status.NOT_FINITE
    return _record_pass(flow, model, amplitude, EPMCPoint(y0=y0, omega=omega, xi=xi), status, it,
                        integrator, newton_tol, floquet)


def _record_pass(flow, model, amplitude, point, status, iterations, integrator, newton_tol,
                 floquet) -> EPMCResult:
    """The record pass at ``point``: coefficients, residual and the whole-state periodicity;
    ``floquet`` is kept where the point stays CONVERGED."""
    n, d, N = model.n_dof, model.drive_dof, flow.harmonics
    if not (point.omega > 0.0 and np.isfinite(point.y0).all() and math.isfinite(point.xi)):
        return EPMCResult(point=point, status=status, residual=math.nan, iterations=iterations,
                          x_cos=None, x_sin=None, periodicity=math.nan, floquet=None)
    (y0, _, _, u, c), ok = flow.run(point.y0, point.omega, point.xi, sensitivities=False, harmonics=N)
    x_cos = c[:N + 1, :n].copy()
    x_sin = np.concatenate([np.zeros((1, n)), c[N + 1:, :n]])
    floor = size_floor(integrator.atol, newton_tol)
    scale = structure_scales(model, x_cos[1:], x_sin[1:], point.omega)
    dy, _ = defect(y0, u[:model.n_y], scale, floor)
    cond = max(abs(x_cos[1, d]), abs(x_sin[1, d] - amplitude)) / (scale[d] + floor)
    residual = max(dy, cond) if math.isfinite(dy) and math.isfinite(cond) else math.nan
    if not ok:
        status = Status.NOT_FINITE
    elif status is Status.CONVERGED and not dy <= tolerance(integrator.rtol, integrator.atol, newton_tol):
        status = Status.NOT_PERIODIC
    return EPMCResult(point=replace(point, y0=y0), status=status, residual=residual,
                      iterations=iterations, x_cos=x_cos, x_sin=x_sin, periodicity=dy,
                      floquet=floquet if status is Status.CONVERGED else None)


def linear_start(system, model: StructureModel, amplitude: float, mode: int = 0) -> EPMCPoint:
    """The linear mode ``mode`` at ``x = X sin(tau)`` on the drive DOF, with its modal
    ``xi = phi^T C phi`` (mass-normalized ``phi``: ``2 zeta omega``)."""
    modes = system.linear_modes()
    phi = modes.phi[:, mode]
    if abs(phi[model.drive_dof]) < 1e-12 * np.abs(phi).max():
        raise InputError(f"mode {mode} has a node at the drive DOF {model.drive_dof}: its amplitude "
                         f"cannot normalize the EPMC there")
    omega = float(modes.omega[mode])
    psi = amplitude * phi / phi[model.drive_dof]
    y0 = np.concatenate([np.zeros(model.n_dof), omega * psi, np.zeros(model.n_sliders)])
    return EPMCPoint(y0=y0, omega=omega, xi=float(phi @ system.C @ phi))


def start_from(sol: PeriodicSolution, model: StructureModel) -> EPMCPoint:
    """An EPMC start from any record: its orbit, and its ``xi`` (an EPMC record's
    ``settings["xi"]``, else that of its fundamental drive-point power). A shooting EPMC record
    of an unreduced model starts from its own initial state (``settings["initial_state"]``):
    the state rebuilt from 15 harmonics is ~1e-3 off on a Jenkins orbit, and a self-excited orbit
    that amplifies a perturbation 2e3 times a period (X1 = 0.05 m) leaves Newton nowhere near it
    (iteration limit, at 617 m)."""
    check_guess(sol, model)
    y0 = sol.settings.get("initial_state") if sol.solver == "shooting" and sol.scenario == "epmc" else None
    if y0 is not None and "reduction" not in sol.settings and len(y0) == model.n_y:
        return EPMCPoint(y0=np.array(y0, dtype=float), omega=sol.omega, xi=float(sol.settings["xi"]))
    xi = sol.settings.get("xi") if sol.scenario == "epmc" else None
    if xi is None:
        d = sol.drive_dof
        v1 = sol.omega * np.hypot(sol.x_cos[1], sol.x_sin[1])
        power = 0.5 * sol.omega * (sol.f_cos[1, d] * sol.x_sin[1, d] - sol.f_sin[1, d] * sol.x_cos[1, d])
        xi = 2.0 * power / max(v1 @ model.M @ v1, 1e-300)
    return EPMCPoint(y0=model.state_from_harmonics(sol.omega, sol.x_cos, sol.x_sin), omega=sol.omega,
                     xi=float(xi))


def march(solve_at, start: EPMCPoint, x0: float, x1: float, *, step: float, min_step: float,
          max_step: float, max_points: int, progress=None):
    """Natural-parameter continuation in ``ln X`` from ``x0`` to ``x1`` with a secant predictor:
    ``solve_at(X, start) -> EPMCResult``; a failed step is retried at half the length, an easy
    one (<= 4 iterations) doubles it, up to ``max_step``. Returns ``(results, status,
    message)``; every result is CONVERGED, the first at ``x0``."""
    first = solve_at(x0, start)
    if first.status is not Status.CONVERGED:
        return [first], first.status, f"no converged start point at X = {x0:.6g} m: {first.status.value}"
    out, lns = [first], [math.log(x0)]
    l1, h = math.log(x1), step
    sign = 1.0 if x1 > x0 else -1.0
    while True:
        if len(out) >= max_points:
            return out, Status.MAX_POINTS, f"{len(out)} points"
        ln = lns[-1] + sign * min(h, abs(l1 - lns[-1]))
        guess = out[-1].point
        if len(out) > 1:   # secant in ln X through the last two points
            a, s = out[-2].point, (ln - lns[-1]) / (lns[-1] - lns[-2])
            guess = EPMCPoint(y0=guess.y0 + s * (guess.y0 - a.y0), omega=guess.omega + s * (guess.omega - a.omega),
                              xi=guess.xi + s * (guess.xi - a.xi))
        res = solve_at(math.exp(ln), guess)
        if res.status is not Status.CONVERGED:
            h *= 0.5
            if h < min_step:
                return out, Status.STEP_TOO_SMALL, f"after {len(out)} points: {res.status.value}"
            continue
        out.append(res)
        lns.append(ln)
        if progress is not None:
            progress(f"point {len(out)}: X1 = {math.exp(ln):.6g} m, {res.iterations} iterations")
        if abs(ln - l1) <= 1e-12:
            return out, Status.TARGET_REACHED, f"amplitude reached {x1:g} m"
        if res.iterations <= 4:
            h = min(2.0 * h, max_step)
