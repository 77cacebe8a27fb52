"""The content-keyed caches of systems.memo on the point's omega-independent parts: a cached
answer equals the computation it replaces, every cache empties at once, bad input fails every
time (a raised check is never cached)."""
import numpy as np
import pytest

from hb.condensed import CondensedResidual, _checked_modal
from hb.basis import HBBasis
from hb.timecheck import fastest_mode
from systems import CubicSpring, System, memo
from systems.errors import InputError
from systems.generators import accurate_modes, beam, modal_damping
from systems.oscillators import _linear_modes
from systems.reduction import _fixed_interface, _reduced, craig_bampton


def _beam(elements=8):
    b = beam(length=0.7, width=0.014, height=0.014, E=2.05e11, rho=7800.0, elements=elements)
    return System(name="beam", M=b.M, C=modal_damping(b.M, b.K, 0.01), K=b.K,
                  elements=(CubicSpring(dof=b.tip, k_nl=-6e9),), drive_dof=b.tip)


def test_linear_modes_equal_the_three_operand_einsums():
    """The BLAS normalization and damping ratios against the einsums they replaced."""
    from scipy.linalg import eigh

    s = _beam()
    modes = s.linear_modes()
    M, C = np.asarray(s.M), np.asarray(s.C)
    lam, phi = eigh(s.small_amplitude_stiffness(), M)
    phi = phi / np.sqrt(np.einsum("ir,ij,jr->r", phi, M, phi))
    phi = phi * np.sign(phi[np.argmax(np.abs(phi), axis=0), np.arange(phi.shape[1])])
    np.testing.assert_allclose(modes.omega, np.sqrt(np.clip(lam, 0.0, None)), rtol=1e-15)
    np.testing.assert_allclose(modes.phi, phi, rtol=1e-12, atol=1e-14 * np.abs(phi).max())
    zeta = np.einsum("ir,ij,jr->r", phi, C, phi) / (2.0 * modes.omega)
    np.testing.assert_allclose(modes.zeta, zeta, rtol=1e-12)
    assert not modes.phi.flags.writeable and s.linear_modes().phi is modes.phi
    _, p = accurate_modes(M, np.asarray(s.K))
    np.testing.assert_allclose(np.einsum("ir,ij,jr->r", p, M, p), 1.0, rtol=1e-13)


def test_cached_answers_equal_fresh_computations():
    s = _beam()
    M, C, K = (np.asarray(a) for a in (s.M, s.C, s.K))
    R = s.interface_dofs
    E = np.setdiff1d(np.arange(s.n_dof), R)
    ends = np.array([1, 15])
    memo.cache_clear()
    first = craig_bampton(s, cutoff=2e4), _checked_modal(M, C, K, R, E, ends), fastest_mode(np.diag([1.0, -3.0]))
    again = craig_bampton(s, cutoff=2e4), _checked_modal(M, C, K, R, E, ends)
    assert again[0].T is first[0].T and again[1] is first[1] and first[2] == 3.0
    fresh = _reduced.__wrapped__(M, C, K, R, first[0].modes)
    for a, b in zip(fresh, (first[0].T, first[0].system.M, first[0].system.C, first[0].system.K)):
        np.testing.assert_array_equal(a, b)
    w, Psi, Phi = _fixed_interface.__wrapped__(M, K, R)
    np.testing.assert_array_equal(w[:first[0].modes], first[0].omega_kept)
    modal = _checked_modal.__wrapped__(M, C, K, R, E, ends)
    for name in ("omega2", "c", "phi_R", "phi_E", "_P"):
        np.testing.assert_array_equal(getattr(modal, name), getattr(first[1], name))
    # a residual of another basis asks again with its own orders
    r = CondensedResidual(s, HBBasis(s.n_dof, 31, 128, True), (1,))
    assert r.modal is not None and r.modal is not first[1]


def test_cache_clear_empties_every_cache():
    s = _beam()
    M, K = np.asarray(s.M), np.asarray(s.K)
    a, b = accurate_modes(M, K), craig_bampton(s, modes=2).T
    m = _linear_modes(s.small_amplitude_stiffness(), M, np.asarray(s.C))
    assert accurate_modes(M, K) is a
    memo.cache_clear()
    assert accurate_modes(M, K) is not a and craig_bampton(s, modes=2).T is not b
    assert _linear_modes(s.small_amplitude_stiffness(), M, np.asarray(s.C)) is not m


def test_a_failed_check_fails_again():
    bad = np.array([[1.0, 0.5], [0.0, 1.0]])
    for _ in range(2):
        with pytest.raises(InputError, match="M must be symmetric"):
            System(name="t", M=bad, C=np.zeros((2, 2)), K=np.eye(2))
    System(name="t", M=np.eye(2), C=np.zeros((2, 2)), K=np.eye(2))
    for _ in range(2):
        with pytest.raises(InputError, match="K must be positive semi-definite"):
            System(name="t", M=np.eye(2), C=np.zeros((2, 2)), K=-np.eye(2))


def test_large_arrays_are_keyed_by_a_digest():
    """Above DIGEST_ABOVE bytes the key holds a digest, not a copy: equal content hits, one ulp
    apart misses."""
    calls = []
    f = memo.by_content(lambda a: calls.append(1) or float(a.sum()))
    a = np.random.default_rng(1).normal(size=(memo.DIGEST_ABOVE // 8 + 1,))
    key = memo._key(a)
    assert len(key[2]) == 32 and key == memo._key(a.copy())
    b = a.copy()
    b[7] = np.nextafter(b[7], np.inf)
    f(a), f(a.copy()), f(b)
    assert len(calls) == 2
