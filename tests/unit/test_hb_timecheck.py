"""hb's a-posteriori check (hb.timecheck, hb.timeflow; issue 11): the time integrator against
closed forms (linear, contact and stick-slip switches), exact orbits at round-off, the defect and
the truncation estimate of the paper's systems against each other and against refinement in N_h,
and the artifacts of the truncated balance that must not be CONVERGED."""
import numpy as np
import pytest

import hb
from hb.api import HBOptions, _problem
from hb.basis import HBBasis, default_samples
from hb.timecheck import CEILING, MARGIN, sampled_states, time_defect
from hb.timeflow import OK, TimeModel
from systems import Status, System, make_system
from systems.elements import ContactSpring, CubicSpring, JenkinsElement

RTOL = 1e-10
CLOSED_FORM = 1e-11       # integrator against closed forms over a few periods, switches located (measured 4e-14 .. 2e-12)
ROUNDOFF = 1e-13          # defect of an orbit hb resolves exactly (measured 5e-16 .. 3e-14)
# defect / estimate on resolved orbits: measured 0.22 .. 1.54 at N_h = 3 and 15 (baseline, MPPR,
# EC); the bounds leave a factor 3 or more each way and stay far inside MARGIN = 100
RATIO = (0.05, 5.0)
# estimate / refinement error |hb(N_h = 15) - hb(63)|: measured 1.0 (Duffing), 1.2 .. 2.1 (contact,
# Jenkins), 10 .. 25 in EC (the structure the check drives has no shaker to suppress harmonics)
ESTIMATE_VS_REFINEMENT = (0.5, 50.0)


def _integrate(system, y0, t1, force=(1.0, [0.0], [0.0])):
    omega, cos, sin = force
    m = TimeModel(system, omega, [1.0], cos, sin)
    scale = np.ones(m.n_y)
    y, outcome = m.integrate(0.0, t1, y0, scale, rtol=RTOL, atol=1e-2 * RTOL * scale, blowup=1e3, max_step=0.1)
    assert outcome == OK
    return y


def _sdof(element, k=1.0, c=0.0):
    return System(name="t", M=[[1.0]], C=[[c]], K=[[k]], elements=(element,))


def test_integrator_forced_linear_oscillator_closed_form():
    """x'' + c x' + k x = F cos(W t): particular plus homogeneous solution."""
    k, c, F, W = 2.0, 0.1, 0.7, 1.3
    system = _sdof(CubicSpring(k_nl=0.0), k=k, c=c)
    x0, v0, t1 = 0.3, -0.2, 7.0
    H = F / (k - W**2 + 1j * c * W)                        # x_p = Re(H e^{iWt})
    xp0, vp0 = H.real, (1j * W * H).real
    wd, s = np.sqrt(k - c**2 / 4), -c / 2
    a, b = x0 - xp0, (v0 - vp0 - s * (x0 - xp0)) / wd
    e = np.exp(s * t1)
    x = (H * np.exp(1j * W * t1)).real + e * (a * np.cos(wd * t1) + b * np.sin(wd * t1))
    v = (1j * W * H * np.exp(1j * W * t1)).real + e * ((s * a + wd * b) * np.cos(wd * t1) + (s * b - wd * a) * np.sin(wd * t1))
    y = _integrate(system, [x0, v0], t1, (W, [F], [0.0]))
    np.testing.assert_allclose(y, [x, v], rtol=0, atol=CLOSED_FORM)


def test_integrator_contact_closes_and_opens_at_the_gap():
    """Unforced, undamped: x = sin t until x = x_g, harmonic at sqrt(k + k_p) about the shifted
    equilibrium while closed, open again with the mirrored velocity."""
    k, kp, xg = 1.0, 5.0, 0.5
    system = _sdof(ContactSpring(k_p=kp, x_g=xg), k=k)
    t1 = np.arcsin(xg)                                      # the gap closes
    v1 = np.cos(t1)
    w2, xe = np.sqrt(k + kp), kp * xg / (k + kp)
    a, b = xg - xe, v1 / w2
    tau = 2.0 * np.arctan2(b, a) / w2                       # back at the gap, velocity -v1
    s = 0.4                                                 # open again for s
    x, v = xg * np.cos(s) - v1 * np.sin(s), -xg * np.sin(s) - v1 * np.cos(s)
    y = _integrate(system, [0.0, 1.0], t1 + tau + s)
    np.testing.assert_allclose(y, [x, v], rtol=0, atol=CLOSED_FORM)
    tc = t1 + 0.5 * tau                                     # mid-contact: the deepest point
    y = _integrate(system, [0.0, 1.0], tc)
    np.testing.assert_allclose(y, [xe + np.hypot(a, b), 0.0], rtol=0, atol=CLOSED_FORM)


def test_integrator_jenkins_sticks_slips_and_sticks_again():
    """A mass on a Jenkins element alone: stuck, x = A sin(w_T t) until k_T x = F_s; slipping
    under the constant force -F_s until the velocity vanishes; stuck again about the new slider
    position w = x_max - F_s / k_T."""
    el = JenkinsElement(k_T=50.0, mu=0.2, k_N=100.0, y0=-1.0 / 101.0)
    kT, Fs = el.k_T, el.slip_force
    system = _sdof(el, k=0.0)
    wT, v0 = np.sqrt(kT), 0.1
    A = v0 / wT
    t1 = np.arcsin(Fs / (kT * A)) / wT                     # slip starts
    x1, v1 = Fs / kT, v0 * np.cos(wT * t1)
    t2 = v1 / Fs                                            # slip ends (m = 1)
    xmax = x1 + v1 * t2 - 0.5 * Fs * t2**2
    s = 0.3                                                 # stuck again for s
    x = xmax - Fs / kT * (1.0 - np.cos(wT * s))
    v = -Fs / kT * wT * np.sin(wT * s)
    y = _integrate(system, [0.0, v0, 0.0], t1 + t2 + s)
    np.testing.assert_allclose(y, [x, v, xmax - Fs / kT], rtol=0, atol=CLOSED_FORM)


@pytest.mark.parametrize("name,X,kw", [
    ("duffing", 0.5, dict(k_nl=0.0)),      # linear: hb is exact
    ("jenkins", 0.001, {}),                # stuck all period: linear
    ("contact", 0.4, {}),                  # below the gap: linear
    ("duffing2dof", 0.3, dict(k_nl=0.0)),
])
def test_exact_orbits_have_round_off_defect(name, X, kw):
    s = hb.solve_point(make_system(name, **kw), amplitude=X)
    assert s.status is Status.CONVERGED and s.settings["time_check"] == "passed"
    assert s.settings["time_defect"] < ROUNDOFF and s.settings["truncation_estimate"] < ROUNDOFF


CASES = [("duffing", 1.0), ("duffing", 1.3), ("contact", 0.51), ("contact", 2.0), ("jenkins", 0.005),
         ("jenkins", 0.3), ("duffing2dof", 0.8)]


@pytest.mark.parametrize("scenario", ["baseline", "mppr", "ec"])
@pytest.mark.parametrize("harmonics", [3, 15])
@pytest.mark.parametrize("name,X", CASES)
def test_defect_agrees_with_the_truncation_estimate(name, X, harmonics, scenario):
    s = hb.solve_point(make_system(name), amplitude=X, scenario=scenario, harmonics=harmonics)
    st = s.settings
    if st["truncation_estimate"] < ROUNDOFF:              # EC Duffing at N_h = 15: the shaker leaves nothing above
        assert s.converged and st["time_defect"] < ROUNDOFF
        return
    ratio = st["time_defect"] / st["truncation_estimate"]
    print(f"{name} {scenario} N_h={harmonics} X1={X}: defect {st['time_defect']:.2e} "
          f"estimate {st['truncation_estimate']:.2e} ratio {ratio:.2f}")
    assert s.status is Status.CONVERGED and st["time_check"] == "passed"
    assert RATIO[0] < ratio < RATIO[1]
    assert st["time_defect_limit"] == pytest.approx(min(MARGIN * st["truncation_estimate"] + 1e-8 + harmonics * 1e-8,
                                                        CEILING), rel=1e-12)


def _states(sol, S=4096):
    b = HBBasis(sol.n_dof, sol.harmonics, S, False)
    q = b.from_record(sol.x_cos, sol.x_sin)
    x, v = b.to_samples(q), sol.omega * b.to_samples(b.derivative_matrix() @ q)
    return x, v


@pytest.mark.parametrize("name,X,scenario", [("duffing", 1.3, "baseline"), ("contact", 2.0, "baseline"),
                                             ("jenkins", 0.01, "baseline"), ("jenkins", 0.3, "mppr"),
                                             ("contact", 2.0, "ec")])
def test_truncation_estimate_against_refinement(name, X, scenario):
    """The estimate against the actual error of the N_h = 15 orbit: the scaled sup-norm distance
    of its displacement and velocity to the orbit at N_h = 63 (4x the samples when non-smooth)."""
    system = make_system(name)
    a = hb.solve_point(system, amplitude=X, scenario=scenario)
    opts = None if name == "duffing" else HBOptions(n_samples=4 * default_samples(63, False))
    b = hb.solve_point(system, amplitude=X, scenario=scenario, harmonics=63, guess=a, options=opts)
    assert a.converged and b.converged
    (xa, va), (xb, vb) = _states(a), _states(b)
    err = max(np.abs(xa - xb).max() / np.abs(xb).max(), np.abs(va - vb).max() / np.abs(vb).max())
    ratio = a.settings["truncation_estimate"] / err
    print(f"{name} {scenario} X1={X}: estimate {a.settings['truncation_estimate']:.2e}, |hb15 - hb63| {err:.2e}")
    assert ESTIMATE_VS_REFINEMENT[0] < ratio < ESTIMATE_VS_REFINEMENT[1]


@pytest.mark.parametrize("X,reason", [(1.65, "diverged"), (1.7, "not a positive frequency")])
def test_duffing_artifacts_are_not_converged(X, reason):
    """Past X1 ~ 1.64 m Newton from the first-order guess converges (residual ~1e-16) on balance
    solutions that are no orbits: omega = 0.045 rad/s with a spectrum that does not decay (1.65 m,
    the integration escapes over the saddle), and omega < 0 (1.7 m)."""
    s = hb.solve_point(make_system("duffing"), amplitude=X)
    assert s.residual < 1e-12                              # the balance alone cannot tell
    assert s.status is Status.NOT_AN_ORBIT and not s.converged
    assert reason in s.settings["time_check"]


def _branch_point(X):
    system = make_system("duffing")
    return system, hb.continuation(system, start_amplitude=1.5, stop_amplitude=X).solutions[-1]


def test_resolved_orbit_near_the_separatrix_passes_only_when_split():
    """X1 = 1.6 m on the branch is a real, resolved orbit (N_h = 63 integrates onto itself to
    round-off, N_h = 15 is 1.3e-5 off it, as estimated); the one-period map without windows
    multiplies that error by ~1e3, the 16 windows do not."""
    system, s = _branch_point(1.6)
    st = s.settings
    assert s.converged and st["time_defect"] < 2.0 * st["truncation_estimate"]
    ref = hb.solve_point(system, amplitude=1.6, harmonics=63, guess=s)
    assert ref.converged and ref.settings["time_defect"] < 1e-10
    p = _problem(system, "baseline", 15, None, None, HBOptions())
    q, fq, omega = p.res.unpack(p.from_solution(s))
    m = TimeModel(system, omega, [1.0], [fq[p.basis.cos_index(1), 0]], [0.0])
    Y, scale = sampled_states(m, p.basis, q, omega)
    assert time_defect(m, Y, scale, omega, 16) == pytest.approx(st["time_defect"], rel=1e-9)
    assert time_defect(m, Y, scale, omega, 1) > MARGIN * st["truncation_estimate"]     # would fail the rule


def test_duffing_branch_past_where_shooting_ends_is_made_of_orbits():
    """At X1 = 1.7 m (past 1.637 m, where shooting's branch ends) the continuation's point is an
    orbit: at N_h = 63 the balance integrates onto itself to 2e-11 (16 windows), and the N_h = 15
    point is within its estimate of it (omega 1.8e-6 off). Only the point solve from the
    first-order guess, omega < 0, is an artifact."""
    system, s = _branch_point(1.7)
    ref = hb.solve_point(system, amplitude=1.7, harmonics=63, guess=s)
    assert s.converged and ref.converged and ref.settings["time_defect"] < 1e-10
    assert abs(s.omega - ref.omega) / ref.omega < s.settings["truncation_estimate"]


def test_continuation_ends_before_the_first_point_that_fails():
    """The Duffing branch past X1 ~ 1.77 m is no longer resolved at N_h = 15 (estimate 0.03 .. 4,
    defects of the orbit's size): the branch ends there, and every returned point passed."""
    br = hb.continuation(make_system("duffing"), start_amplitude=1.5, stop_amplitude=1.8)
    assert br.stop is Status.NOT_AN_ORBIT and "is not an orbit" in br.message
    assert all(s.converged and s.settings["time_check"] == "passed" for s in br)
    assert 1.7 < br.amplitude[-1] < 1.79 and np.all(br.omega > 0.1)


def test_continuation_from_an_artifact_returns_it_as_not_converged():
    """A start point that fails the check ends the branch at once: its record says why."""
    br = hb.continuation(make_system("duffing"), start_amplitude=1.7, stop_amplitude=1.8)
    assert br.stop is Status.NOT_AN_ORBIT and len(br) == 1 and not br[0].converged
    assert "not a positive frequency" in br.message


def test_undersampled_balance_is_not_converged():
    """Contact at N_h = 15 with 32 AFT samples: the balance converges but the residual at twice
    the samples is 4e-3; with 64 samples 3.8e-4, below the limit."""
    system = make_system("contact")
    s = hb.solve_point(system, amplitude=2.0, options=HBOptions(n_samples=32))
    assert s.status is Status.NOT_AN_ORBIT and "sampling" in s.settings["time_check"]
    assert hb.solve_point(system, amplitude=2.0, options=HBOptions(n_samples=64)).converged


def test_record_carries_the_check():
    for scenario in ("baseline", "ec"):
        s = hb.solve_point(make_system("jenkins"), amplitude=0.01, scenario=scenario)
        for key in ("sample_check", "sample_check_limit", "time_defect", "truncation_estimate",
                    "time_defect_limit", "time_check"):
            assert key in s.settings
        assert s.settings["time_defect"] <= s.settings["time_defect_limit"]


def _beam(elements=20):
    from systems.generators import beam, modal_damping

    b = beam(length=0.7, width=0.014, height=0.014, E=2.05e11, rho=7800.0, elements=elements)
    return System(name="beam", M=b.M, C=modal_damping(b.M, b.K, 0.01), K=b.K,
                  elements=(CubicSpring(dof=b.tip, k_nl=-6e9),), drive_dof=b.tip)


def test_large_linear_part_is_checked_on_its_craig_bampton_model(monkeypatch):
    """The beam's check integrates a Craig-Bampton model; the model's own windowed error,
    computed on its linear part, accounts for the defect (measured 1.403e-5 against 1.390e-5),
    and the whole structure, integrated as it is, confirms the orbit (defect 4.9e-8)."""
    from hb import timecheck

    system = _beam()
    sol = hb.solve_point(system, amplitude=0.002)
    st = sol.settings
    assert sol.status is Status.CONVERGED and st["time_check_model"].startswith("its Craig-Bampton model: 13")
    assert st["time_check_model_error"] == pytest.approx(st["time_defect"], rel=0.05)
    assert st["time_defect_limit"] >= MARGIN * st["truncation_estimate"] + st["time_check_model_error"]
    monkeypatch.setattr(timecheck, "CHECK_BAND", 1e9)          # every mode kept: the structure itself
    p = _problem(system, "baseline", 15, None, None, HBOptions())
    whole = p.verify(p.from_solution(sol))
    assert whole.passed and whole.model == "the structure" and whole.model_error == 0.0
    assert whole.defect < 1e-6


def test_craig_bampton_check_rejects_what_is_not_an_orbit():
    """hb's beam orbit with its third harmonic at the tip raised by 1 %: not an orbit of the
    equations, and the reduced model's check says so (measured: defect 1.3e-3, limit 2.8e-5)."""
    system = _beam()
    sol = hb.solve_point(system, amplitude=0.002)
    p = _problem(system, "baseline", 15, None, None, HBOptions())
    z = p.from_solution(sol)
    q, fq, omega = p.res.unpack(z)
    q[p.basis.sin_index(3)] *= 1.01
    q[p.basis.cos_index(3)] *= 1.01
    v = _check_of(p, q, fq, omega)
    assert not v.passed and v.defect > 10 * v.model_error


def _check_of(p, q, fq, omega):
    from hb.timecheck import check

    return check(p.system, p.basis, p.check.basis, q, fq, omega, sample_check=0.0, step_tol=p.options.step_tol)


def test_the_nonlinear_mode_of_a_beam_is_checked_on_its_reduced_flow():
    """The EPMC's autonomous flow (damping C - xi M) reduced like the structure: the same
    accounting of the model's error (measured 1.4745e-5 against the defect 1.4766e-5)."""
    sol = hb.solve_point(_beam(), amplitude=1e-3, scenario="epmc")
    st = sol.settings
    assert sol.status is Status.CONVERGED and st["time_check_model"].startswith("its Craig-Bampton model")
    assert st["time_check_model_error"] == pytest.approx(st["time_defect"], rel=0.05)


def test_a_reduced_models_error_is_taken_with_a_margin():
    """beam_cubic EPMC at X1 = 0.774 mm: the Craig-Bampton model's error (3.0e-5) makes almost all
    of the defect; the defect exceeds it by 1.6e-7, more than the floor's 1.6e-7 for hb's own
    error, though the orbit is resolved (truncation estimate 2.6e-12). The continuation stopped
    there as "not an orbit" before the margin on the model error."""
    from hb.timecheck import MODEL_MARGIN

    sol = hb.solve_point(make_system("beam_cubic"), amplitude=0.000773758, scenario="epmc", estimate=False,
                         stability=False)
    st = sol.settings
    assert sol.converged, st.get("time_check")
    assert st["time_defect"] > st["time_check_model_error"] + 1e-7
    assert st["time_defect"] < (1.0 + MODEL_MARGIN) * st["time_check_model_error"]
