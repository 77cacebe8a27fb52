"""shooting, experimental conditions (paper Section 6): the stability-sized fixed step, the
linear structure on the shaker in closed form, the level forms, the record, validation."""
import numpy as np
import pytest

import shooting
import shooting.orbit.ec as ec
import shooting.plant.shaker as shaker
from shooting import ShootingOptions
from shooting.orbit.ec import ec_period
from shooting.plant.shaker import ShakerModel, _stability_radius
from shooting.engine.integrator import IntegratorOptions
from systems import Status, make_shaker, make_system
from systems.errors import InputError

DP54_REAL_AXIS = 3.3066     # Dormand-Prince 5(4) stability interval [-3.3066, 0] (literature)
CLOSED = 1e-10              # a linear orbit against its closed form (Newton tol 1e-10, scaled)
STEP_AGREE = 1e-10          # one orbit at two stability-sized steps


def test_stability_radius_of_dp54_on_the_real_axis():
    assert _stability_radius("DP54", np.array([-1.0 + 0j])) == pytest.approx(DP54_REAL_AXIS, abs=1e-3)


def test_step_beyond_the_stability_limit_blows_up():
    """The sizing is not conservative by accident: 1.3 times the limit diverges in one period."""
    model = ShakerModel.from_system(make_system("duffing"), make_shaker())
    omega = 1.0
    h = _stability_radius("DOP853", model.linear_eigenvalues() / omega)
    y0 = np.array([0.0, 0.01, 0.0, 0.0, 0.0])
    good = ec_period(model, y0, omega, (1.0, 0.0), harmonics=1,
                     options=IntegratorOptions(fixed_step=0.8 * h, max_steps=10**6))
    assert good.stats.ok and np.all(np.abs(good.y_end) < 1.0)
    bad = ec_period(model, y0, omega, (1.0, 0.0), harmonics=1,
                    options=IntegratorOptions(fixed_step=1.3 * h, max_steps=10**6))
    assert not bad.stats.ok or not np.all(np.abs(bad.y_end) < 1.0)


def _linear_closed_form(system, sh, X):
    """Linear SDOF: quadrature of the stinger force at omega_n = sqrt(k/m), F = c omega X, and
    V = (F + Z X_1) / T with the shaker's impedances (shaker.md)."""
    m, c, k = system.M[0, 0], system.C[0, 0], system.K[0, 0]
    w = np.sqrt(k / m)
    S = sh.k_s2 + 1j * w * sh.c_s2
    E = sh.R + 1j * w * sh.L
    Da = -w**2 * sh.m_a + 1j * w * sh.c_s1 + sh.k_s1 + 1j * w * sh.G**2 / E
    Z, T = S * Da / (S + Da), S * sh.G * sh.G_A / (E * (S + Da))
    F = c * w * X
    return w, F, (F + Z * (-1j * X)) / T


@pytest.mark.parametrize("preset", ["sandia_50lbf", "bk4809"])
def test_linear_structure_in_closed_form(preset):
    system = make_system("duffing", k_nl=0.0)
    sh = make_shaker(preset)
    X = 0.01       # the low end of the range: solved from the linear guess, no marching
    sol = shooting.solve_point(system, amplitude=X, scenario="ec", shaker=sh)
    w, F, V = _linear_closed_form(system, sh, X)
    assert sol.converged and sol.scenario == "ec"
    assert sol.omega == pytest.approx(w, rel=CLOSED)
    assert sol.force_amplitude == pytest.approx(F, rel=CLOSED)
    vc, vs = sol.signals["voltage"]
    assert vc[1] - 1j * vs[1] == pytest.approx(V, rel=CLOSED)
    np.testing.assert_allclose(np.hypot(sol.f_cos[2:, 0], sol.f_sin[2:, 0]), 0.0, atol=CLOSED * F)
    assert sol.x_cos[1, 0] == pytest.approx(0.0, abs=CLOSED * X)
    assert sol.f_sin[1, 0] == pytest.approx(0.0, abs=CLOSED * F)
    assert sol.stable is True


def test_level_forms_and_step_halving(monkeypatch):
    system = make_system("duffing")
    a = shooting.solve_point(system, amplitude=0.01, scenario="ec")
    assert a.converged and set(a.signals) == {"voltage", "armature", "current"}
    V = float(np.hypot(a.signals["voltage"][0][1], a.signals["voltage"][1][1]))
    b = shooting.solve_point(system, voltage=V, scenario="ec", guess=a)
    c = shooting.solve_point(system, force=a.force_amplitude, scenario="ec", guess=a)
    for s in (b, c):
        assert s.converged and s.amplitude == pytest.approx(0.01, rel=1e-9)
    monkeypatch.setattr(shaker, "STABILITY_SAFETY", 0.4)
    half = shooting.solve_point(system, amplitude=0.01, scenario="ec", guess=a)
    assert half.settings["steps"] >= 1.9 * a.settings["steps"]
    assert half.omega == pytest.approx(a.omega, rel=STEP_AGREE)
    assert half.force_amplitude == pytest.approx(a.force_amplitude, rel=STEP_AGREE)


@pytest.mark.parametrize("kwargs, match", [
    (dict(scenario="ec"), "exactly one of amplitude, force or voltage"),
    (dict(scenario="ec", amplitude=0.1, voltage=1.0), "exactly one"),
    (dict(scenario="ec", voltage=-1.0), "voltage must be positive"),
    (dict(scenario="ec", voltage=1e40), "voltage must be of magnitude in"),
    (dict(scenario="ec", amplitude=0.1, shaker=1.0), "shaker must be a systems.ShakerParams"),
    (dict(amplitude=0.1, shaker=make_shaker()), "apply only to scenario 'ec'"),
])
def test_validation(kwargs, match):
    with pytest.raises(InputError, match=match):
        shooting.solve_point(make_system("duffing"), **kwargs)


def test_continuation_records():
    br = shooting.continuation(make_system("duffing"), scenario="ec", start_amplitude=0.01,
                               stop_amplitude=0.05, options=ShootingOptions(step=0.01, max_step=0.02))
    assert br.stop is Status.TARGET_REACHED and len(br) >= 3
    assert all(s.scenario == "ec" and s.converged for s in br)


def test_march_steps_are_sized_by_the_amplitude_they_start_from(monkeypatch):
    """Issue 11: sized by the range alone, a voltage solve's first step from X = 0.001 m went to
    0.101 m, and the level solve started between those orbits. Every step is at most
    ``MAX_STEP_RATIO`` of the amplitude it leaves, so the bracket of a level is that close too."""
    import shooting.orbit.ec_api as ec_api

    def easy(model, guess, level, value, harmonics, options):   # every correction converges
        return ec.ECResult(point=guess, status=Status.CONVERGED, residual=0.0, iterations=1,
                           period=None, floquet=None, stable=None, step=0.0)

    monkeypatch.setattr(ec_api, "_solve", easy)
    system = make_system("jenkins")
    out, _ = ec_api._march(system, ec_api._model(system, None), 15, ShootingOptions(), 1e-3,
                           5.0, max_points=60)
    x = np.array(out.amplitudes)
    assert x[1] == pytest.approx(1e-3 * (1 + ec_api.MAX_STEP_RATIO), rel=1e-12)
    assert np.all(x[1:] / x[:-1] <= 1 + ec_api.MAX_STEP_RATIO + 1e-12)
    # once the range's own step is the smaller, it rules (ShootingOptions.max_step of 5 m)
    assert np.diff(x).max() == pytest.approx(0.05 * (5.0 - 1e-3), rel=1e-12)


@pytest.mark.parametrize("omega", [0.3, 0.95, 2.0])
def test_fixed_step_from_the_radius_in_time(omega):
    """The stability radius computed once in time and scaled by omega is the radius of the
    eigenvalues in tau (bit for bit here), step count included."""
    m = ShakerModel.from_system(make_system("duffing"), make_shaker())
    direct = shaker.STABILITY_SAFETY * _stability_radius("DOP853", m.linear_eigenvalues() / omega)
    assert m.fixed_step(omega, "DOP853") == pytest.approx(2.0 * np.pi / np.ceil(2.0 * np.pi / direct), rel=1e-13)
    assert m.fixed_step(omega, "DOP853") == m.fixed_step(omega, "DOP853")
