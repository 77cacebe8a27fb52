"""The a-posteriori periodicity check of every orbit ``shooting`` reports (issue 11).

Whatever the unknowns of a Newton solve are (a slider's ``w(0)`` may be slaved to ``x(0)`` or
held, ``StructureModel.free_mask``), a converged orbit is verified on the **whole** state of the
pass that records it: the defect ``|y_i(2 pi) - y_i(0)| / s_i`` of every component ``i``
(structure, sliders, shaker states), ``s_i`` the component's natural size plus ``atol``. The
slider positions are compared as they are, whatever their modes at both ends: a stick/slip mode
is a function of the state (contact closed iff ``x >= x_g``; a slider slips iff its spring force
is at the slip limit and the mass moves away from it, and one held at the limit in stick
slips at once), so ``y(2 pi) = y(0)`` means that the next period repeats this one, and a slider
that slips at ``tau = 0`` and ends the period stuck elsewhere shows as a defect of its ``w``.

Tolerance: ``max(FACTOR * max(rtol, atol), newton_tol)`` of ``|dy_i| / (s_i + floor)``, the floor
of :func:`size_floor` (an absolute defect below ``newton_tol`` passes). Measured on the converged baseline
orbits of ``shooting.continuation`` at the default tolerances (``rtol = atol = 1e-12``): Duffing
(73 solves) at most 1.1e-11, contact (54) 5.1e-12, Jenkins (375) 1.9e-10, so 1e-9 leaves a
factor 5 above the worst; the orbit of issue 11 (Jenkins, EC, 1.3 V) had 0.26.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np


FACTOR = 1e3


def tolerance(rtol: float, atol: float, newton_tol: float) -> float:
    """The largest defect (relative to each component's size) of a periodic orbit."""
    return max(FACTOR * max(rtol, atol), newton_tol)


def size_floor(atol: float, newton_tol: float) -> float:
    """What is added to every component's size (m, m/s) before the defect is divided by it:
    ``newton_tol / tolerance``, so that an absolute defect below ``newton_tol`` always passes.

    The integrator's ``atol`` is absolute, so a component whose size is far below the orbit's
    (a joint's relative motion, a small orbit) returns only to about the number of steps times
    ``atol`` (measured: 2.0e-11 m/s on a component of 8e-3 m/s, 23 steps, for any Newton
    tolerance); and Newton's own test ``|dz_i| <= newton_tol (1 + |z_i|)`` is absolute below 1.
    A defect under ``newton_tol`` is below what the solve resolves, not a sign of a non-orbit
    (issue 11's slider: 1.6e-3 m)."""
    return max(atol, newton_tol / tolerance(0.0, atol, newton_tol))


def structure_scales(model, h_cos, h_sin, omega: float) -> np.ndarray:
    """Natural sizes ``(n_y,)`` of ``[x, v, w]`` of an orbit with the displacement harmonics
    ``h_cos, h_sin`` (N, n) (m; harmonics 1..N, no mean) at omega (rad/s): per DOF the sum of
    the harmonic amplitudes ``A = sum_h |X_h|`` (a bound of ``|x - mean|``), ``omega sum_h h
    |X_h|`` for its velocity, and a slider the ``A`` of its DOF (it moves no more than its
    DOF)."""
    s = _weights(h_cos.shape[0]) @ np.hypot(h_cos, h_sin)
    s[1] *= omega
    if model.n_sliders == 0:
        return s.ravel()
    return np.concatenate([s.ravel(), s[0, model.slider_dof]])


@lru_cache(maxsize=16)
def _weights(N: int) -> np.ndarray:
    """``[[1 ...], [1, 2, ..., N]]``: the sums ``sum_h |X_h|`` and ``sum_h h |X_h|``."""
    w = np.ones((2, N))
    w[1] = np.arange(1, N + 1)
    w.setflags(write=False)
    return w
