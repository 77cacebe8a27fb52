"""Public entry points of ``hb`` (contract: ``docs/dev/solver-api.md``).

:func:`solve_point` solves the phase-resonance residual (:mod:`hb.residual`) with one extra
condition, ``X_{1,s} = amplitude`` or ``F_{1,c} = force`` at the drive DOF, by Newton from a
first-order guess (:mod:`hb.firstorder`) or a given solution. :func:`continuation` follows the
backbone by pseudo-arclength continuation (:mod:`hb.arclength`) from a point solve at the
start amplitude.

Scaling: displacement unknowns are measured relative to the current fundamental amplitude ``A``,
force unknowns relative to ``max(F_1, 1e-3 k_ref A)``, omega relative to itself; residuals relative
to ``k_ref A`` with ``k_ref = max(|K_0|, omega^2 |M|)``. One tolerance then serves amplitudes from
1e-3 m to 3 m and frequencies from 7 rad/s to 1 rad/s.

Scenario ``"ec"`` (paper Section 6) uses :class:`hb.ec.ECProblem` with the same interface, so
point solves and continuation run unchanged on the coupled shaker residual.

The number of samples defaults to :func:`hb.basis.default_samples`. A point Newton converged on is
CONVERGED only when it passes the a-posteriori check of :mod:`hb.timecheck` (else NOT_AN_ORBIT):
omega > 0, the residual of the same unknowns with twice the samples (``settings["sample_check"]``)
below its limit, and a time integration of the equations of motion along hb's orbit that agrees
with it to the truncation estimate (``settings["time_defect"]``, ``["truncation_estimate"]``,
``["time_defect_limit"]``; ``["time_check"]`` says ``"passed"`` or why not).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from functools import cached_property

import numpy as np

from systems.errors import InputError, check_int, check_positive
from systems.limits import check_harmonics, check_hb_size, check_level, check_samples
from systems.oscillators import System
from systems.shaker import ShakerParams, make_shaker
from systems.scenarios import amplitude_range, check_scenario, resonant_set
from systems.accuracy import continuation_points, not_asked
from systems.solution import Branch, PeriodicSolution, Status

from . import refine
from .basis import HBBasis, default_samples, problem_basis
from .arclength import ContinuationOptions, Reason, Stop, pseudo_arclength
from .firstorder import first_order
from .hill import hill
from .laws import polynomial_degree
from .monodromy import MAX_EXPLICIT_STEPS, monodromy, monodromy_ec, monodromy_epmc
from .newton import solve_at
from .ec import ECProblem
from .condensed import CondensedResidual, retained_dofs
from .epmc import EPMCProblem, check_resonant
from .residual import PhaseResonanceResidual
from .timecheck import TimeCheck, check as check_orbit, record_entries


# Condense by default when at least this many DOFs leave the balance (HBOptions.condense)
CONDENSE_MIN = 4
# A branch followed downward stops when it climbs above RISE_LIMIT times its start (or the
# ``ceiling`` given): near its start it may pass a fold above it (the Jenkins large-slip segment
# from 0.1239 m rises to its fold at 0.1353 m first); a neighbouring sheet reached past a
# corner goes on climbing.
RISE_LIMIT = 2.0


@dataclass(frozen=True, kw_only=True)
class HBOptions:
    """Options of the harmonic-balance solver.

    n_samples : AFT samples per period (None: :func:`hb.basis.default_samples`).
    odd_only : keep only odd harmonics and no mean (None: when every element is odd).
    mode : linear mode (0-based) whose shape builds the first-order guess.
    tol : scaled residual tolerance.  step_tol : scaled Newton step tolerance.
    max_iterations : Newton iterations of a point solve.
    continuation : step control of :func:`continuation`.
    condense : condense the DOFs without elements (other than the drive and response DOFs)
    exactly out of the balance (:mod:`hb.condensed`); None: when that removes at least
    ``CONDENSE_MIN`` DOFs (below that the full balance costs no more).
    """

    n_samples: int | None = None
    odd_only: bool | None = None
    mode: int = 0
    tol: float = 1e-10
    step_tol: float = 1e-8
    max_iterations: int = 40
    continuation: ContinuationOptions = field(default_factory=ContinuationOptions)
    condense: bool | None = None

    def __post_init__(self):
        if self.n_samples is not None:
            check_samples("n_samples", self.n_samples, 3)
        check_int("mode", self.mode, 0)
        check_positive("tol", self.tol)
        check_positive("step_tol", self.step_tol)
        check_int("max_iterations", self.max_iterations, 1)
        if not isinstance(self.continuation, ContinuationOptions):
            raise InputError(f"continuation must be a ContinuationOptions, got {self.continuation!r}")


class _Problem:
    """A residual with its scales and the record builder, for one system and setting."""

    def __init__(self, system, scenario, harmonics, resonant, options):
        self.system, self.scenario, self.options = system, scenario, options
        self.basis = problem_basis(system, harmonics, options)
        odd, S = self.basis.odd_only, self.basis.n_samples
        if resonant is None:
            resonant = resonant_set(system, scenario, harmonics)
        resonant = tuple(sorted(int(n) for n in resonant))
        if odd:
            even = [n for n in resonant if n % 2 == 0]
            if even:
                raise InputError(f"resonant harmonics {even} are even, but the basis of the odd "
                                 f"system {system.name!r} holds odd harmonics only (set odd_only=False)")
        removable = system.n_dof - retained_dofs(system).size
        condense = removable >= CONDENSE_MIN if options.condense is None else bool(options.condense)
        residual = CondensedResidual if condense and removable else PhaseResonanceResidual
        self.res = residual(system, self.basis, resonant)
        self._check_args = HBBasis(system.n_dof, harmonics, 2 * S, odd), resonant
        K0 = system.small_amplitude_stiffness()
        self.k_abs, self.m_abs = float(np.abs(K0).max()), float(np.abs(system.M).max())
        self.i_amp = self.res.amplitude_index()
        self.i_force = self.res.force_index(1)

    @cached_property
    def check(self):
        """The residual with twice the samples (the sample check and the truncation estimate's
        basis), condensed as the solve's is (the eliminated DOFs are linear, their balance exact
        at any sampling); made when first asked for: an error estimate's reference solve never is."""
        basis, resonant = self._check_args
        if isinstance(self.res, CondensedResidual):
            return CondensedResidual(self.system, basis, resonant, modal=self.res.modal)
        return PhaseResonanceResidual(self.system, basis, resonant)

    # --- scales -------------------------------------------------------------------------------
    def _amp(self, z) -> float:
        return max(abs(z[self.i_amp]), 1e-12)

    def _r_ref(self, z) -> float:
        return max(self.k_abs, z[-1] ** 2 * self.m_abs) * self._amp(z)

    def r_scale(self, z) -> np.ndarray:
        return np.full(self.res.n_equations, self._r_ref(z))

    def z_scale(self, z) -> np.ndarray:
        A = self._amp(z)
        s = np.full(self.res.n_unknowns, A)
        nr = len(self.res.resonant)
        s[self.res.n_free: self.res.n_free + nr] = max(abs(z[self.i_force]), 1e-3 * self.k_abs * A)
        s[-1] = max(abs(z[-1]), 1e-12)
        return s

    # --- guesses and solves -------------------------------------------------------------------
    def first_order_guess(self, X: float) -> np.ndarray:
        psi, omega, F = first_order(self.system, X, self.options.mode)
        q = np.zeros((self.basis.n_coef, self.system.n_dof))
        q[self.basis.sin_index(1)] = psi
        force = np.zeros(len(self.res.resonant))
        force[0] = F
        return self.res.pack(q, omega, force)

    def from_solution(self, sol: PeriodicSolution) -> np.ndarray:
        if sol.n_dof != self.system.n_dof:
            raise InputError(f"guess has {sol.n_dof} DOFs, system {self.system.n_dof}")
        q = self.basis.from_record(sol.x_cos, sol.x_sin)
        d = self.system.drive_dof
        force = [sol.f_cos[n, d] if n <= sol.harmonics else 0.0 for n in self.res.resonant]
        return self.res.pack(q, sol.omega, force)

    def solve(self, z0, index: int, value: float):
        """Newton on ``[R(z); z[index] - value] = 0``."""
        return solve_at(self.res, z0, index, value, z_scale=self.z_scale, r_scale=self.r_scale,
                        options=self.options)

    # --- the a-posteriori check and records ----------------------------------------------------
    def sample_check(self, z) -> float:
        """Scaled residual of ``z`` with twice the AFT samples."""
        R2 = self.check(z)[0]
        return float(np.max(np.abs(R2)) / self._r_ref(z))

    def verify(self, z) -> TimeCheck:
        """The check of :mod:`hb.timecheck` on the orbit ``z``."""
        q, fq, omega = self.res.unpack(z)
        return check_orbit(self.system, self.basis, self.check.basis, q, fq, omega,
                           sample_check=self.sample_check(z), step_tol=self.options.step_tol,
                           response=getattr(self.res, "response", None))

    def record(self, z, status: Status, residual: float, iterations: int,
               verified: TimeCheck | None = None, reference: bool = False) -> PeriodicSolution:
        """The record of ``z``; a CONVERGED point is verified (``verified``: its check, if done)
        and becomes NOT_AN_ORBIT when it fails. ``reference``: the refined solve of an error
        estimate, whose omega and zeta only are read and which is never returned: not verified."""
        q, fq, omega = self.res.unpack(z)
        N = self.basis.harmonics
        xc, xs = self.basis.to_record(q, N)
        fc, fs = self.basis.to_record(fq, N)
        o = self.options
        status, checked = record_entries(self, z, status, verified, reference)
        settings = dict(harmonics=N, n_samples=self.basis.n_samples, odd_only=self.basis.odd_only,
                        resonant=list(self.res.resonant), tol=o.tol, step_tol=o.step_tol,
                        max_iterations=o.max_iterations, mode=o.mode, iterations=int(iterations),
                        continuation=asdict(o.continuation),
                        condensed_onto=self.res.R.tolist() if isinstance(self.res, CondensedResidual) else None,
                        **checked)
        return PeriodicSolution(system=self.system.name, solver="hb", scenario=self.scenario, omega=omega,
                                x_cos=xc, x_sin=xs, f_cos=fc, f_sin=fs, drive_dof=self.system.drive_dof,
                                response_dof=self.system.response_dof, status=status, residual=residual,
                                settings=settings)


def _problem(system, scenario, harmonics, resonant, shaker, options):
    if not isinstance(system, System):
        raise InputError(f"system must be a systems.System, got {type(system).__name__}")
    check_scenario(scenario)
    if scenario != "ec" and shaker is not None:
        raise InputError("shaker applies only to scenario 'ec'")
    check_harmonics("harmonics", harmonics)
    options = HBOptions() if options is None else options
    if not isinstance(options, HBOptions):
        raise InputError(f"options must be an hb.HBOptions, got {type(options).__name__}")
    check_hb_size(system.n_dof, harmonics, options.n_samples)
    if scenario == "ec":
        return _ec_problem(system, harmonics, resonant, shaker, options)
    if scenario == "epmc":
        check_resonant(resonant)
        return EPMCProblem(system, harmonics, options)
    return _Problem(system, scenario, harmonics, resonant, options)


def _ec_problem(system, harmonics, resonant, shaker, options) -> ECProblem:
    """The EC problem (:mod:`hb.ec`): phase resonance on the stinger force at the fundamental."""
    if resonant is not None and tuple(resonant) != (1,):
        raise InputError(f"scenario 'ec' holds the fundamental only in phase resonance; resonant "
                         f"must be None or (1,), got {resonant!r}")
    shaker = make_shaker() if shaker is None else shaker
    if not isinstance(shaker, ShakerParams):
        raise InputError(f"shaker must be a systems.ShakerParams, got {type(shaker).__name__}")
    return ECProblem(system, "ec", problem_basis(system, harmonics, options), shaker, options)


def _force_guess_amplitude(system: System, force: float, mode: int) -> float:
    """The smallest amplitude whose first-order force equals ``force`` (a scan, then bisection);
    beyond the first-order force maximum, the amplitude of that maximum."""
    lo, hi = amplitude_range(system)
    X = np.geomspace(lo * 1e-3, hi * 3.0, 400)
    F = np.array([first_order(system, x, mode)[2] for x in X])
    above = np.flatnonzero(F >= force)
    if above.size == 0:
        return float(X[np.argmax(F)])
    k = int(above[0])
    if k == 0:
        return float(X[0] * force / F[0])
    a, b = X[k - 1], X[k]
    for _ in range(60):
        m = 0.5 * (a + b)
        a, b = (m, b) if first_order(system, m, mode)[2] < force else (a, m)
    return float(0.5 * (a + b))


def _voltage_guess_amplitude(p: ECProblem, voltage: float) -> float:
    """The smallest amplitude whose first-order EC guess needs ``voltage`` (a scan, then
    bisection); beyond the scan's largest voltage, the amplitude of that maximum."""
    lo, hi = amplitude_range(p.system)
    i_v = p.res.i_v

    def volts(X):
        return float(np.hypot(*p.first_order_guess(X)[i_v:i_v + 2]))

    X = np.geomspace(lo * 1e-3, hi * 3.0, 200)
    V = np.array([volts(x) for x in X])
    above = np.flatnonzero(V >= voltage)
    if above.size == 0:
        return float(X[np.argmax(V)])
    k = int(above[0])
    if k == 0:
        return float(X[0] * voltage / V[0])
    a, b = X[k - 1], X[k]
    for _ in range(60):
        m = 0.5 * (a + b)
        a, b = (m, b) if volts(m) < voltage else (a, m)
    return float(0.5 * (a + b))


def solve_point(system: System, *, amplitude=None, force=None, voltage=None, scenario: str = "baseline",
                harmonics: int | str = 15, resonant=None, shaker=None, guess: PeriodicSolution | None = None,
                options: HBOptions | None = None, tol: float | None = None, estimate: bool = True,
                stability: bool = True) -> PeriodicSolution:
    """One phase-resonant orbit at a prescribed fundamental amplitude (m) or force (N).

    Exactly one of ``amplitude`` (> 0, drive-DOF ``X_{1,s}``), ``force`` (> 0, ``F_{1,c}``; in
    the EC scenario the stinger-force fundamental) or ``voltage`` (> 0, V; EC only: the
    fundamental voltage amplitude, its phase free). Scenario ``"ec"`` couples the shaker
    ``shaker`` (default :func:`systems.make_shaker`) and returns the voltage, armature and current
    harmonics in ``signals`` (:mod:`hb.ec`). ``resonant`` defaults
    to :func:`systems.scenarios.resonant_set`. The guess is ``guess`` when given, else the
    first-order approximation at the amplitude (for a force: at the smallest first-order amplitude
    reaching it).

    ``harmonics`` is N_h, or ``"auto"``: raise N_h (and the AFT samples with it) from 15 until
    hb's own error estimate is at most ``tol`` (relative, in omega and zeta; in
    :data:`hb.refine.TOL_RANGE`; an accuracy, not Newton's residual tolerance ``HBOptions.tol``)
    (:func:`hb.refine.solve_auto`; ``tol`` only with ``"auto"``).
    A converged record carries ``error_estimate`` (:mod:`hb.refine`: the relative change of omega
    and zeta at twice the harmonics and samples, from one more solve started from the orbit),
    None with ``settings["error_estimate_method"]`` saying why when that solve fails.
    ``estimate=False`` skips that solve (the record carries None; not with ``"auto"``, which
    chooses N_h by it); ``stability=False`` skips the stability verdict (:func:`with_stability`:
    Hill's method or a monodromy integration), ``stable`` and ``floquet`` stay None.

    Returns a :class:`PeriodicSolution` (``solver="hb"``) whose status says whether Newton
    converged. Raises ``InputError`` for bad input.
    """
    if not isinstance(system, System):
        raise InputError(f"system must be a systems.System, got {type(system).__name__}")
    auto = isinstance(harmonics, str)
    if auto and harmonics != "auto":
        raise InputError(f"harmonics must be an integer, got {harmonics!r} (or 'auto': chosen to the tolerance tol)")
    if tol is not None and not auto:
        raise InputError(f"tol applies only with harmonics='auto', got harmonics={harmonics!r}")
    if auto and not estimate:
        raise InputError("estimate=False does not apply with harmonics='auto' (it chooses N_h by the estimate)")
    if auto:
        tol = refine.check_tol("tol", refine.AUTO_TOL if tol is None else tol)
    options = HBOptions() if options is None else options
    if not isinstance(options, HBOptions):
        raise InputError(f"options must be an hb.HBOptions, got {type(options).__name__}")
    kw = dict(amplitude=amplitude, force=force, voltage=voltage, scenario=scenario, shaker=shaker)

    def solve(N, S, start, reference=False):
        if start is None:
            return _solve_point(system, **kw, harmonics=N, resonant=resonant, guess=guess,
                                options=options if S is None else replace(options, n_samples=S))
        # a refinement of ``start``: its forced harmonics (MPPR: those of the first N_h) stay
        forced = tuple(start.settings["resonant"]) if scenario in ("baseline", "mppr") else resonant
        return _solve_point(system, **kw, harmonics=N, resonant=forced, guess=start,
                            options=replace(options, n_samples=S, tol=options.tol * 1e-2), reference=reference)

    if auto:
        S0, degree = options.n_samples, polynomial_degree(system)
        if S0 is None:
            S0 = (default_samples(refine.AUTO_START, True, degree) if degree is not None
                  else refine.AUTO_SAMPLE_FACTOR * default_samples(refine.AUTO_START, False))
        sol = refine.solve_auto(solve, S0, tol, system.M, resample=degree is None or options.n_samples is not None,
                                switching=any(e.smooth == "switching" for e in system.elements))
    elif estimate:
        # the estimate's refined solve is read for omega and zeta only: no time check of its own
        sol = refine.with_estimate(lambda N, S, start: solve(N, S, start, reference=True),
                                   solve(harmonics, None, None), system.M)
    else:
        sol = not_asked(solve(harmonics, None, None))
    return with_stability(system, sol) if stability else without_stability(sol)


def _solve_point(system, *, amplitude, force, voltage, scenario, harmonics, resonant, shaker, guess,
                 options, reference: bool = False) -> PeriodicSolution:
    """:func:`solve_point` at ``harmonics``, without the error estimate and stability."""
    given = [v is not None for v in (amplitude, force, voltage)]
    if sum(given) != 1:
        raise InputError("give exactly one of amplitude, force or voltage, got "
                         f"amplitude={amplitude!r}, force={force!r}, voltage={voltage!r}")
    if voltage is not None and scenario != "ec":
        raise InputError(f"voltage applies only to scenario 'ec', got scenario {scenario!r}")
    if force is not None and scenario == "epmc":
        raise InputError("scenario 'epmc' is autonomous (no force): give amplitude, not force")
    p = _problem(system, scenario, harmonics, resonant, shaker, options)
    if amplitude is not None:
        target, index = check_level("amplitude", amplitude), p.i_amp
    elif force is not None:
        target = check_level("force", force)
        index = "force" if scenario == "ec" else p.i_force
    else:
        target, index = check_level("voltage", voltage), "voltage"
    if guess is not None:
        if not isinstance(guess, PeriodicSolution):
            raise InputError(f"guess must be a PeriodicSolution, got {type(guess).__name__}")
        z0 = p.from_solution(guess)
    else:
        # the level's first-order amplitude is a scan: only needed without a guess
        if amplitude is not None:
            X0 = target
        elif force is not None:
            X0 = _force_guess_amplitude(system, target, p.options.mode)
        else:
            X0 = _voltage_guess_amplitude(p, target)
        z0 = p.first_order_guess(X0)
    r = p.solve(z0, index, target)
    return p.record(r.z, r.status, r.residual, r.iterations, reference=reference)


def with_stability(system: System, sol: PeriodicSolution) -> PeriodicSolution:
    """``sol`` with ``stable`` and ``floquet`` when it is a converged orbit. Forced orbits
    (baseline, MPPR) with smooth laws (every element ``polynomial`` or ``C1``): Hill's method
    (:mod:`hb.hill`). A switching law, or a Hill matrix beyond ``hb.hill.MAX_SIZE``: the
    monodromy of hb's time flow (:mod:`hb.monodromy`), which locates the switches as events: a
    slider's tangent remembers its last slip (Hill's method does not apply), and a gap's kink
    leaves Hill's matrix slowly converging Fourier coefficients (contact at X1 = 1 m, N_h = 15:
    moduli 0.8795 twice against shooting's 0.9083 and 0.8516; the monodromy 0.9076 and 0.8523).
    EC: the monodromy of the closed loop of structure, stinger, armature and coil
    (:mod:`hb.closedloop`). EPMC: the monodromy of its autonomous flow, the time shift's
    multiplier deflated (:func:`hb.monodromy.monodromy_epmc`). Each gives the verdict by
    :func:`hb.hill.verdict`, shooting's rule. ``settings["stability"]`` says which method, or why
    there is none (an integration of the flow failed); an unconverged point is returned as it
    is."""
    if not sol.converged:
        return sol
    if sol.scenario in ("ec", "epmc"):
        why = ("the closed loop of structure, stinger, armature and coil" if sol.scenario == "ec"
                        else "the EPMC's autonomous flow, the time shift deflated")
        m = (monodromy_ec if sol.scenario == "ec" else monodromy_epmc)(system, sol)
    else:
        switching = [e.kind for e in system.elements if e.smooth == "switching"]
        h = None if switching else hill(system, sol)
        if h is not None:
            return replace(sol, stable=h.stable, floquet=h.multipliers,
                           settings={**sol.settings, "stability": "Hill's method", "hill_spread": h.spread})
        why = f"switching element {', '.join(sorted(set(switching)))}" if switching else "Hill's matrix too large"
        m = monodromy(system, sol)
    if m is None:
        return replace(sol, settings={**sol.settings, "stability": f"not computed: {why}, and the time flow's "
                                      "integration from hb's orbit failed or would take more than "
                                      f"{MAX_EXPLICIT_STEPS:.0e} explicit steps (hb.monodromy.MAX_EXPLICIT_STEPS)"})
    return replace(sol, stable=m.stable, floquet=m.multipliers,
                   settings={**sol.settings, "stability": f"monodromy of hb's time flow ({why})",
                             "monodromy": m.settings()})


def without_stability(sol: PeriodicSolution) -> PeriodicSolution:
    """``sol`` without a stability verdict because its caller asked for none (``stability=False``);
    an unconverged point as it is."""
    if not sol.converged:
        return sol
    return replace(sol, settings={**sol.settings, "stability": "not computed: not asked for (stability=False)"})


@continuation_points
def continuation(system: System, *, scenario: str = "baseline", harmonics: int = 15, resonant=None,
                 shaker=None, start_amplitude=None, stop_amplitude=None, max_points=None,
                 options: HBOptions | None = None, progress=None, stop_omega=None,
                 stability: bool = True, ceiling=None) -> Branch:
    """The phase-resonance backbone by pseudo-arclength continuation.

    Starts with a point solve at ``start_amplitude`` (m; default: the low end of
    :func:`systems.scenarios.amplitude_range`) from the first-order guess (the linear solution
    at small amplitude) and moves toward ``stop_amplitude`` (default: the high end; below the
    start, the branch is followed downward). Stops when the amplitude reaches ``stop_amplitude``
    (the last point is solved exactly there), when omega crosses ``stop_omega`` (rad/s, optional),
    at ``max_points``, when the step collapses, when omega or the amplitude leaves (0, inf)
    (``BOUNDARY``; followed downward also above ``ceiling``, m, default ``RISE_LIMIT`` times the
    start), or at the first point that fails the check of :mod:`hb.timecheck`
    (``NOT_AN_ORBIT``); ``Branch.stop`` and ``message`` say which. The points of the last two
    are not returned: every returned point is CONVERGED and verified.

    ``progress`` is an optional callable taking one line of text. Every point carries the
    stability verdict of :func:`with_stability`, unless ``stability=False``.
    """
    p = _problem(system, scenario, harmonics, resonant, shaker, options)
    lo, hi = amplitude_range(system)
    a0 = check_positive("start_amplitude", lo if start_amplitude is None else start_amplitude)
    a1 = check_positive("stop_amplitude", hi if stop_amplitude is None else stop_amplitude)
    if a0 == a1:
        raise InputError(f"stop_amplitude must differ from start_amplitude, got {a1!r}")
    copts = p.options.continuation
    if max_points is not None:
        copts = ContinuationOptions(**{**asdict(copts), "max_points": check_int("max_points", max_points, 1)})
    w_stop = None if stop_omega is None else check_positive("stop_omega", stop_omega)
    up = a1 > a0

    first = p.solve(p.first_order_guess(a0), p.i_amp, a0)
    if first.status is not Status.CONVERGED:
        sol = p.record(first.z, first.status, first.residual, first.iterations)
        return Branch(solutions=(sol,), stop=first.status, message="the start point did not converge")
    checks = {}     # the check of each point, by the bytes of its z

    def verify(z) -> TimeCheck:
        checks[z.tobytes()] = c = p.verify(z)
        return c

    start = verify(first.z)
    if not start.passed:
        sol = p.record(first.z, first.status, first.residual, first.iterations, start)
        return Branch(solutions=(sol,), stop=Status.NOT_AN_ORBIT,
                      message=f"the start point is not an orbit: {start.reason}")
    w_start = first.z[-1]
    top = RISE_LIMIT * a0 if ceiling is None else check_positive("ceiling", ceiling)

    def stop(z):
        # the first two verdicts end the branch before z: it is not returned
        A, w = z[p.i_amp], z[-1]
        if A <= 0.0 or w <= 0.0:
            return Stop(Status.BOUNDARY, f"left amplitude > 0, omega > 0 (amplitude {A:g}, omega {w:g})",
                        Reason.BOUNDARY)
        c = verify(z)
        if not c.passed:
            return Stop(Status.NOT_AN_ORBIT, f"the next point, X1 = {A:g} m, is not an orbit: {c.reason}",
                        Reason.NOT_AN_ORBIT)
        if not up and A > top * (1.0 + 1e-9):   # left the range it was asked to follow
            return Stop(Status.BOUNDARY, f"the branch followed down from {a0:g} m rose above {top:g} m "
                        f"(to {A:g} m)", Reason.BOUNDARY)
        if (A >= a1) if up else (A <= a1):
            return Stop(Status.TARGET_REACHED, f"amplitude reached {a1:g} m", Reason.AMPLITUDE)
        if w_stop is not None and (w - w_stop) * (w_start - w_stop) <= 0.0:
            return Stop(Status.TARGET_REACHED, f"omega reached {w_stop:g} rad/s", Reason.OMEGA)
        return None

    direction = np.zeros(p.res.n_unknowns)
    direction[p.i_amp] = 1.0 if up else -1.0
    run = pseudo_arclength(p.res, first.z, direction, z_scale=p.z_scale, r_scale=p.r_scale, stop=stop,
                           options=copts, progress=progress, start_iterations=first.iterations,
                           start_residual=first.residual)
    points, iters, resids = list(run.points), list(run.iterations), list(run.residuals)
    message = run.message
    if run.reason in (Reason.BOUNDARY, Reason.NOT_AN_ORBIT):
        del points[-1], iters[-1], resids[-1]
    if run.reason is Reason.AMPLITUDE and len(points) > 1:
        za, zb = points[-2], points[-1]
        frac = (a1 - za[p.i_amp]) / (zb[p.i_amp] - za[p.i_amp])
        land = p.solve(za + frac * (zb - za), p.i_amp, a1)
        if land.status is Status.CONVERGED and verify(land.z).passed:
            points[-1], iters[-1], resids[-1] = land.z, land.iterations, land.residual
        else:
            message += " (landing exactly on it failed; the last point lies beyond)"
    judge = (lambda s: with_stability(system, s)) if stability else without_stability
    sols = tuple(judge(p.record(z, Status.CONVERGED, r, i, checks[z.tobytes()])) for z, r, i in zip(points, resids, iters))
    return Branch(solutions=sols, stop=run.status, message=message)
