"""hb.forces and hb.firstorder: sample Jacobians against finite differences, the Jenkins march
against an independent many-pass reference, and the first-order describing functions (paper
Eqs. 40, A.12, B.10-B.11) against quadrature of the force laws."""
import numpy as np
import pytest

from hb import forces
from hb.basis import HBBasis
from hb.firstorder import describing
from systems import ContactSpring, CubicSpring, JenkinsElement

FD_STEP = 1e-7      # relative to the amplitude; far below the distance of a sample to a switch
FD_TOL = 1e-6       # central differences: O(h^2) plus round-off ~1e-16/h

JENKINS = JenkinsElement(k_T=50.0, mu=0.2, k_N=100.0, y0=-1.0 / 101.0)
LAWS = {
    "cubic": lambda x, E: forces.cubic(x, E, 0.5),
    "contact": lambda x, E: forces.contact(x, E, 5.0, 0.5),
    "jenkins": lambda x, E: forces.jenkins(x, E, JENKINS.k_T, JENKINS.slip_force),
}


@pytest.mark.parametrize("name", LAWS)
@pytest.mark.parametrize("amp", [0.003, 0.02, 1.0])
def test_sample_jacobian_against_finite_differences(name, amp):
    rng = np.random.default_rng(3)
    b = HBBasis(1, 5, 128, False)
    q = amp * rng.normal(size=b.n_coef) / np.arange(1, b.n_coef + 1)
    law = LAWS[name]
    f, G = law(b.E @ q, b.E)
    fd = np.empty_like(G)
    for k in range(b.n_coef):
        dq = np.zeros(b.n_coef)
        dq[k] = FD_STEP * amp
        fd[:, k] = (law(b.E @ (q + dq), b.E)[0] - law(b.E @ (q - dq), b.E)[0]) / (2 * FD_STEP * amp)
    scale = np.abs(G).max() + 1e-300
    np.testing.assert_allclose(G, fd, atol=FD_TOL * scale)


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


@pytest.mark.parametrize("amp", [0.002, 0.01, 0.3])
def test_jenkins_two_passes_are_the_periodic_state(amp):
    theta = 2 * np.pi * np.arange(200) / 200
    x = amp * (np.sin(theta) + 0.3 * np.cos(3 * theta) - 0.1 * np.sin(5 * theta))
    f, _ = forces.jenkins(x, np.zeros((200, 1)), JENKINS.k_T, JENKINS.slip_force)
    np.testing.assert_allclose(f, _jenkins_reference(x, JENKINS.k_T, JENKINS.slip_force), atol=1e-14)
    assert np.abs(f).max() <= JENKINS.slip_force * (1 + 1e-14)


def test_jenkins_stuck_is_linear_about_rest():
    theta = 2 * np.pi * np.arange(64) / 64
    x = 0.9 * JENKINS.slip_force / JENKINS.k_T * np.sin(theta)
    f, _ = forces.jenkins(x, np.zeros((64, 1)), JENKINS.k_T, JENKINS.slip_force)
    np.testing.assert_allclose(f, JENKINS.k_T * x, atol=1e-15)


QUAD_SAMPLES = 2**16   # trapezoid on a periodic kinked integrand: error ~ S^-2 ~ 1e-10
QUAD_TOL = 1e-7


@pytest.mark.parametrize("element,amps", [
    (CubicSpring(k_nl=0.5), [0.1, 1.3]),
    (ContactSpring(k_p=5.0, x_g=0.5), [0.4, 0.6, 3.0]),
    (JENKINS, [0.003, 0.005, 0.01, 0.5]),
])
def test_describing_functions_against_quadrature(element, amps):
    b = HBBasis(1, 1, QUAD_SAMPLES, False)
    theta = 2 * np.pi * np.arange(QUAD_SAMPLES) / QUAD_SAMPLES
    for A in amps:
        for sign in (1.0, -1.0):
            x = sign * A * np.sin(theta)
            if isinstance(element, CubicSpring):
                f, _ = forces.cubic(x, b.E, element.k_nl)
            elif isinstance(element, ContactSpring):
                f, _ = forces.contact(x, b.E, element.k_p, element.x_g)
            else:
                f, _ = forces.jenkins(x, b.E, element.k_T, element.slip_force)
            c0, c1, s1 = b.from_samples(f[:, None])[:, 0]
            fs, fc = describing(element, sign * A)
            scale = abs(s1) + abs(c1) + 1e-300
            assert abs(fs - s1) <= QUAD_TOL * scale, (A, sign, fs, s1)
            assert abs(fc - c1) <= QUAD_TOL * scale, (A, sign, fc, c1)
