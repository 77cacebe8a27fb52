"""hb's exponential collocation (hb.expflow) for the time check and the monodromy of stiff smooth
models: exact on the linear part, its order in the step, against DOP853 (hb.timeflow) on the
beam's Craig-Bampton model, the failing perturbed orbit, and the tangent map against the
differences of DOP853."""
from math import gcd

import numpy as np
import pytest

import hb
from hb import expflow, monodromy as mono, timecheck
from hb.api import HBOptions, _problem
from hb.expflow import ExpFlow
from hb.timecheck import BLOWUP, EXP_NAME, check, forced_flow, time_defect, truncation_estimate
from hb.timeflow import OK, TimeModel
from systems import CubicSpring, System, make_system
from systems.elements import ContactSpring
from systems.generators import accurate_modes, beam, modal_damping

# DOP853 at rtol 1e-13 against the collocation per window and state (scaled): measured 1.5e-12 ..
# 2.1e-12 on the 40-element beam's models at N_h = 15 and 31, and on the 20-element one below
AGREE = 1e-11


def _beam(elements=20):
    b = beam(length=0.7, width=0.014, height=0.014, E=2.05e11, rho=7800.0, elements=elements)
    return System(name="beam", M=b.M, C=modal_damping(b.M, b.K, 0.01), K=b.K,
                  elements=(CubicSpring(dof=b.tip, k_nl=-6e9),), drive_dof=b.tip)


@pytest.fixture(scope="module")
def beam_orbit():
    system = _beam()
    sol = hb.solve_point(system, amplitude=0.002)
    p = _problem(system, "baseline", 15, None, None, HBOptions())
    q, fq, omega = p.res.unpack(p.from_solution(sol))
    return system, sol, p, q, fq, omega


def _windows(model, Y, scale, omega, windows, steps, tangent=False):
    S = Y.shape[0]
    T = 2.0 * np.pi / omega
    j0 = np.arange(windows) * S // windows
    flow = ExpFlow(model, T / (windows * steps))
    return flow.run(j0 * T / S, Y[j0], steps, scale, BLOWUP, tangent=tangent), j0


def test_linear_part_is_exact():
    """x'' + c x' + k x = F cos(W t) (the cubic term 0): the closed form to 1e-11 of the state's
    scales after 400 steps, the stiff case included (k = 1e6: 17 rad of the mode per step,
    7000 rad in all; measured 4.6e-12)."""
    for k in (2.0, 1e6):
        c, F, W = 0.1, 0.7, 1.3
        system = System(name="t", M=[[1.0]], C=[[c]], K=[[k]], elements=(CubicSpring(k_nl=0.0),))
        model = TimeModel(system, W, [1.0], [F], [0.0])
        x0, v0, t1 = 0.3, -0.2, 7.0
        H = F / (k - W**2 + 1j * c * W)
        lam = np.roots([1.0, c, k])
        # homogeneous part: a e^{l1 t} + b e^{l2 t} matching x0 - xp(0), v0 - vp(0)
        r0 = np.array([x0 - H.real, v0 - (1j * W * H).real])
        ab = np.linalg.solve(np.array([[1.0, 1.0], lam]), r0)
        x = (H * np.exp(1j * W * t1)).real + (ab * np.exp(lam * t1)).sum().real
        v = (1j * W * H * np.exp(1j * W * t1)).real + (ab * lam * np.exp(lam * t1)).sum().real
        y1, outcome = ExpFlow(model, t1 / 400).run([0.0], [[x0, v0]], 400, np.array([1.0, np.sqrt(k)]), BLOWUP)
        assert outcome == OK
        assert np.all(np.abs(y1[0] - [x, v]) <= 1e-11 * np.array([1.0, np.sqrt(k)])), (k, y1[0], [x, v])


def test_collocation_converges_at_high_order(beam_orbit):
    """Halving the step shrinks the windows' error (against 64 steps per window) by 2^6 at
    least where the step resolves the harmonics (measured at 8 and 16 steps per window, N_h omega
    h = 0.74 and 0.37 rad: 8.5e-9 and 2.5e-12, 2^11.7; below 8 steps the error stalls at 2e-7;
    the check takes 24)."""
    system, sol, p, q, fq, omega = beam_orbit
    model, Y, scale, _, _ = forced_flow(system, p.basis, q, fq, omega)
    W = gcd(p.basis.n_samples, timecheck.WINDOWS)
    assert expflow.steps_per_window(15, W) >= 16
    (ref, _), _ = _windows(model, Y, scale, omega, W, 64)
    errors = []
    for steps in (8, 16):
        (y1, outcome), _ = _windows(model, Y, scale, omega, W, steps)
        assert outcome == OK
        errors.append(np.max(np.abs(y1 - ref) / scale))
    print("errors at 8 and 16 steps per window:", errors)
    assert errors[1] < errors[0] / 64.0 and errors[1] < 1e-10


def test_agrees_with_dop853_on_the_beams_craig_bampton_model(beam_orbit):
    """Each window's end state against DOP853 at rtol 1e-13 (AGREE), and the check's defect with
    either integrator (DOP853 at the check's rtol 1e-10) to 1e-9 of the defect's scale."""
    system, sol, p, q, fq, omega = beam_orbit
    model, Y, scale, what, _ = forced_flow(system, p.basis, q, fq, omega)
    assert what.startswith("its Craig-Bampton model")
    W = gcd(p.basis.n_samples, timecheck.WINDOWS)
    assert timecheck.integrator_for(model, 15, omega) == EXP_NAME
    steps = expflow.steps_per_window(15, W)
    (y1, outcome), j0 = _windows(model, Y, scale, omega, W, steps)
    assert outcome == OK
    T = 2.0 * np.pi / omega
    worst = 0.0
    for k in range(W):
        y, o = model.integrate(k * T / W, (k + 1) * T / W, Y[j0[k]], scale, rtol=1e-13,
                               atol=1e-15 * scale, blowup=BLOWUP, max_step=T / (4 * W))
        assert o == OK
        worst = max(worst, np.max(np.abs(y - y1[k]) / scale))
    print(f"max window difference {worst:.2e}")
    assert worst < AGREE
    d_exp, how = time_defect(model, Y, scale, omega, W, 15)
    d_dop = time_defect(model, Y, scale, omega, W)
    assert how == EXP_NAME and abs(d_exp - d_dop) < 1e-9
    st = sol.settings
    assert st["time_check_integrator"] == EXP_NAME and st["time_defect"] == pytest.approx(d_exp, rel=1e-12)


def test_perturbed_orbit_still_fails(beam_orbit):
    """The beam's orbit with its third tip harmonic raised by 1 %: not an orbit, and the
    collocation's check says so as DOP853's did (defect 1.3e-3 against a limit of 2.8e-5)."""
    system, sol, p, q, fq, omega = beam_orbit
    q = q.copy()
    q[p.basis.sin_index(3)] *= 1.01
    q[p.basis.cos_index(3)] *= 1.01
    v = check(system, p.basis, p.check.basis, q, fq, omega, sample_check=0.0, step_tol=p.options.step_tol)
    assert v.integrator == EXP_NAME and not v.passed and v.defect > 10 * v.model_error
    model, Y, scale, _, _ = forced_flow(system, p.basis, q, fq, omega)
    d_dop = time_defect(model, Y, scale, omega, gcd(p.basis.n_samples, timecheck.WINDOWS))
    assert v.defect == pytest.approx(d_dop, rel=1e-6)


def test_switching_laws_keep_dop853():
    """A contact has no smooth-only flow: the check integrates it by DOP853."""
    system = System(name="t", M=[[1.0]], C=[[0.05]], K=[[1.0]], elements=(ContactSpring(k_p=5.0, x_g=0.5),))
    model = TimeModel(system, 1.0, [1.0], [0.1], [0.0])
    assert not expflow.applies(model)
    assert timecheck.integrator_for(model, 15, 1.0) == timecheck.DOP853_NAME
    s = hb.solve_point(make_system("duffing"), amplitude=0.8)      # smooth but not stiff
    assert s.converged and s.settings["time_check_integrator"] == timecheck.DOP853_NAME


def _window_tangent(beam_orbit, steps: int = 24):
    """The beam orbit's monodromy model, its states and scales, the collocation over one of 16
    windows in ``steps`` steps, and that window's tangent map."""
    system, sol, p, q, fq, omega = beam_orbit
    model, Y, scale, _, _ = forced_flow(system, p.basis, q, fq, omega, band=mono.BAND)
    flow = ExpFlow(model, 2.0 * np.pi / omega / (16 * steps))
    _, outcome, phi = flow.run([0.0], Y[:1], steps, scale, BLOWUP, tangent=True)
    assert outcome == OK
    return model, Y, scale, flow, steps, phi


def test_tangent_is_the_derivative_of_the_map(beam_orbit):
    """The tangent map against central differences of the collocation's own map (step 1e-6 of
    each scale), over one window."""
    model, Y, scale, flow, steps, phi = _window_tangent(beam_orbit)
    fd = np.empty_like(phi[0])
    for c in range(model.n_y):
        h = 1e-6 * scale[c]
        e = np.zeros(model.n_y)
        e[c] = h
        yp, _ = flow.run([0.0], Y[:1] + e, steps, scale, BLOWUP)
        ym, _ = flow.run([0.0], Y[:1] - e, steps, scale, BLOWUP)
        fd[:, c] = (yp[0] - ym[0]) / (2.0 * h)
    scaled = np.abs(phi[0] - fd) * scale[None, :] / scale[:, None]
    assert np.max(scaled) < 1e-6


def test_tangent_over_steps_is_the_product_of_one_step_tangents(beam_orbit):
    """The kernel's accumulated tangent (its products row by row) against the product, in numpy,
    of one-step tangents along the same trajectory: round-off (each step's Newton converges to
    1e-14 from a different start)."""
    model, Y, scale, flow, steps, phi = _window_tangent(beam_orbit)
    y, P = Y[:1], np.eye(model.n_y)
    for k in range(steps):
        y, out, step = flow.run([k * flow.h], y, 1, scale, BLOWUP, tangent=True)
        assert out == OK
        P = step[0] @ P
    scaled = np.abs(phi[0] - P) * scale[None, :] / scale[:, None]
    assert np.max(scaled) < 1e-12 * max(1.0, np.max(np.abs(P) * scale[None, :] / scale[:, None]))


def test_monodromy_agrees_with_the_differences_of_dop853(beam_orbit, monkeypatch):
    """The beam's multipliers from the tangent map and from DOP853's central differences (the
    path switching laws keep): within 1e-6 (measured 7.8e-9 on the 40-element beam)."""
    system, sol, *_ = beam_orbit
    a = mono.monodromy(system, sol)
    assert a.method == mono.TANGENT and sol.settings["monodromy"]["method"] == mono.TANGENT
    monkeypatch.setattr(timecheck, "STIFF", np.inf)
    monkeypatch.setattr(mono, "integrator_for", timecheck.integrator_for)
    b = mono.monodromy(system, sol)
    assert b.method == mono.DIFFERENCES and a.multipliers.size == b.multipliers.size
    assert max(np.min(np.abs(b.multipliers - m)) for m in a.multipliers) < 1e-6
    assert a.stable == b.stable


def test_modal_truncation_estimate_equals_the_dense_one(beam_orbit):
    """The estimate from the condensed residual's modes against the dense solves: 1e-10."""
    system, sol, p, q, fq, omega = beam_orbit
    dense = truncation_estimate(system, p.check.basis, q, omega)
    modal = truncation_estimate(system, p.check.basis, q, omega, p.res.response)
    assert dense > 0.0 and modal == pytest.approx(dense, rel=1e-10)


def test_memoized_modes_are_read_only_and_equal():
    system = _beam(6)
    M, K = np.asarray(system.M), np.asarray(system.K)
    accurate_modes.cache_clear()
    w1, p1 = accurate_modes(M, K)
    w2, p2 = accurate_modes(M.copy(), K.copy())
    assert w1 is w2 and not p1.flags.writeable
    with pytest.raises(ValueError):
        p1[0, 0] = 1.0
    accurate_modes.cache_clear()
    w3, p3 = accurate_modes(M, K)
    np.testing.assert_array_equal(w3, w1)
    np.testing.assert_array_equal(p3, p1)


def test_diverging_window_is_reported():
    """The softening cubic escapes in finite time from a large start: DIVERGED, not OK."""
    system = System(name="t", M=[[1.0]], C=[[0.0]], K=[[1.0]], elements=(CubicSpring(k_nl=1.0),))
    model = TimeModel(system, 1.3, [1.0], [0.0], [0.0])
    y1, outcome = ExpFlow(model, 0.05).run([0.0], [[3.0, 3.0]], 200, np.ones(2), BLOWUP)
    assert outcome in (expflow.DIVERGED, expflow.NO_CONVERGENCE)


def test_drive_without_steady_response_falls_back_to_dop853(monkeypatch):
    """Undamped and driven at its natural frequency, the drive has no steady response (``i w - A``
    singular): the collocation refuses, and the time check integrates by DOP853."""
    system = System(name="t", M=[[1.0]], C=[[0.0]], K=[[1.0]], elements=(CubicSpring(k_nl=0.1),))
    model = TimeModel(system, 1.0, [1.0], [0.1], [0.0])
    with pytest.raises(np.linalg.LinAlgError):
        ExpFlow(model, 0.1)
    monkeypatch.setattr(timecheck, "STIFF", 0.0)
    assert timecheck.integrator_for(model, 1, 1.0) == EXP_NAME
    t = np.arange(4) * np.pi / 2
    Y = np.stack([np.sin(t), np.cos(t)], axis=1)
    defect, how = time_defect(model, Y, np.ones(2), 1.0, 4, 1)
    assert how == timecheck.DOP853_NAME and defect == time_defect(model, Y, np.ones(2), 1.0, 4)
