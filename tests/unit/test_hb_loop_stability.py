"""hb's stability of EC orbits (the closed loop of :mod:`hb.closedloop`) and EPMC orbits (the
autonomous flow, the time shift deflated): against the linear closed loop's exponents, shooting's
Floquet multipliers, and the exact multiplier 1 of a conservative orbit's family."""
import numpy as np
import pytest

import hb
import shooting
from hb.monodromy import deflated
from systems import make_shaker, make_system


def _moduli(sol):
    return np.sort(np.abs(np.asarray(sol.floquet)))[::-1]


def _linear_loop_multipliers(system, shaker, omega):
    """exp(lambda T) of the linear closed loop written in the armature position x_a and the
    current i (the shaker reference's equations as they stand, not hb.closedloop's form)."""
    s, n, d = shaker, system.n_dof, system.drive_dof
    M, C, K = (np.asarray(a, dtype=float) for a in (system.M, system.C, system.K0 if hasattr(system, "K0")
                                                     else system.small_amplitude_stiffness()))
    # state [x, v, x_a, v_a, i]
    A = np.zeros((2 * n + 3, 2 * n + 3))
    Mi = np.linalg.inv(M)
    e = np.eye(n)[d]
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n] = -Mi @ (K + s.k_s2 * np.outer(e, e))
    A[n:2 * n, n:2 * n] = -Mi @ (C + s.c_s2 * np.outer(e, e))
    A[n:2 * n, 2 * n] = Mi @ e * s.k_s2
    A[n:2 * n, 2 * n + 1] = Mi @ e * s.c_s2
    A[2 * n, 2 * n + 1] = 1.0
    A[2 * n + 1, :n] = s.k_s2 * e / s.m_a
    A[2 * n + 1, n:2 * n] = s.c_s2 * e / s.m_a
    A[2 * n + 1, 2 * n] = -(s.k_s1 + s.k_s2) / s.m_a
    A[2 * n + 1, 2 * n + 1] = -(s.c_s1 + s.c_s2) / s.m_a
    A[2 * n + 1, 2 * n + 2] = s.G / s.m_a
    A[2 * n + 2, 2 * n + 1] = -s.G / s.L
    A[2 * n + 2, 2 * n + 2] = -s.R / s.L
    return np.sort(np.abs(np.exp(np.linalg.eigvals(A) * 2.0 * np.pi / omega)))[::-1]


def test_ec_linear_limit_matches_the_closed_loops_exponents():
    """Duffing at X1 = 1 cm (k_nl x^2 ~ 5e-5 of k): the slowest closed-loop root (-3.26 1/s, the
    structure overdamped by the coil's back-EMF through the stinger) gives the leading multiplier,
    1.2e-9; the rest are below 1e-20."""
    system = make_system("duffing")
    sol = hb.solve_point(system, amplitude=0.01, scenario="ec", estimate=False)
    assert sol.converged and sol.stable is True
    assert sol.settings["stability"].startswith("monodromy of hb's time flow (the closed loop")
    exact = _linear_loop_multipliers(system, make_shaker(), sol.omega)
    mu = _moduli(sol)
    assert mu.size == exact.size == 5
    assert mu[0] == pytest.approx(exact[0], rel=1e-3)
    assert np.all(mu[1:] < 1e-15) and np.all(exact[1:] < 1e-15)


def test_ec_without_inductance():
    """bk4809 (L = 0): the coil is algebraic, no charge coordinate, so 2 n + 2 multipliers (the
    structure's and the stinger deflection's); stable."""
    system = make_system("duffing2dof")
    kw = dict(amplitude=0.1, scenario="ec", shaker=make_shaker("bk4809"))
    h = hb.solve_point(system, **kw, estimate=False)
    assert h.converged and h.stable is True and len(h.floquet) == 2 * system.n_dof + 2


@pytest.mark.parametrize("name, X", [("jenkins", 0.005), ("jenkins", 0.01), ("duffing2dof", 0.1)])
def test_ec_agrees_with_shooting(name, X):
    """hb's closed loop against shooting's EC Floquet multipliers: equal (1e-6) where above 1e-3.
    Below, shooting's EC monodromy is a forward difference of its period map (shooting.orbit.ec),
    whose truncation leaves multipliers of 2e-4 .. 6e-4 whatever the integrator's tolerance,
    where hb has < 1e-6 and the linear limit is 1.2e-9 (test above; shooting's fixed DOP853 step
    itself damps that slowest root to 1.236e-9 per period)."""
    system = make_system(name)
    h = hb.solve_point(system, amplitude=X, scenario="ec", estimate=False)
    s = shooting.solve_point(system, amplitude=X, scenario="ec")
    assert h.converged and s.converged and h.stable is s.stable is True
    mh, ms = _moduli(h), _moduli(s)
    big = ms > 1e-3
    assert big.any()
    assert np.abs(mh[:big.sum()] - ms[big]).max() < 1e-6
    assert np.all(mh[big.sum():] < 1e-3)


def test_deflation_keeps_a_jordan_family_multiplier():
    """A conservative orbit's monodromy [[1, a], [0, 1]] (flow direction e1) perturbed by 1e-9:
    the eigenvalues split by ~sqrt(1e-9 a) = 1e-3, the Poincare map's multiplier stays 1 to 1e-8."""
    rng = np.random.default_rng(1)
    T = np.linalg.qr(rng.normal(size=(2, 2)))[0] * [1.0, 3.0]
    Phi = T @ np.array([[1.0, 1e3], [0.0, 1.0]]) @ np.linalg.inv(T) + 1e-9 * rng.normal(size=(2, 2))
    assert np.abs(np.abs(np.linalg.eigvals(Phi)) - 1.0).max() > 1e-4
    f = T[:, 0]
    B = deflated(Phi, np.ones(2), f, f)
    assert B.shape == (1, 1) and abs(B[0, 0] - 1.0) < 1e-8


@pytest.mark.parametrize("name, X", [("duffing", 0.5), ("duffing", 1.3), ("contact", 0.7), ("contact", 1.2)])
def test_epmc_conservative_family_multiplier_is_one(name, X):
    """SDOF, viscous damping: xi = c / m, the flow is conservative and the family's multiplier is
    exactly 1 (measured: within 1e-6 at these levels, the top of Duffing's range included)."""
    sol = hb.solve_point(make_system(name), amplitude=X, scenario="epmc", estimate=False)
    assert sol.converged and sol.stable is True and len(sol.floquet) == 1
    assert abs(complex(sol.floquet[0]) - 1.0) < 1e-5
    assert sol.settings["monodromy"]["time_shift"].startswith("deflated")


@pytest.mark.parametrize("name, X, harmonics, rel", [("duffing2dof", 0.5, 15, 1e-6), ("jenkins", 0.01, 63, 1e-4),
                                                      ("jenkins", 0.03, 15, 2e-3), ("jenkins", 0.36, 15, 5e-3)])
def test_epmc_agrees_with_shooting(name, X, harmonics, rel):
    """hb's deflated monodromy against shooting's EPMC multipliers. Jenkins: the self-excited
    flow's amplitude runs away where friction saturates (0.03 m: 67, 0.36 m: 9.5, unstable in
    both); at N_h = 15 hb's truncation shows (0.01 m: 0.36507 against 0.36471, which N_h = 63
    meets to 1.4e-5)."""
    system = make_system(name)
    h = hb.solve_point(system, amplitude=X, scenario="epmc", harmonics=harmonics, estimate=False)
    s = shooting.solve_point(system, amplitude=X, scenario="epmc")
    assert h.converged and s.converged and h.stable is s.stable
    mh, ms = _moduli(h), _moduli(s)
    k = min(mh.size, ms.size)
    assert mh[:k] == pytest.approx(ms[:k], rel=rel, abs=1e-9)


def test_no_differences_where_a_period_takes_too_many_explicit_steps():
    """A 0.2 mg armature on the contact law (no exponential collocation): the closed loop's
    fastest mode is at 4.4e7 1/s and one period would take 3.5e7 DOP853 steps, so the record
    says why it has no verdict instead of integrating for minutes."""
    from hb.monodromy import MAX_EXPLICIT_STEPS

    shaker = make_shaker(m_a=0.227e-6, k_s1=2312.0e-6, c_s1=20.0e-6, G=30.0e-3)
    sol = hb.solve_point(make_system("contact"), amplitude=2.0, scenario="ec", shaker=shaker, estimate=False)
    assert sol.converged and sol.stable is None and sol.floquet is None
    assert sol.settings["stability"].startswith("not computed") and f"{MAX_EXPLICIT_STEPS:.0e}" in sol.settings["stability"]
