"""systems.solution and systems.scenarios: PeriodicSolution/Branch properties, phase lag,
save/load round trip (signals, Floquet multipliers, statuses), resonant sets, and validation."""
import numpy as np
import pytest

from systems import Branch, InputError, PeriodicSolution, Status, make_system
from systems.scenarios import SCENARIOS, amplitude_range, check_scenario, resonant_set


def sol(omega=1.0, X=0.3, F=0.02, n_h=3, n_dof=1, **kw):
    z = np.zeros((n_h + 1, n_dof))
    xs, fc = z.copy(), z.copy()
    xs[1, 0], fc[1, 0] = X, F
    xc = z.copy()
    xc[2] = 0.01  # a harmonic that must survive save/load
    return PeriodicSolution(system="duffing", solver="test", scenario="baseline", omega=omega,
                            x_cos=xc, x_sin=xs, f_cos=fc, f_sin=z, **kw)


def test_properties():
    s = sol(X=0.3, F=0.02, n_h=4)
    assert s.harmonics == 4 and s.n_dof == 1 and s.converged
    assert s.amplitude == pytest.approx(0.3) and s.force_amplitude == pytest.approx(0.02)
    assert s.phase_lag == pytest.approx(np.pi / 2)  # Eqs. 36-37
    assert not s.x_cos.flags.writeable
    assert not sol(status=Status.MAX_ITERATIONS).converged


@pytest.mark.parametrize("lag", [0.1, 1.0, np.pi / 2, 3.0, -2.0])
def test_phase_lag_wraps_into_minus_pi_pi(lag):
    z = np.zeros((2, 1))
    xc, xs = z + np.c_[[0.0, np.cos(0.7 - lag)]], z + np.c_[[0.0, np.sin(0.7 - lag)]]
    fc, fs = z + np.c_[[0.0, np.cos(0.7)]], z + np.c_[[0.0, np.sin(0.7)]]
    s = PeriodicSolution(system="x", solver="t", scenario="baseline", omega=1.0,
                         x_cos=xc, x_sin=xs, f_cos=fc, f_sin=fs)
    assert s.phase_lag == pytest.approx(-lag)  # x = cos(w t - (0.7 - lag)) leads f by lag


def test_status_ok_and_messages():
    assert Status.CONVERGED.ok and Status.JUMPED.ok and not Status.SINGULAR.ok
    assert Status("converged") is Status.CONVERGED
    assert all(isinstance(s.value, str) and s.value for s in Status)


def test_branch_stacks_and_slices():
    sols = tuple(sol(omega=1 + 0.1 * i, X=0.1 * (i + 1), residual=1e-12 * i) for i in range(5))
    b = Branch(solutions=sols, stop=Status.MAX_POINTS, message="done")
    assert len(b) == 5 and list(b) == list(sols) and b[2] is sols[2]
    np.testing.assert_allclose(b.omega, [1.0, 1.1, 1.2, 1.3, 1.4])
    np.testing.assert_allclose(b.amplitude, [0.1, 0.2, 0.3, 0.4, 0.5])
    np.testing.assert_allclose(b.force_amplitude, 0.02)
    np.testing.assert_allclose(b.residual, 1e-12 * np.arange(5))
    assert b.stacked("x_sin").shape == (5, 4, 1)
    head = b[:2]
    assert isinstance(head, Branch) and len(head) == 2 and head.stop is Status.MAX_POINTS
    assert len(Branch()) == 0


def test_save_load_round_trip(tmp_path):
    a = sol(status=Status.CONVERGED, residual=3e-13, settings={"tol": 1e-10, "harmonics": 3},
            signals={"voltage": (np.arange(4.0), -np.arange(4.0))}, stable=np.bool_(True),
            floquet=np.array([0.5 + 0.2j, 0.5 - 0.2j]), drive_dof=np.int64(0))
    b = sol(omega=1.2, status=Status.MAX_ITERATIONS, stable=None)
    br = Branch(solutions=(a, b), stop=Status.STEP_TOO_SMALL, message="step 1e-9")
    for name in ("branch.npz", "branch"):  # numpy appends .npz to a bare path unless avoided
        path = tmp_path / name
        br.save(path)
        back = Branch.load(path)
        assert back.stop is Status.STEP_TOO_SMALL and back.message == "step 1e-9"
        for s0, s1 in zip(br, back):
            for f in ("system", "solver", "scenario", "omega", "drive_dof", "response_dof", "status",
                      "settings", "stable"):
                assert getattr(s1, f) == getattr(s0, f), f
            for f in ("x_cos", "x_sin", "f_cos", "f_sin"):
                np.testing.assert_array_equal(getattr(s1, f), getattr(s0, f))
            assert s1.residual == s0.residual or (np.isnan(s1.residual) and np.isnan(s0.residual))
            assert sorted(s1.signals) == sorted(s0.signals)
            for k in s0.signals:
                np.testing.assert_array_equal(s1.signals[k][0], s0.signals[k][0])
                np.testing.assert_array_equal(s1.signals[k][1], s0.signals[k][1])
        np.testing.assert_array_equal(back[0].floquet, a.floquet)
        assert back[1].floquet is None and back[0].stable is True
    Branch().save(tmp_path / "empty.npz")
    assert len(Branch.load(tmp_path / "empty.npz")) == 0


def test_resonant_sets():
    d, c, j = (make_system(n) for n in ("duffing", "contact", "jenkins"))
    assert SCENARIOS == ("baseline", "mppr", "ec")
    for s in (d, c, j):
        assert resonant_set(s, "baseline", 15) == (1,) and resonant_set(s, "ec", 15) == (1,)
    assert resonant_set(d, "mppr", 15) == (1, 3, 5, 7, 9, 11, 13, 15)
    assert resonant_set(j, "mppr", 6) == (1, 3, 5)
    assert resonant_set(c, "mppr", 4) == (1, 2, 3, 4)
    assert resonant_set(d, "mppr", 1) == (1,)
    assert amplitude_range(d) == (0.01, 1.3) and amplitude_range(j) == (1e-3, 0.5)
    assert amplitude_range(make_system("duffing2dof")) == (0.01, 0.8)


@pytest.mark.parametrize("call, match", [
    (lambda: PeriodicSolution(system="x", solver="t", scenario="b", omega=1.0, x_cos=np.zeros((1, 1)),
                              x_sin=np.zeros((1, 1)), f_cos=np.zeros((1, 1)), f_sin=np.zeros((1, 1))),
     r"x_cos must have shape \(N \+ 1, n_dof\) with N >= 1"),
    (lambda: PeriodicSolution(system="x", solver="t", scenario="b", omega=1.0, x_cos=np.zeros((3, 1, 1)),
                              x_sin=np.zeros((3, 1)), f_cos=np.zeros((3, 1)), f_sin=np.zeros((3, 1))),
     "x_cos must have shape"),
    (lambda: PeriodicSolution(system="x", solver="t", scenario="b", omega=1.0, x_cos=np.zeros((3, 1)),
                              x_sin=np.zeros((4, 1)), f_cos=np.zeros((3, 1)), f_sin=np.zeros((3, 1))),
     r"x_sin must have shape \(3, 1\)"),
    (lambda: sol(signals={"v": (np.zeros(3), np.zeros(3))}), "signal 'v' must have 4 harmonics"),
    (lambda: sol(signals={"v": (np.zeros(4), np.zeros(5))}), "signal 'v' must have 4 harmonics"),
    (lambda: sol(drive_dof=1), r"drive_dof must be in \[0, 0\]"),
    (lambda: sol(response_dof=-1), r"response_dof must be in \[0, 0\]"),
    (lambda: sol(drive_dof=0.5), "drive_dof must be an integer"),
    (lambda: Branch(solutions=(sol(n_h=3), sol(n_h=4))), "all solutions of a branch must have one shape"),
    (lambda: Branch(solutions=(sol(),)).stacked("v_cos"), "name must be one of"),
    (lambda: check_scenario("sweep"), "scenario must be one of baseline, mppr, ec"),
    (lambda: resonant_set(make_system("duffing"), "mppr", 0), "harmonics must be >= 1"),
    (lambda: resonant_set(make_system("duffing"), "nope", 3), "scenario must be one of"),
])
def test_validation_errors(call, match):
    with pytest.raises(InputError, match=match):
        call()


def test_unknown_status_is_rejected():
    with pytest.raises(ValueError):
        sol(status="fine")
