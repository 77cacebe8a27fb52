"""The element kit in shooting's kernels (``shooting.plant._elements``): every law's tangent against
central differences of its force, the period map's sensitivities of a system with each new
element against central differences of the map, the new laws against the old ones where they
coincide (a polynomial spring that is the cubic one; an Iwan joint that is a set of Jenkins
elements), closed-form damping (the quadratic damper's first harmonic, Segalman's dissipation),
and the loud failure of a code or kind the kernels do not know."""
import numpy as np
import pytest

import shooting
from shooting.plant import _elements as E
from shooting.engine.integrator import IntegratorOptions
from shooting.plant.model import StructureModel
from shooting.orbit.period import PeriodMap
from period_fd import period_and_jacobians
from systems import InputError, JenkinsElement, PolynomialSpring, Status, System, TanhCoulomb, make_system

# central differences of a law with step 1e-6 of its argument's size: truncation ~1e-12 of the
# third derivative, rounding ~1e-16 / 1e-6
LAW_TOL = 1e-8
# the period map's (tests/unit/period_fd.py): as tests/unit/test_shooting_period.py
FD_TOL = 1e-7
# the quadratic damper's df/dv = 2 c_q |v| has a kink at v = 0 that the integrator does not
# locate, and the sensitivities of a smooth model ride along outside the step control
# (shooting.orbit.period): measured 1.6e-6 relative; without df/dv the error is ~c_q |v| ~ 1e-2
FD_TOL_KINK = 1e-5
# shooting's Newton tolerance (1e-10) on both orbits, the integrator at 1e-12
SAME_ORBIT_CUBIC = 1e-12
SAME_ORBIT_IWAN = 1e-10


def _law(et, p, x, v, w=(), modes=()):
    """Force, (df/dx, df/dv) and df/dw_i of one element at (x, v) with sliders ``w``."""
    fp = np.asarray(p, dtype=float)
    n_w = len(w)
    u = np.array(list(w) + [0.0])
    out = np.zeros_like(u)
    md = np.array(list(modes) + [0], dtype=np.int64)
    cnt = n_w if n_w else fp.size
    f = E.force(et, fp, 0, cnt, x, v, u, 0 if n_w else -1, md, 0, False, out, 1.0)
    fx, fv = E.tangent(et, fp, 0, cnt, x, v, md, 0)
    fw = [E.tangent_w(et, fp, 0, cnt, i, md[i]) for i in range(n_w)]
    return f, (fx, fv), fw


def _central(fun, z, h):
    return (fun(z + h) - fun(z - h)) / (2.0 * h)


LAWS = {  # code, parameters, (x, v), sliders, their modes
    "quadratic_damper": (E.QUADRATIC_DAMPER, [0.02], (0.3, -0.7), (), ()),
    "polynomial": (E.POLYNOMIAL, [0.4, -0.3, 0.5, 0.0, -0.2], (0.6, 0.2), (), ()),
    "tanh_coulomb": (E.TANH_COULOMB, [0.1, 0.05], (0.1, 0.03), (), ()),
    "iwan": (E.IWAN, [3.0, 2.0, 1.0, 0.03, 0.05, 0.08], (0.02, 0.4), (0.01, -0.02, 0.5), (0, 1, 0)),
}


@pytest.mark.parametrize("name", list(LAWS))
def test_tangents_match_central_differences(name):
    et, p, (x, v), w, modes = LAWS[name]
    f, (fx, fv), fw = _law(et, p, x, v, w, modes)
    h = 1e-6
    dfx = _central(lambda s: _law(et, p, s, v, w, modes)[0], x, h * max(abs(x), 1.0))
    dfv = _central(lambda s: _law(et, p, x, s, w, modes)[0], v, h * max(abs(v), 1.0))
    assert abs(fx - dfx) < LAW_TOL * max(1.0, abs(dfx)) and abs(fv - dfv) < LAW_TOL * max(1.0, abs(dfv))
    for i in range(len(w)):
        def at(s, i=i):
            ws = list(w)
            ws[i] = s
            return _law(et, p, x, v, ws, modes)[0]
        assert abs(fw[i] - _central(at, w[i], h)) < LAW_TOL
    if name == "quadratic_damper":
        assert fv == pytest.approx(2 * 0.02 * abs(v), rel=1e-15)


def test_kernel_final_branch_fails_loudly():
    """An unknown code gives NaN (force, tangent, switching function), keeps its mode, and its
    consistent state reports it; a period with it fails and the orbit solver says NOT_FINITE."""
    unknown = 99
    f, (fx, fv), _ = _law(unknown, [1.0, 1.0], 0.1, 0.2)
    assert np.isnan(f) and np.isnan(fx) and np.isnan(fv)
    assert np.isnan(E.event(unknown, np.ones(2), 0, 1, 0, 0.1, 0.2, 0.0, 0))
    assert np.isnan(E.event_grad(unknown, np.ones(2), 0, 1, 0, 0.1, 0.2, 0.0, 0)).all()
    assert np.isnan(E.tangent_w(unknown, np.ones(2), 0, 1, 0, 0))
    assert E.switch(unknown, 0.1, 0.0, 1) == 1
    assert not E.consistent(unknown, np.ones(2), 0, 1, 0.1, 0.2, np.zeros(2), 0, np.zeros(2, dtype=np.int64), 0, 0.0)
    model = StructureModel.from_system(make_system("duffing"))
    object.__setattr__(model, "etype", np.array([unknown]))  # past the guard of from_system
    pm = PeriodMap(model, (1,), harmonics=1, sensitivities=True, options=IntegratorOptions())
    pm.run([0.1, 0.0], 1.0, [0.01])
    assert not pm.ok and pm.stats.status != 0
    from shooting.orbit.solve import OrbitGuess, phase_resonance
    res = phase_resonance(model, (1,), OrbitGuess(y0=np.array([0.1, 0.0]), omega=1.0,
                                                  forces=np.array([0.01])),
                          integrator=IntegratorOptions(), newton_tol=1e-10, max_iterations=5,
                          harmonics=3)
    assert res.status is Status.NOT_FINITE


def test_a_kind_shooting_does_not_know_is_refused_before_any_kernel(monkeypatch):
    monkeypatch.delitem(E.CODES, "iwan")
    with pytest.raises(InputError, match="shooting does not implement element type 'iwan'"):
        shooting.solve_point(make_system("iwan"), amplitude=0.003)


def _system(*elements, k=1.0, c=0.05):
    return System(name="sdof", M=[[1.0]], C=[[c]], K=[[k]], elements=elements)


SYSTEMS = {  # a period from a start away from any switch (every slider stuck, unloaded)
    "quadratic_damper": (lambda: make_system("duffing_quadratic"), [0.0, 0.5], 0.95, 0.05, 0),
    "polynomial": (lambda: _system(PolynomialSpring(a=(0.2, 0.3, -0.4))), [0.1, 0.4], 1.1, 0.05, 0),
    "tanh_coulomb": (lambda: _system(TanhCoulomb(f_s=0.05, v_reg=0.1)), [0.0, 0.6], 1.0, 0.1, 0),
    "iwan": (lambda: make_system("iwan", n_sliders=6), [0.0, 0.05] + [0.0] * 6, 6.0, 0.05, 8),
}


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_period_map_sensitivities_match_finite_differences(name):
    build, y0, om, F, min_events = SYSTEMS[name]
    model = StructureModel.from_system(build())
    r, J, Ja = period_and_jacobians(model, y0, om, F)
    assert r.stats.ok and r.stats.events >= min_events
    tol = FD_TOL_KINK if name == "quadratic_damper" else FD_TOL
    assert np.abs(J - Ja).max() < tol * max(1.0, np.abs(J).max())


def test_polynomial_spring_is_the_cubic_spring():
    duffing = make_system("duffing")
    poly = System(name="duffing_poly", M=duffing.M, C=duffing.C, K=duffing.K,
                  elements=(PolynomialSpring(a=(0.0, 0.0, -duffing.elements[0].k_nl)),))
    a, b = (shooting.solve_point(s, amplitude=0.8) for s in (duffing, poly))
    assert a.converged and b.converged
    assert abs(a.omega - b.omega) < SAME_ORBIT_CUBIC * a.omega
    assert abs(a.force_amplitude - b.force_amplitude) < SAME_ORBIT_CUBIC * a.force_amplitude


@pytest.mark.parametrize("X", [0.003, 0.02])
def test_iwan_is_its_jenkins_sliders(X):
    """The joint and its sliders as separate Jenkins elements (``F_s = mu k_N |y0|`` with
    ``mu = k_N = 1``, ``y0 = -F_i``): one element of n switching units or n elements."""
    iwan = make_system("iwan", n_sliders=6)
    k, f = iwan.elements[0].sliders()
    sliders = tuple(JenkinsElement(k_T=ki, mu=1.0, k_N=1.0, y0=-fi) for ki, fi in zip(k, f))
    jen = System(name="jenkins6", M=iwan.M, C=iwan.C, K=iwan.K, elements=sliders)
    a, b = (shooting.solve_point(s, amplitude=X) for s in (iwan, jen))
    assert a.converged and b.converged
    assert abs(a.omega - b.omega) < SAME_ORBIT_IWAN * a.omega
    assert abs(a.force_amplitude - b.force_amplitude) < SAME_ORBIT_IWAN * a.force_amplitude
    # the harmonics, not the mean: sliders stuck for the whole period hold any offset of x
    # balanced by their springs (a neutral family of orbits; Newton picks one of them)
    assert np.abs(a.x_cos[1:] - b.x_cos[1:]).max() < SAME_ORBIT_IWAN * X
    assert np.abs(a.x_sin - b.x_sin).max() < SAME_ORBIT_IWAN * X


def _viscous(sol, c):
    """The elements' equivalent viscous damping (N s/m) of an SDOF phase-resonant orbit: the
    force's work ``pi F_1 X_1`` less the linear damper's ``pi c omega sum_h h^2 X_h^2``,
    over ``pi omega X_1^2``."""
    X = np.hypot(sol.x_cos[:, 0], sol.x_sin[:, 0])
    h = np.arange(X.size)
    work = np.pi * sol.force_amplitude * X[1] - np.pi * c * sol.omega * np.sum(h**2 * X**2)
    return work / (np.pi * sol.omega * X[1] ** 2)


# the quadratic damper's first-order balance takes x as a pure sine: its work changes linearly
# with the third harmonic's share X_3 / X_1 ~ k_nl X^2 / (32 k) (1.6e-4 at 0.1 m); measured
# 1.2e-5 at 0.02 m and 2.8e-4 at 0.1 m
QUADRATIC_BALANCE = 1e-3


@pytest.mark.parametrize("X", [0.02, 0.1])
def test_quadratic_damper_first_order_energy_balance(X):
    system = make_system("duffing_quadratic")
    sol = shooting.solve_point(system, amplitude=X)
    assert sol.converged
    c_eq = 8.0 * 0.02 * sol.omega * X / (3.0 * np.pi)
    assert _viscous(sol, 0.05) == pytest.approx(c_eq, rel=QUADRATIC_BALANCE)


# the 20-slider discretization of the continuous joint (systems.elements.IwanJoint: within 5 %
# for 1e-2 phi_max <= X <= phi_max)
SEGALMAN = 0.05


@pytest.mark.parametrize("X", [2e-4, 1e-3, 3e-3])
def test_iwan_damping_follows_segalman_at_small_amplitude(X):
    system = make_system("iwan")
    joint = system.elements[0]
    assert X < joint.phi_max
    sol = shooting.solve_point(system, amplitude=X)
    assert sol.converged
    D = float(joint.dissipation_small_amplitude(X))
    assert _viscous(sol, 0.01) == pytest.approx(D / (np.pi * sol.omega * X**2), rel=SEGALMAN)
