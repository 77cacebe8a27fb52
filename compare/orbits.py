"""Every phase-resonant orbit at one level, and the one rule that says which is *the* orbit there.

A phase-resonance curve can cross a level (X1, F1 or a voltage) more than once: the Jenkins
curve winds through folds in X1, a softening Duffing curve passes its force maximum. A solver
asked for "the orbit at X1 = 0.05 m" must then say which one, and both solvers must say the
same. The rule (issue 13), applied by each solver with its own continuation:

1. The curve is followed upward from the small-amplitude (linear or stuck) limit ("up"). Where it
   stops before the top of the amplitude range, it is also followed downward from the
   large-amplitude end ("down", started from the solver's own large-amplitude guess); the two
   are one curve when their last orbits coincide (the Jenkins curve's non-smooth junction, where
   neither continuation can step across).
2. The orbits at a level are the curve's crossings of it: on "up" in curve order, then those of
   "down" not already found, coming down from the large end. Each crossing is solved exactly by
   the solver from the curve's nearest orbit. The first is the **primary** orbit (``branch`` 1):
   the first crossing coming up from the small-amplitude limit, or, where "up" never reaches the
   level, the first coming down from the large end.
3. A level the computed curve never reaches is an answer too: :class:`Unreachable`, with the
   largest level on the curve and where it lies.

Curves are cached per process (a grid of levels follows each curve once) and on disk between
processes (:mod:`compare.curve_store`, keyed by everything they depend on, the code included).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from systems import Branch, InputError, PeriodicSolution, Status
from systems.scenarios import amplitude_range

from . import curve_store
from .solvers import REGISTRY

# Two branch ends closer than this (relative, in X1, omega and F1) are one orbit: the junction
# of the Jenkins curve (hb at N_h = 31 vs 63 moves it by 2e-5 relative; compare.cases).
JUNCTION_MATCH = 1e-3
# Two solved crossings closer than this in omega and X1 (relative) are the same orbit (the
# overlap of "up" and "down" next to their junction): far below the distance of neighbouring
# orbits of one level (the closest on the Jenkins curve differ by 1e-2 in omega).
SAME_ORBIT = 1e-6
# hb's curve is refollowed at the next N_h where its two ends do not meet: at N_h = 15 the
# Jenkins curve from the stuck state stalls at X1 = 0.040 m, a truncation artifact that 31 passes.
HB_CURVE_LADDER = (31, 63)
# The omega an orbit may move by between the N_h of its curve and the one asked for: hb's N_h = 15
# error on the Jenkins curve is up to 1e-2 (X1 = 0.1 m, against N_h = 31), its sheets lie
# >= 5e-2 apart.
TRUNCATION_SLACK = 1e-2
# A level within this (relative) beyond a sampled extremum of the curve's level may still be
# reached between the samples: the true extremum is found (the Duffing force maximum lies
# 3e-3 above the nearest of its continuation's samples)
EXTREMUM_REACH = 0.05
LEVELS = ("amplitude", "force", "voltage")
UNITS = {"amplitude": "m", "force": "N", "voltage": "V"}
SYMBOLS = {"amplitude": "X1", "force": "F1", "voltage": "V1"}


def level_of(sol: PeriodicSolution, kind: str) -> float:
    """The level ``kind`` of ``sol``: X1 (m), F1 (N) or the fundamental voltage amplitude (V)."""
    if kind == "amplitude":
        return sol.amplitude
    if kind == "force":
        return sol.force_amplitude
    c, s = sol.signals["voltage"]
    return float(np.hypot(c[1], s[1]))


@dataclass(frozen=True)
class Curve:
    """One solver's phase-resonance curve of a system and scenario (module docstring).

    up : from the small-amplitude end upward.  down : from the top of the amplitude range
    downward, or None when ``up`` reached the top.  joined : ``up`` and ``down`` end at the
    same orbit.  harmonics : N_h the curve was followed at (hb may raise it, ``HB_CURVE_LADDER``).
    """

    solver: str
    scenario: str
    harmonics: int
    span: tuple
    up: Branch
    down: Branch | None
    joined: bool

    @property
    def covered(self) -> bool:
        """The curve spans the amplitude range: ``up`` reaches its top, or the two meet."""
        return self.down is None or self.joined

    @property
    def junction(self) -> PeriodicSolution | None:
        return self.up[-1] if self.joined else None

    def orbits(self) -> list[PeriodicSolution]:
        """The curve's converged orbits from the small-amplitude end: ``up``, then ``down``
        reversed when they meet (else ``down`` as a separate piece after it)."""
        up = [s for s in self.up if s.converged]
        down = [s for s in self.down if s.converged][::-1] if self.down is not None else []
        return up + down

    def describe(self) -> str:
        """How the curve was followed, in one line: each continuation's start, orbits, stop and
        its last converged orbit (a failed start is named as such, without its numbers)."""
        def piece(name, start, br):
            ok = [s for s in br if s.converged]
            end = (f" after X1 = {ok[-1].amplitude:.6g} m, omega = {ok[-1].omega:.6g} rad/s" if ok
                   else f" ({br.message})" if br.message else "")
            return f"{name} from X1 = {start:g} m: {len(ok)} orbits, {br.stop.name}{end}"

        parts = [piece("up", self.span[0], self.up)]
        if self.down is not None:
            parts.append(piece("down", self.span[1], self.down))
            parts.append("the two meet (one curve)" if self.joined else "the two do not meet: a gap")
        return "; ".join(parts)


def _ends_meet(a: Branch, b: Branch) -> bool:
    if not (len(a) and len(b)):
        return False
    u, v = (np.array([br[-1].amplitude, br[-1].omega, br[-1].force_amplitude]) for br in (a, b))
    return bool(np.all(np.abs(u - v) <= JUNCTION_MATCH * np.abs(v)))


_CURVES: dict = {}


def forget() -> None:
    """Drop the cached curves."""
    _CURVES.clear()


def curve(solver: str, system, *, scenario: str = "baseline", harmonics: int = 15, shaker=None,
          top: float | None = None, progress=None, announce=None) -> Curve:
    """The phase-resonance curve of ``system`` by ``solver`` ("hb" or "shooting"), over its
    amplitude range (:func:`systems.scenarios.amplitude_range`, its top raised to ``top`` m when
    given); cached per process by the system's content, scenario, N_h and top. ``announce``
    (optional callable) gets one line before each continuation pair and one with the outcome."""
    entry = REGISTRY[solver]
    if not entry.continuation:
        raise InputError(f"--solver {solver} has no continuation: it has no curve to list orbits on")
    lo, hi = amplitude_range(system)
    hi = max(hi, top or 0.0)
    key = curve_key(solver, system, scenario, harmonics, hi, shaker)
    hit = _CURVES.get(key)
    if hit is not None:
        return hit
    stored = curve_store.key(solver, key)
    c = _stored(stored, solver, scenario)
    if c is not None:
        if announce:
            announce(f"read the curve of {system.name} by {solver} from {curve_store.directory()} "
                     f"(followed by an earlier process): {c.describe()}")
        _CURVES[key] = c
        return c
    mod = entry.load()
    kw = dict(scenario=scenario, shaker=shaker, progress=progress)
    ladder = (harmonics,) + (tuple(n for n in HB_CURVE_LADDER if n > harmonics) if solver == "hb" else ())
    t0 = time.perf_counter()
    for n in ladder:
        if announce:
            announce(f"following the phase-resonance curve of {system.name} with {solver} at N_h = {n} "
                     f"over X1 = {lo:g}..{hi:g} m (once per process)")
        up = mod.continuation(system, harmonics=n, start_amplitude=lo, stop_amplitude=hi, **kw)
        reached = len(up) and up[-1].amplitude >= hi * (1 - 1e-9)
        # the range's top is the ceiling: a sheet climbing above it has left the range
        down = None if reached else mod.continuation(system, harmonics=n, start_amplitude=hi,
                                                     stop_amplitude=lo, ceiling=hi, **kw)
        c = Curve(solver=solver, scenario=scenario, harmonics=n, span=(lo, hi), up=up, down=down,
                  joined=down is not None and _ends_meet(up, down))
        if c.covered:
            break
    if announce:
        announce(f"followed in {time.perf_counter() - t0:.1f} s: {c.describe()}")
    _CURVES[key] = c
    curve_store.save(stored, dict(harmonics=c.harmonics, span=list(c.span), joined=c.joined), c.up, c.down)
    return c


def _stored(k: str, solver: str, scenario: str) -> Curve | None:
    got = curve_store.load(k)
    if got is None:
        return None
    header, up, down = got
    return Curve(solver=solver, scenario=scenario, harmonics=int(header["harmonics"]),
                 span=tuple(header["span"]), up=up, down=down, joined=bool(header["joined"]))


def curve_key(solver: str, system, scenario: str, harmonics: int, top: float, shaker) -> tuple:
    """What a curve depends on besides the code: the key of the process's cache and, hashed with
    the code's fingerprint, of the store on disk."""
    return (solver, _content(system), scenario, harmonics, top, repr(shaker))


def _content(system) -> tuple:
    """What a curve depends on in ``system`` (a new object per command, equal in content)."""
    return (system.name, system.M.tobytes(), system.C.tobytes(), system.K.tobytes(), repr(system.elements),
            system.drive_dof, system.response_dof, system.amplitude_range)


@dataclass(frozen=True)
class Orbit:
    """One orbit of a level: ``solution`` (exact at the level, at the requested N_h),
    ``branch`` (1 = primary), ``piece`` ("up" or "down": the continuation it was found on)."""

    solution: PeriodicSolution
    branch: int
    piece: str


@dataclass(frozen=True)
class Catalogue:
    """The orbits of one level on one solver's curve (module docstring)."""

    kind: str
    level: float
    curve: Curve
    system: object = None
    orbits: tuple = field(default_factory=tuple)

    @property
    def multiplicity(self) -> int:
        return len(self.orbits)

    def unreachable(self) -> str:
        """The one line for a level no orbit of the curve reaches (the reachable range)."""
        sym, unit = SYMBOLS[self.kind], UNITS[self.kind]
        pts = self.curve.orbits()
        if not pts:
            return (f"no phase-resonant orbit with {sym} = {self.level:g} {unit}: the solver "
                    f"followed no curve ({self.curve.describe()})")
        vals = np.array([level_of(s, self.kind) for s in pts])
        high = self.level > vals.max()
        k = int(np.argmax(vals) if high else np.argmin(vals))
        best, X = vals[k], pts[k].amplitude
        if self.kind != "amplitude" and 0 < k < len(pts) - 1:
            top = _extremum(self.system, self.curve, pts, k, self.kind, high)
            if top is not None:
                best, X = level_of(top, self.kind), top.amplitude
        where = f" at X1 = {X:.6g} m" if self.kind != "amplitude" else ""
        gap = "" if self.curve.covered else f" (the computed part of it: {self.curve.describe()})"
        return (f"no phase-resonant orbit with {sym} = {self.level:g} {unit}: the "
                f"{'maximum' if high else 'minimum'} on this curve is {best:.6g} {unit}{where}{gap}")

    def pick(self, branch: int | None = None, near_omega: float | None = None) -> Orbit:
        """The primary orbit, or orbit number ``branch`` (1-based), or the one nearest in omega
        to ``near_omega`` (rad/s). ``InputError`` for a branch that does not exist."""
        if branch is not None:
            if not 1 <= branch <= self.multiplicity:
                raise InputError(f"--branch must be in 1..{self.multiplicity} (the orbits with "
                                 f"{SYMBOLS[self.kind]} = {self.level:g} {UNITS[self.kind]}), got {branch}")
            return self.orbits[branch - 1]
        if near_omega is not None:
            return min(self.orbits, key=lambda o: abs(o.solution.omega - near_omega))
        return self.orbits[0]


def _extremum(system, c: Curve, pts, k: int, kind: str, high: bool) -> PeriodicSolution | None:
    """The orbit where the level ``kind`` peaks (``high``) or dips between the neighbours of the
    curve's orbit ``k``: a bounded scalar search over X1, each orbit solved from orbit ``k``;
    None where it finds nothing beyond orbit ``k`` itself."""
    from scipy.optimize import minimize_scalar

    mod, sign = REGISTRY[c.solver].load(), -1.0 if high else 1.0
    X = sorted((pts[k - 1].amplitude, pts[k + 1].amplitude))
    solved = {}

    def value(x):
        s = solved[float(x)] = mod.solve_point(system, amplitude=float(x), scenario=c.scenario,
                                               harmonics=c.harmonics, guess=pts[k])
        return sign * level_of(s, kind) if s.converged else np.inf

    r = minimize_scalar(value, bounds=X, method="bounded", options={"xatol": 1e-7 * X[1]})
    best = solved.get(float(r.x))
    v0 = level_of(pts[k], kind)
    if best is None or not best.converged or (level_of(best, kind) < v0 if high else level_of(best, kind) > v0):
        return None
    return best


def _refined(system, c: Curve, pts, kind: str, level: float) -> list:
    """``pts`` with each local extremum of the level that the level lies just beyond (within
    ``EXTREMUM_REACH``) replaced by the curve's true extremum: a level between the sampled peak
    and the true one is crossed twice, and the samples alone miss both crossings."""
    if kind == "amplitude" or len(pts) < 3:
        return pts
    q = np.array([level_of(s, kind) for s in pts])
    out = list(pts)
    for k in range(1, len(q) - 1):
        high = q[k] >= q[k - 1] and q[k] >= q[k + 1]
        low = q[k] <= q[k - 1] and q[k] <= q[k + 1]
        beyond = (level > q[k]) if high else (level < q[k])
        if (high or low) and beyond and abs(level - q[k]) <= EXTREMUM_REACH * abs(q[k]):
            top = _extremum(system, c, pts, k, kind, high)
            if top is not None:
                out[k] = top
    return out


def _crossings(pts, kind: str, level: float) -> list[tuple[int, int]]:
    """Index pairs ``(i, i + 1)`` of consecutive orbits of ``pts`` whose level brackets
    ``level`` (a point exactly on it counted once)."""
    q = np.array([level_of(s, kind) for s in pts]) - level
    out = []
    for i in range(len(q) - 1):
        if q[i] == 0.0 and out and out[-1][1] == i:
            continue
        if q[i] * q[i + 1] <= 0.0 and not (q[i] == 0.0 == q[i + 1]):
            out.append((i, i + 1))
    return out


def _on_bracket(sol: PeriodicSolution, a: PeriodicSolution, b: PeriodicSolution) -> bool:
    """``sol`` (at the bracket's N_h) lies between the bracket's orbits in omega, with the
    bracket's own width as slack: Newton from the bracket landed on the crossing, not on another
    sheet."""
    lo, hi = sorted((a.omega, b.omega))
    slack = max(hi - lo, SAME_ORBIT * hi)
    return lo - slack <= sol.omega <= hi + slack


def _land(mod, system, c: Curve, a, b, kind: str, level: float, scenario, shaker, options):
    """The orbit of the crossing between the curve's orbits ``a`` and ``b``, solved at the
    curve's own N_h (from the crossing found along X1 for a force or voltage, else from the
    nearer, then the farther bracket orbit) and checked to lie on the bracket; else the last
    attempt (its status says what happened, or JUMPED for an orbit elsewhere)."""
    near, far = (a, b) if abs(level_of(a, kind) - level) <= abs(level_of(b, kind) - level) else (b, a)
    start = _at_crossing(mod, system, c, a, b, kind, level, scenario, shaker) if kind != "amplitude" else None
    extra = {} if options is None else {"options": options}
    s = None
    for g in ((start,) if start is not None else ()) + (near, far):
        s = mod.solve_point(system, scenario=scenario, harmonics=c.harmonics, shaker=shaker, guess=g,
                            **{kind: level}, **extra)
        if s.converged and _on_bracket(s, a, b):
            return s
    return replace(s, status=Status.JUMPED) if s.converged else s


def _at_crossing(mod, system, c: Curve, a, b, kind: str, level: float, scenario, shaker):
    """The curve's orbit where its force (or voltage) crosses ``level`` between the orbits ``a``
    and ``b``, found along X1 (a root search of the level over amplitude solves at the curve's
    N_h), or None. Next to an extremum of the level the two crossings lie close together, and
    Newton at the level from either bracket orbit lands on whichever is nearer (the Duffing
    force maximum: both brackets gave the orbit past the fold)."""
    from scipy.optimize import brentq

    lo, hi = sorted((a.amplitude, b.amplitude))
    if not lo < hi:
        return None
    near = a if abs(level_of(a, kind) - level) <= abs(level_of(b, kind) - level) else b
    solved = {}

    def g(x):
        s = solved[x] = mod.solve_point(system, amplitude=float(x), scenario=scenario, harmonics=c.harmonics,
                                        shaker=shaker, guess=near)
        if not s.converged:
            raise ArithmeticError("an amplitude solve on the bracket failed")
        return level_of(s, kind) - level

    try:
        ga, gb = g(lo), g(hi)
        if ga * gb > 0.0:
            return None
        x = brentq(g, lo, hi, xtol=1e-12 * hi, rtol=1e-12)
    except (ArithmeticError, ValueError):
        return None
    return solved.get(x) or solved[min(solved, key=lambda y: abs(y - x))]


def _found(s: PeriodicSolution) -> bool:
    """An orbit was found: converged, or (hb, harmonics auto) short only of the tolerance asked."""
    return s.converged or s.status is Status.TOLERANCE_NOT_MET


def _same(a: PeriodicSolution, b: PeriodicSolution) -> bool:
    return (abs(a.omega - b.omega) <= SAME_ORBIT * b.omega
            and abs(a.amplitude - b.amplitude) <= SAME_ORBIT * max(b.amplitude, 1e-300))


def orbits_at(solver: str, system, kind: str, level: float, *, scenario: str = "baseline",
              harmonics: int | str = 15, tol: float | None = None, shaker=None, options=None,
              progress=None, announce=None) -> Catalogue:
    """Every orbit of ``solver``'s curve at ``kind`` (``"amplitude"``, ``"force"``,
    ``"voltage"``) = ``level``, each solved exactly at ``harmonics`` from the curve's nearer
    orbit of its crossing (module docstring). ``harmonics="auto"`` (hb, with ``tol``): the
    curve is followed from N_h = 15 and each orbit solved to the tolerance (``hb.refine``)."""
    if kind not in LEVELS:
        raise InputError(f"level kind must be one of {', '.join(LEVELS)}, got {kind!r}")
    c = curve(solver, system, scenario=scenario, harmonics=15 if harmonics == "auto" else harmonics, shaker=shaker,
              top=2.0 * level if kind == "amplitude" and level > amplitude_range(system)[1] else None,
              progress=progress, announce=announce)
    mod = REGISTRY[solver].load()
    extra = ({} if options is None else {"options": options}) | ({} if tol is None else {"tol": tol})
    found: list[Orbit] = []
    pieces = [("up", [s for s in c.up if s.converged])]
    if c.down is not None:
        pieces.append(("down", [s for s in c.down if s.converged]))
    pieces = [(name, _refined(system, c, pts, kind, level)) for name, pts in pieces]
    bases: list = []   # each orbit at the curve's own N_h: what tells two crossings apart
    for piece, pts in pieces:
        for i, j in _crossings(pts, kind, level):
            a, b = pts[i], pts[j]
            base = _land(mod, system, c, a, b, kind, level, scenario, shaker, options)
            sol, why = base, ""
            if _found(base) and (harmonics != c.harmonics or tol is not None):
                # the requested N_h (or tolerance) from the curve's orbit of this crossing
                sol = mod.solve_point(system, scenario=scenario, harmonics=harmonics, shaker=shaker,
                                      guess=base, **{kind: level}, **extra)
                if _found(sol) and abs(sol.omega - base.omega) > TRUNCATION_SLACK * base.omega:
                    why = (f"at N_h = {harmonics} Newton from this crossing's orbit at N_h = {c.harmonics} "
                           f"(omega {base.omega:.6g} rad/s) went to omega {sol.omega:.6g} rad/s")
                elif _found(sol) and any(_same(sol, o.solution) for o in found if _found(o.solution)):
                    why = (f"at N_h = {harmonics} this crossing's orbit (omega {base.omega:.6g} rad/s at "
                           f"N_h = {c.harmonics}) merges with an orbit already listed")
            elif not _found(base):
                why = (f"Newton from the curve's orbits at X1 = {a.amplitude:.6g} and {b.amplitude:.6g} m "
                       f"(omega {a.omega:.6g}, {b.omega:.6g} rad/s) did not land on the crossing between them"
                       + ("" if base.converged else f": {base.status.value}"))
            if _found(base) and any(_same(base, o) for o in bases if _found(o)):
                continue   # the same crossing reached from the other continuation
            if why:   # say so rather than report the orbit Newton found elsewhere
                sol = replace(sol, settings={**sol.settings, "message": why},
                              status=Status.JUMPED if sol.converged else sol.status)
            bases.append(base)
            found.append(Orbit(solution=sol, branch=len(found) + 1, piece=piece))
    return Catalogue(kind=kind, level=level, curve=c, system=system, orbits=tuple(found))

