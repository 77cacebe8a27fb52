"""Elements between two DOFs (``dof2``): the law acts on ``x[dof] - x[dof2]``, the force on both.

Checked four ways: hb's Jacobian and shooting's sensitivities against finite differences; an
exact change of coordinates (a joint in ``x`` is a grounded element in ``q = T x``, same orbit);
and hb against shooting on the same joint."""
import numpy as np
import pytest

import hb
import shooting
from hb.basis import HBBasis
from hb.residual import PhaseResonanceResidual
from shooting.engine.integrator import IntegratorOptions
from shooting.plant.model import StructureModel
from shooting.orbit.period import period_map
from systems import ContactSpring, CubicSpring, InputError, JenkinsElement, System

M = np.diag([1.0, 0.5])
K = np.array([[2.0, -1.0], [-1.0, 1.0]])
C = 0.02 * K + 0.01 * M
LAWS = {
    "cubic": lambda **d: CubicSpring(k_nl=0.3, **d),
    "contact": lambda **d: ContactSpring(k_p=3.0, x_g=0.2, **d),
    "jenkins": lambda **d: JenkinsElement(k_T=5.0, mu=0.2, k_N=1.0, y0=-0.5, **d),
}
# q = T x: q0 = x0 - x1 (the joint's displacement), q1 = x1 (driven and measured)
T = np.array([[1.0, -1.0], [0.0, 1.0]])
Ti = np.linalg.inv(T)


def _joint(kind, drive=1):
    return System(name=f"joint_{kind}", M=M, C=C, K=K, elements=(LAWS[kind](dof=0, dof2=1),),
                  drive_dof=drive)


def _grounded_in_q(kind):
    """The same structure in q: M_q = T^-T M T^-1 (likewise C, K); the drive on x1 is on q1."""
    def congruent(a):
        return Ti.T @ a @ Ti

    return System(name=f"q_{kind}", M=congruent(M), C=congruent(C), K=congruent(K),
                  elements=(LAWS[kind](dof=0),), drive_dof=1)


@pytest.mark.parametrize("kind", list(LAWS))
def test_hb_jacobian_of_a_joint_against_finite_differences(kind):
    system = _joint(kind)
    b = HBBasis(2, 5, 128, system.odd)
    r = PhaseResonanceResidual(system, b, (1,))
    rng = np.random.default_rng(3)
    z = 0.5 * rng.normal(size=r.n_unknowns) / np.sqrt(np.arange(1, r.n_unknowns + 1))
    z[-1] = 0.9
    _, J = r(z)
    fd = np.empty_like(J)
    for k in range(r.n_unknowns):
        h = 1e-7 * max(abs(z[k]), 0.5)
        dz = np.zeros_like(z)
        dz[k] = h
        fd[:, k] = (r(z + dz)[0] - r(z - dz)[0]) / (2 * h)
    np.testing.assert_allclose(J, fd, atol=1e-6 * np.abs(J).max())
    # the joint's force is internal: the nonlinear balance of the two DOFs sums to zero
    Fnl, _ = r.nonlinear(r.unpack(z)[0])
    assert np.abs(Fnl.reshape(-1, 2).sum(axis=1)).max() < 1e-14 * np.abs(Fnl).max()


@pytest.mark.parametrize("kind", list(LAWS))
def test_shooting_sensitivities_of_a_joint_against_finite_differences(kind):
    model = StructureModel.from_system(_joint(kind))
    opt = IntegratorOptions(rtol=1e-13, atol=1e-13)
    # a consistent start (inside the slip limit: |k_T (x0 - x1 - w)| <= F_s), so that the
    # differences do not include the projection onto it
    y0 = [0.0, 0.0, 0.6, 0.0, 0.0] if kind == "jenkins" else [0.6, 0.0, 0.0, 0.0]
    om, F = 0.9, 0.3

    def outputs(p):
        r = period_map(model, p[:model.n_y], p[model.n_y], (1,), p[model.n_y + 1:], harmonics=2,
                       sensitivities=False, options=opt)
        return np.concatenate([r.y_end, r.x_cos.ravel(), r.x_sin[1:].ravel()])

    r = period_map(model, y0, om, (1,), [F], harmonics=2, sensitivities=True, options=opt)
    if kind != "cubic":
        assert r.stats.events >= 2
    p0 = np.concatenate([r.y0, [om, F]])
    J = np.empty((outputs(p0).size, p0.size))
    for j in range(p0.size):
        e = np.zeros(p0.size)
        e[j] = 1e-6 * max(1.0, abs(p0[j]))
        J[:, j] = (outputs(p0 + e) - outputs(p0 - e)) / (2 * e[j])
    dc, ds = r.dcoeff()
    Ja = np.vstack([r.sens[:model.n_y], dc.reshape(-1, p0.size), ds[1:].reshape(-1, p0.size)])
    assert np.abs(J - Ja).max() < 1e-7 * max(1.0, np.abs(J).max())


@pytest.mark.parametrize("kind, X, agree", [("cubic", 0.5, 1e-11), ("contact", 0.5, 1e-11),
                                            ("jenkins", 0.5, 1e-11)])
def test_a_joint_is_a_grounded_element_in_the_joint_coordinate(kind, X, agree):
    """Exact: the orbits in x and q are one orbit, so omega and F1 agree to the solvers'
    tolerances (measured: omega within 6.7e-14, F1 within 1.9e-13, for both solvers). The
    grounded Jenkins in q made the periodicity check refuse the march's first, stuck orbit
    (a q0 of 3.5e-5 m returns to 2e-12 m, an atol-limited defect) until the check got its
    absolute floor (shooting.orbit.periodicity.size_floor)."""
    joint, grounded = _joint(kind), _grounded_in_q(kind)
    for solver in (hb, shooting):
        a = solver.solve_point(joint, amplitude=X) if solver is shooting else \
            hb.continuation(joint, stop_amplitude=X).solutions[-1]
        b = solver.solve_point(grounded, amplitude=X) if solver is shooting else \
            hb.continuation(grounded, stop_amplitude=X).solutions[-1]
        assert a.converged and b.converged
        assert a.omega == pytest.approx(b.omega, rel=agree)
        assert a.force_amplitude == pytest.approx(b.force_amplitude, rel=1e3 * agree)


@pytest.mark.parametrize("kind, agree", [("cubic", 1e-11), ("contact", 1e-7), ("jenkins", 1e-6)])
def test_hb_and_shooting_agree_on_a_joint(kind, agree):
    """hb at N_h 31 against shooting (1e-12): the smooth joint to round-off (measured 1.2e-13),
    the switching ones to hb's truncation (contact 3.4e-9, Jenkins 1.7e-7 measured)."""
    system = _joint(kind, drive=0)
    ref = shooting.solve_point(system, amplitude=0.5)
    orbit = hb.continuation(system, harmonics=31, stop_amplitude=0.5).solutions[-1]
    assert ref.converged and orbit.converged
    assert orbit.omega == pytest.approx(ref.omega, rel=agree)


def test_dof2_is_validated():
    with pytest.raises(InputError, match="dof2 must differ from dof"):
        CubicSpring(dof=1, dof2=1, k_nl=1.0)
    with pytest.raises(InputError, match="element dof2 must be in"):
        System(name="x", M=M, C=C, K=K, elements=(CubicSpring(dof=0, dof2=2, k_nl=1.0),))
