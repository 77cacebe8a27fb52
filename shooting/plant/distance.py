"""How far a plant state is from repeating itself, relative to the state's natural sizes: the
periodicity defect of an orbit (``shooting.orbit.periodicity``) and the distance of a simulated
test's captured window from a periodic state (``shooting.pll.experiment``).
"""
from __future__ import annotations

import math


def defect(y0, y_end, scale, atol: float) -> tuple[float, int]:
    """``(max_i |y_end_i - y0_i| / (scale_i + atol), the worst i)``; NaN if a term is not
    finite. (A handful of numbers, once per orbit: Python floats beat numpy's calls.)"""
    d = [abs(b - a) / (s + atol) for a, b, s in zip(y0.tolist(), y_end.tolist(), scale.tolist())]
    if not all(map(math.isfinite, d)):
        return math.nan, -1
    i = max(range(len(d)), key=d.__getitem__)
    return d[i], i


def capture_distance(model, y_start, y_end, samples, decay: float, atol: float) -> tuple[float, int]:
    """How far a captured window of whole periods of a simulated test is from a periodic orbit:
    ``(max_i |y_end_i - y_start_i| / ((1 - decay) (s_i + atol)), the worst i)``.

    y_start, y_end : the plant state (n_p,) at the window's ends (the same excitation phase).
    samples : (S, n_p) plant states inside the window; ``s_i`` is half their range (a slider's:
    its DOF's; ``model`` the ``StructureModel`` of the first components).  decay : the factor
    ``rho^P`` by which a transient decays over the window's P periods: a transient
    ``e rho^k`` leaves ``y_end - y_start = e (rho^P - 1)``, so the quotient is the distance
    ``|e|`` of the window's start from the orbit, relative to the orbit's size.
    """
    s = 0.5 * (samples.max(axis=0) - samples.min(axis=0))
    s[2 * model.n_dof:2 * model.n_dof + model.n_sliders] = s[model.slider_dof]
    return defect(y_start, y_end, (1.0 - decay) * s, (1.0 - decay) * atol)
