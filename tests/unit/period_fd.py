"""The finite-difference check of the period map's sensitivities, shared by the structure and
the element-kit tests: central differences of one period's end state and Fourier record in
``(y0, omega, F_1, F_3)`` against the analytic sensitivities."""
import numpy as np

from shooting.engine.integrator import IntegratorOptions
from shooting.orbit.period import period_map

OPT = IntegratorOptions(rtol=1e-13, atol=1e-13)
FD_STEP = 1e-6
N = 3


def _outputs(model, p):
    r = period_map(model, p[:model.n_y], p[model.n_y], (1, 3), p[model.n_y + 1:], harmonics=N,
                   sensitivities=False, options=OPT)
    return np.concatenate([r.y_end, r.x_cos.ravel(), r.x_sin[1:].ravel()])


def period_and_jacobians(model, y0, om, F):
    """``(r, J_fd, J_analytic)``: the period map from ``y0`` at ``om`` with forces ``F`` and
    ``0.3 F`` at harmonics 1 and 3, and its Jacobian by central differences and analytically."""
    r = period_map(model, y0, om, (1, 3), [F, 0.3 * F], harmonics=N, sensitivities=True, options=OPT)
    p0 = np.concatenate([r.y0, [om, F, 0.3 * F]])
    J = np.empty((_outputs(model, p0).size, p0.size))
    for j in range(p0.size):
        e = np.zeros(p0.size)
        e[j] = FD_STEP * max(1.0, abs(p0[j]))
        J[:, j] = (_outputs(model, p0 + e) - _outputs(model, p0 - e)) / (2 * e[j])
    dc, ds = r.dcoeff()
    Ja = np.vstack([r.sens[:model.n_y], dc.reshape(-1, p0.size), ds[1:].reshape(-1, p0.size)])
    return r, J, Ja
