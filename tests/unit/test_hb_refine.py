"""The error estimate every converged point carries (hb: refinement to 2 N_h + 1 harmonics and
twice the samples; shooting: 100x tighter integrator tolerances) against the true error, and
hb's harmonics chosen to a tolerance (issue 13 item 3).

The true error of hb is its difference from shooting (shooting's own error, estimated the same
way, is below 1e-12 on these orbits); the true error of shooting where hb is exact (Duffing,
spectral: hb's estimate below 1e-15) is its difference from hb.
"""
import numpy as np
import pytest

import hb
import shooting
from hb import refine
from shooting import ShootingOptions
from systems import Branch, InputError, Status, make_system
from systems.accuracy import damping_ratio

# An estimate "of the size of the true error": within this factor either way. Measured (ratio
# estimate / true): Jenkins X1 = 0.36 m omega 1.25, zeta 1.24; contact X1 = 2 m omega 1.04,
# zeta 0.74; shooting on Duffing X1 = 1 m omega 0.99.
SIZE_FACTOR = 3.0
# Duffing's spectral convergence: its estimate at N_h = 15 (measured <= 5e-16)
DUFFING_TINY = 1e-10
# The issue's acceptance: hb at harmonics="auto", tol=1e-6 against shooting on the large-slip branch
AUTO_TOL = 1e-6


def _true(h, s, system):
    """The relative errors of ``h`` against ``s`` in omega and zeta."""
    zh, zs = damping_ratio(h, system.M), damping_ratio(s, system.M)
    return abs(h.omega / s.omega - 1.0), abs(zh / zs - 1.0)


@pytest.mark.parametrize("name,X", [("jenkins", 0.36), ("contact", 2.0)])
def test_hb_estimate_is_of_the_size_of_its_error(name, X):
    system = make_system(name)
    h = hb.solve_point(system, amplitude=X)
    s = shooting.solve_point(system, amplitude=X, guess=h)
    assert h.converged and s.converged
    true_w, true_z = _true(h, s, system)
    est = h.error_estimate
    print(f"{name} X1 = {X}: hb at N_h = 15 estimate omega {est['omega']:.3g} zeta {est['zeta']:.3g}; "
          f"hb - shooting omega {true_w:.3g} zeta {true_z:.3g}; shooting's estimate {s.error_estimate}")
    assert true_w / SIZE_FACTOR <= est["omega"] <= SIZE_FACTOR * true_w
    assert true_z / SIZE_FACTOR <= est["zeta"] <= SIZE_FACTOR * true_z
    assert max(s.error_estimate.values()) < 1e-12   # the reference is exact at this scale
    assert "N_h = 31" in h.settings["error_estimate_method"]


def test_jenkins_large_slip_estimate_at_15_is_the_issues_error():
    """The issue: at N_h = 15 hb is 3.6e-4 off in omega at X1 = 0.36 m; its estimate says so."""
    h = hb.solve_point(make_system("jenkins"), amplitude=0.36)
    assert 3.6e-4 / SIZE_FACTOR <= h.error_estimate["omega"] <= 3.6e-4 * SIZE_FACTOR


def test_duffing_estimates_are_tiny_and_shootings_is_its_error():
    system = make_system("duffing")
    h = hb.solve_point(system, amplitude=1.0)
    s = shooting.solve_point(system, amplitude=1.0, guess=h)
    assert max(h.error_estimate.values()) < DUFFING_TINY
    true_w, _ = _true(s, h, system)   # hb is exact here: the difference is shooting's error
    print(f"duffing: hb estimate {h.error_estimate}, shooting estimate {s.error_estimate}, |shooting - hb| "
          f"{true_w:.3g}")
    assert true_w / SIZE_FACTOR <= s.error_estimate["omega"] <= SIZE_FACTOR * true_w
    assert "rtol = 1e-14" in s.settings["error_estimate_method"]


@pytest.mark.parametrize("X", [0.2, 0.36, 0.5])
def test_auto_meets_shooting_on_the_large_slip_branch(X):
    system = make_system("jenkins")
    a = hb.solve_point(system, amplitude=X, harmonics="auto", tol=AUTO_TOL)
    s = shooting.solve_point(system, amplitude=X, guess=a)
    assert a.converged and s.converged, a.reason
    true_w, true_z = _true(a, s, system)
    print(f"jenkins X1 = {X}: auto N_h = {a.harmonics}, estimate {a.error_estimate}, hb - shooting omega "
          f"{true_w:.3g} zeta {true_z:.3g}; steps {a.settings['harmonics_auto']['steps']}")
    assert max(a.error_estimate.values()) <= AUTO_TOL
    assert true_w <= AUTO_TOL and true_z <= AUTO_TOL
    steps = a.settings["harmonics_auto"]["steps"]
    assert [st["harmonics"] for st in steps] == list(refine.LADDER[1:len(steps) + 1])
    assert a.harmonics == steps[-1]["harmonics"] and a.settings["n_samples"] == steps[-1]["n_samples"]


def test_auto_resamples_where_truncation_and_sampling_cancel():
    """Jenkins X1 = 0.2392 m: N_h = 31 at 4096 samples and 63 at 8192 are both ~4.3e-6 off
    shooting, and 5e-8 apart; re-solving N_h = 31 at 8192 samples moves it by 2e-6, so the ladder
    goes on, to an orbit within its estimate of shooting (measured 3.3e-8 against 4.9e-7)."""
    system = make_system("jenkins")
    a = hb.solve_point(system, amplitude=0.2392, harmonics="auto", tol=AUTO_TOL)
    s = shooting.solve_point(system, amplitude=0.2392, guess=a)
    assert a.converged and s.converged
    steps = a.settings["harmonics_auto"]["steps"]
    assert steps[1]["harmonics"] == 63 and steps[1]["omega"] > 1e-6   # the resampling saw it
    true_w, true_z = _true(a, s, system)
    assert true_w <= a.error_estimate["omega"] and true_z <= a.error_estimate["zeta"]
    assert "re-solved at 32768" in a.settings["error_estimate_method"]


def test_auto_stops_at_the_first_step_when_it_meets_the_tolerance():
    a = hb.solve_point(make_system("duffing"), amplitude=1.0, harmonics="auto", tol=1e-10)
    assert a.converged and a.harmonics == 31 and a.stable is not None   # the refined orbit
    assert a.settings["harmonics_auto"]["outcome"] == "met at N_h = 31"
    assert len(a.settings["harmonics_auto"]["steps"]) == 1
    assert "re-solved" not in a.settings["error_estimate_method"]   # a polynomial AFT is exact: no resampling


def test_auto_past_the_cap_is_not_converged_and_says_why():
    a = hb.solve_point(make_system("jenkins"), amplitude=0.36, harmonics="auto", tol=1e-9)
    assert a.status is Status.TOLERANCE_NOT_MET and not a.converged
    assert a.harmonics == refine.LADDER[-1] and max(a.error_estimate.values()) > 1e-9
    assert "the ladder ends: N_h = 255 is its last step" in a.reason


def test_refinement_beyond_the_bounds_gives_no_estimate_and_says_why():
    h = hb.solve_point(make_system("duffing"), amplitude=0.5, harmonics=200)
    assert h.converged and h.error_estimate is None
    assert h.settings["error_estimate_method"].startswith("not computed: the refinement to N_h = 401")
    s = shooting.solve_point(make_system("duffing"), amplitude=0.5, guess=h,
                             options=ShootingOptions(rtol=1e-15, atol=1e-15))
    assert s.converged and s.error_estimate is None
    assert "floor" in s.settings["error_estimate_method"]


def test_mppr_refinement_keeps_the_forced_harmonics():
    system = make_system("duffing")
    h = hb.solve_point(system, amplitude=1.0, scenario="mppr", harmonics=5)
    assert h.converged and max(h.error_estimate.values()) < 1e-3
    assert h.settings["resonant"] == [1, 3, 5]


def test_continuation_points_say_why_they_carry_no_estimate():
    for solver in (hb, shooting):
        br = solver.continuation(make_system("duffing"), start_amplitude=0.1, stop_amplitude=0.3)
        assert len(br) > 1
        assert all(s.error_estimate is None and "continuation point" in s.settings["error_estimate_method"]
                   for s in br)


def test_estimate_survives_save_and_load(tmp_path):
    h = hb.solve_point(make_system("jenkins"), amplitude=0.36)
    Branch(solutions=(h,)).save(tmp_path / "b.npz")
    back = Branch.load(tmp_path / "b.npz")[0]
    assert back.error_estimate == h.error_estimate and back.error_estimate["omega"] > 0


def test_bad_values_name_the_parameter_and_range():
    duffing = make_system("duffing")
    for tol in (-1.0, 0.0, 1.0, 1e-12, float("nan")):
        with pytest.raises(InputError, match=r"tol must be (in \[1e-10, 0.1\]|finite)"):
            hb.solve_point(duffing, amplitude=0.5, harmonics="auto", tol=tol)
    with pytest.raises(InputError, match="tol applies only with harmonics='auto'"):
        hb.solve_point(duffing, amplitude=0.5, tol=1e-6)
    with pytest.raises(InputError, match=r"harmonics must be an integer, got 'many' \(or 'auto'"):
        hb.solve_point(duffing, amplitude=0.5, harmonics="many")
    with pytest.raises(InputError, match="harmonics must be >= 1"):
        hb.solve_point(duffing, amplitude=0.5, harmonics=0)
    with pytest.raises(InputError, match="harmonics must be an integer"):
        shooting.solve_point(duffing, amplitude=0.5, harmonics="auto")


def test_error_estimate_field_is_checked():
    h = hb.solve_point(make_system("duffing"), amplitude=0.5)
    from dataclasses import replace
    with pytest.raises(InputError, match="error_estimate must have the keys omega and zeta"):
        replace(h, error_estimate={"omega": 1.0})
    assert np.isnan(replace(h, error_estimate={"omega": np.nan, "zeta": 1}).error_estimate["omega"])


def test_shootings_estimate_covers_its_craig_bampton_model():
    """beam_cubic (40 DOFs): shooting integrates a 5-mode Craig-Bampton model; its estimate
    refines the model too (10 modes). hb (condensed exactly) is spectrally exact here, so its
    difference from shooting is shooting's error: measured 1.38e-5 in omega, estimate 1.32e-5."""
    system = make_system("beam_cubic")
    h = hb.solve_point(system, force=0.5)
    s = shooting.solve_point(system, force=0.5, guess=h)
    assert h.converged and s.converged and max(h.error_estimate.values()) < DUFFING_TINY
    true_w, true_z = _true(s, h, system)
    print(f"beam_cubic: shooting estimate {s.error_estimate}, |shooting - hb| omega {true_w:.3g} zeta {true_z:.3g}")
    assert true_w / SIZE_FACTOR <= s.error_estimate["omega"] <= SIZE_FACTOR * true_w
    assert true_z / SIZE_FACTOR <= s.error_estimate["zeta"] <= SIZE_FACTOR * true_z
    assert "10 fixed-interface modes (not 5)" in s.settings["error_estimate_method"]
