"""hb.continuation: the acceptance backbones (paper Sections 4-6) with N_h = 15 and default
options, the three identifiers on every point (Section 5), linear limits below onset, and the
two Jenkins branches."""
import numpy as np
import pytest

from hb.api import HBOptions, continuation, solve_point
from hb.arclength import ContinuationOptions
from systems import Status, make_system

EXACT = 1e-12       # linear regimes: exact up to round-off
ID_TOL = 1e-12      # the three SDOF identifiers are algebraically identical (Section 3.4)


def _identifiers(s, m):
    """SDOF EPMC (Eq. 30), modal power (Eq. 25 with phi = 1/sqrt m) and FRF (Eqs. 28-29)."""
    Xc, Xs, Fc, Fs, w = s.x_cos[1, 0], s.x_sin[1, 0], s.f_cos[1, 0], s.f_sin[1, 0], s.omega
    epmc = (Fc * Xs - Xc * Fs) / (2 * m * w**2 * (Xc**2 + Xs**2))
    Vc, Vs = w * Xs * np.sqrt(m), -w * Xc * np.sqrt(m)           # modal velocity, q = sqrt(m) x
    Fqc, Fqs = Fc / np.sqrt(m), Fs / np.sqrt(m)
    modal = (Fqc * Vc + Fqs * Vs) / (2 * w * (Vc**2 + Vs**2))
    H = np.hypot(w**2 * Xc, w**2 * Xs) / np.hypot(Fc, Fs)
    frf = (1.0 / m) / (2 * H)
    return epmc, modal, frf


@pytest.fixture(scope="module")
def branches():
    out = {}
    for name in ("duffing", "contact", "jenkins"):
        for scenario in ("baseline", "mppr"):
            out[name, scenario] = continuation(make_system(name), scenario=scenario)
    return out


@pytest.mark.parametrize("scenario", ["baseline", "mppr"])
def test_duffing_covers_range_and_passes_force_maximum(branches, scenario):
    br = branches["duffing", scenario]
    assert br.stop is Status.TARGET_REACHED
    assert br.amplitude[0] == pytest.approx(0.01) and br.amplitude[-1] == pytest.approx(1.3, rel=EXACT)
    F = br.force_amplitude
    k = int(np.argmax(F))
    assert 0 < k < len(br) - 1 and F[-1] < F[k]                      # an interior maximum, passed
    end = solve_point(make_system("duffing"), amplitude=1.3, scenario=scenario)
    assert br[-1].omega == pytest.approx(end.omega, rel=1e-9)


@pytest.mark.parametrize("scenario", ["baseline", "mppr"])
def test_contact_linear_below_gap_and_continuous_through_onset(branches, scenario):
    br = branches["contact", scenario]
    assert br.stop is Status.TARGET_REACHED and br.amplitude[-1] == pytest.approx(3.0, rel=EXACT)
    A, w = br.amplitude, br.omega
    assert A[0] < 0.5
    below = A <= 0.5
    np.testing.assert_allclose(w[below], 1.0, rtol=EXACT)
    for s in br[: int(below.sum())]:
        assert np.abs(s.x_cos[0]).max() == 0.0 and np.abs(s.x_sin[2:]).max() == 0.0
    # continuity: small steps in omega everywhere, and omega -> 1 as A -> x_g from above
    assert np.abs(np.diff(w)).max() < 0.05
    just = (A > 0.5) & (A < 0.52)
    assert just.any() and np.all(np.abs(w[just] - 1.0) < 0.02)


@pytest.mark.parametrize("name", ["duffing", "contact", "jenkins"])
def test_identifiers_agree_on_every_point(branches, name):
    br = branches[name, "baseline"]
    m = make_system(name).M[0, 0]
    for s in br:
        e, q, f = _identifiers(s, m)
        assert q == pytest.approx(e, rel=ID_TOL) and f == pytest.approx(e, rel=ID_TOL)


def test_linear_system_every_amplitude():
    br = continuation(make_system("duffing", k_nl=0.0), start_amplitude=1e-3, stop_amplitude=10.0)
    assert br.stop is Status.TARGET_REACHED
    np.testing.assert_allclose(br.omega, 1.0, rtol=EXACT)
    for s in br:
        assert _identifiers(s, 1.0)[0] == pytest.approx(0.05 / 2, rel=EXACT)


@pytest.mark.parametrize("scenario", ["baseline", "mppr"])
def test_jenkins_stuck_then_slip(branches, scenario):
    br = branches["jenkins", scenario]
    el = make_system("jenkins").elements[0]
    onset = el.slip_force / el.k_T                                  # 3.96 mm (paper: ~4 mm)
    A, w = br.amplitude, br.omega
    stuck = A <= onset
    assert stuck.sum() >= 3
    np.testing.assert_allclose(w[stuck], np.sqrt(51.0), rtol=EXACT)
    for s in br[: int(stuck.sum())]:
        assert _identifiers(s, 1.0)[0] == pytest.approx(0.01 / (2 * np.sqrt(51.0)), rel=1e-10)
    assert A.max() > 0.02 and w.min() < 1.6                        # through slip onset, far on
    # continuous: no step changes omega or the amplitude by more than the (relative) step limit
    jump = ContinuationOptions().max_step * 1.2                     # + the corrector's offset
    assert np.abs(np.diff(w) / w[:-1]).max() < jump and np.abs(np.diff(A) / A[:-1]).max() < jump
    if scenario == "mppr":
        assert br.stop is Status.TARGET_REACHED and A[-1] == pytest.approx(0.5, rel=EXACT)


def test_jenkins_baseline_winds_and_large_slip_branch_is_separate(branches):
    """Baseline: the branch from the stuck state folds in amplitude near omega ~ 1.7 and ~ 1.5
    (and again below 1) and never reaches the large-slip orbits; those lie on a branch started
    from the first-order guess at 0.35 m, monotone up to 0.5 m and folding below ~0.17 m."""
    low = branches["jenkins", "baseline"]
    A = low.amplitude
    folds = np.flatnonzero(np.diff(np.sign(np.diff(A))) != 0) + 1
    assert len(folds) >= 2 and 1.6 < low.omega[folds[0]] < 1.85 and 1.4 < low.omega[folds[1]] < 1.6
    assert A.max() < 0.1
    up = continuation(make_system("jenkins"), start_amplitude=0.35, stop_amplitude=0.5)
    assert up.stop is Status.TARGET_REACHED and np.all(np.diff(up.amplitude) > 0)
    down = continuation(make_system("jenkins"), start_amplitude=0.35, stop_amplitude=0.005, max_points=30)
    Ad = down.amplitude
    k = int(np.argmin(Ad[:20]))
    assert 0.15 < Ad[k] < 0.18 and Ad[k + 1] > Ad[k]               # the fold near 0.167 m


def test_max_points_and_failed_step_status():
    br = continuation(make_system("duffing"), max_points=5)
    assert br.stop is Status.MAX_POINTS and len(br) == 5
    tight = HBOptions(continuation=ContinuationOptions(max_iterations=1, step=0.2, min_step=0.1))
    br = continuation(make_system("duffing"), options=tight)
    assert br.stop is Status.STEP_TOO_SMALL and len(br) >= 1 and all(s.converged for s in br)
    assert "after" in br.message


def test_stop_at_omega_and_downward():
    br = continuation(make_system("duffing"), stop_omega=0.9)
    assert br.stop is Status.TARGET_REACHED and "omega" in br.message
    assert br.omega[-1] <= 0.9 < br.omega[-2]
    down = continuation(make_system("duffing"), start_amplitude=1.0, stop_amplitude=0.1)
    assert down.stop is Status.TARGET_REACHED and down.amplitude[-1] == pytest.approx(0.1, rel=EXACT)


def test_two_dof_backbone():
    br = continuation(make_system("duffing2dof"))
    assert br.stop is Status.TARGET_REACHED and br.amplitude[-1] == pytest.approx(0.8, rel=EXACT)
    assert np.all(np.diff(br.omega) < 0)                            # softening
    s = br[-1]
    assert s.n_dof == 2 and abs(s.x_sin[1, 1]) > 0.1                # both DOFs move
