"""hb.residual: the analytic Jacobian (displacements, forces, omega) against central finite
differences for every preset and both scenarios; the linear balance in closed form."""
import numpy as np
import pytest

from hb.basis import HBBasis
from hb.residual import PhaseResonanceResidual
from systems import make_system
from systems.errors import InputError
from systems.scenarios import resonant_set

FD_STEP = 1e-7   # relative; sample switches are at a distance >> this from a random point
FD_TOL = 1e-6    # relative to the largest Jacobian entry


def _problem(name, scenario, N=5, S=128):
    system = make_system(name)
    b = HBBasis(system.n_dof, N, S, system.odd)
    return PhaseResonanceResidual(system, b, resonant_set(system, scenario, N))


@pytest.mark.parametrize("name", ["duffing", "contact", "jenkins", "duffing2dof"])
@pytest.mark.parametrize("scenario", ["baseline", "mppr"])
@pytest.mark.parametrize("amp", [0.005, 0.8])
def test_jacobian_against_finite_differences(name, scenario, amp):
    r = _problem(name, scenario)
    rng = np.random.default_rng(7)
    z = amp * rng.normal(size=r.n_unknowns) / np.sqrt(np.arange(1, r.n_unknowns + 1))
    z[r.amplitude_index()] = amp
    z[-1] = 1.3
    R, J = r(z)
    assert R.shape == (r.n_equations,) and J.shape == (r.n_equations, r.n_unknowns)
    fd = np.empty_like(J)
    for k in range(r.n_unknowns):
        h = FD_STEP * max(abs(z[k]), amp)
        dz = np.zeros_like(z)
        dz[k] = h
        fd[:, k] = (r(z + dz)[0] - r(z - dz)[0]) / (2 * h)
    np.testing.assert_allclose(J, fd, atol=FD_TOL * np.abs(J).max())


def test_linear_balance_closed_form():
    """k_nl = 0: at x = X sin, f = F cos the balance is (k - w^2 m) X = 0, c w X = F."""
    system = make_system("duffing", k_nl=0.0, m=2.0, k=3.0, c=0.1)
    r = PhaseResonanceResidual(system, HBBasis(1, 3, 16, True), (1,))
    q = np.zeros((r.basis.n_coef, 1))
    X, w = 0.7, 1.1
    q[r.basis.sin_index(1)] = X
    R, _ = r(r.pack(q, w, [0.25]))
    c, s = r.basis.cos_index(1), r.basis.sin_index(1)
    assert R[c] == pytest.approx(0.1 * w * X - 0.25, abs=1e-15)
    assert R[s] == pytest.approx((3.0 - 2.0 * w**2) * X, abs=1e-15)


def test_layout_roundtrip_and_errors():
    r = _problem("contact", "mppr", N=4, S=64)
    rng = np.random.default_rng(2)
    z = rng.normal(size=r.n_unknowns)
    q, fq, w = r.unpack(z)
    d = r.system.drive_dof
    for n in r.resonant:
        assert q[r.basis.cos_index(n), d] == 0.0            # X_{n,c} = 0
        assert fq[r.basis.sin_index(n), d] == 0.0           # F_{n,s} = 0
    np.testing.assert_array_equal(r.pack(q, w, z[r.n_free:-1]), z)
    assert r.n_unknowns == r.n_equations + 1
    with pytest.raises(InputError, match="resonant"):
        PhaseResonanceResidual(r.system, r.basis, (2,))
    with pytest.raises(InputError, match="harmonic 2"):
        PhaseResonanceResidual(make_system("duffing"), HBBasis(1, 3, 16, True), (1, 2))
