"""Named systems: the paper's Table 2 oscillators and a 2-DOF extension.

``make_system(name, **overrides)`` builds a preset; ``overrides`` are the preset's parameter
names (as listed by ``nfa systems``), e.g. ``make_system("duffing", k_nl=0.3)``.
"""
from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .elements import ContactSpring, CubicSpring, IwanJoint, JenkinsElement, QuadraticDamper
from .errors import InputError, check_nonnegative, check_positive
from .generators import beam, chain, modal_damping
from .limits import check_magnitude
from .oscillators import System


def _sdof(name, m, c, k, element, params, c_name="c", k_name="k", k_positive=True,
          amplitude_range=None) -> System:
    """One mass on a linear spring and damper with ``element`` (one, or a tuple). ``k_positive``:
    the linear stiffness must be > 0 (no linear mode, and no backbone to start from, without it)."""
    m = check_magnitude("m", check_positive("m", m), zero=False)
    c = check_magnitude(c_name, check_nonnegative(c_name, c))
    k = check_magnitude(k_name, (check_positive if k_positive else check_nonnegative)(k_name, k),
                        zero=not k_positive)
    elements = element if isinstance(element, tuple) else (element,)
    return System(name=name, M=[[m]], C=[[c]], K=[[k]], elements=elements,
                  parameters={key: float(v) for key, v in params.items()}, amplitude_range=amplitude_range)


def duffing(*, m=1.0, c=0.05, k=1.0, k_nl=0.5) -> System:
    """Softening Duffing oscillator (Table 2): ``m x'' + c x' + k x - k_nl x^3 = f``.

    k > 0: the backbone starts from the linear mode ``sqrt(k/m)``."""
    return _sdof("duffing", m, c, k, CubicSpring(dof=0, k_nl=k_nl), dict(m=m, c=c, k=k, k_nl=k_nl))


def contact(*, m=1.0, c=0.05, k=1.0, k_p=5.0, x_g=0.5) -> System:
    """Contact-gap oscillator (Table 2): penalty spring ``k_p`` beyond the gap ``x_g``.

    k > 0: inside the gap the mass hangs on ``k`` alone (its linear mode)."""
    return _sdof("contact", m, c, k, ContactSpring(dof=0, k_p=k_p, x_g=x_g),
                 dict(m=m, c=c, k=k, k_p=k_p, x_g=x_g))


def jenkins(*, m=1.0, c_1=0.01, k_1=1.0, k_2=1.0, k_N=100.0, k_T=50.0, mu=0.2, preload=-1.0) -> System:
    """Single-mass oscillator with a Jenkins element (Table 2, Eqs. 31-35), reduced to x.

    The static preload ``f_N = -1 N`` gives ``y0 = preload / (k_2 + k_N) = -1/101 m`` and the
    slip force ``mu k_N |y0| = 0.198 N``; slip starts near 4 mm fundamental amplitude.
    ``k_1 >= 0``: the stuck element's ``k_T`` gives the linear mode.
    """
    el = JenkinsElement.from_preload(dof=0, k_T=k_T, mu=mu, k_N=k_N, k_2=k_2, preload=preload)
    return _sdof("jenkins", m, c_1, k_1, el,
                 dict(m=m, c_1=c_1, k_1=k_1, k_2=k_2, k_N=k_N, k_T=k_T, mu=mu, preload=preload),
                 c_name="c_1", k_name="k_1", k_positive=False)


def duffing_quadratic(*, m=1.0, c=0.05, k=1.0, k_nl=0.5, c_q=0.02) -> System:
    """The Duffing oscillator plus a quadratic damper: ``m x'' + c x' + c_q |x'| x' + k x - k_nl x^3 = f``.

    A rate-dependent element: its damping grows with amplitude (``8 c_q omega X / (3 pi)``)."""
    return _sdof("duffing_quadratic", m, c, k, (CubicSpring(dof=0, k_nl=k_nl), QuadraticDamper(dof=0, c_q=c_q)),
                 dict(m=m, c=c, k=k, k_nl=k_nl, c_q=c_q), amplitude_range=(0.01, 1.3))


def iwan(*, m=1.0, c_1=0.01, k_1=1.0, k_T=50.0, f_s=20.0 / 101.0, chi=-0.5, beta=1.0, n_sliders=20) -> System:
    """The Jenkins oscillator with a 20-slider Iwan joint of the same ``k_T`` and slip force.

    Segalman's four-parameter joint (``systems.elements.IwanJoint``): ``f_s = 0.198 N`` is the
    Jenkins preset's ``mu k_N |y0|``; microslip spreads the softening and the damping over
    amplitudes below macroslip (dissipation ~ X^(chi+3) = X^2.5 at small amplitude).
    """
    joint = IwanJoint(dof=0, k_T=k_T, f_s=f_s, chi=chi, beta=beta, n_sliders=n_sliders)
    return _sdof("iwan", m, c_1, k_1, joint,
                 dict(m=m, c_1=c_1, k_1=k_1, k_T=k_T, f_s=f_s, chi=chi, beta=beta, n_sliders=n_sliders),
                 c_name="c_1", k_name="k_1", k_positive=False, amplitude_range=(1e-4, 0.1))


def duffing2dof(*, m=1.0, k=1.0, c=0.02, k_nl=0.5) -> System:
    """Two-DOF chain with a softening cubic spring on DOF 0 (driven and measured there).

    Two equal masses, ground - k - m - k - m - k - ground, proportional damping ``C = (c/k) K``.

    Modes: ``omega_1 = sqrt(k/m)``, ``omega_2 = sqrt(3 k/m)``; the first is tracked.
    """
    m = check_magnitude("m", check_positive("m", m), zero=False)
    k = check_magnitude("k", check_positive("k", k), zero=False)
    c = check_magnitude("c", check_nonnegative("c", c))
    K = k * np.array([[2.0, -1.0], [-1.0, 2.0]])
    spring = CubicSpring(dof=0, k_nl=k_nl)
    return System(name="duffing2dof", M=m * np.eye(2), C=(c / k) * K, K=K, elements=(spring,),
                  drive_dof=0, parameters=dict(m=m, k=k, c=c, k_nl=spring.k_nl))


def chain3_joint(*, m=1.0, k=1.0, c=0.02, k_T=2.0, mu=0.1, k_N=1.0, k_2=1.0, preload=-0.5) -> System:
    """Three-mass chain with a Jenkins joint between masses 2 and 3 (driven and measured at mass 1).

    ground - k - m - k - m - k - m - k - ground, proportional damping ``C = (c/k) K``; the joint
    (spring ``k_T`` in series with a slider of slip force ``mu k_N |y0|``, ``y0 = preload /
    (k_2 + k_N)``, as the ``jenkins`` preset) acts on ``x_2 - x_3`` (DOFs 1 and 2): 0.025 N
    at the defaults, so it slips within the default range 0.01-0.5 m.
    """
    m = check_magnitude("m", check_positive("m", m), zero=False)
    k = check_magnitude("k", check_positive("k", k), zero=False)
    c = check_magnitude("c", check_nonnegative("c", c))
    M, K = chain(n=3, m=m, k=k)
    joint = JenkinsElement.from_preload(dof=1, dof2=2, k_T=k_T, mu=mu, k_N=k_N, k_2=k_2, preload=preload)
    return System(name="chain3_joint", M=M, C=(c / k) * K, K=K, elements=(joint,), drive_dof=0,
                  parameters=dict(m=m, k=k, c=c, k_T=k_T, mu=mu, k_N=k_N, k_2=k_2, preload=preload),
                  amplitude_range=(0.01, 0.5))


def beam_cubic(*, length=0.7, width=0.014, height=0.014, E=2.05e11, rho=7800.0, elements=20,
               zeta=0.01, k_nl=-6e9) -> System:
    """Clamped-free steel beam with a hardening cubic spring at the free end (issue 14's benchmark).

    Euler-Bernoulli, cubic Hermite elements with consistent mass (``systems.generators.beam``;
    DOFs per node: transverse displacement, rotation; the clamped node removed), modal damping
    ``zeta`` on every mode, a grounded spring ``f = -k_nl q_tip^3`` (``k_nl < 0``: hardening,
    +6e9 N/m^3 q^3 at the defaults) at the tip's transverse DOF, where the force acts and the
    response is measured. Default range 0.1-3 mm of tip amplitude (first bending mode).
    """
    b = beam(length=length, width=width, height=height, E=E, rho=rho, elements=elements)
    spring = CubicSpring(dof=b.tip, k_nl=k_nl)
    C = modal_damping(b.M, b.K, zeta)
    return System(name="beam_cubic", M=b.M, C=C, K=b.K, elements=(spring,), drive_dof=b.tip,
                  parameters=dict(length=length, width=width, height=height, E=E, rho=rho,
                                  elements=elements, zeta=zeta, k_nl=spring.k_nl),
                  amplitude_range=(1e-4, 3e-3))


@dataclass(frozen=True)
class Preset:
    build: Callable[..., System]
    paper: bool

    @property
    def description(self) -> str:
        return inspect.getdoc(self.build).splitlines()[0].replace("``", "")

    @property
    def defaults(self) -> dict[str, float]:
        return {p.name: p.default for p in inspect.signature(self.build).parameters.values()}


PRESETS: dict[str, Preset] = {
    "duffing": Preset(duffing, paper=True),
    "contact": Preset(contact, paper=True),
    "jenkins": Preset(jenkins, paper=True),
    "duffing_quadratic": Preset(duffing_quadratic, paper=False),
    "iwan": Preset(iwan, paper=False),
    "duffing2dof": Preset(duffing2dof, paper=False),
    "chain3_joint": Preset(chain3_joint, paper=False),
    "beam_cubic": Preset(beam_cubic, paper=False),
}

PAPER_SYSTEMS = tuple(name for name, p in PRESETS.items() if p.paper)


def make_system(name: str, **overrides: float) -> System:
    """Build preset ``name``; unknown names or parameters raise ``InputError``, as does a value
    that is not a real number (``"1"`` is refused, not stored as text)."""
    if not isinstance(name, str):
        raise InputError(f"system name must be a string, got {type(name).__name__} {name!r}")
    if name not in PRESETS:
        raise InputError(f"unknown system {name!r}; known: {', '.join(PRESETS)}")
    preset = PRESETS[name]
    for key in overrides:
        if key not in preset.defaults:
            raise InputError(f"unknown parameter {key!r} for system {name!r}; "
                             f"known: {', '.join(preset.defaults)}")
    return preset.build(**overrides)
