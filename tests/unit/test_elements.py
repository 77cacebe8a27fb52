"""systems.elements: the kit's registry and properties, each element's validation, and the Iwan
joint's discretization against Segalman's closed forms (checked by an independent march of the
sliders' hysteresis loops, not by the slider formula the closed form uses)."""
import dataclasses

import numpy as np
import pytest

from systems import ELEMENT_TYPES, InputError, IwanJoint, PolynomialSpring, QuadraticDamper, System, TanhCoulomb
from systems.elements import SMOOTHNESS, check_known
from systems.presets import make_system
from systems.sysfile import ELEMENTS, parse_system

EXAMPLES = {
    "cubic": dict(k_nl=0.5),
    "contact": dict(k_p=5.0, x_g=0.5),
    "jenkins": dict(k_T=50.0, mu=0.2, k_N=100.0, y0=-0.01),
    "quadratic_damper": dict(c_q=0.02),
    "polynomial": dict(a=(1.0, 0.3, -0.5)),
    "tanh_coulomb": dict(f_s=0.1, v_reg=1e-3),
    "iwan": dict(k_T=50.0, f_s=0.2),
}


def test_every_kind_states_its_properties():
    assert set(EXAMPLES) == set(ELEMENT_TYPES)
    for kind, cls in ELEMENT_TYPES.items():
        e = cls(dof=0, **EXAMPLES[kind])
        assert e.kind == kind and e.smooth in SMOOTHNESS
        assert isinstance(e.hysteretic, bool) and isinstance(e.rate_dependent, bool)
        assert e.parameters.dtype == float and e.parameters.ndim == 1 and np.all(np.isfinite(e.parameters))
        assert cls.__doc__ and "parameters:" in cls.__doc__   # the vector's order is documented
    rate = {k for k, c in ELEMENT_TYPES.items() if c.rate_dependent}
    assert rate == {"quadratic_damper", "tanh_coulomb"}
    assert {k for k, c in ELEMENT_TYPES.items() if c.hysteretic} == {"jenkins", "iwan"}
    assert {k for k, c in ELEMENT_TYPES.items() if c.smooth == "polynomial"} == {"cubic", "polynomial"}


def test_polynomial_parity_and_linear_term():
    assert PolynomialSpring(a=(0.0, 0.0, -0.5)).odd
    p = PolynomialSpring(a=(2.0, 0.1))
    assert not p.odd and p.small_amplitude_stiffness == 2.0 and p.degree == 2
    s = System(name="p", M=[[1.0]], C=[[0.0]], K=[[1.0]], elements=(p,))
    np.testing.assert_allclose(s.small_amplitude_stiffness(), [[3.0]])


@pytest.mark.parametrize("kwargs, key", [
    (dict(c_q=0.0), "c_q"), (dict(c_q=np.nan), "c_q"),
])
def test_quadratic_damper_errors(kwargs, key):
    with pytest.raises(InputError, match=key):
        QuadraticDamper(**kwargs)


@pytest.mark.parametrize("cls, kwargs, key", [
    (PolynomialSpring, dict(a=()), "a must"), (PolynomialSpring, dict(a=(0.0, 0.0)), "nonzero"),
    (PolynomialSpring, dict(a=tuple(range(1, 12))), "1 to 9"), (PolynomialSpring, dict(a=(1.0, np.inf)), r"a\[1\]"),
    (TanhCoulomb, dict(f_s=-1.0, v_reg=1.0), "f_s"), (TanhCoulomb, dict(f_s=1.0, v_reg=0.0), "v_reg"),
    (IwanJoint, dict(k_T=1.0, f_s=1.0, chi=-1.0), "chi"), (IwanJoint, dict(k_T=1.0, f_s=1.0, chi=0.1), "chi"),
    (IwanJoint, dict(k_T=1.0, f_s=1.0, beta=-0.1), "beta"), (IwanJoint, dict(k_T=1.0, f_s=1.0, n_sliders=1), "n_sliders"),
    (IwanJoint, dict(k_T=1.0, f_s=1.0, n_sliders=201), "n_sliders"), (IwanJoint, dict(k_T=0.0, f_s=1.0), "k_T"),
])
def test_element_errors_name_the_parameter(cls, kwargs, key):
    with pytest.raises(InputError, match=key):
        cls(**kwargs)


def test_system_refuses_what_is_not_in_the_kit():
    @dataclasses.dataclass(frozen=True)
    class Fake:
        kind = "cubic"
        dof: int = 0
        dof2: None = None
    with pytest.raises(InputError, match="element kit"):
        System(name="x", M=[[1.0]], C=[[0.0]], K=[[1.0]], elements=(Fake(),))
    with pytest.raises(InputError, match="hb does not implement element type 'iwan'"):
        check_known(IwanJoint(k_T=1.0, f_s=1.0), {"cubic"}, "hb")


def _loop_dissipation(e: IwanJoint, X: float, samples: int = 4000) -> float:
    """Energy per cycle ``oint f dr`` of the sliders driven by ``r = X cos(theta)``, marched as
    the hysteresis it is (two cycles: the first erases the start), trapezoidal in r."""
    k, fs = e.sliders()
    w = np.zeros_like(k)
    th = np.linspace(0.0, 4.0 * np.pi, 2 * samples + 1)
    r = X * np.cos(th)
    f = np.empty_like(r)
    for j, x in enumerate(r):
        trial = k * (x - w)
        slip = np.abs(trial) > fs
        w = np.where(slip, x - np.sign(trial) * fs / k, w)
        f[j] = np.sum(k * (x - w))
    cyc = slice(samples, 2 * samples + 1)
    return np.trapezoid(f[cyc], r[cyc])   # the work the drive does on the joint


def test_iwan_discretization_is_exact_in_stiffness_and_slip_force():
    for chi, beta, n in ((-0.5, 1.0, 20), (-0.2, 0.0, 7), (0.0, 3.0, 50)):
        e = IwanJoint(k_T=50.0, f_s=0.198, chi=chi, beta=beta, n_sliders=n)
        k, fs = e.sliders()
        assert k.size == n and np.all(k > 0) and np.all(np.diff(fs / k) > 0)
        assert k.sum() == pytest.approx(50.0, rel=1e-13)
        assert fs.sum() == pytest.approx(0.198, rel=1e-13)
        if beta > 0:   # the macroslip slider sits at phi_max; else the last interval's mean is below
            assert (fs / k)[-1] == pytest.approx(e.phi_max, rel=1e-13)
        else:
            assert (fs / k)[-1] < e.phi_max
        assert e.S == pytest.approx(beta * e.R * e.phi_max ** (chi + 1) / (chi + 1), rel=1e-13)


def test_iwan_small_amplitude_dissipation_follows_segalman():
    """``D = 4 R X^(chi+3) / ((chi+2)(chi+3))`` within 5 % over two decades below phi_max at 20
    sliders, and the fitted exponent ``chi + 3`` within 0.03."""
    e = make_system("iwan").elements[0]
    X = e.phi_max * np.logspace(-2, -0.02, 9)
    D = np.array([_loop_dissipation(e, x) for x in X])
    np.testing.assert_allclose(D, e.dissipation_small_amplitude(X), rtol=0.05)
    slope = np.polyfit(np.log(X), np.log(D), 1)[0]
    assert slope == pytest.approx(e.chi + 3.0, abs=0.03)
    fine = IwanJoint(k_T=e.k_T, f_s=e.f_s, n_sliders=200)   # the discretization converges
    Xm = 0.1 * e.phi_max
    assert abs(_loop_dissipation(fine, Xm) / fine.dissipation_small_amplitude(Xm) - 1) < 0.01


def test_iwan_macroslip_limit():
    """Far beyond phi_max every slider slips: the loop is the rectangle ``4 f_s X`` less the
    stick parts, ``D = 4 (f_s X - sum_i f_i phi_i)``."""
    e = make_system("iwan").elements[0]
    k, fs = e.sliders()
    for X in (2 * e.phi_max, 50 * e.phi_max):
        D = _loop_dissipation(e, X)
        assert D == pytest.approx(4.0 * (e.f_s * X - np.sum(fs**2 / k)), rel=1e-4)
    assert _loop_dissipation(e, 1e3 * e.phi_max) / (4 * e.f_s * 1e3 * e.phi_max) == pytest.approx(1, abs=2e-3)


def test_new_presets():
    q = make_system("duffing_quadratic")
    assert [el.kind for el in q.elements] == ["cubic", "quadratic_damper"] and q.elements[1].c_q == 0.02
    i = make_system("iwan")
    (el,) = i.elements
    j = make_system("jenkins").elements[0]
    assert el.kind == "iwan" and el.n_sliders == 20 and (el.chi, el.beta) == (-0.5, 1.0)
    assert el.k_T == j.k_T and el.f_s == pytest.approx(j.slip_force, rel=1e-15)
    np.testing.assert_allclose(i.linear_modes().omega, make_system("jenkins").linear_modes().omega, rtol=1e-15)


def test_system_file_takes_every_kind():
    assert set(ELEMENTS) == set(ELEMENT_TYPES)
    for kind, vals in EXAMPLES.items():
        table = {"type": kind, "dof": 0, **{k: list(v) if isinstance(v, tuple) else v for k, v in vals.items()}}
        s = parse_system({"linear": {"M": [[1.0]], "C": [[0.0]], "K": [[1.0]]}, "elements": [table]})
        assert s.elements[0].kind == kind
    with pytest.raises(InputError, match=r"elements\[0\]: unknown key 'k_nl'"):
        parse_system({"linear": {"M": [[1.0]], "K": [[1.0]]},
                      "elements": [{"type": "iwan", "k_T": 1.0, "f_s": 1.0, "k_nl": 1.0}]})


def test_large_amplitude_stiffness_is_the_slipping_limit_or_none():
    # a slipping slider adds no stiffness (its force stays F_s); a cubic or contact force grows
    # without bound, so there is no large-amplitude linear limit
    from systems import make_system

    np.testing.assert_array_equal(make_system("jenkins").large_amplitude_stiffness(), [[1.0]])
    np.testing.assert_array_equal(make_system("iwan").large_amplitude_stiffness(), [[1.0]])
    chain = make_system("chain3_joint")
    K = chain.large_amplitude_stiffness()
    b = np.array([0.0, 1.0, -1.0])
    np.testing.assert_allclose(chain.small_amplitude_stiffness() - K, 2.0 * np.outer(b, b), atol=0)  # k_T = 2
    assert make_system("duffing").large_amplitude_stiffness() is None
    assert make_system("contact").large_amplitude_stiffness() is None
