"""hb.condensed: the balance condensed onto the element, drive and response DOFs equals the full
balance (residual and Jacobian), and the orbits of both agree."""
import numpy as np
import pytest

import hb
from hb.api import HBOptions
from hb.basis import HBBasis
from hb.condensed import CondensedResidual, retained_dofs
from hb.residual import PhaseResonanceResidual
from systems import ContactSpring, CubicSpring, JenkinsElement, System
from systems.generators import beam, chain, modal_damping


def _chain_system(element):
    """Six masses with an element at masses 2-3 and the drive at mass 0: four linear DOFs."""
    M, K = chain(n=6, m=1.0, k=1.0)
    return System(name="chain6", M=M, C=modal_damping(M, K, 0.02), K=K, elements=(element,), drive_dof=0)


ELEMENTS = {
    "cubic": CubicSpring(dof=2, dof2=3, k_nl=0.4),
    "contact": ContactSpring(dof=2, k_p=3.0, x_g=0.05),
    "jenkins": JenkinsElement(dof=2, dof2=3, k_T=2.0, mu=0.05, k_N=1.0, y0=-0.5),
}


@pytest.mark.parametrize("kind", list(ELEMENTS))
def test_condensed_residual_is_the_full_one_with_the_linear_dofs_eliminated(kind):
    system = _chain_system(ELEMENTS[kind])
    b = HBBasis(system.n_dof, 7, 64, system.odd)
    full = PhaseResonanceResidual(system, b, (1,))
    cond = CondensedResidual(system, b, (1,))
    assert cond.R.tolist() == ([0, 2, 3] if kind != "contact" else [0, 2])
    rng = np.random.default_rng(5)
    zc = 0.3 * rng.normal(size=cond.n_unknowns) / np.arange(1, cond.n_unknowns + 1)
    zc[-1] = 0.7
    q, fq, omega = cond.unpack(zc)
    zf = full.pack(q, omega, fq[full.basis.cos_index(1), system.drive_dof:system.drive_dof + 1])
    Rf, Jf = full(zf)
    Rc, Jc = cond(zc)
    Rf = Rf.reshape(b.n_coef, system.n_dof)
    # the eliminated DOFs balance exactly; the retained ones carry the condensed residual
    scale = np.abs(Rf).max()
    assert np.abs(Rf[:, cond.E]).max() < 1e-14 * scale
    assert np.abs(Rf[:, cond.R].ravel() - Rc).max() < 1e-14 * scale
    # Jacobian against central differences (omega column included: dD_c/domega)
    fd = np.empty_like(Jc)
    for k in range(cond.n_unknowns):
        h = 1e-7 * max(abs(zc[k]), 0.3)
        dz = np.zeros_like(zc)
        dz[k] = h
        fd[:, k] = (cond(zc + dz)[0] - cond(zc - dz)[0]) / (2 * h)
    np.testing.assert_allclose(Jc, fd, atol=1e-6 * np.abs(Jc).max())


@pytest.mark.parametrize("kind", list(ELEMENTS))
def test_condensed_and_full_orbits_agree(kind):
    """The same Newton problem in fewer unknowns: omega and F1 to 1e-12 and 1e-10 (measured
    2.2e-16 and <= 7.9e-15)."""
    system = _chain_system(ELEMENTS[kind])
    X = 0.3
    a = hb.continuation(system, stop_amplitude=X, options=HBOptions(condense=True)).solutions[-1]
    b = hb.continuation(system, stop_amplitude=X, options=HBOptions(condense=False)).solutions[-1]
    assert a.converged and b.converged
    assert a.settings["condensed_onto"] == retained_dofs(system).tolist()
    assert b.settings["condensed_onto"] is None
    assert a.omega == pytest.approx(b.omega, rel=1e-12)
    assert a.force_amplitude == pytest.approx(b.force_amplitude, rel=1e-10)
    np.testing.assert_allclose(a.x_sin, b.x_sin, rtol=0, atol=1e-11 * X)


def test_beam_condensed_onto_the_tip():
    """The issue's beam (20 elements, 40 DOFs, hardening cubic spring at the tip): one retained
    DOF; condensed and full balances agree (measured: omega 2.5e-12, F1 5.5e-12 relative, the
    conditioning of the beam's K, ~1e10)."""
    b = beam(length=0.7, width=0.014, height=0.014, E=2.05e11, rho=7800.0, elements=20)
    system = System(name="beam", M=b.M, C=modal_damping(b.M, b.K, 0.01), K=b.K,
                    elements=(CubicSpring(dof=b.tip, k_nl=-6e9),), drive_dof=b.tip)
    a = hb.solve_point(system, amplitude=0.002, options=HBOptions(condense=True))
    f = hb.solve_point(system, amplitude=0.002, options=HBOptions(condense=False))
    assert a.converged and f.converged and a.settings["condensed_onto"] == [b.tip]
    assert a.omega == pytest.approx(f.omega, rel=1e-10)
    assert a.force_amplitude == pytest.approx(f.force_amplitude, rel=1e-10)


def _beam_system(elements=20):
    b = beam(length=0.7, width=0.014, height=0.014, E=2.05e11, rho=7800.0, elements=elements)
    return System(name="beam", M=b.M, C=modal_damping(b.M, b.K, 0.01), K=b.K,
                  elements=(CubicSpring(dof=b.tip, k_nl=-6e9),), drive_dof=b.tip), b.tip


@pytest.mark.parametrize("case", ["chain_modal", "chain_rayleigh", "beam"])
def test_modal_receptance_equals_the_schur_complement(case):
    """``D_c = H_RR^-1`` from the modes against the dense Schur complement: residual, Jacobian
    (omega column included) and the eliminated DOFs to 1e-13 of their size on the chain
    (measured <= 7.5e-15), 3e-11 on the beam, whose K has a condition number ~1e10 (measured:
    residual 2.0e-12, Jacobian 9.7e-12, eliminated DOFs 6.0e-12)."""
    if case == "beam":
        system, tip = _beam_system()
        X = 0.002
    else:
        M, K = chain(n=6, m=1.0, k=1.0)
        C = modal_damping(M, K, 0.02) if case == "chain_modal" else 0.01 * M + 0.03 * K
        system = System(name="chain6", M=M, C=C, K=K, elements=(ELEMENTS["jenkins"],), drive_dof=0)
        X = 0.3
    b = HBBasis(system.n_dof, 7, 64, system.odd)
    modal = CondensedResidual(system, b, (1,))
    schur = CondensedResidual(system, b, (1,))
    schur.modal = None
    assert modal.modal is not None
    rng = np.random.default_rng(3)
    z = X * rng.normal(size=modal.n_unknowns) / np.arange(1, modal.n_unknowns + 1) ** 2
    z[modal.omega_index] = 0.8 * system.linear_modes().omega[0]
    (Rm, Jm), (Rs, Js) = modal(z), schur(z)
    qm, qs = modal.unpack(z)[0], schur.unpack(z)[0]
    tol = 3e-11 if case == "beam" else 1e-13
    assert np.abs(Rm - Rs).max() <= tol * np.abs(Rs).max()
    assert np.abs(Jm - Js).max() <= tol * np.abs(Js).max()
    assert np.abs(qm - qs).max() <= tol * np.abs(qs).max()


def test_non_modal_damping_or_a_free_mode_uses_the_schur_complement():
    M, K = chain(n=6, m=1.0, k=1.0)
    C = np.zeros((6, 6))
    C[4, 4] = 0.1                     # a local damper: not diagonal in the modes
    system = System(name="c", M=M, C=C, K=K, elements=(ELEMENTS["cubic"],), drive_dof=0)
    b = HBBasis(6, 5, 32, True)
    assert CondensedResidual(system, b, (1,)).modal is None
    K_free = K.copy()
    K_free[0, 0] -= 1.0
    K_free[-1, -1] -= 1.0             # both ground springs removed: a rigid-body mode
    free = System(name="f", M=M, C=0.01 * M, K=K_free, elements=(ContactSpring(dof=2, k_p=3.0, x_g=0.05),),
                  drive_dof=0)
    assert CondensedResidual(free, HBBasis(6, 5, 32, False), (1,)).modal is None
