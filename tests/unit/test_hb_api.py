"""hb.solve_point and the options: input validation, the returned record, point solves from the
first-order guess on every system, linear systems in closed form."""
import numpy as np
import pytest
from scipy.optimize import brentq

from hb.api import HBOptions, continuation, solve_point
from hb.arclength import ContinuationOptions
from systems import Status, make_shaker, make_system
from systems.errors import InputError

EXACT = 1e-12          # linear problems: Newton is exact after one step, up to round-off
TOL_SOLVE = 1e-8       # two converged solves of one problem (solver tol 1e-10, scaled)


def _amplitudes():
    return {
        "duffing": [0.01, 0.1, 0.5, 1.0, 1.3],
        "contact": [0.1, 0.5, 0.51, 0.7, 1.0, 2.0, 3.0],
        # below slip, just above, and the large-slip orbits where the solution is unique
        "jenkins": [0.001, 0.0039, 0.004, 0.005, 0.01, 0.2, 0.3, 0.5],
        "duffing2dof": [0.01, 0.3, 0.8],
    }


@pytest.mark.parametrize("scenario", ["baseline", "mppr"])
@pytest.mark.parametrize("name", list(_amplitudes()))
def test_point_solve_from_first_order_guess(name, scenario):
    system = make_system(name)
    for X in _amplitudes()[name]:
        s = solve_point(system, amplitude=X, scenario=scenario)
        assert s.status is Status.CONVERGED, (name, X)
        d = s.drive_dof
        assert s.x_sin[1, d] == pytest.approx(X, rel=EXACT)
        assert s.x_cos[1, d] == 0.0 and s.f_sin[1, d] == 0.0 and s.f_cos[1, d] > 0.0
        assert s.phase_lag == pytest.approx(np.pi / 2, abs=EXACT)
        assert s.residual <= 1e-10
        assert s.settings["sample_check"] < 1e-3, "AFT samples not converged"


def test_record_settings_and_shape():
    s = solve_point(make_system("contact"), amplitude=1.0, scenario="mppr", harmonics=6)
    assert s.solver == "hb" and s.scenario == "mppr" and s.harmonics == 6
    assert s.settings["resonant"] == [1, 2, 3, 4, 5, 6]
    for key in ("harmonics", "n_samples", "tol", "step_tol", "iterations", "sample_check"):
        assert key in s.settings
    # MPPR: every resonant harmonic in quadrature, F_{n,s} = X_{n,c} = 0
    np.testing.assert_array_equal(s.x_cos[1:, 0], 0.0)
    np.testing.assert_array_equal(s.f_sin[:, 0], 0.0)
    assert s.f_cos[0, 0] == 0.0 and s.x_cos[0, 0] < 0.0   # contact pushes back: negative mean, unforced
    odd = solve_point(make_system("duffing"), amplitude=1.0, harmonics=6)
    assert odd.harmonics == 6 and np.all(odd.x_sin[2::2] == 0.0)   # odd system: odd harmonics only


def test_force_prescribed_point_and_guess_roundtrip():
    system = make_system("duffing")
    a = solve_point(system, amplitude=0.6)
    b = solve_point(system, force=a.force_amplitude)
    assert b.converged and b.amplitude == pytest.approx(0.6, rel=TOL_SOLVE)
    c = solve_point(system, amplitude=0.61, guess=a)
    assert c.converged and c.settings["iterations"] <= 4


def test_linear_sdof_exact():
    system = make_system("duffing", k_nl=0.0, m=2.0, k=3.0, c=0.1)
    for X in (1e-3, 1.0, 30.0):
        s = solve_point(system, amplitude=X)
        assert s.omega == pytest.approx(np.sqrt(1.5), rel=EXACT)
        zeta = s.force_amplitude / (2 * 2.0 * s.omega**2 * X)          # Eq. 39
        assert zeta == pytest.approx(0.1 / (2 * np.sqrt(2.0 * 3.0)), rel=EXACT)


def test_linear_2dof_phase_resonance_closed_form():
    """k_nl = 0: the drive-point receptance is purely imaginary at phase resonance."""
    system = make_system("duffing2dof", k_nl=0.0)
    K, M, C = system.K, system.M, system.C
    re = lambda w: np.linalg.inv(K - w**2 * M + 1j * w * C)[0, 0].real
    w_pr = brentq(re, 0.9, 1.1, xtol=1e-15)
    for X in (0.01, 1.0):
        s = solve_point(system, amplitude=X)
        assert s.omega == pytest.approx(w_pr, rel=EXACT)
        H = np.linalg.inv(K - w_pr**2 * M + 1j * w_pr * C)
        np.testing.assert_allclose(s.x_sin[1], -(H[:, 0] * s.force_amplitude).imag, rtol=1e-10, atol=0)


@pytest.mark.parametrize("kwargs,match", [
    (dict(), "exactly one"),
    (dict(amplitude=0.1, force=0.1), "exactly one"),
    (dict(voltage=1.0), "voltage"),
    (dict(amplitude=-0.1), "amplitude must be positive"),
    (dict(force=0.0), "force must be positive"),
    (dict(amplitude=0.1, scenario="ec", resonant=(1, 3)), "ec"),   # EC: the fundamental only
    (dict(amplitude=0.1, scenario="nope"), "scenario"),
    (dict(amplitude=0.1, shaker=make_shaker()), "shaker"),
    (dict(amplitude=0.1, harmonics=0), "harmonics"),
    (dict(amplitude=0.1, resonant=(1, 2)), "even"),
    (dict(amplitude=0.1, resonant=(3,)), "resonant"),
    (dict(amplitude=0.1, options=HBOptions(n_samples=8)), "n_samples"),
    (dict(amplitude=0.1, options=HBOptions(mode=3)), "mode"),
    (dict(amplitude=0.1, options="fast"), "options"),
    (dict(amplitude=0.1, guess="zero"), "guess"),
])
def test_solve_point_validation(kwargs, match):
    with pytest.raises(InputError, match=match):
        solve_point(make_system("duffing"), **kwargs)


def test_other_validation():
    with pytest.raises(InputError, match="system"):
        solve_point("duffing", amplitude=0.1)
    with pytest.raises(InputError, match="stop_amplitude"):
        continuation(make_system("duffing"), start_amplitude=0.1, stop_amplitude=0.1)
    with pytest.raises(InputError, match="max_points"):
        continuation(make_system("duffing"), max_points=0)
    with pytest.raises(InputError, match="stop_omega"):
        continuation(make_system("duffing"), stop_omega=-1.0)
    with pytest.raises(InputError, match="tol"):
        HBOptions(tol=0.0)
    with pytest.raises(InputError, match="continuation"):
        HBOptions(continuation=dict(step=0.1))
    with pytest.raises(InputError, match="step"):
        ContinuationOptions(step=1.0, max_step=0.5)
    with pytest.raises(InputError, match="max_angle"):
        ContinuationOptions(max_angle=2.0)
    with pytest.raises(InputError, match="target_iterations"):
        ContinuationOptions(target_iterations=0)


def test_branch_settings_survive_save_load(tmp_path):
    from systems import Branch

    lines = []
    br = continuation(make_system("contact"), max_points=4, progress=lines.append)
    br.save(tmp_path / "b.npz")
    back = Branch.load(tmp_path / "b.npz")
    assert back.stop is Status.MAX_POINTS and len(lines) == 3
    assert dict(back[1].settings) == dict(br[1].settings)
