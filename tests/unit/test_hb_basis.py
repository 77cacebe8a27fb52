"""hb.basis: the real-FFT AFT transforms against the suite's Fourier convention and the basis
matrix, the derivative operator against finite differences of samples, index bookkeeping."""
import numpy as np
import pytest

from hb.basis import HBBasis, default_samples
from systems import fourier
from systems.errors import InputError

EXACT = 1e-12  # transforms are exact up to round-off for band-limited signals


@pytest.mark.parametrize("odd_only", [False, True])
def test_transforms_match_convention_and_basis_matrix(odd_only):
    rng = np.random.default_rng(0)
    b = HBBasis(2, 7, 40, odd_only)
    q = rng.normal(size=(b.n_coef, 2))
    x = b.to_samples(q)
    np.testing.assert_allclose(x, b.E @ q, atol=EXACT)
    cos, sin = b.to_record(q, 7)
    np.testing.assert_allclose(x, fourier.to_samples(cos, sin, 40), atol=EXACT)
    np.testing.assert_allclose(b.from_samples(x), q, atol=EXACT)
    np.testing.assert_allclose(b.from_record(cos, sin), q, atol=EXACT)


def test_from_samples_is_the_projection_of_content_outside_the_basis():
    b = HBBasis(1, 3, 32, True)
    theta = 2 * np.pi * np.arange(32) / 32
    f = np.sin(theta) + 0.3 * np.cos(2 * theta) + 0.2 + 0.1 * np.sin(5 * theta)
    q = b.from_samples(f[:, None])[:, 0]
    np.testing.assert_allclose(q, [0, 1, 0, 0], atol=EXACT)   # c1 s1 c3 s3


def test_derivative_matrix_against_finite_differences():
    rng = np.random.default_rng(1)
    b = HBBasis(1, 5, 64, False)
    q = rng.normal(size=(b.n_coef, 1))
    h = 1e-6
    theta = 2 * np.pi * np.arange(64) / 64
    def series(th):
        out = q[0, 0] * np.ones_like(th)
        for n in b.orders:
            i = b.cos_index(int(n))
            out += q[i, 0] * np.cos(n * th) + q[i + 1, 0] * np.sin(n * th)
        return out
    fd = (series(theta + h) - series(theta - h)) / (2 * h)
    # central difference error ~ h^2 |x'''| ~ 1e-12 * 125 * |q|
    np.testing.assert_allclose(b.to_samples(b.derivative_matrix() @ q)[:, 0], fd, atol=1e-7)


def test_indices_and_errors():
    b = HBBasis(1, 6, 32, True)
    assert b.orders.tolist() == [1, 3, 5]
    assert (b.cos_index(1), b.sin_index(3)) == (0, 3)
    with pytest.raises(InputError, match="harmonic 2"):
        b.cos_index(2)
    with pytest.raises(InputError, match="mean"):
        b.cos_index(0)
    with pytest.raises(InputError, match="n_samples"):
        HBBasis(1, 6, 12, False)


def test_default_samples_rules():
    assert default_samples(15, True) == 64          # >= 4N + 1 = 61: alias-free cubic
    assert default_samples(15, False) == 1024       # >= 64 (N + 1) for non-smooth laws
