"""Monodromy matrix and parameter sensitivities of the period map against finite differences;
Floquet multipliers of a linear oscillator against the closed form."""
import numpy as np
import pytest
from numba import njit

from shooting.engine._rk import APPLY_SIG
from shooting.engine.integrator import IntegratorOptions, integrate
from shooting.orbit.floquet import is_stable, multipliers
from shooting.orbit.period import period_map
from shooting.plant import _layout as L
from shooting.plant._structure import apply_event
from shooting.plant.model import StructureModel
from period_fd import period_and_jacobians
from systems import make_system
from systems.errors import InputError

OPT = IntegratorOptions(rtol=1e-13, atol=1e-13)
# central differences with step 1e-6: truncation ~1e-12 * third derivative, rounding ~1e-13/1e-6
FD_STEP = 1e-6
FD_TOL = 1e-7

CASES = {  # a period with every kind of switching event of the system
    "duffing": ([0.0, 0.3], 0.95, 0.02),
    "contact": ([0.1, 1.2], 1.1, 0.1),
    "jenkins": ([0.0, 0.3, 0.0], 3.0, 0.2),
    "duffing2dof": ([0.0, 0.0, 0.3, 0.2], 1.0, 0.02),
}


@pytest.mark.parametrize("name", list(CASES))
def test_sensitivities_match_finite_differences(name):
    y0, om, F = CASES[name]
    model = StructureModel.from_system(make_system(name))
    r, J, Ja = period_and_jacobians(model, y0, om, F)
    if name != "duffing" and name != "duffing2dof":
        assert r.stats.events >= 2
    assert np.abs(J - Ja).max() < FD_TOL * max(1.0, np.abs(J).max())


@njit(APPLY_SIG)
def _apply_without_jump(tau, u, fp, ip, modes, k):
    """``shooting.plant._structure.apply_event`` with the saltation left out (the mode switches, the
    sensitivities pass the event unchanged)."""
    ip0 = ip.copy()
    ip0[L.IP_NPAR] = 0
    apply_event(tau, u, fp, ip0, modes, k)


def test_saltation_matters_for_jenkins():
    """From a slipping start (the slider on its limit, the mass moving away): the monodromy in
    the free coordinates (``w`` follows ``x``) matches central differences of the period map
    with the jump term at stick -> slip (``w'`` from 0 to ``x'``), and fails without it
    (measured: 3e-10 with it, 0.12 without, of entries up to 0.67)."""
    model = StructureModel.from_system(make_system("jenkins"))
    k_T, f_s = model.element_parameters(0)
    y0 = np.array([f_s / k_T + 1e-3, 0.3, 0.0])    # the spring beyond the slip force: projected
    om, F = 3.0, 0.2
    r = period_map(model, y0, om, (1,), [F], harmonics=1, sensitivities=True, options=OPT)
    assert r.modes0[0] == 1                          # it slips at tau = 0 ...
    assert r.modes_end[model.n_modes] >= 2           # ... sticks and slips again
    # the directions along which the start keeps slipping: x(0) carrying w(0) along; v(0)
    E = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])

    def y_end(y):
        return period_map(model, y, om, (1,), [F], harmonics=1, sensitivities=False,
                          options=OPT).y_end

    fd = np.empty((model.n_y, 2))
    for j in range(2):   # along the directions: the slider stays on its limit (SLIP_SNAP)
        e = FD_STEP * E[:, j]
        fd[:, j] = (y_end(r.y0 + e) - y_end(r.y0 - e)) / (2 * FD_STEP)
    with_jump = r.monodromy @ E
    assert np.abs(with_jump - fd).max() < FD_TOL * np.abs(fd).max()

    from shooting.plant import _structure

    fp, ip = model.params(om, (1,), [F], harmonics=None, sensitivities=True)
    u0 = np.zeros(model.n_y * (1 + model.n_par(1)))
    u0[:model.n_y] = r.y0
    u0[model.n_y:].reshape(model.n_y, -1)[:, :model.n_y] = np.eye(model.n_y)
    modes = model.consistent_state(r.y0)[1]
    u, _, stats = integrate(_structure.rhs, _structure.events, _apply_without_jump,
                            model.n_modes, model.n_y, 0.0, 2 * np.pi, u0, fp, ip, modes,
                            options=OPT)
    assert stats.ok and np.allclose(u[:model.n_y], r.y_end, rtol=0.0, atol=1e-11)
    without_jump = u[model.n_y:].reshape(model.n_y, -1)[:, :model.n_y] @ E
    assert np.abs(without_jump - fd).max() > 1e3 * FD_TOL * np.abs(fd).max()


def test_floquet_multipliers_of_linear_oscillator():
    m, c, k = 2.0, 0.3, 5.0
    sys_ = make_system("duffing", m=m, c=c, k=k, k_nl=0.0)
    model = StructureModel.from_system(sys_)
    om = 1.7
    r = period_map(model, [0.1, 0.0], om, (1,), [1.0], harmonics=1, sensitivities=True,
                   options=OPT)
    wn = np.sqrt(k / m)
    z = c / (2 * np.sqrt(k * m))
    wd = wn * np.sqrt(1 - z**2)
    T = 2 * np.pi / om
    expected = np.exp((-z * wn + 1j * wd * np.array([1, -1])) * T)
    mu = multipliers(r.monodromy)
    assert np.allclose(np.sort_complex(mu), np.sort_complex(expected), rtol=1e-11, atol=1e-12)
    assert is_stable(mu, 0.0)


def test_stability_flag():
    assert not is_stable(np.array([1.01, 0.5]), 1e-6)
    assert is_stable(np.array([1.0 + 1e-8]), 1e-6)
    with pytest.raises(InputError, match="tol must be non-negative"):
        is_stable(np.array([0.5]), -1.0)


def test_sensitivities_need_event_location():
    model = StructureModel.from_system(make_system("contact"))
    with pytest.raises(InputError, match="locate_events"):
        period_map(model, [0.1, 1.2], 1.1, (1,), [0.1], harmonics=1, sensitivities=True,
                   options=IntegratorOptions(locate_events=False))
