"""hb against shooting in the experimental-conditions scenario (paper Section 6): the two solvers
implement the shaker independently (coupled harmonic balance vs time integration of the coupled
state), so their agreement checks both. Duffing at N_h = 15 to 1e-8 (omega, F_1, zeta and the
uncontrolled force harmonics, which are not in phase resonance: paper Fig. 11e-f); for contact
and Jenkins the difference shrinks with N_h at the rate the baseline shows in the same test."""
import numpy as np
import pytest

import hb
import shooting
from compare.identifiers import identify
from systems import make_system

AGREE = 1e-8           # acceptance: Duffing, N_h = 15 (hb is spectrally converged there)
PHASE_FLOOR = 1e-6     # harmonics below this fraction of F_1 carry no meaningful phase
PHASE_TOL = 1e-6       # rad, harmonics above the floor
SHRINK = 0.1           # N_h = 7 -> 63: the difference falls by at least a decade (measured: 1.5-4)
BASELINE_FACTOR = 1.0  # EC difference at most the baseline's at every N_h (measured ratio <= 0.8)


@pytest.mark.parametrize("X", [0.3, 1.0, 1.3])
def test_duffing_agrees_at_15_harmonics(X):
    system = make_system("duffing")
    h = hb.solve_point(system, amplitude=X, scenario="ec")
    s = shooting.solve_point(system, amplitude=X, scenario="ec", guess=h)
    assert h.converged and s.converged
    assert s.omega == pytest.approx(h.omega, rel=AGREE)
    assert s.force_amplitude == pytest.approx(h.force_amplitude, rel=AGREE)
    zh, zs = identify(h, system), identify(s, system)
    for key in zh:
        assert zs[key] == pytest.approx(zh[key], rel=AGREE), key
    Fh, Fs = np.hypot(h.f_cos[:, 0], h.f_sin[:, 0]), np.hypot(s.f_cos[:, 0], s.f_sin[:, 0])
    np.testing.assert_allclose(Fs, Fh, rtol=0, atol=AGREE * h.force_amplitude)
    big = Fh > PHASE_FLOOR * h.force_amplitude
    ph, ps = np.arctan2(h.f_sin[big, 0], h.f_cos[big, 0]), np.arctan2(s.f_sin[big, 0], s.f_cos[big, 0])
    np.testing.assert_allclose(np.angle(np.exp(1j * (ps - ph))), 0.0, atol=PHASE_TOL)
    # not in phase resonance: the third force harmonic is neither in phase nor in quadrature
    # with the third displacement harmonic
    lag3 = np.arctan2(h.x_sin[3, 0], h.x_cos[3, 0]) - np.arctan2(h.f_sin[3, 0], h.f_cos[3, 0])
    assert abs(abs(np.angle(np.exp(1j * lag3))) - np.pi / 2) > 1e-3
    for name in ("voltage", "armature", "current"):
        for k in (0, 1):
            np.testing.assert_allclose(s.signals[name][k], h.signals[name][k], rtol=0,
                                       atol=1e-7 * np.abs(h.signals[name][k]).max())


@pytest.mark.parametrize("name,X", [("contact", 1.5), ("jenkins", 0.02)])
def test_nonsmooth_difference_shrinks_with_harmonics_like_the_baseline(name, X):
    """Measured (omega): contact baseline 1.0e-5, 3.8e-7, 1.8e-8, 1.3e-8 at N_h = 7, 15, 31, 63,
    EC 6.1e-7, 2.9e-7, 2.4e-8, 1.3e-8; Jenkins (X = 0.02) baseline 1.2e-3 .. 1.7e-7, EC
    1.1e-6 .. 3.0e-8, not monotone. The shaker clamps the higher displacement harmonics, so the
    EC truncation error is at most the baseline's; both reach the same floor (AFT samples)."""
    system = make_system(name)
    Ns = [7, 15, 31, 63]
    err = {}
    for scenario in ("baseline", "ec"):
        hbs = [hb.solve_point(system, amplitude=X, scenario=scenario, harmonics=N) for N in Ns]
        ref = shooting.solve_point(system, amplitude=X, scenario=scenario, guess=hbs[-1])
        assert ref.converged and all(s.converged for s in hbs)
        err[scenario] = np.array([max(abs(s.omega / ref.omega - 1.0),
                                      abs(s.force_amplitude / ref.force_amplitude - 1.0)) for s in hbs])
    for scenario, e in err.items():
        assert e[-1] < SHRINK * e[0], (scenario, e)
    assert np.all(err["ec"] <= BASELINE_FACTOR * err["baseline"]), err


# Issue 11: Jenkins on the shaker solved from rest at a voltage (the EC march, then the level
# solve) is hb's orbit, and periodic in every state. 1.3 and 1.45 V are where shooting once
# returned other orbits (1.3 V: omega 5.854257, a slider not periodic by 1.6e-3 m).
SWEEP_VOLTAGES = [0.7, 0.9, 1.1, 1.2, 1.3, 1.45, 1.65, 1.9, 2.1, 2.3, 2.55, 2.8]
QUICK_VOLTAGES = (1.3, 1.45)
# The shaker's stiff states (stinger deflection and rate, current) at the stability-sized fixed
# step sit off their values at h -> 0 by ~1e-5 of their size (shooting.pll.ec_loop,
# CAPTURE_REFINEMENT); integrated again from the orbit's y(0) at half the step they relax onto
# the finer solution within the period: measured 7.8e-6 (0.7 V) and 5.2e-6 (1.3 V) for the
# stinger rate, the same at a quarter step. The structure's states keep the periodicity tolerance.
STIFF_STEP_END = 3e-5


def _ec_from_rest(system, V, monkeypatch):
    """``shooting.solve_point`` at ``V`` from rest, and the solver's final ``ECResult``."""
    import shooting.orbit.ec_api as ec_api

    results = []
    solve = ec_api._solve

    def spy(*args):
        results.append(solve(*args))
        return results[-1]

    monkeypatch.setattr(ec_api, "_solve", spy)
    return shooting.solve_point(system, scenario="ec", voltage=V), results[-1]


def _hb_estimate(system, V):
    """hb at N_h = 15 and its own error estimate per quantity (compare.tolerances: the
    difference to N_h = 63 with 4x the AFT samples, times the truncation factor at the slowest
    rate), floored at what both solvers promise."""
    from compare.tolerances import (REFERENCE_HARMONICS, SAMPLE_REFINEMENT, SOLVER_FLOOR,
                                    truncation_factor)
    from hb import HBOptions
    from hb.basis import default_samples

    h = hb.solve_point(system, scenario="ec", voltage=V)
    S = SAMPLE_REFINEMENT * default_samples(REFERENCE_HARMONICS, smooth=False)
    ref = hb.solve_point(system, scenario="ec", voltage=V, harmonics=REFERENCE_HARMONICS,
                         options=HBOptions(n_samples=S), guess=h)
    assert h.converged and ref.converged
    factor = truncation_factor(None, h.harmonics)
    tol = {q: max(SOLVER_FLOOR, factor * abs(getattr(h, q) / getattr(ref, q) - 1.0))
           for q in ("omega", "force_amplitude", "amplitude")}
    return h, tol


@pytest.mark.parametrize("V", [V if V in QUICK_VOLTAGES else pytest.param(V, marks=pytest.mark.slow)
                               for V in SWEEP_VOLTAGES])
def test_jenkins_ec_voltage_from_rest_is_hb_s_orbit_and_periodic_in_every_state(V, monkeypatch):
    from shooting import ShootingOptions
    from shooting.orbit.ec import _scales, _verify, ec_period
    from shooting.plant.shaker import ShakerModel
    from shooting.engine.integrator import IntegratorOptions
    from shooting.orbit.periodicity import structure_scales, tolerance
    from systems import Status, make_shaker

    system = make_system("jenkins")
    s, res = _ec_from_rest(system, V, monkeypatch)
    assert s.status is Status.CONVERGED, s.status.value
    o = ShootingOptions()
    tol = tolerance(o.rtol, o.atol, o.newton_tol)
    model = ShakerModel.from_system(system, make_shaker())
    # periodic in every state: the solver's own record pass ...
    assert _verify(model, res.period, res.point, "voltage", V, o.atol)[1] <= tol
    # ... and one period integrated again at half its fixed step
    fine = IntegratorOptions(fixed_step=0.5 * res.step, max_steps=10**6)
    per = ec_period(model, res.point.y0, res.point.omega, res.point.forces, harmonics=15,
                    options=fine)
    st = model.structure
    scale = np.concatenate([structure_scales(st, per.x_cos[1:], per.x_sin[1:], res.point.omega),
                            _scales(model, per, res.point.omega, res.point.forces, 0.0)[st.n_y:model.n_y]])
    d = np.abs(per.y_end - per.y0) / (scale + o.atol)
    assert d[:st.n_y].max() <= tol and d[st.n_y:].max() <= STIFF_STEP_END, d
    h, tol = _hb_estimate(system, V)
    for q, t in tol.items():
        assert getattr(s, q) == pytest.approx(getattr(h, q), rel=t), (q, t)


def test_cli_jenkins_ec_at_1_3_volts_is_hb_s_orbit(capsys):
    """The command of issue 11 (it returned omega 5.854257, exit 0)."""
    import json

    from compare.cli import main

    code = main(["solve", "jenkins", "--solver", "shooting", "--scenario", "ec", "--voltage",
                 "1.3", "--json"])
    rec = json.loads(capsys.readouterr().out)
    assert code == 0 and rec["converged"]
    h, tol = _hb_estimate(make_system("jenkins"), 1.3)
    assert rec["omega"] == pytest.approx(h.omega, rel=tol["omega"])
    assert rec["omega"] == pytest.approx(5.8466, abs=5e-5)
