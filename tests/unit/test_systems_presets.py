"""systems.presets, oscillators, shaker: the paper's Table 2 values, derived quantities, and
every validation error of the system descriptions."""
import numpy as np
import pytest

from systems import (DEFAULT_SHAKER, PAPER_SYSTEMS, PRESETS, SHAKER_PRESETS, ContactSpring, CubicSpring,
                     InputError, JenkinsElement, ShakerParams, System, make_shaker, make_system)
from systems.errors import check_finite, check_int, check_matrix, check_nonnegative, check_positive

ROUNDOFF = 1e-12


def test_table2_duffing_and_contact():
    d = make_system("duffing")
    assert (d.M[0, 0], d.C[0, 0], d.K[0, 0]) == (1.0, 0.05, 1.0)
    (el,) = d.elements
    assert isinstance(el, CubicSpring) and el.k_nl == 0.5 and el.odd and d.odd
    c = make_system("contact")
    assert (c.M[0, 0], c.C[0, 0], c.K[0, 0]) == (1.0, 0.05, 1.0)
    (el,) = c.elements
    assert isinstance(el, ContactSpring) and (el.k_p, el.x_g) == (5.0, 0.5)
    assert not c.odd


def test_table2_jenkins_preload_and_slip_force():
    j = make_system("jenkins")
    assert (j.M[0, 0], j.C[0, 0], j.K[0, 0]) == (1.0, 0.01, 1.0)
    (el,) = j.elements
    assert isinstance(el, JenkinsElement) and (el.k_T, el.mu, el.k_N) == (50.0, 0.2, 100.0)
    assert el.y0 == pytest.approx(-1.0 / 101.0, rel=ROUNDOFF)  # (k_2 + k_N) y0 = f_N = -1 N
    assert el.slip_force == pytest.approx(0.2 * 100.0 / 101.0, rel=ROUNDOFF)
    assert el.slip_force / el.k_T == pytest.approx(0.00396, rel=1e-3)  # "approximately 4 mm"
    assert j.parameters["preload"] == -1.0


def test_small_amplitude_modes():
    j = make_system("jenkins")
    np.testing.assert_allclose(j.small_amplitude_stiffness(), [[51.0]])  # k_1 + stuck k_T
    lm = j.linear_modes()
    np.testing.assert_allclose(lm.omega, [np.sqrt(51.0)], rtol=ROUNDOFF)
    np.testing.assert_allclose(lm.zeta, [0.01 / (2 * np.sqrt(51.0))], rtol=ROUNDOFF)
    d = make_system("duffing")
    np.testing.assert_allclose(d.linear_modes().zeta, [0.025], rtol=ROUNDOFF)


def test_duffing2dof_modes_closed_form():
    m, k, c = 1.5, 2.0, 0.03
    s = make_system("duffing2dof", m=m, k=k, c=c)
    lm = s.linear_modes()
    np.testing.assert_allclose(lm.omega, [np.sqrt(k / m), np.sqrt(3 * k / m)], rtol=ROUNDOFF)
    np.testing.assert_allclose(lm.phi.T @ s.M @ lm.phi, np.eye(2), atol=ROUNDOFF)
    np.testing.assert_allclose(lm.phi[:, 0], [1, 1] / np.sqrt(2 * m), rtol=ROUNDOFF)
    np.testing.assert_allclose(np.abs(lm.phi[:, 1]), [1, 1] / np.sqrt(2 * m), rtol=ROUNDOFF)
    np.testing.assert_allclose(lm.zeta, c * lm.omega / (2 * k), rtol=ROUNDOFF)  # C = (c/k) K
    assert np.all(lm.phi[np.argmax(np.abs(lm.phi), axis=0), [0, 1]] > 0)  # sign convention
    assert s.drive_dof == 0 and s.response_dof == 0


def test_preset_registry():
    assert PAPER_SYSTEMS == ("duffing", "contact", "jenkins")
    assert set(PRESETS) == {"duffing", "contact", "jenkins", "duffing_quadratic", "iwan", "duffing2dof",
                            "chain3_joint", "beam_cubic"}
    for name, p in PRESETS.items():
        assert p.description and "``" not in p.description
        s = make_system(name)
        assert s.name == name and s.parameters == p.defaults
    assert make_system("duffing", k_nl=0.3).elements[0].k_nl == 0.3


def test_from_preload_equilibrium():
    el = JenkinsElement.from_preload(k_T=10.0, mu=0.5, k_N=20.0, k_2=5.0, preload=-2.0)
    assert el.y0 == pytest.approx(-2.0 / 25.0)
    assert el.slip_force == pytest.approx(0.5 * 20.0 * 2.0 / 25.0)
    assert el.small_amplitude_stiffness == 10.0


def test_shaker_presets_and_overrides():
    assert DEFAULT_SHAKER in SHAKER_PRESETS
    s = make_shaker()
    assert s.name == DEFAULT_SHAKER and s.G_A == 1.0
    o = make_shaker("bk4809", R=3.0, L=1e-4)
    assert (o.R, o.L, o.m_a) == (3.0, 1e-4, SHAKER_PRESETS["bk4809"].m_a)
    assert SHAKER_PRESETS["bk4809"].R == 2.0  # the preset itself is untouched


# ---- validation ---------------------------------------------------------------------------

@pytest.mark.parametrize("call, match", [
    (lambda: make_system("pendulum"), "unknown system 'pendulum'"),
    (lambda: make_system("duffing", k_p=1.0), "unknown parameter 'k_p' for system 'duffing'"),
    (lambda: make_system("duffing", m=0.0), "m must be positive, got 0.0"),
    (lambda: make_system("contact", m=-1.0), "m must be positive"),
    (lambda: make_system("duffing", c=-0.1), "c must be non-negative"),
    (lambda: make_system("duffing", k=-1.0), "k must be positive"),
    (lambda: make_system("duffing", k=0.0), "k must be positive"),
    (lambda: make_system("contact", k=0.0), "k must be positive"),
    (lambda: make_system("duffing", k=np.nan), "k must be finite"),
    (lambda: make_system("duffing", k_nl=np.inf), "k_nl must be finite"),
    (lambda: make_system("duffing", m="heavy"), "m must be a finite real number"),
    (lambda: make_system("contact", k_p=0.0), "k_p must be positive"),
    (lambda: make_system("contact", x_g=-0.1), "x_g must be non-negative"),
    (lambda: make_system("jenkins", k_T=0.0), "k_T must be positive"),
    (lambda: make_system("jenkins", mu=-0.2), "mu must be positive"),
    (lambda: make_system("jenkins", k_N=0.0), "k_N must be positive"),
    (lambda: make_system("jenkins", k_2=-1.0), "k_2 must be positive"),
    (lambda: make_system("jenkins", preload=0.0), "preload must be negative"),
    (lambda: make_system("jenkins", c_1=np.nan), "c_1 must be finite"),
    (lambda: make_system("jenkins", k_1=-1.0), "k_1 must be non-negative"),
    (lambda: make_system("duffing2dof", m=0.0), "m must be positive"),
    (lambda: make_system("duffing2dof", k=0.0), "k must be positive"),
    (lambda: make_system("duffing2dof", c=-1.0), "c must be non-negative"),
    (lambda: make_system("duffing2dof", k_nl=np.nan), "k_nl must be finite"),
    (lambda: JenkinsElement(k_T=1.0, mu=0.1, k_N=1.0, y0=0.0), "y0 must be negative"),
    (lambda: CubicSpring(dof=-1, k_nl=1.0), "dof must be >= 0"),
    (lambda: CubicSpring(dof=0.5, k_nl=1.0), "dof must be an integer"),
    (lambda: ContactSpring(dof=None, k_p=1.0, x_g=0.0), "dof must be an integer"),
    (lambda: System(name="s", M=[[1.0, 0.0]], C=[[0.0]], K=[[1.0]]), "M must be a square matrix"),
    (lambda: System(name="s", M="heavy", C=[[0.0]], K=[[1.0]]), "M must be a matrix of real numbers"),
    (lambda: System(name="s", M=[[1.0]], C=np.zeros((2, 2)), K=[[1.0]]), "C must be a 1 x 1 matrix"),
    (lambda: System(name="s", M=[[1.0]], C=[[0.0]], K=[[np.inf]]), "K must be finite"),
    (lambda: System(name="s", M=[[0.0]], C=[[0.0]], K=[[1.0]]), "M must be positive definite"),
    (lambda: System(name="s", M=[[-2.0]], C=[[0.0]], K=[[1.0]]), "M must be positive definite"),
    (lambda: System(name="s", M=[[1.0]], C=[[-0.1]], K=[[1.0]]), "C must be positive semi-definite"),
    (lambda: System(name="s", M=[[1.0]], C=[[0.0]], K=[[-1.0]]), "K must be positive semi-definite"),
    (lambda: System(name="s", M=[[1.0, 0.1], [0.0, 1.0]], C=np.zeros((2, 2)), K=np.eye(2)), "M must be symmetric"),
    (lambda: System(name="s", M=[[1.0]], C=[[0.0]], K=[[1.0]], elements=("spring",)), "elements must be"),
    (lambda: System(name="s", M=[[1.0]], C=[[0.0]], K=[[1.0]], elements=(CubicSpring(dof=1, k_nl=1.0),)),
     r"element dof must be in \[0, 0\]"),
    (lambda: System(name="s", M=[[1.0]], C=[[0.0]], K=[[1.0]], drive_dof=1), r"drive_dof must be in \[0, 0\]"),
    (lambda: System(name="s", M=[[1.0]], C=[[0.0]], K=[[1.0]], response_dof=-1), r"response_dof must be in"),
    (lambda: make_shaker("modal_50a"), "unknown shaker 'modal_50a'"),
    (lambda: make_shaker(stiffness=1.0), "unknown shaker parameter 'stiffness'"),
    (lambda: make_shaker(name="bk4809", m_a=-1.0), "shaker.m_a must be positive"),
    (lambda: make_shaker(L=-1e-4), "L must be non-negative"),
    (lambda: make_shaker(G_A=np.nan), "G_A must be finite"),
    (lambda: ShakerParams(m_a=1.0, k_s1=0.0, c_s1=0.0, R=0.0, L=0.0, G=1.0, k_s2=1.0, c_s2=0.0),
     "R must be positive"),
    (lambda: check_finite("x", [1.0, 2.0]), "x must be a finite real number"),
    (lambda: check_positive("x", -np.inf), "x must be finite"),
    (lambda: check_nonnegative("x", -1e-300), "x must be non-negative"),
    (lambda: check_int("n", True, 0), "n must be an integer, got True"),
    (lambda: check_int("n", "three", 0), "n must be an integer"),
    (lambda: check_int("n", None, 0), "n must be an integer"),
    (lambda: check_int("n", 5, 0, 4), r"n must be in \[0, 4\], got 5"),
    (lambda: check_matrix("A", np.ones(3)), "A must be a square matrix"),
])
def test_validation_errors(call, match):
    with pytest.raises(InputError, match=match):
        call()


def test_input_error_is_a_value_error():
    assert issubclass(InputError, ValueError)
