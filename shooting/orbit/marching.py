"""Natural-parameter continuation in the response amplitude with a secant predictor.

``march`` follows a branch ``X -> z(X)`` of any corrector ``solve(X, guess) -> result`` with
``result.status`` and ``result.point`` (an ``OrbitGuess``): predictor
``z_pred = z_k + (z_k - z_{k-1}) (X_{k+1} - X_k) / (X_k - X_{k-1})``, corrector at fixed
``X_{k+1}``; the step grows by ``GROW`` after an easy correction and halves after a failed one.
It stops at the target amplitude (or a caller's condition), at ``max_points``, or when the step falls below the minimum,
and returns what converged with the ``Status`` that says why it stopped.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from systems.solution import Status

from .solve import OrbitGuess

GROW = 1.5
EASY_ITERATIONS = 4
# An arc point is accepted only when its residual (periodicity of the whole state and the phase
# / level conditions, relative to the orbit's sizes: shooting.orbit.solve._Equations.verify) is below
# ``residual_tol``: at a kink of the period map (slip onset) Newton's steps can vanish while the
# residual stays ~1e-3.
# A leap over a corner may change ln omega by at most max(its ln X change, LEAP_OMEGA): the
# sheets of a winding curve lie further apart than that (Jenkins: >= 0.05)
LEAP_OMEGA = 1e-2
# Leaps over corners closer than LEAP_SPACING orbits to the last one form a run, and a run ends
# the march after MAX_LEAP_RUN leaps: an Iwan joint's sliders start slipping one after another
# (two corners one orbit apart at 0.0374 and 0.0377 m), while next to the Duffing separatrix
# leaps one after another crept along a curve the steps could not follow (133 leaps of 1e-5 m,
# 160 s). The Jenkins curve's corners lie >= 40 orbits apart.
LEAP_SPACING = 4
MAX_LEAP_RUN = 3
# A branch followed downward stops when it climbs above RISE_LIMIT times its start (or the
# ``ceiling`` given): near its start it may pass a fold above it (the Jenkins large-slip segment
# from 0.1239 m rises to its fold at 0.1353 m first), while a neighbouring sheet reached past a
# corner climbed to X = 6e6 m.
RISE_LIMIT = 2.0


@dataclass(frozen=True, kw_only=True)
class MarchResult:
    """amplitudes : the converged amplitudes (m).  results : the corrector results there.
    stop : why it stopped.  message : details for the user."""

    amplitudes: tuple
    results: tuple
    stop: Status
    message: str


def _report(progress, x: float, res) -> None:
    """One progress line per accepted point."""
    if progress is not None:
        progress(f"X = {x:.6g} m  omega = {res.point.omega:.10g} rad/s  "
                 f"F1 = {res.point.forces[0]:.6g} N  ({res.iterations} Newton iterations)")


def march(solve: Callable, first, x_start: float, x_stop: float, *, step: float,
          min_step: float, max_step: float, max_points: int, max_ratio: float = math.inf,
          progress: Callable[[str], None] | None = None,
          stop_when: Callable | None = None) -> MarchResult:
    """Continue from the converged ``first`` (at ``x_start``) towards ``x_stop``.

    step, min_step, max_step : amplitude steps (m, > 0).  max_ratio : largest step relative to
    the amplitude it starts from (the steps of a march over decades of X are then sized by the
    orbits they leave, so every guess stays close to its orbit).  max_points : branch length cap.
    stop_when : optional predicate on a converged result that ends the march early
    (``Status.TARGET_REACHED``).
    """
    n_y = first.point.y0.shape[0]
    xs, rs = [x_start], [first]
    direction = 1.0 if x_stop >= x_start else -1.0
    h = min(step, max_step)
    stop, message = Status.TARGET_REACHED, "reached the stop amplitude"
    while direction * (x_stop - xs[-1]) > 1e-14 * abs(x_stop):
        if len(xs) >= max_points:
            stop, message = Status.MAX_POINTS, f"stopped after {max_points} points"
            break
        h = min(h, max_ratio * abs(xs[-1]))
        if h < min_step:
            stop = Status.STEP_TOO_SMALL
            message = f"step {h:.3g} m fell below {min_step:.3g} m after X = {xs[-1]:.6g} m"
            break
        x_next = xs[-1] + direction * h
        if direction * (x_next - x_stop) > 0.0:
            x_next = x_stop
        z = rs[-1].point.vector()
        if len(xs) >= 2 and rs[-2].point.vector().size == z.size:
            z = z + (z - rs[-2].point.vector()) * (x_next - xs[-1]) / (xs[-1] - xs[-2])
        res = solve(x_next, OrbitGuess.from_vector(z, n_y))
        if res.status is not Status.CONVERGED:
            h *= 0.5
            continue
        xs.append(x_next)
        rs.append(res)
        _report(progress, x_next, res)
        if stop_when is not None and stop_when(res):
            message = "the stop condition was met"
            break
        if res.iterations <= EASY_ITERATIONS:
            h = min(h * GROW, max_step)
    return MarchResult(amplitudes=tuple(xs), results=tuple(rs), stop=stop, message=message)


@dataclass(frozen=True, kw_only=True)
class ArcStep:
    """Step control of :func:`arc`: lengths in the space ``(ln X, ln omega, ln(F_1 + floor))``,
    ``max_turn`` the largest turn (rad) of the secant direction between two steps,
    ``residual_tol`` the largest accepted residual (relative; see ``_good``)."""

    step: float
    min_step: float
    max_step: float
    max_turn: float
    residual_tol: float


def _plane(x: float, r, f_floor: float):
    return np.array([np.log(x), np.log(r.point.omega), np.log(abs(r.point.forces[0]) + f_floor)])


def _turn(a, b) -> float:
    c = a @ b / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def _good(res, residual_tol: float) -> bool:
    return res.status is Status.CONVERGED and res.residual <= residual_tol


def _leap(solve, amplitude, rs, ps, control: ArcStep, force_floor: float):
    """Past a corner where the corrector fails at every short step, try solves at growing
    distances ``h = 4^k min_step`` (up to ``max_step``) ahead of the last orbit: in X along the
    secant's X direction, then in omega along its omega direction. Such a corner is slip onset:
    the slip interval grows like the square root of the amplitude excess, and Newton from the
    stuck side converges onto the kink of the period map instead; where a slip interval
    nucleates at a fold in X (the Jenkins curve at (0.1879 m, 0.697 rad/s)) no amplitude ahead
    has an orbit, and a step in omega passes. Accepted: the first good orbit whose secant turns
    by less than pi/2 and whose other coordinate (omega after an X step, X after an omega step)
    changed (relatively) less than the step, or than ``LEAP_OMEGA``; a larger change is a
    neighbouring sheet of a winding curve. Returns ``(X, result, p)`` or None."""
    n_y = rs[-1].point.y0.shape[0]
    d = ps[-1] - ps[-2]
    for k, other in ((0, 1), (1, 0)):
        h = 4.0 * control.min_step
        while h <= control.max_step:
            target = float(np.exp(ps[-1][k] + np.sign(d[k]) * h))
            g = OrbitGuess.from_vector(rs[-1].point.vector(), n_y)
            res = (solve("amplitude", target, g) if k == 0 else
                   solve("omega", target, OrbitGuess(y0=g.y0, omega=target, forces=g.forces)))
            if _good(res, control.residual_tol):
                x = target if k == 0 else float(amplitude(res))
                p = _plane(x, res, force_floor)
                if _turn(p - ps[-1], d) < 0.5 * np.pi and abs(p[other] - ps[-1][other]) < max(h, LEAP_OMEGA):
                    return x, res, p
            h *= 4.0
    return None


def _land(solve, x_stop: float, x_a: float, a, x_b: float, b, residual_tol: float):
    """The amplitude solve at ``x_stop`` from the point interpolated between the orbits ``a``
    (at ``x_a``) and ``b`` (at ``x_b``) on either side of it; None unless it is good."""
    va, vb = a.point.vector(), b.point.vector()
    s = (x_stop - x_a) / (x_b - x_a)
    z = va + s * (vb - va) if va.size == vb.size else vb
    land = solve("amplitude", x_stop, OrbitGuess.from_vector(z, b.point.y0.shape[0]))
    return land if _good(land, residual_tol) else None


def arc(solve: Callable, amplitude: Callable, first, x_start: float, x_stop: float, *, control: ArcStep,
        force_floor: float, max_points: int, progress: Callable[[str], None] | None = None,
        stop_when: Callable | None = None, ceiling: float | None = None) -> MarchResult:
    """Follow the curve through the converged ``first`` (at ``x_start``) past folds in X, until
    the amplitude crosses ``x_stop``; followed downward, it stops (``BOUNDARY``) above
    ``ceiling`` (m; default ``RISE_LIMIT`` times ``x_start``).

    Each step predicts along the secant of the last two points in ``p = (ln X, ln omega,
    ln(F_1 + force_floor))`` by ``h`` (``force_floor`` > 0, N: below it force changes count as
    absolute ones, so a force growing from nearly nothing, as friction damping does at slip
    onset, does not dominate the step) and corrects with the parameter that changes most along it held at its
    predicted value: the amplitude (``solve("amplitude", X, guess)``), omega
    (``solve("omega", omega, guess)``) or the force (``solve("force", F_1, guess)``, the guess
    carrying it); the curve's tangent always has a component in one of them, so folds in X are
    passed at fixed omega or force. ``amplitude(result)`` is the orbit's X; F_1 > 0 on the curve.
    A step is rejected and halved when the corrector fails or the secant turns by more than
    ``max_turn``: where the curve winds, a corrector landing on a neighbouring sheet turns the
    secant sharply, and a shorter step brings it back onto its own. An accepted step grows by
    ``GROW`` after an easy correction; below ``min_step`` a leap over a corner is tried
    (:func:`_leap`, noted in the message). The step crossing ``x_stop`` is replaced by an
    amplitude solve exactly there (a failed one halves the step). Returns a
    :class:`MarchResult` whose ``stop`` says why it ended (``TARGET_REACHED``, ``MAX_POINTS``,
    ``STEP_TOO_SMALL``).
    """
    n_y = first.point.y0.shape[0]
    xs, rs = [x_start], [first]
    ps = [_plane(x_start, first, force_floor)]
    notes = []
    up = x_stop >= x_start
    h = min(control.step, control.max_step)
    last_leap, leap_run = -LEAP_SPACING, 0
    top = RISE_LIMIT * x_start if ceiling is None else ceiling
    while True:
        if len(xs) >= max_points:
            return MarchResult(amplitudes=tuple(xs), results=tuple(rs), stop=Status.MAX_POINTS,
                               message=f"stopped after {max_points} points" + "".join(notes))
        if h < control.min_step:
            # a few corners in a row are passed; more creep along a curve the steps cannot follow
            near = len(xs) - last_leap < LEAP_SPACING
            leap_run = leap_run + 1 if near else 1
            leapt = (_leap(solve, amplitude, rs, ps, control, force_floor)
                     if len(xs) > 1 and leap_run <= MAX_LEAP_RUN else None)
            last_leap = len(xs)
            if leapt is None:
                return MarchResult(amplitudes=tuple(xs), results=tuple(rs), stop=Status.STEP_TOO_SMALL,
                                   message=f"step {h:.3g} fell below {control.min_step:.3g} after "
                                           f"X = {xs[-1]:.6g} m, omega = {rs[-1].point.omega:.6g} rad/s"
                                           + "".join(notes))
            if (leapt[0] - x_stop) * (xs[-1] - x_stop) <= 0.0:
                # leapt over the target: land on it between the last orbit and the leap's
                land = _land(solve, x_stop, xs[-1], rs[-1], leapt[0], leapt[1],
                             control.residual_tol)
                if land is None:
                    return MarchResult(amplitudes=tuple(xs), results=tuple(rs),
                                       stop=Status.STEP_TOO_SMALL,
                                       message=f"leapt from X = {xs[-1]:.6g} m past the stop "
                                               f"amplitude and could not land on it"
                                               + "".join(notes))
                xs.append(x_stop)
                rs.append(land)
                return MarchResult(amplitudes=tuple(xs), results=tuple(rs),
                                   stop=Status.TARGET_REACHED,
                                   message="reached the stop amplitude after a leap over a "
                                           "corner" + "".join(notes))
            notes.append(f"; leapt from X = {xs[-1]:.6g} m to {leapt[0]:.6g} m over a corner")
            xs.append(leapt[0])
            rs.append(leapt[1])
            ps.append(leapt[2])
            h = control.step
            continue
        v = rs[-1].point.vector()
        if len(xs) == 1:
            d = np.array([1.0 if up else -1.0, 0.0, 0.0])
            dv = np.zeros_like(v)
        else:
            d = ps[-1] - ps[-2]
            dv = (v - rs[-2].point.vector()) / np.linalg.norm(d) if v.size == rs[-2].point.vector().size \
                else np.zeros_like(v)
            d = d / np.linalg.norm(d)
        p_pred = ps[-1] + h * d
        guess = OrbitGuess.from_vector(v + h * dv, n_y)
        k = int(np.argmax(np.abs(d)))
        target = float(np.exp(p_pred[k])) - (force_floor if k == 2 else 0.0)
        if k == 0:
            res = solve("amplitude", target, guess)
        elif k == 1:
            res = solve("omega", target, OrbitGuess(y0=guess.y0, omega=target, forces=guess.forces))
        else:
            res = solve("force", target, OrbitGuess(y0=guess.y0, omega=guess.omega,
                                                    forces=np.r_[target, guess.forces[1:]]))
        if not _good(res, control.residual_tol):
            h *= 0.5
            continue
        x_new = float(amplitude(res))
        p_new = _plane(x_new, res, force_floor)
        if len(xs) > 1 and _turn(p_new - ps[-1], d) > control.max_turn:
            h *= 0.5
            continue
        if not up and x_new > top * (1.0 + 1e-9):   # RISE_LIMIT
            return MarchResult(amplitudes=tuple(xs), results=tuple(rs), stop=Status.BOUNDARY,
                               message=f"the branch followed down from X = {x_start:.6g} m rose above "
                                       f"{top:.6g} m (to {x_new:.6g} m) after X = {xs[-1]:.6g} m" + "".join(notes))
        if (x_new - x_stop) * (xs[-1] - x_stop) <= 0.0:
            land = _land(solve, x_stop, xs[-1], rs[-1], x_new, res, control.residual_tol)
            if land is None:
                h *= 0.5  # as a failed corrector: a shorter step crosses closer to the target
                continue
            xs.append(x_stop)
            rs.append(land)
            return MarchResult(amplitudes=tuple(xs), results=tuple(rs), stop=Status.TARGET_REACHED,
                               message="reached the stop amplitude" + "".join(notes))
        xs.append(x_new)
        rs.append(res)
        ps.append(p_new)
        _report(progress, x_new, res)
        if stop_when is not None and stop_when(res):
            return MarchResult(amplitudes=tuple(xs), results=tuple(rs), stop=Status.TARGET_REACHED,
                               message="the stop condition was met" + "".join(notes))
        if res.iterations <= EASY_ITERATIONS:
            h = min(h * GROW, control.max_step)
