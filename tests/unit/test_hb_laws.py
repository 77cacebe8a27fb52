"""hb.laws (one law per element type) and hb.firstorder: every law's derivatives in the
displacement and the velocity against finite differences, the slider march against an
independent many-pass reference, the describing functions against quadrature of the laws, and
the closed forms (quadratic damper, cubic as a polynomial, Iwan as a sum of Jenkins elements)."""
import numpy as np
import pytest

from hb.basis import HBBasis
from hb.firstorder import describing
from hb.laws import LAWS, law_of, march, polynomial_degree
from systems import System
from systems.elements import (ELEMENT_TYPES, ContactSpring, CubicSpring, IwanJoint, JenkinsElement,
                              PolynomialSpring, QuadraticDamper, TanhCoulomb)

FD_STEP = 1e-7      # relative to the amplitude; far below the distance of a sample to a switch
FD_TOL = 1e-6       # central differences: O(h^2) plus round-off ~1e-16/h

JENKINS = JenkinsElement(k_T=50.0, mu=0.2, k_N=100.0, y0=-1.0 / 101.0)
IWAN = IwanJoint(k_T=50.0, f_s=0.198, n_sliders=20)
ELEMENTS = {
    "cubic": CubicSpring(k_nl=0.5),
    "contact": ContactSpring(k_p=5.0, x_g=0.5),
    "jenkins": JENKINS,
    "quadratic_damper": QuadraticDamper(c_q=0.02),
    "polynomial": PolynomialSpring(a=(0.3, -0.2, -0.5, 0.0, 0.1)),
    "tanh_coulomb": TanhCoulomb(f_s=0.1, v_reg=0.05),
    "iwan": IWAN,
}


def test_every_element_type_has_a_law():
    assert set(LAWS) == set(ELEMENT_TYPES) == set(ELEMENTS)


@pytest.mark.parametrize("kind", ELEMENTS)
def test_law_declares_what_the_element_does(kind):
    """The law depends on the velocity exactly when the element says it is rate dependent."""
    e = ELEMENTS[kind]
    b = HBBasis(1, 3, 64, False)
    r = 0.01 * np.sin(2 * np.pi * np.arange(64) / 64)
    _, _, dfdv = law_of(e).force(e.parameters, r, 0.3 * r if e.rate_dependent else None, b.E)
    assert (dfdv is not None) == e.rate_dependent
    assert (law_of(e).sliders is not None) == e.hysteretic


def _samples(amp, seed=3, harmonics=5, S=128):
    rng = np.random.default_rng(seed)
    b = HBBasis(1, harmonics, S, False)
    q = amp * rng.normal(size=b.n_coef) / np.arange(1, b.n_coef + 1)
    return b, q


@pytest.mark.parametrize("kind", ELEMENTS)
@pytest.mark.parametrize("amp", [0.003, 0.02, 1.0])
def test_displacement_jacobian_against_finite_differences(kind, amp):
    """``G = df/dq`` through ``r = E q`` (the history of the period for the sliders)."""
    e = ELEMENTS[kind]
    b, q = _samples(amp)
    v = 0.7 * b.E @ (b.derivative_matrix() @ q) if e.rate_dependent else None
    force = law_of(e).force

    def f(qq):
        return force(e.parameters, b.E @ qq, v, b.E)[0]

    G = force(e.parameters, b.E @ q, v, b.E)[1]
    fd = np.empty((b.n_samples, b.n_coef))
    for k in range(b.n_coef):
        dq = np.zeros(b.n_coef)
        dq[k] = FD_STEP * amp
        fd[:, k] = (f(q + dq) - f(q - dq)) / (2 * FD_STEP * amp)
    if G is None:                       # the law does not see the displacement
        assert np.all(fd == 0.0)
        return
    np.testing.assert_allclose(G, fd, atol=FD_TOL * (np.abs(G).max() + 1e-300))


@pytest.mark.parametrize("kind", [k for k, e in ELEMENTS.items() if e.rate_dependent])
@pytest.mark.parametrize("vamp", [0.003, 0.05, 2.0])
def test_velocity_derivative_against_finite_differences(kind, vamp):
    """``dfdv`` pointwise, sample by sample."""
    e = ELEMENTS[kind]
    b, q = _samples(0.1)
    r = b.E @ q
    v = vamp * np.sin(2 * np.pi * np.arange(b.n_samples) / b.n_samples + 0.3)
    force = law_of(e).force
    dfdv = force(e.parameters, r, v, b.E)[2]
    h = FD_STEP * vamp
    fd = (force(e.parameters, r, v + h, b.E)[0] - force(e.parameters, r, v - h, b.E)[0]) / (2 * h)
    np.testing.assert_allclose(dfdv, fd, atol=FD_TOL * np.abs(dfdv).max())


def test_polynomial_derivative_pointwise():
    """With ``E = I`` the displacement Jacobian is ``diag(df/dr)``: ``sum_k k a_k r^(k-1)``."""
    e = ELEMENTS["polynomial"]
    r = np.linspace(-1.3, 1.1, 17)
    f, G, _ = law_of(e).force(e.parameters, r, None, np.eye(17))
    a = np.array(e.a)
    k = np.arange(1, a.size + 1)
    np.testing.assert_allclose(f, (a * r[:, None] ** k).sum(axis=1), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(G, np.diag((k * a * r[:, None] ** (k - 1)).sum(axis=1)), rtol=1e-14, atol=1e-15)


def _jenkins_reference(x, k_T, f_s, passes=6):
    """Plain loop, many passes from w = 0; returns the last pass."""
    w, out = 0.0, np.empty_like(x)
    for _ in range(passes):
        for j, xj in enumerate(x):
            trial = k_T * (xj - w)
            if abs(trial) > f_s:
                trial = np.sign(trial) * f_s
                w = xj - trial / k_T
            out[j] = trial
    return out


def _jenkins(x):
    return law_of(JENKINS).force(JENKINS.parameters, x, None, np.zeros((x.size, 1)))[0]


@pytest.mark.parametrize("amp", [0.002, 0.01, 0.3])
def test_jenkins_two_passes_are_the_periodic_state(amp):
    theta = 2 * np.pi * np.arange(200) / 200
    x = amp * (np.sin(theta) + 0.3 * np.cos(3 * theta) - 0.1 * np.sin(5 * theta))
    f = _jenkins(x)
    np.testing.assert_allclose(f, _jenkins_reference(x, JENKINS.k_T, JENKINS.slip_force), atol=1e-14)
    assert np.abs(f).max() <= JENKINS.slip_force * (1 + 1e-14)


def test_jenkins_stuck_is_linear_about_rest():
    theta = 2 * np.pi * np.arange(64) / 64
    x = 0.9 * JENKINS.slip_force / JENKINS.k_T * np.sin(theta)
    np.testing.assert_allclose(_jenkins(x), JENKINS.k_T * x, atol=1e-15)


@pytest.mark.parametrize("amp", [1e-4, 0.003, 0.02])
def test_iwan_is_the_sum_of_its_sliders(amp):
    """The vectorized march of the joint equals each slider marched alone by the reference
    loop, summed; the positions it returns are ``r - f_i / k_i``."""
    theta = 2 * np.pi * np.arange(256) / 256
    x = amp * (np.sin(theta) + 0.2 * np.cos(3 * theta))
    k, fs = IWAN.sliders()
    f, _, w = march(k, fs, x, np.zeros((256, 0)))
    ref = [_jenkins_reference(x, ki, fi) for ki, fi in zip(k, fs)]
    np.testing.assert_allclose(f, np.sum(ref, axis=0), atol=1e-15 * IWAN.f_s * k.size)
    np.testing.assert_allclose(w, x[:, None] - np.array(ref).T / k, atol=1e-13 * amp)


def test_polynomial_degree_decides_the_samples():
    def sdof(*els):
        return System(name="t", M=[[1.0]], C=[[0.0]], K=[[1.0]], elements=els)

    assert polynomial_degree(sdof(CubicSpring(k_nl=1.0))) == 3
    assert polynomial_degree(sdof(CubicSpring(k_nl=1.0), PolynomialSpring(a=(0, 0, 0, 0, 2.0, 0.0)))) == 5
    assert polynomial_degree(sdof(CubicSpring(k_nl=1.0), QuadraticDamper(c_q=1.0))) is None


QUAD_SAMPLES = 2**16   # trapezoid on a periodic kinked integrand: error ~ S^-2 ~ 1e-10
QUAD_TOL = 1e-7
OMEGA = 1.7


@pytest.mark.parametrize("kind,amps", [
    ("cubic", [0.1, 1.3]),
    ("contact", [0.4, 0.6, 3.0]),
    ("jenkins", [0.003, 0.005, 0.01, 0.5]),
    ("quadratic_damper", [0.01, 0.8]),
    ("polynomial", [0.05, 1.2]),
    ("tanh_coulomb", [0.001, 0.03, 2.0]),
    ("iwan", [1e-5, 1e-3, 0.004, 0.05]),
])
def test_describing_functions_against_quadrature(kind, amps):
    e = ELEMENTS[kind]
    b = HBBasis(1, 1, QUAD_SAMPLES, False)
    theta = 2 * np.pi * np.arange(QUAD_SAMPLES) / QUAD_SAMPLES
    for A in amps:
        for sign in (1.0, -1.0):
            x, v = sign * A * np.sin(theta), sign * A * OMEGA * np.cos(theta)
            f = law_of(e).force(e.parameters, x, v if e.rate_dependent else None, b.E)[0]
            c0, c1, s1 = b.from_samples(f[:, None])[:, 0]
            fs, fc = describing(e, sign * A, OMEGA)
            scale = abs(s1) + abs(c1) + 1e-300
            assert abs(fs - s1) <= QUAD_TOL * scale, (A, sign, fs, s1)
            assert abs(fc - c1) <= QUAD_TOL * scale, (A, sign, fc, c1)


def test_quadratic_damper_first_harmonic_closed_form():
    """``c_q |v| v`` at ``x = X sin``: the first harmonic is in quadrature (cos), ``F_c =
    8 c_q omega^2 X^2 / (3 pi)`` (an equivalent viscous damping ``8 c_q omega X / (3 pi)``), and
    ``F_s = 0``; the AFT at 4096 samples leaves the n^-4 tail's aliasing, < 1e-12."""
    e = ELEMENTS["quadratic_damper"]
    b = HBBasis(1, 3, 4096, False)
    X, w = 0.3, 1.3
    q = np.zeros(b.n_coef)
    q[b.sin_index(1)] = X
    v = w * b.E @ (b.derivative_matrix() @ q)
    f = law_of(e).force(e.parameters, b.E @ q, v, b.E)[0]
    F = b.from_samples(f)
    closed = 8.0 * e.c_q * w**2 * X**2 / (3.0 * np.pi)
    assert F[b.cos_index(1)] == pytest.approx(closed, rel=1e-12)
    assert abs(F[b.sin_index(1)]) < 1e-15 and abs(F[0]) < 1e-15
    assert F[b.cos_index(3)] == pytest.approx(8.0 * e.c_q * w**2 * X**2 / (15.0 * np.pi), rel=1e-10)
