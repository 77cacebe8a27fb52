"""The frequency form of the phase-resonance Newton and the arc continuation past folds
(``shooting.orbit.solve.phase_resonance(fixed_omega=True)``, ``shooting.orbit.marching.arc``)."""
import importlib
from dataclasses import replace

import numpy as np
import pytest

import shooting
from shooting import ShootingOptions
from shooting.plant.model import StructureModel
from shooting.orbit.solve import OrbitGuess, phase_resonance
from systems import make_system
from systems.solution import Status

arc_module = importlib.import_module("shooting.orbit.marching")

# Newton stops at steps below 1e-10 (1 + |z|): the converged orbits agree to far better than this
SAME_ORBIT = 1e-8
OPTS = ShootingOptions()


def _solve(model, guess, **kw):
    return phase_resonance(model, (1,), guess, integrator=OPTS.integrator, newton_tol=OPTS.newton_tol,
                           max_iterations=OPTS.max_iterations, harmonics=5, **kw)


@pytest.mark.parametrize("name, X", [("duffing", 0.9), ("jenkins", 0.02)])
def test_frequency_form_reproduces_the_amplitude_form(name, X):
    system = make_system(name)
    ref = shooting.solve_point(system, amplitude=X)
    model = StructureModel.from_system(system)
    # start off the orbit: 1 % off in the state and the force, omega held at the reference
    y0 = np.concatenate([ref.x_cos.sum(axis=0), ref.omega * (np.arange(ref.harmonics + 1)[:, None]
                                                             * ref.x_sin).sum(axis=0)])
    y0 = np.concatenate([y0, np.zeros(model.n_y - y0.size)]) * 1.01
    res = _solve(model, OrbitGuess(y0=y0, omega=ref.omega, forces=np.array([1.01 * ref.force_amplitude])),
                 fixed_omega=True)
    assert res.status is Status.CONVERGED
    assert res.point.omega == ref.omega                       # held, not solved for
    assert res.period.x_sin[1, 0] == pytest.approx(X, rel=SAME_ORBIT)
    assert res.point.forces[0] == pytest.approx(ref.force_amplitude, rel=SAME_ORBIT)


def test_arc_follows_a_monotone_backbone_to_the_target():
    br = shooting.continuation(make_system("duffing"), start_amplitude=0.1, stop_amplitude=1.2)
    assert br.stop is Status.TARGET_REACHED and br.amplitude[-1] == pytest.approx(1.2, rel=1e-12)
    assert np.all(np.diff(br.amplitude) > 0) and np.all(np.diff(br.omega) < 0)
    ref = shooting.solve_point(make_system("duffing"), amplitude=1.2, guess=br[-1])
    assert br.omega[-1] == pytest.approx(ref.omega, rel=SAME_ORBIT)


def test_arc_point_acceptance_needs_a_small_residual():
    # Newton's steps can vanish on a kink of the period map with the residual still large:
    # such a point is not an orbit and the continuation must not take it
    class R:
        status = Status.CONVERGED
        residual = 1e-6
        point = OrbitGuess(y0=np.zeros(2), omega=7.0, forces=np.array([1.0]))
    assert not arc_module._good(R, 1e-9)
    R.residual = 1e-15
    assert arc_module._good(R, 1e-9)


def _duffing_arc(x_stop, *, min_step, max_points, fails):
    """Duffing's arc from X = 0.1 m to ``x_stop`` with a corrector that reports a failure
    (MAX_ITERATIONS) whenever ``fails(kind, value, call_number)``."""
    system = make_system("duffing")
    model = StructureModel.from_system(system)
    calls = []

    def solve(kind, value, guess):
        calls.append(value)
        res = _solve(model, guess, amplitude=value if kind == "amplitude" else None,
                     fixed_omega=kind == "omega")
        return replace(res, status=Status.MAX_ITERATIONS) if fails(kind, value, len(calls)) else res

    ref = shooting.solve_point(system, amplitude=0.1)
    first = _solve(model, OrbitGuess(y0=model.state_from_harmonics(ref.omega, ref.x_cos, ref.x_sin),
                                     omega=ref.omega, forces=np.array([ref.force_amplitude])),
                   amplitude=0.1)
    control = arc_module.ArcStep(step=0.02, min_step=min_step, max_step=0.1, max_turn=0.3,
                                 residual_tol=1e-9)
    return arc_module.arc(solve, lambda r: r.period.x_sin[1, 0], first, 0.1, x_stop,
                          control=control, force_floor=1e-3, max_points=max_points)


def test_arc_never_reports_an_overshoot_as_the_target():
    # the step that crosses the stop amplitude is replaced by a solve exactly there; when that
    # solve fails, the crossing point (another amplitude) must not come back as TARGET_REACHED
    x_stop = 0.3
    out = _duffing_arc(x_stop, min_step=1e-6, max_points=500,
                       fails=lambda kind, value, n: kind == "amplitude" and value == x_stop)
    assert out.stop is not Status.TARGET_REACHED and x_stop not in out.amplitudes


def test_arc_lands_on_the_target_after_a_leap_over_it():
    # correctors failing just past the first step (calls 2-6) shrink the step below min_step;
    # the leap that follows jumps over the stop amplitude and must land on it, not run on past it
    x1 = 0.1 * np.exp(0.02)               # the first step's amplitude
    x_stop = x1 * np.exp(0.002)           # between it and the first leap, 4 min_step ahead
    out = _duffing_arc(x_stop, min_step=1e-3, max_points=50,
                       fails=lambda kind, value, n: 2 <= n <= 6)
    assert out.stop is Status.TARGET_REACHED and "leap" in out.message
    assert out.amplitudes[-1] == x_stop and len(out.amplitudes) == 3
    assert out.results[-1].period.x_sin[1, 0] == pytest.approx(x_stop, rel=1e-12)


def test_solve_point_lands_on_the_amplitude_at_tight_tolerances():
    # at rtol = 1e-14 the landing solve's residual (~newton_tol) once exceeded the acceptance
    # threshold and an orbit at X = 0.824 m was returned, converged, for 0.8 m
    sol = shooting.solve_point(make_system("duffing"), amplitude=0.8,
                               options=ShootingOptions(rtol=1e-14, atol=1e-14))
    assert sol.converged and sol.amplitude == pytest.approx(0.8, rel=1e-12)


def test_jenkins_arc_passes_slip_onset_and_the_folds_in_amplitude():
    # from the stuck state: slip onset at F_s / k_T, then the curve winds; the first folds in X
    # lie at X = 0.0281 and 0.0121 m (hb and shooting agree on them to 1e-3). The second fold
    # takes ~20 short steps (it is sharp in (ln X, ln omega, ln F1)): it is the 119th point
    system = make_system("jenkins")
    br = shooting.continuation(system, stop_amplitude=0.03, max_points=140)
    assert all(s.converged for s in br)
    X, w = br.amplitude, br.omega
    turns = np.flatnonzero(np.diff(np.sign(np.diff(X))) != 0) + 1
    assert len(turns) >= 2
    assert X[turns[0]] == pytest.approx(0.0281, rel=1e-2) and w[turns[0]] == pytest.approx(1.74, rel=1e-2)
    assert X[turns[1]] == pytest.approx(0.0121, rel=1e-2) and w[turns[1]] == pytest.approx(1.49, rel=1e-2)
    assert "leapt" in br.message   # over slip onset
