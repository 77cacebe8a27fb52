"""The cross-validation cases: which solver runs which system and scenario on which amplitudes.

A *case* is one system (the paper's Table 2), one scenario (baseline, MPPR, EC; paper
Sections 4-6) and one solver. The independent variable is the fundamental displacement
amplitude ``X_1`` at the drive DOF (m), as in the paper's figures. Every solver is driven
through the contract of ``docs/dev/solver-api.md`` (``solve_point``, ``continuation``) and found
in the registry :mod:`compare.solvers`: a scenario the registry says a solver does not run is
reported as *not available*; a solver that cannot be imported raises ``ImportError`` (a broken
installation is a failure, never a missing feature).

Matching along a branch: where ``X_1`` does not identify one orbit (the curve turns back in
``X_1``, as the Jenkins phase-resonance curve can), every branch segment that brackets a grid
amplitude gives its own match, each solved from its own branch point as the guess; the other
solvers are then started from the hb solution of that match, so they converge to the same orbit.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from systems import Branch, PeriodicSolution, make_system
from systems.scenarios import amplitude_range

from .solvers import ORBIT_ONLY
from .solvers import solver as registered


def amplitude_grid(system_name: str, n: int) -> np.ndarray:
    """``n`` geometrically spaced amplitudes (m) over the paper's range for the system.

    Geometric spacing because the paper's interesting regimes (gap closing at ``x_g``, slip
    onset near 4 mm) sit low in ranges that span one to three decades.
    """
    lo, hi = amplitude_range(make_system(system_name))
    return np.geomspace(lo, hi, n)


@dataclass(frozen=True, kw_only=True)
class Point:
    """One solved grid point: the grid amplitude (m), which branch match it is (0 for the first
    orbit with that amplitude), and the solution (None when the solver raised)."""

    amplitude: float
    match: int
    solution: PeriodicSolution | None
    message: str = ""

    @property
    def ok(self) -> bool:
        """Converged to a physical orbit (positive frequency and amplitude)."""
        s = self.solution
        return s is not None and s.converged and s.omega > 0.0 and s.amplitude > 0.0


@dataclass(frozen=True, kw_only=True)
class CaseResult:
    """What one solver produced for one system and scenario.

    available : False when the registry (:mod:`compare.solvers`) says the solver does not run
    the scenario (``message`` says so).
    branch : the continuation curve (hb; may be None).  points : grid points, in grid order.
    seconds : wall time spent.
    """

    system: str
    scenario: str
    solver: str
    available: bool
    message: str = ""
    branch: Branch | None = None
    points: tuple = ()
    seconds: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def solutions(self) -> list[PeriodicSolution]:
        """The converged grid solutions, in grid order."""
        return [p.solution for p in self.points if p.ok]

    @property
    def failures(self) -> list[Point]:
        return [p for p in self.points if not p.ok]


def _not_run(base: dict, solvers, t0: float) -> CaseResult | None:
    """The not-available CaseResult of ``base`` (system, scenario, solver) when the registry
    ``solvers`` says the solver does not run the scenario, else None."""
    if registered(base["solver"], solvers).supports(base["scenario"]):
        return None
    return CaseResult(**base, available=False, seconds=time.perf_counter() - t0,
                      message=f"{base['solver']} does not run scenario {base['scenario']!r} (compare.solvers)")


def _solve(mod, system, guess=None, **kw) -> tuple[PeriodicSolution | None, str]:
    """One ``solve_point``; a crash is a failed point (its message says why)."""
    try:
        sol = mod.solve_point(system, guess=guess, **kw)
    except Exception as exc:  # a supported request that crashed: a failed point, reported
        return None, f"{type(exc).__name__}: {exc}"
    if sol.converged and not (sol.omega > 0.0 and sol.amplitude > 0.0):
        return sol, f"converged to a non-physical orbit (omega {sol.omega:g}, X1 {sol.amplitude:g})"
    return sol, ("" if sol.converged else sol.status.value + (f": {sol.reason}" if sol.reason else ""))


def branch_matches(branch: Branch, grid) -> list[tuple[float, int, PeriodicSolution]]:
    """``(X, match, guess)`` for every branch segment bracketing a grid amplitude ``X``.

    The guess is the segment end nearer in ``log X``; ``match`` counts the orbits found so far
    with that amplitude (0, 1, ...), in branch order.
    """
    amps = branch.amplitude
    out = []
    for X in grid:
        k = 0
        for i in range(len(amps) - 1):
            a, b = amps[i], amps[i + 1]
            if (a - X) * (b - X) < 0.0 or a == X:  # a shared end counts once
                near = i if abs(np.log(a / X)) <= abs(np.log(b / X)) else i + 1
                out.append((float(X), k, branch[near]))
                k += 1
        if k == 0:  # beyond where the curve stopped: start from its nearest point
            out.append((float(X), 0, branch[int(np.argmin(np.abs(np.log(amps / X))))]))
    return sorted(out, key=lambda t: (t[1], t[0]))


def run_hb(system_name: str, scenario: str, grid, *, harmonics: int = 15, solvers=None,
           progress=None, continuation: bool = True) -> CaseResult:
    """hb on one case: the continuation curve (for figures and matching), then one
    ``solve_point`` per grid amplitude and branch match (see the module docstring)."""
    t0 = time.perf_counter()
    system = make_system(system_name)
    base = dict(system=system_name, scenario=scenario, solver="hb")
    if (na := _not_run(base, solvers, t0)) is not None:
        return na
    hb = registered("hb", solvers)
    mod = hb.load()
    branch = None
    if continuation and hb.continuation:
        lo, hi = float(np.min(grid)), float(np.max(grid))
        branch = mod.continuation(system, scenario=scenario, harmonics=harmonics,
                                  start_amplitude=lo, stop_amplitude=hi, stability=False)
    if branch is not None and len(branch) >= 2:
        matches = branch_matches(branch, grid)
    else:
        matches = []
    points = []
    if matches:
        for X, k, guess in matches:
            sol, msg = _solve(mod, system, guess=guess, amplitude=X, scenario=scenario,
                              harmonics=harmonics, **ORBIT_ONLY["hb"])
            points.append(Point(amplitude=X, match=k, solution=sol, message=msg))
    else:  # no usable curve: march along the grid, each point from the previous one
        guess = None
        for X in grid:
            sol, msg = _solve(mod, system, guess=guess, amplitude=float(X), scenario=scenario,
                              harmonics=harmonics, **ORBIT_ONLY["hb"])
            points.append(Point(amplitude=float(X), match=0, solution=sol, message=msg))
            if Point(amplitude=float(X), match=0, solution=sol).ok:
                guess = sol
    res = CaseResult(**base, available=True, branch=branch, points=tuple(points),
                     seconds=time.perf_counter() - t0)
    if progress:
        progress(f"  hb {system_name}/{scenario}: {len(res.solutions)}/{len(points)} grid points, "
                 f"{len(branch) if branch is not None else 0} on the curve ({res.seconds:.1f} s)")
    return res


# Relative omega difference above which a solver started from hb's orbit is taken to have
# converged to another orbit (the curve's neighbouring sheets differ by far more, solver error
# by far less).
ORBIT_MATCH = 1e-2


def _done(base: dict, points, t0: float, progress, label: str) -> CaseResult:
    """The CaseResult of a finished run of points, with one progress line."""
    res = CaseResult(**base, available=True, points=tuple(points), seconds=time.perf_counter() - t0)
    if progress:
        progress(f"  {label} {base['system']}/{base['scenario']}: {len(res.solutions)}/"
                 f"{len(points)} points ({res.seconds:.1f} s)")
    return res


def run_following(solver: str, hb_points, *, harmonics: int = 15, resonant=None, options=None,
                  solvers=None, progress=None, system_name: str, scenario: str, label: str = "") -> CaseResult:
    """``solver`` at the amplitudes of ``hb_points`` (Points), each started from hb's orbit.

    Used for shooting, and for hb itself at a different harmonic count (truncation estimates;
    ``resonant`` then keeps the forced harmonics of the compared problem; ``options`` are the
    solver's options, e.g. more AFT samples). Near a turning point
    of the curve in X1 the amplitude does not pin the orbit down: when the solve lands on
    another orbit (omega off by more than ORBIT_MATCH) or fails, it is repeated at hb's
    fundamental force, which pins the orbit there (the match along the branch).
    """
    t0 = time.perf_counter()
    system = make_system(system_name)
    base = dict(system=system_name, scenario=scenario, solver=solver)
    extra = {} if resonant is None else {"resonant": resonant}
    if options is not None:
        extra["options"] = options
    if (na := _not_run(base, solvers, t0)) is not None:
        return na
    mod = registered(solver, solvers).load()
    points = []
    for p in hb_points:
        if not p.ok:
            continue
        kw = dict(scenario=scenario, harmonics=harmonics, **extra, **ORBIT_ONLY.get(solver, {}))
        sol, msg = _solve(mod, system, guess=p.solution, amplitude=p.amplitude, **kw)
        pt = Point(amplitude=p.amplitude, match=p.match, solution=sol, message=msg)
        if not pt.ok or abs(sol.omega - p.solution.omega) > ORBIT_MATCH * p.solution.omega:
            alt, amsg = _solve(mod, system, guess=p.solution, force=p.solution.force_amplitude, **kw)
            alt_pt = Point(amplitude=p.amplitude, match=p.match, solution=alt,
                           message=amsg or "solved at hb's force (amplitude did not pin the orbit)")
            if alt_pt.ok and abs(alt.omega - p.solution.omega) <= ORBIT_MATCH * p.solution.omega:
                pt = alt_pt
            elif pt.ok:
                pt = Point(amplitude=p.amplitude, match=p.match, solution=None,
                           message=f"converged to another orbit (omega {sol.omega:.6g} against "
                                   f"hb's {p.solution.omega:.6g} rad/s), also at hb's force")
        points.append(pt)
    return _done(base, points, t0, progress, f"{solver} (N_h={harmonics}{label})")


# Shooting started from hb's orbit is taken to be on the same orbit when its omega lies within
# MATCH_FACTOR times hb's own truncation estimate |omega(N_h) - omega(N_ref)| of the reference
# orbit (at least MATCH_FLOOR relative): where the curve winds, neighbouring orbits at the same
# X1 can lie 4e-4 apart, closer than ORBIT_MATCH, while hb's truncation error is ~1e-4.
MATCH_FACTOR = 3.0
MATCH_FLOOR = 1e-6
# Harmonics of the extra hb guesses tried, in turn, when neither the N_h nor the N_ref orbit leads
# shooting to the matched orbit. Since shooting starts a guess's Jenkins sliders where the
# orbit's own history leaves them (commit 7bc6d03) the first guess matches on the report's grid;
# the closer guesses remain for orbits near grazing switches, where the basins are small.
FINE_HARMONICS = (31, 127)


def _bracketing(branches, X: float, omega: float) -> list[PeriodicSolution]:
    """Points of ``branches`` on segments that bracket ``X`` (the end nearer in log X), nearest in
    omega to ``omega`` first."""
    out = []
    for b in branches:
        for _, _, sol in branch_matches(b, [X]) if b is not None and len(b) >= 2 else ():
            if b.amplitude.min() <= X <= b.amplitude.max():
                out.append(sol)
    return sorted(out, key=lambda s: abs(s.omega - omega))


def run_shooting(hb_points, ref_points, *, harmonics: int = 15, solvers=None, progress=None,
                 system_name: str, scenario: str, curves=()) -> CaseResult:
    """shooting at the amplitudes of ``hb_points``, matched to the orbit hb computed there.

    ``ref_points`` are hb's orbits at ``REFERENCE_HARMONICS`` for the same points (from
    :func:`run_following`). Guesses are tried in the order hb(N_ref), hb(N_h), the points of
    shooting's own ``curves`` (Branches) bracketing the amplitude (nearest in omega first), then hb
    at each of ``FINE_HARMONICS`` (each from the previous), each at the amplitude; the first
    shooting orbit whose omega lies within ``max(MATCH_FACTOR |omega(N_h) - omega(N_ref)|,
    MATCH_FLOOR omega)`` of the reference orbit is the match. If none does, the converged orbit
    nearest in omega is compared (the check then judges it), and the message lists the tries.
    """
    t0 = time.perf_counter()
    system = make_system(system_name)
    base = dict(system=system_name, scenario=scenario, solver="shooting")
    if (na := _not_run(base, solvers, t0)) is not None:
        return na
    mod = registered("shooting", solvers).load()
    hb_mod = registered("hb", solvers).load()
    points = []
    refs = {(round(r.amplitude, 12), r.match): r for r in ref_points}
    for p in hb_points:
        if not p.ok:
            continue
        r = refs.get((round(p.amplitude, 12), p.match))
        target = r.solution if r is not None and r.ok else p.solution
        window = max(MATCH_FACTOR * abs(p.solution.omega - target.omega), MATCH_FLOOR * target.omega)
        kw = dict(scenario=scenario, harmonics=harmonics, amplitude=p.amplitude, **ORBIT_ONLY["shooting"])
        tried, best, last = [], None, target
        guesses = (target, p.solution) + tuple(_bracketing(curves, p.amplitude, target.omega)[:3]) \
            + FINE_HARMONICS
        for guess in guesses:
            if isinstance(guess, int):  # a closer guess: hb at more harmonics
                fine, _ = _solve(hb_mod, system, guess=last, amplitude=p.amplitude, scenario=scenario,
                                 harmonics=guess, resonant=tuple(target.settings.get("resonant", (1,))),
                                 **ORBIT_ONLY["hb"])
                if fine is None or not fine.converged:
                    break
                guess = last = fine
            sol, msg = _solve(mod, system, guess=guess, **kw)
            cand = Point(amplitude=p.amplitude, match=p.match, solution=sol, message=msg)
            if cand.ok and (best is None or abs(sol.omega - target.omega) < abs(best.solution.omega - target.omega)):
                best = cand
            if cand.ok and abs(sol.omega - target.omega) <= window:
                break
            tried.append(f"{sol.omega:.7g}" if cand.ok else (msg or "failed"))
        else:
            best = Point(amplitude=p.amplitude, match=p.match, solution=best.solution if best else None,
                         message=f"no shooting orbit within {window:.2g} rad/s of hb's {target.omega:.7g} "
                                 f"(tries: {', '.join(tried)}); the nearest is compared")
        points.append(best if best is not None else
                      Point(amplitude=p.amplitude, match=p.match, solution=None, message=", ".join(tried)))
    return _done(base, points, t0, progress, f"shooting (N_h={harmonics})")


def subset(points, n: int) -> tuple:
    """``n`` of the converged ``points`` spread evenly over the list (ends included)."""
    good = [p for p in points if p.ok]
    if n >= len(good):
        return tuple(good)
    idx = np.unique(np.round(np.linspace(0, len(good) - 1, n)).astype(int))
    return tuple(good[i] for i in idx)



# --- the organization of a winding phase-resonance curve (Jenkins, baseline) ---------------------

# Harmonics of hb's organization curves: at N_h = 15 the curve from the stuck state stalls at
# X1 = 0.040 m (an artifact of the truncation; N_h = 31 and 63 pass it), at 31 both branches reach
# their junction, and N_h = 31 vs 63 agree there to 2e-5 in X1 and 1e-4 in omega.
CURVE_HARMONICS = 31
# Start of the large-slip branch (m), from the first-order guess: continuation from the stuck
# state does not reach it at any N_h tried.
LARGE_SLIP_START = 0.35
# Two branch ends closer than this (relative, in X1, omega and F1) are the same orbit: the
# branches join there (N_h = 31 vs 63 move the junction by 2e-5 relative).
JUNCTION_MATCH = 1e-3


@dataclass(frozen=True, kw_only=True)
class Curves:
    """Branches of one phase-resonance curve from both solvers.

    hb, shooting : dict name -> Branch ("stuck": from the small-amplitude start upward;
    "large_down" / "large_up": from the large-amplitude start down to the small end / up to the
    large end). junction : ``(X1, omega, F1)`` where hb's "stuck" and "large_down" ends meet, or
    None. folds : dict (solver, name) -> list of ``(X1, omega)`` turning points in X1.
    """

    system: str
    hb: dict
    shooting: dict
    junction: tuple | None
    folds: dict
    messages: dict
    seconds: float


def folds_in_amplitude(branch: Branch) -> list[tuple[float, float]]:
    """``(X1, omega)`` at the points where a branch turns back in X1."""
    if branch is None or len(branch) < 3:
        return []
    X, w = branch.amplitude, branch.omega
    i = np.flatnonzero(np.diff(np.sign(np.diff(X))) != 0) + 1
    return [(float(X[k]), float(w[k])) for k in i]


def junction(stuck: Branch, large_down: Branch) -> tuple | None:
    """``(X1, omega, F1)`` midway between the last points of the two branches when they are the
    same orbit (within ``JUNCTION_MATCH``), else None."""
    if not (len(stuck) and len(large_down)):
        return None
    a, b = (np.array([br[-1].amplitude, br[-1].omega, br[-1].force_amplitude]) for br in (stuck, large_down))
    if np.all(np.abs(a - b) <= JUNCTION_MATCH * np.abs(b)):
        return tuple(float(v) for v in 0.5 * (a + b))
    return None


def curve_branches(mod, system, *, guess=None, **kw) -> dict:
    """The branches of one solver module ``mod`` (``continuation`` with the keywords ``kw``): from
    the small-amplitude end upward ("stuck"), and from ``LARGE_SLIP_START`` (from the orbit
    ``guess`` when given) down to the small end ("large_down", stopped where it rises past its
    start: past a corner, a slip interval nucleating at a fold, shooting's continuation can leap
    onto a neighbouring sheet that climbs back up, genuine orbits but not the branch it was asked
    to follow) and up to the large end ("large_up")."""
    lo, hi = amplitude_range(system)
    out = {"stuck": mod.continuation(system, start_amplitude=lo, stop_amplitude=hi, **kw)}
    extra = {} if guess is None else {"guess": guess}
    out["large_down"] = mod.continuation(system, start_amplitude=LARGE_SLIP_START, stop_amplitude=lo,
                                         ceiling=LARGE_SLIP_START, **kw, **extra)
    out["large_up"] = mod.continuation(system, start_amplitude=LARGE_SLIP_START, stop_amplitude=hi, **kw, **extra)
    return out


def run_curves(system_name: str = "jenkins", *, solvers=None, progress=None) -> Curves:
    """hb (``CURVE_HARMONICS``) and shooting :func:`curve_branches` of the baseline curve
    (shooting starts the large-slip branches from hb's orbit)."""
    t0 = time.perf_counter()
    system = make_system(system_name)
    hbc = curve_branches(registered("hb", solvers).load(), system, harmonics=CURVE_HARMONICS, stability=False)
    out = {"hb": hbc,
           "shooting": curve_branches(registered("shooting", solvers).load(), system, guess=hbc["large_down"][0])}
    messages = {}
    for solver, branches in out.items():
        for name, b in branches.items():
            messages[(solver, name)] = f"{len(b)} points, {b.stop.name}: {b.message}"
            if progress:
                progress(f"  {solver} {system_name} curve {name}: {messages[(solver, name)]}")
    folds = {(s, n): folds_in_amplitude(b) for s in out for n, b in out[s].items()}
    return Curves(system=system_name, hb=hbc, shooting=out["shooting"],
                  junction=junction(hbc["stuck"], hbc["large_down"]), folds=folds, messages=messages,
                  seconds=time.perf_counter() - t0)
