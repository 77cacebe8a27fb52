"""The numba integrator against closed forms and scipy's DOP853, and its option validation."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from shooting.engine.integrator import IntegratorOptions
from shooting.plant.model import StructureModel
from shooting.orbit.period import trajectory
from systems import make_system
from systems.errors import InputError

TIGHT = IntegratorOptions(rtol=1e-13, atol=1e-13)
# acceptance: agreement with solve_ivp(DOP853, rtol 1e-12) to 1e-9 over two periods
SCIPY_AGREEMENT = 1e-9
TAU = np.linspace(0.0, 4.0 * np.pi, 17)[1:]


def test_linear_oscillator_matches_closed_form():
    m, c, k = 1.0, 0.05, 1.0
    sys_ = make_system("duffing", k_nl=0.0)
    model = StructureModel.from_system(sys_)
    y, stats = trajectory(model, [1.0, 0.0], 1.0, (1,), [0.0], TAU, options=TIGHT)
    wn = np.sqrt(k / m)
    z = c / (2 * np.sqrt(k * m))
    wd = wn * np.sqrt(1 - z**2)
    t = TAU  # omega = 1: tau = t
    x = np.exp(-z * wn * t) * (np.cos(wd * t) + z * wn / wd * np.sin(wd * t))
    assert stats.ok and stats.events == 0
    assert np.abs(y[:, 0] - x).max() < 1e-11


def _segmented_scipy(rhs_modes, events_of_mode, switch, y0, mode, omega, t_end):
    """solve_ivp restarted at every switching event: an independent gold standard."""
    t, y, out_y = 0.0, np.array(y0, float), []
    t_eval = TAU / omega
    while t < t_end:
        ev = events_of_mode(mode)
        ev.terminal, ev.direction = True, -1
        te = t_eval[(t_eval > t) & (t_eval <= t_end)]
        sol = solve_ivp(lambda tt, yy: rhs_modes(tt, yy, mode), (t, t_end), y, method="DOP853",
                        rtol=1e-12, atol=1e-12, t_eval=te, events=ev)
        if len(sol.t):
            out_y += list(np.asarray(sol.y).T)
        if sol.status == 1:
            t, y = sol.t_events[0][0], sol.y_events[0][0]
            mode = switch(y, mode)
        else:
            break
    return np.array(out_y)


def test_duffing_trajectory_matches_scipy():
    sys_ = make_system("duffing")
    model = StructureModel.from_system(sys_)
    om, F = 0.95, 0.02
    y, _ = trajectory(model, [0.0, 0.3], om, (1,), [F], TAU, options=TIGHT)
    sol = solve_ivp(lambda t, u: [u[1], F * np.cos(om * t) - 0.05 * u[1] - u[0] + 0.5 * u[0] ** 3],
                    (0, TAU[-1] / om), [0.0, 0.3], method="DOP853", rtol=1e-12, atol=1e-12,
                    t_eval=TAU / om)
    assert np.abs(sol.y.T - y).max() < SCIPY_AGREEMENT


def test_contact_trajectory_matches_segmented_scipy():
    model = StructureModel.from_system(make_system("contact"))
    om, F = 1.2, 0.1

    def f(t, u, mode):
        fn = 5.0 * (u[0] - 0.5) if mode else 0.0
        return [u[1], F * np.cos(om * t) - 0.05 * u[1] - u[0] - fn]

    def ev(mode):
        return lambda t, u: (0.5 - u[0]) if mode == 0 else (u[0] - 0.5)

    ref = _segmented_scipy(f, ev, lambda y, mo: 1 - mo, [0.0, 1.2], 0, om, TAU[-1] / om)
    y, stats = trajectory(model, [0.0, 1.2], om, (1,), [F], TAU, options=TIGHT)
    assert stats.events >= 2
    assert np.abs(ref - y).max() < SCIPY_AGREEMENT


def test_jenkins_trajectory_matches_segmented_scipy():
    sys_ = make_system("jenkins")
    el = sys_.elements[0]
    kT, Fs = el.k_T, el.slip_force
    model = StructureModel.from_system(sys_)
    om, F = 3.0, 0.2

    def f(t, u, mode):
        fT = kT * (u[0] - u[2]) if mode == 0 else mode * Fs
        return [u[1], F * np.cos(om * t) - 0.01 * u[1] - u[0] - fT, u[1] if mode else 0.0]

    def ev(mode):
        if mode == 0:
            return lambda t, u: Fs - abs(kT * (u[0] - u[2]))
        return lambda t, u: mode * u[1]

    def switch(y, mode):
        return (1 if y[0] > y[2] else -1) if mode == 0 else 0

    ref = _segmented_scipy(f, ev, switch, [0.0, 0.1, 0.0], 0, om, TAU[-1] / om)
    y, stats = trajectory(model, [0.0, 0.1, 0.0], om, (1,), [F], TAU, options=TIGHT)
    assert stats.events >= 4
    assert np.abs(ref - y).max() < SCIPY_AGREEMENT


def test_fixed_step_counts_steps():
    model = StructureModel.from_system(make_system("duffing"))
    _, stats = trajectory(model, [0.0, 0.3], 1.0, (1,), [0.0], [2 * np.pi],
                          options=IntegratorOptions(fixed_step=2 * np.pi / 40))
    assert stats.steps == 40 and stats.rejected == 0


def test_step_limit_reports_status():
    model = StructureModel.from_system(make_system("duffing"))
    _, stats = trajectory(model, [0.0, 0.3], 1.0, (1,), [0.0], [2 * np.pi],
                          options=IntegratorOptions(max_steps=3))
    assert not stats.ok and stats.status == 1


@pytest.mark.parametrize("kwargs, match", [
    (dict(rtol=0.0), "rtol must be positive"),
    (dict(atol=1e-17), "atol must be >= 1e-15"),
    (dict(tableau="RK4"), "tableau must be one of"),
    (dict(fixed_step=-1.0), "fixed_step must be positive"),
    (dict(max_steps=0), "max_steps must be >= 1"),
    (dict(first_step=0.0), "first_step must be positive"),
])
def test_integrator_options_validation(kwargs, match):
    with pytest.raises(InputError, match=match):
        IntegratorOptions(**kwargs)


def test_model_parameter_validation():
    model = StructureModel.from_system(make_system("duffing"))
    with pytest.raises(InputError, match="omega must be positive"):
        model.params(-1.0, (1,), [1.0], harmonics=3, sensitivities=False)
    with pytest.raises(InputError, match="one entry per forced harmonic"):
        model.params(1.0, (1, 3), [1.0], harmonics=3, sensitivities=False)
    with pytest.raises(InputError, match="initial state"):
        model.consistent_state([0.0, 1.0, 2.0])
    with pytest.raises(InputError, match="t1 must exceed t0"):
        trajectory(model, [0.0, 0.1], 1.0, (1,), [0.0], [0.0], options=TIGHT)
