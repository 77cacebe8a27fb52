"""Phase-resonant orbits by shooting: closed forms, self-consistency under tolerance refinement,
the record's conventions, MPPR conditions, and the identifiers on the baseline orbits."""
import numpy as np
import pytest

import shooting
import shooting.orbit.solve as solve_module
from compare.identifiers import identify
from shooting import ShootingOptions
from shooting.orbit.api import _guess_from_solution
from shooting.engine.integrator import IntegratorOptions
from shooting.plant.model import model_of
from shooting.orbit.period import prepared_map
from shooting.orbit.periodicity import size_floor
from shooting.orbit.solve import _Equations, phase_resonance
from systems import make_system
from systems.solution import Status

FINE = ShootingOptions(rtol=1e-12, atol=1e-12)
# acceptance: omega and zeta self-consistent under tolerance refinement, from the default
# tolerances (1e-12) to 100 times tighter (rtol = 1e-10 gives Duffing's zeta to ~3e-10: not a
# setting that claims 1e-10)
REFINED = ShootingOptions(rtol=1e-14, atol=1e-14)
SMOOTH_CONSISTENCY = 1e-10
NONSMOOTH_CONSISTENCY = 1e-8
# acceptance: linear zeta = c / (2 sqrt(k m)) to 1e-10
LINEAR_ZETA = 1e-10
# the three identifiers reduce to one formula for an SDOF (paper Section 3.4); rounding only
IDENTIFIER_AGREEMENT = 1e-9


def zeta_eq30(sol, m=1.0):
    """Eq. 30 (SDOF EPMC), inline."""
    Fc, Fs = sol.f_cos[1, 0], sol.f_sin[1, 0]
    Xc, Xs = sol.x_cos[1, 0], sol.x_sin[1, 0]
    return (Fc * Xs - Xc * Fs) / (2 * m * sol.omega**2 * (Xc**2 + Xs**2))


def zeta_eq28(sol, m):
    """Eqs. 28-29 with phi_dp^2 = 1/m and the accelerance of the fundamental."""
    A = sol.omega**2 * np.hypot(sol.x_cos[1, 0], sol.x_sin[1, 0])
    return (1.0 / m) / (2 * A / np.hypot(sol.f_cos[1, 0], sol.f_sin[1, 0]))


@pytest.mark.parametrize("m, c, k", [(1.0, 0.05, 1.0), (2.5, 0.3, 7.0)])
def test_linear_zeta_closed_form(m, c, k):
    sys_ = make_system("duffing", m=m, c=c, k=k, k_nl=0.0)
    sol = shooting.solve_point(sys_, amplitude=0.3, options=FINE)
    assert sol.converged
    zeta = c / (2 * np.sqrt(k * m))
    Fc, Xs = sol.f_cos[1, 0], sol.x_sin[1, 0]
    assert Fc / (2 * m * sol.omega**2 * Xs) == pytest.approx(zeta, rel=LINEAR_ZETA)
    assert zeta_eq28(sol, m) == pytest.approx(zeta, rel=LINEAR_ZETA)
    assert sol.omega == pytest.approx(np.sqrt(k / m), rel=LINEAR_ZETA)


def test_jenkins_stuck_regime_is_linear():
    sys_ = make_system("jenkins")
    sol = shooting.solve_point(sys_, amplitude=2e-3, options=FINE)
    assert sol.converged and sol.settings["events"] == 0
    assert sol.omega == pytest.approx(np.sqrt(51.0), rel=LINEAR_ZETA)
    assert zeta_eq28(sol, 1.0) == pytest.approx(0.01 / (2 * np.sqrt(51.0)), rel=LINEAR_ZETA)


@pytest.mark.parametrize("name, X, tol", [
    ("duffing", 0.8, SMOOTH_CONSISTENCY),
    ("contact", 1.5, NONSMOOTH_CONSISTENCY),
    ("jenkins", 0.02, NONSMOOTH_CONSISTENCY),
])
def test_self_consistent_under_tolerance_refinement(name, X, tol):
    sys_ = make_system(name)
    a = shooting.solve_point(sys_, amplitude=X)
    b = shooting.solve_point(sys_, amplitude=X, guess=a, options=REFINED)
    assert a.converged and b.converged
    assert abs(a.omega - b.omega) < tol * b.omega
    assert abs(zeta_eq30(a) - zeta_eq30(b)) < tol * zeta_eq30(b)


@pytest.mark.parametrize("name", ["duffing", "contact", "jenkins", "duffing2dof"])
def test_record_conventions_and_settings(name):
    sys_ = make_system(name)
    X = {"duffing": 0.5, "contact": 1.0, "jenkins": 0.01, "duffing2dof": 0.3}[name]
    sol = shooting.solve_point(sys_, amplitude=X)
    d = sol.drive_dof
    assert sol.status is Status.CONVERGED and sol.solver == "shooting"
    assert sol.harmonics == 15 and sol.x_cos.shape == (16, sys_.n_dof)
    assert sol.amplitude == pytest.approx(X, rel=1e-12)
    assert abs(sol.x_cos[1, d]) < 1e-12 and sol.x_sin[1, d] > 0 and sol.f_cos[1, d] > 0
    assert np.all(sol.f_sin == 0) and np.all(sol.f_cos[2:] == 0)
    assert sol.phase_lag == pytest.approx(np.pi / 2, abs=1e-10)
    assert sol.residual < 1e-9
    for key in ("rtol", "atol", "steps", "events", "newton_iterations", "harmonics"):
        assert key in sol.settings
    assert sol.floquet is not None and sol.stable is not None
    if name in ("contact", "jenkins"):
        assert sol.settings["events"] >= 2


def test_force_form_reproduces_amplitude_form():
    sys_ = make_system("duffing")
    a = shooting.solve_point(sys_, amplitude=0.6)
    b = shooting.solve_point(sys_, force=a.force_amplitude)
    assert b.converged
    assert b.amplitude == pytest.approx(0.6, rel=1e-9)
    assert b.omega == pytest.approx(a.omega, rel=1e-10)


def test_mppr_quadrature_at_every_resonant_harmonic():
    sys_ = make_system("duffing")
    sol = shooting.solve_point(sys_, amplitude=0.8, scenario="mppr")
    assert sol.converged
    for h in range(1, 16, 2):
        assert abs(sol.x_cos[h, 0]) < 1e-12
    assert np.abs(sol.f_cos[3, 0]) > 0 and np.all(sol.f_cos[2::2] == 0)
    base = shooting.solve_point(sys_, amplitude=0.8)
    # higher harmonics in resonance carry part of the dissipation: a different F_1 (Section 6)
    assert sol.force_amplitude != pytest.approx(base.force_amplitude, rel=1e-6)


@pytest.mark.parametrize("name", ["duffing", "contact", "jenkins"])
def test_identifiers_agree_on_baseline_orbits(name):
    sys_ = make_system(name)
    lo, hi = {"duffing": (0.05, 1.2), "contact": (0.2, 2.5), "jenkins": (2e-3, 0.02)}[name]
    br = shooting.continuation(sys_, start_amplitude=lo, stop_amplitude=hi,
                               options=ShootingOptions(max_step=0.2))
    assert br.stop is Status.TARGET_REACHED and len(br) >= 3
    z = identify(br, sys_)
    m = sys_.M[0, 0]
    inline = np.array([zeta_eq28(s, m) for s in br])
    for key in ("epmc", "modal", "frf"):
        assert np.allclose(z[key], inline, rtol=IDENTIFIER_AGREEMENT, atol=0.0)


def test_duffing_backbone_matches_first_order_at_small_amplitude():
    # Eq. 42 is exact to O(X^4) corrections: check the trend, not the digits
    sys_ = make_system("duffing")
    sol = shooting.solve_point(sys_, amplitude=0.05)
    assert sol.omega == pytest.approx(np.sqrt(4 - 3 * 0.5 * 0.05**2) / 2, rel=1e-5)


def test_duffing2dof_backbone():
    sys_ = make_system("duffing2dof")
    br = shooting.continuation(sys_)
    assert br.stop is Status.TARGET_REACHED
    assert br.omega[0] == pytest.approx(1.0, rel=1e-3)
    assert np.all(np.diff(br.omega) < 0)  # softening
    assert all(s.stable for s in br)


# a point verified by its own record pass is within one Newton update (<= newton_tol) of the
# orbit converged with a further Jacobian pass; omega ~0.87 rad/s, X 0.8 m
VERIFIED_AGREEMENT = 1e-10


@pytest.mark.parametrize("form", ["force", "amplitude", "omega"])
def test_record_pass_verified_point_is_the_orbit_and_its_residual_is_its_own(form):
    sys_ = make_system("duffing")
    model = model_of(sys_)
    target = shooting.solve_point(sys_, amplitude=0.8)
    g = _guess_from_solution(shooting.solve_point(sys_, amplitude=0.78), model, (1,))
    if form == "force":
        g = type(g)(y0=g.y0, omega=g.omega, forces=np.array([target.force_amplitude]))
    elif form == "omega":
        g = type(g)(y0=g.y0, omega=target.omega, forces=g.forces)
    kw = dict(amplitude=0.8 if form == "amplitude" else None, fixed_omega=form == "omega")
    opts = IntegratorOptions()
    res = phase_resonance(model, (1,), g, integrator=opts, newton_tol=1e-10, max_iterations=25,
                          harmonics=15, **kw)
    assert res.status is Status.CONVERGED
    # the returned point and residual: re-integrating the record there gives the same residual
    rec = prepared_map(model, (1,), harmonics=15, sensitivities=False, options=opts)
    out = rec.run(res.point.y0, res.point.omega, res.point.forces)
    eq = _Equations(model, (1,), kw["amplitude"], kw["fixed_omega"])
    floor = size_floor(opts.atol, 1e-10)
    assert eq.verify(out[0], out[3], out[4], 15, res.point.omega, floor)[0] == res.residual
    assert np.array_equal(out[4][:16, 0], res.period.x_cos[:, 0])
    # without the verification shortcut (a factor no update meets), the same orbit
    old = solve_module.VERIFY_FACTOR
    try:
        solve_module.VERIFY_FACTOR = 0.0
        ref = phase_resonance(model, (1,), g, integrator=opts, newton_tol=1e-10,
                              max_iterations=25, harmonics=15, **kw)
    finally:
        solve_module.VERIFY_FACTOR = old
    assert old > 0.0 and ref.status is Status.CONVERGED
    assert ref.iterations == res.iterations + 1  # one Jacobian pass saved
    assert res.point.omega == pytest.approx(ref.point.omega, rel=VERIFIED_AGREEMENT)
    assert res.point.forces[0] == pytest.approx(ref.point.forces[0], rel=VERIFIED_AGREEMENT)
