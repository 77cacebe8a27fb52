"""hb, experimental conditions (paper Section 6): the coupled shaker residuals (explicit and
condensed) against finite differences and against each other, the three level forms, the
recorded shaker signals against the shaker equations, the soft-shaker limit, continuation over
the paper's ranges, and the validation errors."""
import numpy as np
import pytest

from hb import solve_point
from hb.api import HBOptions, _problem, continuation
from hb.basis import HBBasis
from hb.newton import newton
from hb.shaker import CondensedECResidual, ECResidual, impedances
from systems import SHAKER_PRESETS, Status, make_shaker, make_system
from systems.errors import InputError
from systems.fourier import derivative
from systems.scenarios import amplitude_range

FD_STEP = 1e-7        # relative central-difference step
FD_TOL = 1e-6         # relative to the largest Jacobian entry (FD truncation ~ step^2 * scale)
ROUNDOFF = 1e-11      # two formulations of one problem: the shaker's impedance is ~5e4 times the
                      # structure's at resonance, so the stinger force is a difference of terms
                      # 5e4 times larger than itself; 1e-16 * 5e4 * (Newton, growth) < 1e-11
TOL_SOLVE = 1e-8      # two converged solves of one problem (solver tol 1e-10, scaled)
SIGNAL_TOL = 1e-9     # shaker equations on the recorded harmonics, relative to their largest term


@pytest.mark.parametrize("cls", [ECResidual, CondensedECResidual])
@pytest.mark.parametrize("name", ["duffing", "contact", "jenkins", "duffing2dof"])
def test_jacobian_against_finite_differences(cls, name):
    system = make_system(name)
    r = cls(system, HBBasis(system.n_dof, 5, 128, system.odd), make_shaker())
    rng = np.random.default_rng(3)
    z = 0.3 * rng.normal(size=r.n_unknowns)
    z[-1] = 1.2
    R, J = r(z)
    assert R.shape == (r.n_equations,) and J.shape == (r.n_equations, r.n_unknowns)
    assert r.n_unknowns == r.n_equations + 1
    fd = np.empty_like(J)
    for k in range(r.n_unknowns):
        h = FD_STEP * max(abs(z[k]), 0.3)
        dz = np.zeros_like(z)
        dz[k] = h
        fd[:, k] = (r(z + dz)[0] - r(z - dz)[0]) / (2 * h)
    np.testing.assert_allclose(J, fd, atol=FD_TOL * np.abs(J).max())


def _condensed_solve(p, z_explicit, amplitude):
    """Newton on the condensed residual from the explicit solution's structure unknowns."""
    r = CondensedECResidual(p.system, p.basis, p.shaker)
    e = p.res
    z0 = np.concatenate([z_explicit[: e.n_free], z_explicit[e.i_v:e.i_v + 2], [z_explicit[-1]]])
    i_amp = r.amplitude_index()
    row = np.eye(r.n_unknowns)[i_amp]

    def fun(z):
        R, J = r(z)
        return np.append(R, z[i_amp] - amplitude), np.vstack([J, row])

    s = np.abs(z0) + 1e-3 * amplitude
    out = newton(fun, z0 * (1 + 1e-6), z_scale=s, r_scale=np.full(r.n_equations + 1, amplitude),
                 tol=1e-13, step_tol=1e-12, max_iter=20)
    assert out.status is Status.CONVERGED
    return r, out.z


@pytest.mark.parametrize("name,X", [("duffing", 1.0), ("contact", 2.0), ("jenkins", 0.1),
                                    ("duffing2dof", 0.5)])
def test_explicit_and_condensed_agree_to_roundoff(name, X):
    system = make_system(name)
    p = _problem(system, "ec", 15, None, make_shaker(), None)
    sol = solve_point(system, amplitude=X, scenario="ec")
    assert sol.converged
    z = p.from_solution(sol)
    r, zc = _condensed_solve(p, z, X)
    q, v, w = r.unpack(zc)
    f = r.stinger(q, v, w)
    assert w == pytest.approx(sol.omega, rel=ROUNDOFF)
    np.testing.assert_allclose(v, [sol.signals["voltage"][0][1], sol.signals["voltage"][1][1]],
                               rtol=ROUNDOFF, atol=ROUNDOFF * np.hypot(*v))
    fc, fs = p.basis.to_record(f[:, None], 15)
    F1 = sol.force_amplitude
    np.testing.assert_allclose(fc[:, 0], sol.f_cos[:, 0], rtol=0, atol=ROUNDOFF * F1 * 10)
    np.testing.assert_allclose(fs[:, 0], sol.f_sin[:, 0], rtol=0, atol=ROUNDOFF * F1 * 10)


def test_impedance_closed_forms():
    """Z and T against a direct solve of the armature and coil equations at one frequency."""
    sh = make_shaker("modal_shop_100lbf")
    w = 700.0
    S, Da, Z, T = impedances(sh, w)
    # unknowns x_a, i for given structure motion X and voltage V (complex amplitudes)
    X, V = 0.3 - 0.1j, 2.0 + 0.5j
    A = np.array([[-w**2 * sh.m_a + 1j * w * sh.c_s1 + sh.k_s1 + S, -sh.G],
                  [1j * w * sh.G, sh.R + 1j * w * sh.L]])
    xa, cur = np.linalg.solve(A, [S * X, sh.G_A * V])
    f_st = S * (xa - X)
    assert f_st == pytest.approx(T * V - Z * X, rel=1e-13)


def test_solve_forms_and_record():
    system = make_system("duffing")
    a = solve_point(system, amplitude=0.8, scenario="ec")
    assert a.converged and a.scenario == "ec" and set(a.signals) == {"voltage", "armature", "current"}
    assert a.x_cos[1, 0] == 0.0 and a.f_sin[1, 0] == pytest.approx(0.0, abs=1e-12 * a.force_amplitude)
    assert a.f_cos[1, 0] > 0 and a.phase_lag == pytest.approx(np.pi / 2, abs=1e-10)
    vc, vs = a.signals["voltage"]
    assert np.all(vc[2:] == 0.0) and np.all(vs[2:] == 0.0) and vs[1] != 0.0  # phase of V is free
    V = float(np.hypot(vc[1], vs[1]))
    b = solve_point(system, voltage=V, scenario="ec")
    c = solve_point(system, force=a.force_amplitude, scenario="ec")
    d = solve_point(system, amplitude=0.81, scenario="ec", guess=a)
    for s in (b, c):
        assert s.converged and s.amplitude == pytest.approx(0.8, rel=TOL_SOLVE)
        assert s.omega == pytest.approx(a.omega, rel=TOL_SOLVE)
    assert d.converged and d.settings["iterations"] <= 4
    assert a.settings["shaker"]["name"] == "sandia_50lbf"


@pytest.mark.parametrize("name,X", [("duffing", 1.2), ("contact", 2.5), ("jenkins", 0.3)])
def test_recorded_signals_satisfy_the_shaker_equations(name, X):
    """The records' armature, current and voltage harmonics against the shaker equations of
    systems/shaker.py, written in systems.fourier's convention (independent of hb.shaker)."""
    sh = make_shaker()
    sol = solve_point(make_system(name), amplitude=X, scenario="ec", shaker=sh)
    assert sol.converged
    w = sol.omega
    x = (sol.x_cos[:, 0], sol.x_sin[:, 0])
    xa, cur, v = sol.signals["armature"], sol.signals["current"], sol.signals["voltage"]
    dx, dxa = derivative(*x, w), derivative(*xa, w)
    ddxa, dcur = derivative(*xa, w, order=2), derivative(*cur, w)
    for k in (0, 1):   # cos, sin
        f = sh.k_s2 * (xa[k] - x[k]) + sh.c_s2 * (dxa[k] - dx[k])
        np.testing.assert_allclose(f, (sol.f_cos[:, 0], sol.f_sin[:, 0])[k], rtol=0,
                                   atol=SIGNAL_TOL * 1e3 * sol.force_amplitude)  # k_s2 (xa - x) cancels
        arm = sh.m_a * ddxa[k] + sh.c_s1 * dxa[k] + sh.k_s1 * xa[k] - sh.G * cur[k] + f
        coil = sh.L * dcur[k] + sh.R * cur[k] + sh.G * dxa[k] - sh.G_A * v[k]
        assert np.abs(arm).max() <= SIGNAL_TOL * sh.G * np.abs(cur[k]).max()
        assert np.abs(coil).max() <= SIGNAL_TOL * sh.G_A * np.abs(v[k]).max()


def _soft(eps):
    """Impedance scaled by eps: armature mass, suspension and back-EMF damping G^2/R -> 0."""
    return make_shaker(m_a=0.227 * eps, k_s1=2312.0 * eps, c_s1=20.0 * eps, G=30.0 * np.sqrt(eps))


@pytest.mark.parametrize("name,X", [("duffing", 1.0), ("contact", 2.0), ("jenkins", 0.005)])
def test_soft_shaker_tends_to_the_baseline(name, X):
    """|Z| = O(eps) at every harmonic, so the EC orbit differs from the baseline by O(eps)."""
    system = make_system(name)
    base = solve_point(system, amplitude=X)
    errs = []
    for eps in (1e-6, 1e-8):
        ec = solve_point(system, amplitude=X, scenario="ec", shaker=_soft(eps))
        assert ec.converged
        e_w = abs(ec.omega / base.omega - 1.0)
        e_f = np.abs(np.hypot(ec.f_cos, ec.f_sin) - np.hypot(base.f_cos, base.f_sin)).max() / base.force_amplitude
        errs.append(max(e_w, e_f))
    assert errs[1] < 1e-3, errs                    # the limit is reached ...
    assert errs[1] < 3e-2 * errs[0], errs          # ... at the rate O(eps) (1e-2 per two decades)


@pytest.mark.parametrize("name", ["duffing", "contact", "jenkins"])
def test_continuation_covers_the_paper_range(name):
    """Coverage only: no stability (the closed loop's monodromy costs ~1 s a point on contact
    and Jenkins: tests/unit/test_hb_loop_stability.py)."""
    system = make_system(name)
    br = continuation(system, scenario="ec", stability=False)
    lo, hi = amplitude_range(system)
    assert br.stop is Status.TARGET_REACHED, br.message
    assert br.amplitude[0] == pytest.approx(lo) and br.amplitude[-1] == pytest.approx(hi)
    for s in br:
        assert s.scenario == "ec" and s.f_sin[1, 0] == pytest.approx(0.0, abs=1e-9 * s.force_amplitude)
        assert s.settings["sample_check"] < 1e-3


@pytest.mark.parametrize("preset", sorted(SHAKER_PRESETS))
def test_every_preset_solves(preset):
    s = solve_point(make_system("duffing"), amplitude=0.5, scenario="ec", shaker=make_shaker(preset))
    assert s.converged and s.settings["shaker"]["name"] == preset


def test_validation_errors():
    system = make_system("duffing")
    with pytest.raises(InputError, match="voltage applies only to scenario 'ec'"):
        solve_point(system, voltage=1.0)
    with pytest.raises(InputError, match="shaker applies only"):
        solve_point(system, amplitude=0.1, shaker=make_shaker())
    with pytest.raises(InputError, match="resonant must be None or"):
        solve_point(system, amplitude=0.1, scenario="ec", resonant=(1, 3))
    with pytest.raises(InputError, match="shaker must be a systems.ShakerParams"):
        solve_point(system, amplitude=0.1, scenario="ec", shaker="sandia_50lbf")
    with pytest.raises(InputError, match="voltage must be positive"):
        solve_point(system, voltage=-1.0, scenario="ec")
    with pytest.raises(InputError, match="exactly one"):
        solve_point(system, voltage=1.0, amplitude=0.1, scenario="ec")
    with pytest.raises(InputError, match="shaker must be a systems.ShakerParams"):
        ECResidual(system, HBBasis(1, 3, 16, True), None)
    with pytest.raises(InputError, match="basis has 2 DOFs"):
        CondensedECResidual(system, HBBasis(2, 3, 16, True), make_shaker())
    with pytest.raises(InputError, match="level must be one of"):
        _problem(system, "ec", 3, None, None, HBOptions()).level_row("power", np.zeros(20))
