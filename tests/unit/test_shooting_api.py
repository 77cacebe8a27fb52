"""Validation errors of the shooting API and the continuation's stop statuses."""
import pytest

import shooting
from shooting import ShootingOptions
from systems import make_system
from systems.errors import InputError
from systems.solution import Status

DUFFING = make_system("duffing")


@pytest.mark.parametrize("kwargs, match", [
    (dict(), "exactly one of amplitude or force"),
    (dict(amplitude=0.1, force=0.1), "exactly one of amplitude or force"),
    (dict(amplitude=-0.1), "amplitude must be positive"),
    (dict(force=0.0), "force must be positive"),
    (dict(amplitude=0.1, scenario="ec", resonant=(1, 3)), "fundamental only"),
    (dict(amplitude=0.1, voltage=1.0), "apply only to scenario 'ec'"),
    (dict(amplitude=0.1, scenario="sweep"), "scenario must be one of"),
    (dict(amplitude=0.1, harmonics=0), "harmonics must be >= 1"),
    (dict(amplitude=0.1, resonant=(3,)), "must contain the fundamental"),
    (dict(amplitude=0.1, resonant=(1, 20)), r"resonant harmonic must be in \[1, 15\]"),
    (dict(amplitude=0.1, options=dict(rtol=1e-9)), "options must be a ShootingOptions"),
    (dict(amplitude=0.1, guess=1.0), "guess must be a PeriodicSolution"),
])
def test_solve_point_validation(kwargs, match):
    with pytest.raises(InputError, match=match):
        shooting.solve_point(DUFFING, **kwargs)


@pytest.mark.parametrize("kwargs, match", [
    (dict(rtol=-1.0), "rtol must be positive"),
    (dict(tableau="euler"), "tableau must be one of"),
    (dict(newton_tol=0.0), "newton_tol must be positive"),
    (dict(max_iterations=0), "max_iterations must be >= 1"),
    (dict(stability_tol=-1.0), "stability_tol must be non-negative"),
    (dict(step=2.0), "step must be a fraction"),
    (dict(min_step=0.5, step=0.1), "min_step must not exceed step"),
    (dict(max_points=1), "max_points must be >= 2"),
    (dict(arc_step=0.0), "arc_step must be positive"),
    (dict(arc_step=0.5, arc_max_step=0.1), r"arc_step must be in \[arc_min_step, arc_max_step\]"),
    (dict(max_turn=2.0), r"max_turn must be in \(0, pi/2\)"),
])
def test_options_validation(kwargs, match):
    with pytest.raises(InputError, match=match):
        ShootingOptions(**kwargs)


@pytest.mark.parametrize("kwargs, match", [
    (dict(start_amplitude=-1.0), "start_amplitude must be positive"),
    (dict(stop_amplitude=0.0), "stop_amplitude must be positive"),
    (dict(max_points=1), "max_points must be >= 2"),
    (dict(progress="print"), "progress must be callable"),
    (dict(guess=1.0), "guess must be a PeriodicSolution"),
    (dict(scenario="ec", shaker="sandia_50lbf"), "shaker must be a systems.ShakerParams"),
])
def test_continuation_validation(kwargs, match):
    with pytest.raises(InputError, match=match):
        shooting.continuation(DUFFING, **kwargs)


def test_continuation_stops_at_max_points_and_reports_progress():
    lines = []
    br = shooting.continuation(DUFFING, max_points=4, progress=lines.append)
    assert br.stop is Status.MAX_POINTS and len(br) == 4 and len(lines) == 3
    assert all(s.converged for s in br)


def test_continuation_passes_amplitude_folds():
    # the Jenkins backbone turns back in amplitude near X = 0.028 m (an internal resonance): the
    # arc continuation passes it at fixed omega / force and keeps only converged orbits
    br = shooting.continuation(make_system("jenkins"), start_amplitude=0.02, stop_amplitude=0.05,
                               max_points=60)
    X = br.amplitude
    assert all(s.converged for s in br) and len(br) == 60
    assert X.max() > 0.028 and X[-1] < X.max() - 1e-4   # went past a fold and back down


def test_guess_from_other_record_converges_fast():
    a = shooting.solve_point(DUFFING, amplitude=0.9)
    b = shooting.solve_point(DUFFING, amplitude=0.9, guess=a)
    assert b.converged and b.settings["newton_iterations"] <= 3


def test_undamped_system_converges_to_the_free_oscillation():
    """c = 0: the linear guess's H is infinite at resonance; the guess is the mode in quadrature
    with F = 0, and the orbit is the conservative one. Independent checks: hb on the same system
    (N_h 15, truncation far below 1e-9 at X = 0.5 m) and F1 -> 0 to the solver's tolerance."""
    import hb

    system = make_system("duffing", c=0.0)
    sol = shooting.solve_point(system, amplitude=0.5)
    ref = hb.solve_point(system, amplitude=0.5, harmonics=15)
    assert sol.status is Status.CONVERGED and ref.status is Status.CONVERGED
    assert abs(sol.force_amplitude) < 1e-10
    assert sol.omega == pytest.approx(ref.omega, rel=1e-9)
