"""Natural-parameter continuation in the response amplitude with a secant predictor.

``march`` follows a branch ``X -> z(X)`` of any corrector ``solve(X, guess) -> result`` with
``result.status`` and ``result.point`` (an ``OrbitGuess``): predictor
``z_pred = z_k + (z_k - z_{k-1}) (X_{k+1} - X_k) / (X_k - X_{k-1})``, corrector at fixed
``X_{k+1}``; the step grows by ``GROW`` after an easy correction and halves after a failed one.
It stops at the target amplitude (or a caller's condition), at ``max_points``, or when the step falls below the minimum,
and returns what converged with the ``Status`` that says why it stopped.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from systems.solution import Status

from .solve import OrbitGuess

GROW = 1.5
EASY_ITERATIONS = 4


@dataclass(frozen=True, kw_only=True)
class MarchResult:
    """amplitudes : the converged amplitudes (m).  results : the corrector results there.
    stop : why it stopped.  message : details for the user."""

    amplitudes: tuple
    results: tuple
    stop: Status
    message: str


def march(solve: Callable, first, x_start: float, x_stop: float, *, step: float,
          min_step: float, max_step: float, max_points: int,
          progress: Callable[[str], None] | None = None,
          stop_when: Callable | None = None) -> MarchResult:
    """Continue from the converged ``first`` (at ``x_start``) towards ``x_stop``.

    step, min_step, max_step : amplitude steps (m, > 0).  max_points : branch length cap.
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
        if progress is not None:
            progress(f"X = {x_next:.6g} m  omega = {res.point.omega:.10g} rad/s  "
                     f"F1 = {res.point.forces[0]:.6g} N  ({res.iterations} Newton iterations)")
        if stop_when is not None and stop_when(res):
            message = "the stop condition was met"
            break
        if res.iterations <= EASY_ITERATIONS:
            h = min(h * GROW, max_step)
    return MarchResult(amplitudes=tuple(xs), results=tuple(rs), stop=stop, message=message)
