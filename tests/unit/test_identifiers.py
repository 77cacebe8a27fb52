"""compare.identifiers: EPMC (Eqs. 8-10, 30), modal power (Eq. 25), FRF (Eqs. 28-29), the
untruncated active power, identify(); against closed forms, invariances and energy balance."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from compare.identifiers import (active_power, experimental_mass, identify, zeta_epmc, zeta_frf,
                                 zeta_modal, zeta_multiharmonic)
from systems import Branch, InputError, PeriodicSolution, make_system
from systems.fourier import derivative, from_samples, time_shift, to_samples

# Every identifier is a handful of flops on O(1) data: agreement is limited by roundoff only.
ROUNDOFF = 1e-12
# Exact records of a nonlinear EOM are built by sampling at 4x the highest harmonic; the
# FFT-based construction is exact up to roundoff too, amplified by the O(10) cubic terms.
EOM_ROUNDOFF = 1e-11


def record(omega, xc, xs, fc, fs, *, drive=0, response=0):
    return PeriodicSolution(system="test", solver="exact", scenario="baseline", omega=omega,
                            x_cos=xc, x_sin=xs, f_cos=fc, f_sin=fs, drive_dof=drive,
                            response_dof=response)


def quadrature_record(omega, X, F, n_h=5, higher=0.0, seed=0):
    """SDOF ``x = X sin + higher harmonics``, ``f = F cos + higher harmonics``."""
    rng = np.random.default_rng(seed)
    xc, xs, fc, fs = (higher * rng.standard_normal((n_h + 1, 1)) for _ in range(4))
    xc[:2] = xs[:2] = fc[:2] = fs[:2] = 0.0
    xs[1, 0], fc[1, 0] = X, F
    return record(omega, xc, xs, fc, fs)


def sdof_phi(m):
    return np.array([[1.0 / np.sqrt(m)]])


def all_three(sol, m):
    phi = sdof_phi(m)
    return np.array([zeta_epmc(sol, mass=m), zeta_epmc(sol, phi=phi), zeta_modal(sol, phi=phi),
                     zeta_frf(sol, phi=phi)])


@pytest.mark.parametrize("higher", [0.0, 0.3])
def test_exact_quadrature_record_gives_eq39(higher):
    m, omega, X, F = 2.5, 1.7, 0.3, 0.04
    sol = quadrature_record(omega, X, F, higher=higher)
    z = all_three(sol, m)
    np.testing.assert_allclose(z, F / (2.0 * m * omega ** 2 * X), rtol=ROUNDOFF)


def test_linear_sdof_at_resonance_gives_modal_damping():
    m, c, k, X = 3.0, 0.2, 12.0, 0.01
    omega = np.sqrt(k / m)
    # m x'' + c x' + k x = f for x = X sin: f = c omega X cos at omega = sqrt(k/m)
    sol = quadrature_record(omega, X, c * omega * X)
    np.testing.assert_allclose(all_three(sol, m), c / (2.0 * np.sqrt(k * m)), rtol=ROUNDOFF)


def test_epmc_is_exact_off_quadrature_for_a_linear_sdof():
    """Eq. 30 uses the relative phase, so a lock error leaves c/(2 m omega) unbiased, while the
    magnitude-only FRF form picks up 1/cos(eps) (epmc.md)."""
    m, c, k, omega = 1.0, 0.05, 1.0, 1.1
    X = 0.2 - 0.05j  # x = Re(X e^{iwt}): cos = Re X, sin = -Im X
    F = (k - m * omega ** 2 + 1j * c * omega) * X
    z = np.zeros((3, 1))
    sol = record(omega, z + np.r_[0, X.real, 0][:, None], z - np.r_[0, X.imag, 0][:, None],
                 z + np.r_[0, F.real, 0][:, None], z - np.r_[0, F.imag, 0][:, None])
    assert zeta_epmc(sol, mass=m) == pytest.approx(c / (2 * m * omega), rel=ROUNDOFF)
    eps = abs(sol.phase_lag) - np.pi / 2
    assert zeta_frf(sol, phi=sdof_phi(m)) == pytest.approx(c / (2 * m * omega) / np.cos(eps), rel=ROUNDOFF)


coef = st.floats(-2.0, 2.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(tau=st.floats(-10.0, 10.0), amp=st.floats(0.1, 3.0), phase=st.floats(-np.pi, np.pi),
       seed=st.integers(0, 2 ** 16))
def test_identifiers_invariant_to_time_shift(tau, amp, phase, seed):
    rng = np.random.default_rng(seed)
    omega, n_h = 1.3, 4
    xc, xs, fc, fs = (rng.standard_normal((n_h + 1, 2)) for _ in range(4))
    xc[1, 0], xs[1, 0] = amp * np.cos(phase), amp * np.sin(phase)
    sol = record(omega, xc, xs, fc, fs)
    x2 = time_shift(xc, xs, omega, tau)
    f2 = time_shift(fc, fs, omega, tau)
    shifted = record(omega, *x2, *f2)
    M = np.array([[2.0, 0.3], [0.3, 1.0]])
    phi = make_phi(M)
    for fn, kw in ((zeta_epmc, dict(mass=M)), (zeta_epmc, dict(phi=phi)), (zeta_modal, dict(phi=phi)),
                   (zeta_frf, dict(phi=phi)), (zeta_frf, dict(phi=phi, output_dof=1)),
                   (zeta_multiharmonic, dict(mass=M))):
        a, b = fn(sol, **kw), fn(shifted, **kw)
        assert b == pytest.approx(a, rel=1e-9, abs=1e-12), fn.__name__


def make_phi(M, K=np.array([[3.0, -1.0], [-1.0, 2.0]])):
    from scipy.linalg import eigh

    _, phi = eigh(K, M)  # eigh normalizes phi^T M phi = I
    return phi


@settings(max_examples=60, deadline=None)
@given(a=st.floats(1e-3, 1e3), b=st.floats(1e-3, 1e3), s=st.floats(1e-2, 1e2), seed=st.integers(0, 2 ** 16))
def test_identifiers_scale_with_units(a, b, s, seed):
    """Length x a, force x b, time x s: omega / s, M x b s^2 / a, phi x sqrt(a / (b s^2));
    zeta is dimensionless and must not change."""
    rng = np.random.default_rng(seed)
    omega, n_h = 0.9, 3
    xc, xs, fc, fs = (rng.standard_normal((n_h + 1, 2)) for _ in range(4))
    xs[1] += 2.0
    M = np.array([[1.5, 0.2], [0.2, 0.7]])
    phi = make_phi(M)
    sol = record(omega, xc, xs, fc, fs)
    scaled = record(omega / s, a * xc, a * xs, b * fc, b * fs)
    Ms, phis = M * b * s * s / a, phi * np.sqrt(a / (b * s * s))
    pairs = ((zeta_epmc, dict(mass=M), dict(mass=Ms)), (zeta_epmc, dict(phi=phi), dict(phi=phis)),
             (zeta_modal, dict(phi=phi), dict(phi=phis)), (zeta_frf, dict(phi=phi), dict(phi=phis)),
             (zeta_multiharmonic, dict(mass=M), dict(mass=Ms)))
    for fn, kw, kws in pairs:
        assert fn(scaled, **kws) == pytest.approx(fn(sol, **kw), rel=1e-9), fn.__name__


def linear_2dof():
    sys = make_system("duffing2dof", k_nl=0.0, c=0.03, m=1.5, k=2.0)
    return sys, sys.linear_modes()


@pytest.mark.parametrize("mode", [0, 1])
def test_2dof_appropriated_mode_gives_modal_damping(mode):
    """An appropriated (multi-point) force ``f = C x'`` sustains ``x = q phi_r sin(w_r t)``
    exactly; EPMC with Eq. 10's mass and modal power then return zeta_r."""
    sys, lm = linear_2dof()
    w, shape, q = lm.omega[mode], lm.phi[:, mode], 0.07
    z = np.zeros((3, 2))
    xs = z.copy()
    xs[1] = q * shape
    fc = z.copy()
    fc[1] = w * (sys.C @ xs[1])  # M x'' + K x = 0 for the mode; C x' is left
    sol = record(w, z, xs, fc, z)
    assert zeta_epmc(sol, phi=lm.phi) == pytest.approx(lm.zeta[mode], rel=ROUNDOFF)
    assert zeta_epmc(sol, mass=sys.M) == pytest.approx(lm.zeta[mode], rel=ROUNDOFF)
    assert zeta_epmc(sol, phi=lm.phi[:, mode]) == pytest.approx(lm.zeta[mode], rel=ROUNDOFF)
    assert zeta_modal(sol, phi=lm.phi, mode=mode) == pytest.approx(lm.zeta[mode], rel=ROUNDOFF)
    np.testing.assert_allclose(experimental_mass(lm.phi), sys.M, atol=ROUNDOFF)


@pytest.mark.parametrize("mode", [0, 1])
def test_2dof_single_point_frf_variants(mode):
    """``x = q phi_r sin(w_r t)`` with the drive-point force magnitude that Eq. 27 predicts for a
    damping ratio zeta: the drive-point and the phi_i phi_o (output DOF 1) forms both return zeta,
    also for mode 2 where phi_0 phi_1 < 0."""
    sys, lm = linear_2dof()
    w, shape, zeta, q = lm.omega[mode], lm.phi[:, mode], 0.04, 0.1
    assert (shape[0] * shape[1] < 0) == (mode == 1)
    z = np.zeros((2, 2))
    xs = z.copy()
    xs[1] = q * shape
    fc = z.copy()
    fc[1, 0] = 2.0 * zeta * w ** 2 * q / shape[0]  # |H_dp| = phi_0^2 / (2 zeta) from Eq. 27
    sol = record(w, z, xs, fc, z, response=1)
    assert zeta_frf(sol, phi=lm.phi, mode=mode) == pytest.approx(zeta, rel=ROUNDOFF)
    assert zeta_frf(sol, phi=lm.phi, mode=mode, output_dof=1) == pytest.approx(zeta, rel=ROUNDOFF)


def duffing_record(m, c, k, k_nl, omega, n_h=3, seed=1):
    """An exact multi-harmonic orbit of m x'' + c x' + k x - k_nl x^3 = f: pick x (harmonics
    1..n_h), compute f by sampling; f holds harmonics up to 3 n_h."""
    rng = np.random.default_rng(seed)
    N = 3 * n_h
    xc, xs = np.zeros((N + 1, 1)), np.zeros((N + 1, 1))
    xc[1:n_h + 1], xs[1:n_h + 1] = 0.3 * rng.standard_normal((2, n_h, 1))
    xs[1] = 1.0
    S = 4 * N + 4
    vc, vs = derivative(xc, xs, omega, 1)
    ac, as_ = derivative(xc, xs, omega, 2)
    x = to_samples(xc, xs, S)
    f = m * to_samples(ac, as_, S) + c * to_samples(vc, vs, S) + k * x - k_nl * x ** 3
    fc, fs = from_samples(f, N)
    return record(omega, xc, xs, fc, fs), (x, to_samples(vc, vs, S), f)


def test_multiharmonic_energy_balance_gives_viscous_ratio():
    """The conservative spring does no work over a period, so the untruncated active power is
    c <x'^2> and the all-harmonic EPMC norm returns c / (2 m w) for any harmonic content."""
    m, c, k, k_nl, omega = 1.2, 0.07, 1.0, 0.5, 0.8
    sol, (x, v, f) = duffing_record(m, c, k, k_nl, omega)
    assert active_power(sol, harmonics=None) == pytest.approx(np.mean(v * f), rel=EOM_ROUNDOFF)
    assert active_power(sol, harmonics=None) == pytest.approx(c * np.mean(v * v), rel=EOM_ROUNDOFF)
    assert zeta_multiharmonic(sol, mass=m) == pytest.approx(c / (2 * m * omega), rel=EOM_ROUNDOFF)
    n = np.arange(sol.harmonics + 1)[:, None]
    amp2 = (n ** 2 * (sol.x_cos ** 2 + sol.x_sin ** 2)).sum() / (sol.x_cos[1] ** 2 + sol.x_sin[1] ** 2)
    assert zeta_multiharmonic(sol, mass=m, normalization="fundamental") == pytest.approx(
        c / (2 * m * omega) * amp2[0], rel=EOM_ROUNDOFF)


def test_single_harmonic_force_makes_multiharmonic_equal_fundamental():
    sol = quadrature_record(1.1, 0.4, 0.02, higher=0.2)
    fc = np.array(sol.f_cos)
    fc[2:] = 0.0
    fs = np.zeros_like(fc)
    sol = record(sol.omega, sol.x_cos, sol.x_sin, fc, fs)
    assert active_power(sol, harmonics=None) == pytest.approx(active_power(sol), rel=ROUNDOFF)
    assert zeta_multiharmonic(sol, mass=1.0, normalization="fundamental") == pytest.approx(
        zeta_epmc(sol, mass=1.0), rel=ROUNDOFF)


def test_branch_returns_arrays_matching_points():
    sols = tuple(quadrature_record(1.0 + 0.1 * i, 0.1 * (i + 1), 0.01) for i in range(4))
    br = Branch(solutions=sols)
    phi = sdof_phi(1.0)
    for fn, kw in ((zeta_epmc, dict(mass=1.0)), (zeta_modal, dict(phi=phi)), (zeta_frf, dict(phi=phi)),
                   (zeta_multiharmonic, dict(mass=1.0))):
        got = fn(br, **kw)
        assert isinstance(got, np.ndarray) and got.shape == (4,)
        np.testing.assert_allclose(got, [fn(s, **kw) for s in sols], rtol=0.0, atol=0.0)
    assert zeta_epmc(Branch(), mass=1.0).shape == (0,)
    out = identify(br, make_system("duffing", m=1.0))
    assert set(out) == {"epmc", "modal", "frf"}
    np.testing.assert_allclose(out["epmc"], out["modal"], rtol=ROUNDOFF)
    np.testing.assert_allclose(out["epmc"], out["frf"], rtol=ROUNDOFF)


def test_identify_uses_model_data():
    sys = make_system("jenkins")
    omega = sys.linear_modes().omega[0]
    sol = quadrature_record(omega, 0.002, 0.003)
    out = identify(sol, sys)
    assert all(isinstance(v, float) for v in out.values())
    np.testing.assert_allclose(list(out.values()), 0.003 / (2 * omega ** 2 * 0.002), rtol=ROUNDOFF)


def test_identify_2dof_response_dof_frf():
    sys, lm = linear_2dof()
    w, shape, q = lm.omega[0], lm.phi[:, 0], 0.1
    z = np.zeros((2, 2))
    xs = z.copy()
    xs[1] = q * shape
    fc = z.copy()
    fc[1, 0] = 2.0 * lm.zeta[0] * w ** 2 * q / shape[0]
    out = identify(record(w, z, xs, fc, z, response=1), sys)
    assert out["frf"] == pytest.approx(lm.zeta[0], rel=ROUNDOFF)


# ---- validation ---------------------------------------------------------------------------

GOOD = quadrature_record(1.0, 0.1, 0.01)
TWO = record(1.0, np.zeros((2, 2)), np.ones((2, 2)), np.ones((2, 2)), np.zeros((2, 2)))
TWO_RESPONSE_1 = record(1.0, TWO.x_cos, TWO.x_sin, TWO.f_cos, TWO.f_sin, response=1)


@pytest.mark.parametrize("call, match", [
    (lambda: zeta_epmc("x", mass=1.0), "sol must be a PeriodicSolution or a Branch"),
    (lambda: zeta_epmc(GOOD, mass=1.0, phi=[[1.0]]), "not both"),
    (lambda: zeta_epmc(GOOD), "mass is required"),
    (lambda: zeta_multiharmonic(GOOD), "mass is required"),
    (lambda: zeta_epmc(TWO, mass=1.0), "scalar mass only fits an SDOF"),
    (lambda: zeta_epmc(TWO, mass=np.eye(3)), "mass must be a 2 x 2 matrix"),
    (lambda: zeta_epmc(GOOD, mass=np.nan), "mass must be finite"),
    (lambda: zeta_epmc(GOOD, mass="heavy"), "mass must be an array of real numbers"),
    (lambda: zeta_modal(GOOD, phi="shape"), "phi must be an array of real numbers"),
    (lambda: zeta_epmc(GOOD, mass=-1.0), "mass must be positive definite"),
    (lambda: zeta_epmc(TWO, mass=[[1.0, 0.5], [0.0, 1.0]]), "mass must be symmetric"),
    (lambda: zeta_epmc(TWO, phi=np.ones((3, 2))), r"phi must have shape \(2, n_modes\)"),
    (lambda: zeta_modal(GOOD, phi=np.ones((1, 0))), "phi must have shape"),
    (lambda: zeta_frf(GOOD, phi=[[np.inf]]), "phi must be finite"),
    (lambda: experimental_mass(np.ones((2, 2, 2))), "phi must have shape"),
    (lambda: zeta_modal(GOOD, phi=[[1.0]], mode=1), r"mode must be in \[0, 0\]"),
    (lambda: zeta_frf(GOOD, phi=[[1.0]], mode=-1), r"mode must be in \[0, 0\]"),
    (lambda: zeta_modal(GOOD, phi=[[1.0]], mode=0.5), "mode must be an integer"),
    (lambda: zeta_frf(GOOD, phi=[[1.0]], output_dof=1), r"output_dof must be in \[0, 0\]"),
    (lambda: zeta_epmc(quadrature_record(0.0, 0.1, 0.01), mass=1.0), "sol.omega must be positive"),
    (lambda: zeta_modal(quadrature_record(-1.0, 0.1, 0.01), phi=[[1.0]]), "sol.omega must be positive"),
    (lambda: zeta_frf(quadrature_record(np.nan, 0.1, 0.01), phi=[[1.0]]), "sol.omega must be finite"),
    (lambda: zeta_epmc(quadrature_record(1.0, 0.0, 0.01), mass=1.0), "nonzero fundamental amplitude"),
    (lambda: zeta_multiharmonic(quadrature_record(1.0, 0.0, 0.01), mass=1.0), "nonzero fundamental amplitude"),
    (lambda: zeta_modal(quadrature_record(1.0, 0.0, 0.01), phi=[[1.0]]), "nonzero fundamental modal velocity"),
    (lambda: zeta_frf(quadrature_record(1.0, 0.0, 0.01), phi=[[1.0]]), "nonzero fundamental acceleration"),
    (lambda: zeta_multiharmonic(GOOD, mass=1.0, normalization="rms"), "normalization must be"),
    (lambda: active_power(GOOD, harmonics=6), r"harmonics must be in \[1, 5\]"),
    (lambda: identify(GOOD, "duffing"), "system must be a systems.System"),
    (lambda: identify(GOOD, make_system("duffing2dof")), "sol has 1 DOFs but system"),
    (lambda: identify(Branch(solutions=(TWO, TWO_RESPONSE_1)), make_system("duffing2dof")),
     "share one response_dof"),
])
def test_validation_errors(call, match):
    with pytest.raises(InputError, match=match):
        call()


def test_zero_force_gives_zero_damping():
    sol = quadrature_record(1.0, 0.1, 0.0)
    np.testing.assert_array_equal(all_three(sol, 1.0), 0.0)
