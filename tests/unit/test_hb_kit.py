"""The element kit in hb: the residual Jacobians (omega column included: ``dF_nl/domega`` of the
rate-dependent laws) against finite differences in every formulation, orbits against closed
forms and against equivalent systems (the cubic as a polynomial, an Iwan joint as a sum of
Jenkins elements, Segalman's dissipation), the a-posteriori time check on the new presets, and
the guard that refuses an element type hb does not implement before any numerics run."""
import numpy as np
import pytest

import hb
from hb.basis import HBBasis
from hb.condensed import CondensedResidual
from hb.epmc import EPMCResidual
from hb.residual import PhaseResonanceResidual
from hb.shaker import CondensedECResidual, ECResidual
from hb.timeflow import TimeModel
from systems import InputError, Status, System, make_shaker, make_system
from systems import elements as kit
from systems.elements import CubicSpring, JenkinsElement, PolynomialSpring, QuadraticDamper, TanhCoulomb
from systems.generators import chain

FD_STEP = 1e-7   # relative; sample switches are at a distance >> this from a random point
FD_TOL = 1e-6    # relative to the largest Jacobian entry


def _sdof(*elements, c=0.01, k=1.0):
    return System(name="t", M=[[1.0]], C=[[c]], K=[[k]], elements=elements)


def _joint():
    """Two DOFs: a quadratic damper and a polynomial spring between them, tanh friction to ground."""
    M, K = np.diag([1.0, 0.5]), np.array([[2.0, -1.0], [-1.0, 1.0]])
    return System(name="joint", M=M, C=0.02 * K, K=K, drive_dof=1, elements=(
        QuadraticDamper(dof=0, dof2=1, c_q=0.3), PolynomialSpring(dof=0, dof2=1, a=(0.0, 0.4, -0.6)),
        TanhCoulomb(dof=1, f_s=0.05, v_reg=0.1)))


def _chain():
    """Six masses, a quadratic damper on the first: five linear DOFs to condense."""
    M, K = chain(n=6, m=1.0, k=1.0)
    return System(name="chain6", M=M, C=0.01 * K, K=K, drive_dof=0,
                  elements=(QuadraticDamper(dof=0, c_q=0.05), CubicSpring(dof=0, k_nl=0.2)))


SYSTEMS = {
    "duffing_quadratic": lambda: make_system("duffing_quadratic"),
    "iwan": lambda: make_system("iwan"),
    "even_polynomial_tanh": lambda: _sdof(PolynomialSpring(a=(0.1, 0.3, -0.5)), TanhCoulomb(f_s=0.02, v_reg=0.05)),
    "joint": _joint,
}


def _fd_check(res, z, amp):
    _, J = res(z)
    fd = np.empty_like(J)
    for k in range(z.size):
        h = FD_STEP * max(abs(z[k]), amp)
        dz = np.zeros_like(z)
        dz[k] = h
        fd[:, k] = (res(z + dz)[0] - res(z - dz)[0]) / (2 * h)
    np.testing.assert_allclose(J, fd, atol=FD_TOL * np.abs(J).max())
    return J, fd


def _random_z(n, amp, omega, seed=7):
    z = amp * np.random.default_rng(seed).normal(size=n) / np.sqrt(np.arange(1, n + 1))
    z[-1] = omega
    return z


@pytest.mark.parametrize("name", SYSTEMS)
@pytest.mark.parametrize("amp", [0.004, 0.5])
def test_phase_resonance_jacobian_with_the_omega_column(name, amp):
    system = SYSTEMS[name]()
    r = PhaseResonanceResidual(system, HBBasis(system.n_dof, 5, 128, system.odd), (1,))
    z = _random_z(r.n_unknowns, amp, 1.3)
    _fd_check(r, z, amp)
    q, _, w = r.unpack(z)
    dFw = r.nonlinear(q, w)[2]
    if not any(e.rate_dependent for e in system.elements):
        assert np.all(dFw == 0.0)
        return
    # the element forces' own omega derivative, checked apart from the linear part's
    h = FD_STEP * w
    fd = (r.nonlinear(q, w + h)[0] - r.nonlinear(q, w - h)[0]) / (2 * h)
    assert np.abs(dFw).max() > 0.0
    np.testing.assert_allclose(dFw, fd, atol=FD_TOL * np.abs(dFw).max())


@pytest.mark.parametrize("name", ["duffing_quadratic", "joint"])
def test_epmc_jacobian_with_the_omega_column(name):
    system = SYSTEMS[name]()
    r = EPMCResidual(system, HBBasis(system.n_dof, 5, 128, system.odd))
    z = _random_z(r.n_unknowns, 0.3, 1.1)
    z[r.xi_index] = 0.05
    _fd_check(r, z, 0.3)


@pytest.mark.parametrize("cls", [ECResidual, CondensedECResidual])
def test_ec_jacobian_with_the_omega_column(cls):
    system = make_system("duffing_quadratic")
    r = cls(system, HBBasis(1, 5, 128, True), make_shaker())
    z = _random_z(r.n_unknowns, 0.3, 1.1)
    z[r.amplitude_index()] = 0.3
    _fd_check(r, z, 0.3)


def test_condensed_jacobian_with_the_omega_column():
    system = _chain()
    r = CondensedResidual(system, HBBasis(system.n_dof, 5, 128, system.odd), (1,))
    _fd_check(r, _random_z(r.n_unknowns, 0.3, 0.9), 0.3)


# --- orbits ---------------------------------------------------------------------------------------

def _same_orbit(a, b, tol):
    assert a.converged and b.converged
    scale = np.abs(a.x_sin).max()
    assert abs(a.omega - b.omega) <= tol * a.omega
    assert np.abs(a.x_cos - b.x_cos).max() <= tol * scale and np.abs(a.x_sin - b.x_sin).max() <= tol * scale
    assert abs(a.force_amplitude - b.force_amplitude) <= tol * abs(a.force_amplitude)


@pytest.mark.parametrize("X", [0.3, 1.0, 1.5])
def test_polynomial_spring_reproduces_the_cubic_spring(X):
    """``a = (0, 0, -k_nl)`` on the Duffing preset: the same samples, the same orbit to round-off
    (the Horner sum and ``-k_nl r^3`` differ in the last bit)."""
    duffing = make_system("duffing")
    k, c, k_nl = (duffing.parameters[p] for p in ("k", "c", "k_nl"))
    poly = System(name="duffing", M=[[1.0]], C=[[c]], K=[[k]], elements=(PolynomialSpring(a=(0.0, 0.0, -k_nl)),))
    a, b = hb.solve_point(duffing, amplitude=X), hb.solve_point(poly, amplitude=X)
    assert a.settings["n_samples"] == b.settings["n_samples"] == 64
    _same_orbit(a, b, 1e-14)


def test_even_polynomial_terms_produce_a_mean():
    """``f = a_2 r^2`` pushes the mean to ``X_0 = -a_2 X^2 / (2 k)`` to first order (the mean of
    ``sin^2`` is 1/2), and the odd-only basis is not used (the system is not odd)."""
    k, a2, X = 1.0, 0.2, 0.05
    s = hb.solve_point(_sdof(PolynomialSpring(a=(0.0, a2)), k=k), amplitude=X)
    assert s.converged and not s.settings["odd_only"]
    X0 = -a2 * X**2 / (2.0 * k)
    assert s.x_cos[0, 0] == pytest.approx(X0, rel=0.02)
    assert abs(s.x_cos[2, 0]) > 1e-2 * abs(X0)               # and a second harmonic


def test_iwan_joint_reproduces_its_jenkins_sliders():
    """One IwanJoint against a System of its sliders as JenkinsElements (``mu = 1``, ``k_N =
    F_s,i``, ``y0 = -1``): the same orbit to 1e-12, in microslip and in macroslip."""
    iwan = make_system("iwan", n_sliders=8)
    k, f = iwan.elements[0].sliders()
    sliders = tuple(JenkinsElement(k_T=ki, mu=1.0, k_N=fi, y0=-1.0) for ki, fi in zip(k, f))
    jenk = System(name="iwan", M=iwan.M, C=iwan.C, K=iwan.K, elements=sliders)
    for X in (0.002, 0.01):      # microslip; macroslip (phi_max = 5.9 mm)
        a, b = hb.solve_point(iwan, amplitude=X), hb.solve_point(jenk, amplitude=X)
        _same_orbit(a, b, 1e-12)
        assert a.settings["time_check"] == b.settings["time_check"] == "passed"


SEGALMAN_TOL = 0.06   # the 20-slider discretization's dissipation is within 5 % of the power law


@pytest.mark.parametrize("X", [3e-4, 1e-3, 3e-3])
def test_iwan_modal_damping_against_segalman(X):
    """EPMC on the iwan preset at small amplitude (X < phi_max = 5.9 mm): the joint's part of the
    dissipation per cycle, ``pi omega X^2 (xi m - c_1)`` (energy balance of the fundamental), is
    Segalman's ``4 R X^(chi+3) / ((chi+2)(chi+3))``."""
    system = make_system("iwan")
    joint = system.elements[0]
    s = hb.solve_point(system, amplitude=X, scenario="epmc")
    assert s.converged
    xi, w = s.settings["xi"], s.omega
    D_hb = np.pi * w * X**2 * (xi * system.M[0, 0] - system.C[0, 0])
    D_seg = joint.dissipation_small_amplitude(X)
    print(f"X = {X:g}: D hb {D_hb:.4e}  Segalman {D_seg:.4e}  ratio {D_hb / D_seg:.4f}")
    assert D_hb == pytest.approx(D_seg, rel=SEGALMAN_TOL)


@pytest.mark.parametrize("name,X,scenario", [
    ("duffing_quadratic", 0.1, "baseline"), ("duffing_quadratic", 0.5, "baseline"),
    ("duffing_quadratic", 1.2, "baseline"), ("duffing_quadratic", 0.5, "mppr"),
    ("duffing_quadratic", 0.5, "epmc"), ("duffing_quadratic", 0.5, "ec"),
    ("iwan", 3e-4, "baseline"), ("iwan", 0.003, "baseline"), ("iwan", 0.02, "baseline"),
    ("iwan", 0.003, "epmc"),
])
def test_time_check_passes_on_the_new_presets(name, X, scenario):
    s = hb.solve_point(make_system(name), amplitude=X, scenario=scenario)
    st = s.settings
    print(f"{name} {scenario} X1={X}: omega {s.omega:.10g} defect {st['time_defect']:.2e} "
          f"estimate {st['truncation_estimate']:.2e} limit {st['time_defect_limit']:.2e}")
    assert s.status is Status.CONVERGED and st["time_check"] == "passed"


def test_quadratic_damper_orbit_against_its_equivalent_damping():
    """At small amplitude the orbit is the linear one with ``c + 8 c_q omega X / (3 pi)``: the
    phase-resonance force is ``F = (c + c_eq) omega X`` to the order of the 3rd harmonic it drives."""
    system = make_system("duffing_quadratic", k_nl=0.0)
    X = 0.05
    s = hb.solve_point(system, amplitude=X)
    c, c_q = system.parameters["c"], system.parameters["c_q"]
    F = (c + 8.0 * c_q * s.omega * X / (3.0 * np.pi)) * s.omega * X
    assert s.converged and s.omega == pytest.approx(1.0, abs=1e-6)   # the 3rd harmonic shifts it 2e-8
    assert s.force_amplitude == pytest.approx(F, rel=1e-3)


# --- element types hb does not implement ---------------------------------------------------------

@pytest.fixture
def unknown_kind(monkeypatch):
    """An element type the kit registers but hb has no law for."""
    from dataclasses import dataclass
    from typing import ClassVar

    @dataclass(frozen=True, kw_only=True)
    class Mystery(CubicSpring):
        kind: ClassVar[str] = "mystery"

    monkeypatch.setitem(kit.ELEMENT_TYPES, "mystery", Mystery)
    return _sdof(Mystery(k_nl=0.1))


@pytest.mark.parametrize("call", [
    lambda s: hb.solve_point(s, amplitude=0.1),
    lambda s: hb.solve_point(s, force=0.01),
    lambda s: hb.solve_point(s, amplitude=0.1, scenario="epmc"),
    lambda s: hb.solve_point(s, amplitude=0.1, scenario="ec"),
    lambda s: hb.continuation(s, start_amplitude=0.1, stop_amplitude=0.2),
    lambda s: hb.continuation(s, scenario="epmc", start_amplitude=0.1, stop_amplitude=0.2),
    lambda s: PhaseResonanceResidual(s, HBBasis(1, 3, 16, True), (1,)),
])
def test_unknown_element_type_is_refused_before_any_numerics(unknown_kind, call, monkeypatch):
    import hb.newton

    def no_numerics(*a, **k):
        raise AssertionError("a solve started")

    monkeypatch.setattr(hb.newton, "newton", no_numerics)
    with pytest.raises(InputError, match="hb does not implement element type 'mystery'"):
        call(unknown_kind)


@pytest.mark.parametrize("name,table", [("jenkins", "kind"), ("duffing", "sm_int")])
def test_time_kernel_fails_loudly_on_an_unknown_code(name, table):
    """The kernels' dispatch ends in an explicit branch: an unknown unit code stops the
    integration with an error, never another unit's physics."""
    model = TimeModel(make_system(name), 1.0, [1.0], [0.1], [0.0])
    codes = getattr(model, table)      # the switching kinds, or the smooth rows' code column
    if codes.ndim == 2:
        codes[:, 0] = 7
    else:
        codes[:] = 7
    with pytest.raises(RuntimeError, match="does not implement"):
        model.integrate(0.0, 1.0, np.zeros(model.n_y), np.ones(model.n_y), rtol=1e-10,
                        atol=np.full(model.n_y, 1e-12), blowup=1e3, max_step=0.1)


def test_time_model_smooth_terms_against_scipy():
    """The pointwise smooth terms (polynomial with even powers, quadratic damper, tanh) against
    scipy's DOP853 on the same equation written out here."""
    from scipy.integrate import solve_ivp

    system = _sdof(PolynomialSpring(a=(0.1, 0.3, -0.5)), QuadraticDamper(c_q=0.2),
                   TanhCoulomb(f_s=0.05, v_reg=0.1), c=0.02)
    w, F = 1.1, 0.2
    model = TimeModel(system, w, [1.0], [F], [0.0])

    def rhs(t, y):
        x, v = y
        f = 0.1 * x + 0.3 * x**2 - 0.5 * x**3 + 0.2 * abs(v) * v + 0.05 * np.tanh(v / 0.1)
        return [v, F * np.cos(w * t) - 0.02 * v - x - f]

    y0, t1 = [0.4, -0.1], 9.0
    ref = solve_ivp(rhs, (0.0, t1), y0, method="DOP853", rtol=1e-13, atol=1e-14).y[:, -1]
    y, outcome = model.integrate(0.0, t1, y0, np.ones(2), rtol=1e-12, atol=np.full(2, 1e-14),
                                 blowup=1e3, max_step=0.1)
    assert outcome == 0
    np.testing.assert_allclose(y, ref, rtol=0, atol=1e-10)
