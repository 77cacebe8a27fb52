"""The solver API of ``docs/dev/solver-api.md`` for the time-domain shooting solver.

``solve_point`` returns one phase-resonant orbit (``shooting.orbit.solve``) as a
``systems.PeriodicSolution``; ``continuation`` returns a backbone as a ``systems.Branch``
(``shooting.continuation``). Record convention: ``f(t) = sum_h F_h cos(h omega t)`` at the drive
DOF, ``x_cos[h, d] = 0`` for ``h`` in the resonant set, ``x_sin[1, d] = X > 0``; coefficients as
in ``systems.fourier`` (``cos[0]`` the plain mean), integrated alongside the orbit. Scenario
``"ec"`` (the shaker in the loop, paper Section 6) is solved by ``shooting.orbit.ec_api``.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from functools import cached_property, lru_cache

import numpy as np
from scipy.linalg import eigh

from systems.errors import InputError, check_int, check_nonnegative, check_positive
from systems.limits import check_harmonics, check_level
from systems.reduction import Reduction, craig_bampton
from systems.scenarios import amplitude_range, check_scenario, onset, resonant_set
from systems.shaker import ShakerParams
from systems.accuracy import continuation_points, not_asked, not_estimated, relative_change
from systems.solution import Branch, PeriodicSolution, Status

from .marching import ArcStep, arc
from .ec_api import continuation_ec, solve_point_ec
from .epmc_api import check_inputs as check_epmc_inputs, continuation_epmc, solve_point_epmc
from .floquet import is_stable, multipliers
from ..engine.integrator import IntegratorOptions
from ..plant.model import StructureModel, check_guess, model_of
from .solve import NewtonResult, OrbitGuess, phase_resonance


# Largest residual of an accepted continuation point (relative to the orbit's sizes,
# shooting.orbit.solve._Equations.verify), in units of the integrator tolerance: converged orbits sit
# at ~1e1 of it, an orbit on a kink at ~1e9. Never below newton_tol: a point whose last (chord)
# update was newton_tol has a residual of that order.
RESIDUAL_FACTOR = 1e3
# The error estimate of a converged orbit (solve_point): solved again at this many times tighter
# integrator tolerances, not below the integrator's floor (shooting.engine.integrator)
TIGHTENING = 100.0
RTOL_FLOOR = 1e-15
# Force floor of the continuation's step metric, as a fraction of the stiffness force at the
# start amplitude: force changes below it count as absolute, not relative (shooting.orbit.marching.arc)
FORCE_FLOOR = 1e-2
# A start this many onsets (systems.scenarios.onset) up is taken from the large-amplitude limit
# when the small-amplitude one fails (the top of the Jenkins range is 126 onsets up)
LARGE_ONSETS = 20.0


@dataclass(frozen=True, kw_only=True)
class ShootingOptions:
    """rtol, atol, tableau : integrator tolerances and method (``IntegratorOptions``).
    newton_tol : Newton stops when every update ``|dz_i| <= newton_tol (1 + |z_i|)``.
    max_iterations : Newton iteration cap.  stability_tol : an orbit is stable when every
    Floquet multiplier has ``|mu| <= 1 + stability_tol``.  step, min_step, max_step : amplitude
    steps of the EC continuation as fractions of the amplitude range.  arc_step, arc_min_step,
    arc_max_step : steps of the baseline / MPPR continuation in ``(ln X, ln omega, ln(F_1 + floor))``
    (``shooting.orbit.marching.arc``).  max_turn : largest turn of its secant per step (rad).
    max_points : branch cap.
    reduce : integrate a Craig-Bampton model of the structure (``systems.reduction``: the
    interface DOFs plus fixed-interface modes) instead of every DOF (baseline and MPPR); None:
    when at least ``REDUCE_MIN`` DOFs would go.  modes : fixed-interface modes kept; None: every
    one below ``band`` times the highest harmonic of the linear first mode, ``band N omega_1``.
    """

    rtol: float = 1e-12
    atol: float = 1e-12
    tableau: str = "DOP853"
    newton_tol: float = 1e-10
    max_iterations: int = 25
    stability_tol: float = 1e-6
    step: float = 0.02
    min_step: float = 1e-5
    max_step: float = 0.05
    arc_step: float = 0.02
    arc_min_step: float = 1e-6
    arc_max_step: float = 0.1
    max_turn: float = 0.3
    max_points: int = 2000
    reduce: bool | None = None
    modes: int | None = None
    band: float = 6.0

    def __post_init__(self):
        self.integrator  # validates rtol, atol, tableau
        check_positive("newton_tol", self.newton_tol)
        check_int("max_iterations", self.max_iterations, 1)
        check_nonnegative("stability_tol", self.stability_tol)
        for name in ("step", "min_step", "max_step"):
            v = check_positive(name, getattr(self, name))
            if v > 1.0:
                raise InputError(f"{name} must be a fraction of the amplitude range in (0, 1], got {v!r}")
        if self.min_step > self.step:
            raise InputError(f"min_step must not exceed step, got {self.min_step!r} > {self.step!r}")
        for name in ("arc_step", "arc_min_step", "arc_max_step"):
            check_positive(name, getattr(self, name))
        if not self.arc_min_step <= self.arc_step <= self.arc_max_step:
            raise InputError(f"arc_step must be in [arc_min_step, arc_max_step] = [{self.arc_min_step!r}, "
                             f"{self.arc_max_step!r}], got {self.arc_step!r}")
        if not 0.0 < self.max_turn < np.pi / 2:
            raise InputError(f"max_turn must be in (0, pi/2) rad, got {self.max_turn!r}")
        check_int("max_points", self.max_points, 2)
        if self.modes is not None:
            check_int("modes", self.modes, 0)
        check_positive("band", self.band)

    @cached_property
    def integrator(self) -> IntegratorOptions:
        return IntegratorOptions(rtol=self.rtol, atol=self.atol, tableau=self.tableau)


_DEFAULT_OPTIONS = ShootingOptions()
# Reduce by default when at least this many DOFs leave the integrated model (ShootingOptions.reduce)
REDUCE_MIN = 4


def _check_common(system, scenario, harmonics, resonant, shaker, voltage, options):
    scenario = check_scenario(scenario)
    if scenario != "ec" and (voltage is not None or shaker is not None):
        raise InputError(f"voltage and shaker apply only to scenario 'ec'; got scenario={scenario!r}, "
                         f"voltage={voltage!r}, shaker={shaker!r}")
    if scenario == "ec" and shaker is not None and not isinstance(shaker, ShakerParams):
        raise InputError(f"shaker must be a systems.ShakerParams, got {type(shaker).__name__}")
    if scenario == "ec" and resonant is not None and tuple(resonant) != (1,):
        raise InputError(f"scenario 'ec' holds the fundamental only in phase resonance; resonant "
                         f"must be None or (1,), got {resonant!r}")
    harmonics = check_harmonics("harmonics", harmonics)
    if scenario == "epmc":  # autonomous: no force, no resonant set (shooting.orbit.epmc_api)
        check_epmc_inputs(resonant, shaker, voltage)
        resonant = ()
    else:
        if resonant is None:
            resonant = resonant_set(system, scenario, harmonics)
        resonant = tuple(sorted({check_int("resonant harmonic", h, 1, harmonics) for h in resonant}))
        if resonant[0] != 1:
            raise InputError(f"resonant must contain the fundamental 1, got {resonant}")
    if options is None:
        options = _DEFAULT_OPTIONS
    if not isinstance(options, ShootingOptions):
        raise InputError(f"options must be a ShootingOptions, got {type(options).__name__}")
    return scenario, harmonics, resonant, options


def _linear_guess(system, model: StructureModel, resonant, *, amplitude=None, force=None, stiffness=None):
    """Forced response of a linear system at its first natural frequency: by default the
    small-amplitude one (``K_0``); ``stiffness`` another (``K_inf``, the large-amplitude limit).
    Each slider starts where the motion's play operator leaves it (stuck at rest below slip)."""
    K = system.small_amplitude_stiffness() if stiffness is None else stiffness
    lam, phi = eigh(K, system.M)
    omega = float(np.sqrt(max(lam[0], 0.0)))
    d = model.drive_dof
    A = K - omega**2 * system.M + 1j * omega * system.C
    if np.linalg.cond(A) < 1e12:
        H = np.linalg.solve(A, np.eye(model.n_dof)[d].astype(complex))
        F = force if force is not None else amplitude / abs(H[d])
        X = F * H
    else:
        # Undamped at resonance (C = 0 on the first mode): H is infinite, its limit shape is the
        # mode in quadrature (-i phi, as H_d = -i / (omega c) of a damped SDOF) and F -> 0.
        F = 0.0 if force is None else force
        X = -1j * (amplitude if amplitude is not None else 1.0) * phi[:, 0] / phi[d, 0]
    x_cos, x_sin = np.zeros((2, model.n_dof)), np.zeros((2, model.n_dof))
    x_cos[1], x_sin[1] = X.real, -X.imag
    forces = np.zeros(len(resonant))
    forces[0] = F
    return OrbitGuess(y0=model.state_from_harmonics(omega, x_cos, x_sin), omega=omega, forces=forces)


def _far_above_onset(system, amplitude: float) -> bool:
    """``amplitude`` lies ``LARGE_ONSETS`` times above the elements' onset
    (``systems.scenarios.onset``), where the large-amplitude limit is the better start. Below,
    a start from it lands on whichever sheet of a winding curve is nearest (the Jenkins orbit at
    X1 = 0.02 m, 5 onsets up, with omega 1.2 instead of the stuck-side 2.63 rad/s)."""
    x = onset(system)
    return x is not None and amplitude >= LARGE_ONSETS * x


def _large_amplitude_guess(system, model: StructureModel, resonant, amplitude):
    """:func:`_linear_guess` of the large-amplitude limit ``K_inf`` (sliders slipping), or None
    where an element's force grows without bound. From the small-amplitude guess Newton does not
    reach the large-slip orbits of a Jenkins oscillator (omega 7.1 rad/s stuck, 1.0 slipping)."""
    K = system.large_amplitude_stiffness()
    return None if K is None else _linear_guess(system, model, resonant, amplitude=amplitude, stiffness=K)


def _guess_from_solution(sol: PeriodicSolution, model: StructureModel, resonant):
    check_guess(sol, model)
    d = model.drive_dof
    forces = np.array([sol.f_cos[h, d] if h <= sol.harmonics else 0.0 for h in resonant])
    return OrbitGuess(y0=model.state_from_harmonics(sol.omega, sol.x_cos, sol.x_sin),
                      omega=sol.omega, forces=forces)


def _reduction(system, harmonics: int, options: ShootingOptions) -> Reduction | None:
    """The Craig-Bampton model to integrate (``ShootingOptions.reduce``), or None."""
    removable = system.n_dof - system.interface_dofs.size
    if not removable or options.reduce is False or (options.reduce is None and removable < REDUCE_MIN):
        return None
    if options.modes is not None:
        return craig_bampton(system, modes=min(options.modes, removable))
    omega_1 = float(system.linear_modes().omega[0])
    return craig_bampton(system, cutoff=options.band * harmonics * omega_1)


def _project(red: Reduction, sol: PeriodicSolution) -> PeriodicSolution:
    """A record of the full system as a guess for the reduced one."""
    if not isinstance(sol, PeriodicSolution):
        raise InputError(f"guess must be a PeriodicSolution, got {type(sol).__name__}")
    if sol.n_dof != red.full.n_dof:
        raise InputError(f"guess has {sol.n_dof} DOFs, the system has {red.full.n_dof}")
    s, d = red.system, red.system.drive_dof
    f_cos = np.zeros((sol.x_cos.shape[0], s.n_dof))
    f_sin = np.zeros_like(f_cos)
    f_cos[:, d], f_sin[:, d] = sol.f_cos[:, red.full.drive_dof], sol.f_sin[:, red.full.drive_dof]
    return replace(sol, x_cos=red.project(sol.x_cos), x_sin=red.project(sol.x_sin), f_cos=f_cos,
                   f_sin=f_sin, drive_dof=d, response_dof=s.response_dof)


def _expand(red: Reduction, sol: PeriodicSolution, options: ShootingOptions) -> PeriodicSolution:
    """A record of the reduced model as one of the full system (``x = T u``)."""
    full, d = red.full, red.system.drive_dof
    f_cos = np.zeros((sol.x_cos.shape[0], full.n_dof))
    f_sin = np.zeros_like(f_cos)
    f_cos[:, full.drive_dof], f_sin[:, full.drive_dof] = sol.f_cos[:, d], sol.f_sin[:, d]
    settings = dict(sol.settings, reduce=options.reduce, reduction=red.settings())
    return replace(sol, system=full.name, x_cos=red.expand(sol.x_cos), x_sin=red.expand(sol.x_sin),
                   f_cos=f_cos, f_sin=f_sin, drive_dof=full.drive_dof, response_dof=full.response_dof,
                   settings=settings)


def _newton(model, resonant, guess, options, harmonics, *, amplitude=None,
            fixed_omega=False) -> NewtonResult:
    return phase_resonance(model, resonant, guess, amplitude=amplitude,
                           integrator=options.integrator, newton_tol=options.newton_tol,
                           max_iterations=options.max_iterations, harmonics=harmonics,
                           fixed_omega=fixed_omega)


@lru_cache(maxsize=64)
def _settings_of(options: ShootingOptions) -> dict:
    """``asdict(options)``, once per options object (it deep-copies every field: ~0.1 ms).
    Callers copy it."""
    return asdict(options)


def _record(system, scenario, resonant, harmonics, options, res: NewtonResult, message: str = "") -> PeriodicSolution:
    """The solution record of ``res``; ``message`` (why a solve failed, beyond its status) goes
    into ``settings["message"]``."""
    n, d = system.n_dof, system.drive_dof
    per = res.period
    x_cos = per.x_cos[:harmonics + 1] if per is not None else np.full((harmonics + 1, n), np.nan)
    x_sin = per.x_sin[:harmonics + 1] if per is not None else np.full((harmonics + 1, n), np.nan)
    f_cos = np.zeros((harmonics + 1, n))
    f_cos[list(resonant), d] = res.point.forces
    mu = stable = None
    if res.status is Status.CONVERGED and res.reduced_monodromy is not None:
        mu = multipliers(res.reduced_monodromy)
        stable = is_stable(mu, options.stability_tol)
    st = per.stats if per is not None else None
    settings = dict(_settings_of(options), harmonics=harmonics, resonant=list(resonant),
                    newton_iterations=res.iterations,
                    steps=st.steps if st else 0, rejected_steps=st.rejected if st else 0,
                    events=st.events if st else 0, rhs_evaluations=st.fev if st else 0)
    if message:
        settings["message"] = message
    return PeriodicSolution(system=system.name, solver="shooting", scenario=scenario,
                            omega=res.point.omega, x_cos=x_cos, x_sin=x_sin, f_cos=f_cos,
                            f_sin=np.zeros_like(f_cos), drive_dof=d,
                            response_dof=system.response_dof, status=res.status,
                            residual=res.residual, settings=settings, stable=stable, floquet=mu)


def _march_to(system, model, resonant, options, harmonics, x_lo, x_hi, *, stop_force=None,
              progress=None, max_points=None, start=None, ceiling=None):
    lo = amplitude_range(system)[0]
    if start is None:
        start = _linear_guess(system, model, resonant, amplitude=x_lo)
    first = _newton(model, resonant, start, options, harmonics, amplitude=x_lo)
    large = (None if first.status is Status.CONVERGED or not _far_above_onset(system, x_lo)
             else _large_amplitude_guess(system, model, resonant, x_lo))
    if large is not None:
        first = _newton(model, resonant, large, options, harmonics, amplitude=x_lo)
    if first.status is not Status.CONVERGED and x_lo > lo:
        # a start far from the linear regime is reached by continuation from the low end
        pre, _ = _march_to(system, model, resonant, options, harmonics, lo, x_lo)
        if pre is not None and pre.stop is Status.TARGET_REACHED:
            first = pre.results[-1]
    if first.status is not Status.CONVERGED:
        return None, first

    def solve(kind, value, g):
        if kind == "amplitude":
            return _newton(model, resonant, g, options, harmonics, amplitude=value)
        return _newton(model, resonant, g, options, harmonics, fixed_omega=kind == "omega")

    k_ref = float(np.abs(system.small_amplitude_stiffness()).max())
    control = ArcStep(step=options.arc_step, min_step=options.arc_min_step,
                      max_step=options.arc_max_step, max_turn=options.max_turn,
                      residual_tol=max(RESIDUAL_FACTOR * max(options.rtol, options.atol),
                                       options.newton_tol))
    out = arc(solve, lambda r: r.period.x_sin[1, model.drive_dof], first, x_lo, x_hi,
              control=control, force_floor=FORCE_FLOOR * k_ref * x_lo,
              max_points=max_points or options.max_points, progress=progress,
              stop_when=None if stop_force is None else (lambda r: r.point.forces[0] >= stop_force),
              ceiling=ceiling)
    return out, first


def solve_point(system, *, amplitude=None, force=None, voltage=None, scenario="baseline",
                harmonics=15, resonant=None, shaker=None, guess=None, options=None,
                estimate: bool = True) -> PeriodicSolution:
    """One phase-resonant orbit at the fundamental drive amplitude ``amplitude`` (m) or the
    fundamental force amplitude ``force`` (N); see ``docs/dev/solver-api.md``.

    Without ``guess``, the orbit is reached by continuation in amplitude from the low end of
    ``systems.scenarios.amplitude_range`` (a linear guess there).

    A converged record carries ``error_estimate`` (:mod:`systems.accuracy`): the relative change
    of omega and zeta when the orbit is solved again, from itself, at ``TIGHTENING`` times
    tighter integrator tolerances (``rtol``, ``atol``; the ``newton_tol`` stays) and, on a
    Craig-Bampton model (``reduce``), twice its fixed-interface modes (beam_cubic, F1 = 0.5 N:
    5 modes are 1.4e-5 off hb in omega, 10 modes 5.9e-7); None, with
    ``settings["error_estimate_method"]`` saying why, when that solve fails or the tolerances
    are already at the integrator's floor. ``estimate=False`` skips that solve (the record
    carries None).

    Raises
    ------
    InputError
        Not exactly one of amplitude / force (/ voltage for ``"ec"``), a non-positive level,
        a voltage or shaker outside the EC scenario, bad harmonics / resonant set / options /
        guess.
    """
    kw = dict(amplitude=amplitude, force=force, voltage=voltage, scenario=scenario, harmonics=harmonics,
              resonant=resonant, shaker=shaker)
    sol = _solve_point(system, **kw, guess=guess, options=options)
    if not estimate:
        return not_asked(sol)
    if not sol.converged:
        return sol
    o = _DEFAULT_OPTIONS if options is None else options
    rtol, atol = max(o.rtol / TIGHTENING, RTOL_FLOOR), max(o.atol / TIGHTENING, RTOL_FLOOR)
    if (rtol, atol) == (o.rtol, o.atol):
        return not_estimated(sol, f"rtol and atol are at the integrator's floor {RTOL_FLOOR:g}")
    finer, model = replace(o, rtol=rtol, atol=atol), ""
    red = sol.settings.get("reduction")
    if red:   # the Craig-Bampton model's error too: twice its fixed-interface modes
        finer = replace(finer, modes=max(1, 2 * red["modes"]))
        model = f" and {finer.modes} fixed-interface modes (not {red['modes']})"
    ref = _solve_point(system, **kw, guess=sol, options=finer)
    if not ref.converged:
        return not_estimated(sol, f"the solve at rtol = {rtol:g}, atol = {atol:g}{model} did not converge "
                                   f"({ref.status.value})")
    how = f"shooting at rtol = {rtol:g}, atol = {atol:g}{model}, from this orbit: relative change"
    return replace(sol, error_estimate=relative_change(sol, ref, system.M),
                   settings={**sol.settings, "error_estimate_method": how})


def _solve_point(system, *, amplitude, force, voltage, scenario, harmonics, resonant, shaker, guess,
                 options) -> PeriodicSolution:
    """:func:`solve_point` without the error estimate."""
    scenario, harmonics, resonant, options = _check_common(system, scenario, harmonics, resonant,
                                                           shaker, voltage, options)
    if scenario == "ec":
        if sum(v is not None for v in (amplitude, force, voltage)) != 1:
            raise InputError("give exactly one of amplitude, force or voltage, got "
                             f"amplitude={amplitude!r}, force={force!r}, voltage={voltage!r}")
        return solve_point_ec(system, amplitude=amplitude, force=force, voltage=voltage,
                              harmonics=harmonics, shaker=shaker, guess=guess, options=options)
    if scenario == "epmc":
        check_epmc_inputs(None, None, None, force)
    elif (amplitude is None) == (force is None):
        raise InputError(f"give exactly one of amplitude or force, got amplitude={amplitude!r}, "
                         f"force={force!r}")
    red = _reduction(system, harmonics, options)
    if red is not None:     # the same Craig-Bampton model for forced orbits and the EPMC
        sol = _solve_point(red.system, amplitude=amplitude, force=force, voltage=None, scenario=scenario,
                           harmonics=harmonics, resonant=resonant or None, shaker=None,
                           guess=None if guess is None else _project(red, guess),
                           options=replace(options, reduce=False))
        return _expand(red, sol, options)
    if scenario == "epmc":
        return solve_point_epmc(system, amplitude=check_level("amplitude", amplitude), harmonics=harmonics,
                                guess=guess, options=options, settings=dict(_settings_of(options)))
    model = model_of(system)
    if amplitude is not None:
        amplitude = check_level("amplitude", amplitude)
    else:
        force = check_level("force", force)
    if guess is not None:
        g = _guess_from_solution(guess, model, resonant)
        if force is not None:
            g = OrbitGuess(y0=g.y0, omega=g.omega, forces=np.concatenate(([force], g.forces[1:])))
        res = _newton(model, resonant, g, options, harmonics, amplitude=amplitude)
        return _record(system, scenario, resonant, harmonics, options, res)
    x_lo = amplitude_range(system)[0]
    if amplitude is not None:
        if amplitude <= x_lo:
            res = _newton(model, resonant,
                          _linear_guess(system, model, resonant, amplitude=amplitude),
                          options, harmonics, amplitude=amplitude)
            return _record(system, scenario, resonant, harmonics, options, res)
        out, first = _march_to(system, model, resonant, options, harmonics, x_lo, amplitude)
        res = first if out is None else out.results[-1]
        why = "" if out is not None else f"no converged start orbit at X1 = {x_lo:.6g} m"
        if out is not None and out.stop is not Status.TARGET_REACHED:
            res = replace(res, status=out.stop)
            why = f"the continuation from X1 = {x_lo:.6g} m toward {amplitude:.6g} m stopped: {out.message}"
        return _record(system, scenario, resonant, harmonics, options, res, message=why)
    lin = _linear_guess(system, model, resonant, force=force)
    res = _newton(model, resonant, lin, options, harmonics)
    if res.status is Status.CONVERGED:
        return _record(system, scenario, resonant, harmonics, options, res)
    # far from linear: continue in amplitude until F_1 passes the target, then correct in F_1
    out, first = _march_to(system, model, resonant, options, harmonics, x_lo,
                           10.0 * amplitude_range(system)[1], stop_force=force)
    if out is None or out.results[-1].point.forces[0] < force:
        last = first if out is None else out.results[-1]
        failed = replace(last, status=Status.BOUNDARY if out else first.status,
                         residual=float("nan"), period=None, reduced_monodromy=None)
        why = (f"no converged start orbit at X1 = {x_lo:.6g} m" if out is None else
               f"the continuation in amplitude ended below F1 = {force:.6g} N "
               f"(largest F1 {max(r.point.forces[0] for r in out.results):.6g} N): {out.message}")
        return _record(system, scenario, resonant, harmonics, options, failed, message=why)
    a, b = out.results[-2].point, out.results[-1].point
    s = (force - a.forces[0]) / (b.forces[0] - a.forces[0])
    z = a.vector() + s * (b.vector() - a.vector()) if a.vector().size == b.vector().size else b.vector()
    g = OrbitGuess.from_vector(z, model.n_y)
    g = OrbitGuess(y0=g.y0, omega=g.omega, forces=np.concatenate(([force], g.forces[1:])))
    res = _newton(model, resonant, g, options, harmonics)
    return _record(system, scenario, resonant, harmonics, options, res)


@continuation_points
def continuation(system, *, scenario="baseline", harmonics=15, resonant=None, shaker=None,
                 start_amplitude=None, stop_amplitude=None, max_points=None, options=None,
                 progress=None, guess=None, ceiling=None) -> Branch:
    """Backbone of phase-resonant orbits from ``start_amplitude`` to ``stop_amplitude`` (m;
    defaults: ``systems.scenarios.amplitude_range``); see ``docs/dev/solver-api.md``. A branch
    followed downward stops (``BOUNDARY``) above ``ceiling`` (m; default
    ``shooting.orbit.marching.RISE_LIMIT`` times its start; baseline and MPPR).

    Baseline and MPPR curves are followed past folds in the amplitude
    (``shooting.orbit.marching.arc``). ``guess`` (a ``PeriodicSolution`` of either solver, optional)
    starts the curve from the orbit it converges to at ``start_amplitude``: a branch that
    continuation from small amplitude does not reach (Jenkins at large slip).

    Raises
    ------
    InputError
        Bad amplitudes, a shaker outside the EC scenario, bad harmonics / resonant set / options.
    """
    scenario, harmonics, resonant, options = _check_common(system, scenario, harmonics, resonant,
                                                           shaker, None, options)
    lo, hi = amplitude_range(system)
    x0 = check_positive("start_amplitude", lo if start_amplitude is None else start_amplitude)
    x1 = check_positive("stop_amplitude", hi if stop_amplitude is None else stop_amplitude)
    if max_points is not None:
        max_points = check_int("max_points", max_points, 2)
    if progress is not None and not callable(progress):
        raise InputError(f"progress must be callable, got {progress!r}")
    if scenario == "ec":
        if guess is not None:
            raise InputError("guess applies to scenarios 'baseline' and 'mppr', not 'ec'")
        return continuation_ec(system, harmonics=harmonics, shaker=shaker, x0=x0, x1=x1,
                               options=options, progress=progress, max_points=max_points)
    red = _reduction(system, harmonics, options)
    if red is not None:     # the same Craig-Bampton model for forced orbits and the EPMC
        br = continuation(red.system, scenario=scenario, harmonics=harmonics, resonant=resonant or None,
                          start_amplitude=x0, stop_amplitude=x1, max_points=max_points,
                          options=replace(options, reduce=False), progress=progress,
                          guess=None if guess is None else _project(red, guess), ceiling=ceiling)
        return Branch(solutions=tuple(_expand(red, s, options) for s in br.solutions),
                      stop=br.stop, message=br.message)
    if scenario == "epmc":
        return continuation_epmc(system, harmonics=harmonics, x0=x0, x1=x1, guess=guess, options=options,
                                 settings=dict(_settings_of(options)), progress=progress,
                                 max_points=max_points)
    model = model_of(system)
    start = None if guess is None else _guess_from_solution(guess, model, resonant)
    out, first = _march_to(system, model, resonant, options, harmonics, x0, x1,
                           progress=progress, max_points=max_points, start=start,
                           ceiling=None if ceiling is None else check_positive("ceiling", ceiling))
    if out is None:
        return Branch(solutions=(), stop=first.status,
                      message=f"no converged start point at X = {x0:.6g} m: {first.status.value}")
    sols = tuple(_record(system, scenario, resonant, harmonics, options, r) for r in out.results)
    return Branch(solutions=sols, stop=out.stop, message=out.message)
