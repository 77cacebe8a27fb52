"""Analytic approximations of the phase-resonant backbones (paper Sections 5 and 6.1).

First order (Section 5.1): ``x = X sin(w t)``, ``f = F cos(w t)`` (Eqs. 36-37) in
``m x'' + c x' + k x + f_nl = f``; with ``f_nl ~ F_0 + F_c cos + F_s sin`` (Eqs. 44, 50) the
balance of sin and cos gives ``-m w^2 X + k X + F_s = 0`` and ``c w X + F_c = F``
(Eqs. 40-41, 45-46, 51-52), hence ``w = sqrt((k X + F_s) / (m X))`` (Eqs. 42, 47, 53) and
``zeta = F / (2 m w^2 X)`` (Eq. 39; Eqs. 43, 48, 54). The nonlinear coefficients are

- cubic spring ``f_nl = -k_nl x^3``: ``F_s = -3/4 k_nl X^3``, ``F_c = 0`` (Eq. 40);
- contact gap: Eqs. A.6-A.12 (``theta_1 = asin(x_g / X)``), written for an effective gap
  ``g = x_g - X_0`` so that a mean ``X_0`` can be included;
- Jenkins element: Eqs. B.6-B.11, with ``mu k_N y0 < 0`` (``y0 < 0``), slip for
  ``X >= F_slip / k_T``.

Every coefficient formula here was checked against an adaptive-quadrature Fourier integral of
the force law over one cycle (tests/unit/test_analytic.py); the printed A.12, B.8-B.11 and
Eqs. 57-60 agree with it to roundoff. Two remarks on Appendix B: B.10 simplifies to the
classical ``F_Tc = (4 F_slip / pi)(1 - F_slip / (k_T X))`` (loop area ``4 F_slip (X - F_slip /
k_T)``); and for ``X > 2 F_slip / k_T`` the slip onset ``theta_1`` of B.8 is negative, so the
five segments listed there do not apply literally, yet B.10-B.11 remain exact (the integrals
are signed). Table 1's Jenkins row omits the absolute values of Eq. 34; Eq. 34 is used.

Beyond the paper, :func:`contact_first_order_with_mean` balances the mean as well:
``x = X_0 + X sin(w t)``, ``k X_0 + F_0(X_0, X) = 0``. The one-sided contact force has a mean
that Eqs. 47-48 drop; it pushes the orbit away from the stop and softens the response.

Second order for the Duffing oscillator (Section 6.1): Eqs. 55-56 balanced at harmonics 1 and 3
(Eqs. 57-60), solved numerically for phase resonance at harmonics 1 and 3
(``X_3c = F_3s = 0``) or at the fundamental only (``F_3c = F_3s = 0``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, root

from systems.errors import InputError
from systems.elements import ELEMENT_TYPES, ContactSpring, CubicSpring, JenkinsElement
from systems.oscillators import System

# The element kinds the paper's approximations cover (Sections 5, 6.1; Appendices A, B)
PAPER_KINDS = ("cubic", "contact", "jenkins")

# Newton/hybrid solves of Eqs. 57-60 and the mean balance are accepted when the residual is
# below this fraction of the linear restoring force k X (roundoff-level for O(1) parameters).
_RESIDUAL_RTOL = 1e-10


@dataclass(frozen=True, kw_only=True)
class FirstOrder:
    """A first-order backbone, each array of shape (n,) like ``X``.

    X : m, fundamental amplitude.  omega : rad/s.  zeta : -, Eq. 39.  force : N, fundamental
    force amplitude ``F``.  valid : where the approximation is defined (``w^2 > 0``); omega,
    zeta and force are NaN elsewhere.  mean : m, the mean ``X_0`` of the ansatz (zero in the
    paper's first order).
    """

    X: np.ndarray
    omega: np.ndarray
    zeta: np.ndarray
    force: np.ndarray
    valid: np.ndarray
    mean: np.ndarray


@dataclass(frozen=True, kw_only=True)
class SecondOrder:
    """A second-order Duffing backbone (Eqs. 55-60), arrays of shape (n,) like ``X1``.

    X1, X3c, X3s : m.  omega : rad/s.  F1, F3c, F3s : N.  zeta : ``F1 / (2 m w^2 X1)`` (Eq. 39,
    fundamental only as in the paper).  converged : the solve met its tolerance; the other
    arrays are NaN where it did not.  resonant : harmonics held in phase resonance.
    """

    X1: np.ndarray
    omega: np.ndarray
    zeta: np.ndarray
    F1: np.ndarray
    F3c: np.ndarray
    F3s: np.ndarray
    X3c: np.ndarray
    X3s: np.ndarray
    converged: np.ndarray
    resonant: tuple


def _amplitudes(name: str, X) -> np.ndarray:
    a = np.atleast_1d(np.array(X, dtype=float))
    if a.ndim != 1 or a.size == 0:
        raise InputError(f"{name} must be a scalar or a non-empty 1-D array, got shape {a.shape}")
    if not np.all(np.isfinite(a)) or np.any(a <= 0.0):
        raise InputError(f"{name} must be finite and positive, got {a[~(np.isfinite(a) & (a > 0))][0]!r}")
    return a


def _names(kinds) -> str:
    return " or ".join(ELEMENT_TYPES[k].__name__ for k in kinds)


def _sdof(system: System, kinds: tuple):
    """``(m, c, k, element)`` of an SDOF system with one element whose ``kind`` is in ``kinds``."""
    if not isinstance(system, System):
        raise InputError(f"system must be a systems.System, got {type(system).__name__}")
    if system.n_dof != 1 or len(system.elements) != 1 or system.elements[0].kind not in kinds:
        kinds_there = [e.kind for e in system.elements]
        raise InputError(f"system must be an SDOF system with one {_names(kinds)} element (element types "
                         f"{', '.join(kinds)}: the approximations of the paper), got {system.name!r} with "
                         f"{system.n_dof} DOFs and element types {kinds_there}")
    return float(system.M[0, 0]), float(system.C[0, 0]), float(system.K[0, 0]), system.elements[0]


def _cubic(el: CubicSpring, X: np.ndarray):
    return np.zeros_like(X), np.zeros_like(X), -0.75 * el.k_nl * X ** 3


def _contact(el: ContactSpring, X: np.ndarray, X0: np.ndarray):
    """A.6-A.12 for ``x = X0 + X sin(theta)``: contact on ``[theta_1, pi - theta_1]`` with
    ``sin(theta_1) = g / X``, ``g = x_g - X0``; plus the mean ``F_0`` that Eqs. 45-46 drop."""
    kp = el.k_p
    g = el.x_g - X0
    f0, fs = np.zeros_like(X), np.zeros_like(X)
    full = g <= -X  # always in contact: a linear spring k_p offset by the gap
    f0[full] = -kp * g[full]
    fs[full] = kp * X[full]
    part = (g < X) & ~full
    Xp, gp = X[part], g[part]
    th1 = np.arcsin(gp / Xp)
    f0[part] = kp / (2.0 * np.pi) * (2.0 * Xp * np.cos(th1) - gp * (np.pi - 2.0 * th1))
    fs[part] = (kp * Xp / np.pi * (0.5 * np.pi - th1 + 0.5 * np.sin(2.0 * th1))
                - 2.0 * kp * gp / np.pi * np.cos(th1))
    return f0, np.zeros_like(X), fs


def _jenkins(el: JenkinsElement, X: np.ndarray):
    """B.6-B.11 as printed, with ``mu k_N y0 < 0``."""
    kT = el.k_T
    muy = el.mu * el.k_N * el.y0  # negative: -F_slip
    fc = np.zeros_like(X)
    fs = kT * X  # B.6-B.7, stuck
    slip = kT * X >= abs(muy)  # B.3 with max(w) = 0 while stuck
    Xs = X[slip]
    w1 = Xs + muy / kT  # B.9
    th1 = np.arcsin(np.clip(-w1 / Xs - muy / (Xs * kT), -1.0, 1.0))  # B.8
    s1, c1 = np.sin(th1), np.cos(th1)
    fc[slip] = (kT * Xs * s1 ** 2 + 2.0 * (kT * w1 + muy) * s1 - kT * Xs + 2.0 * kT * w1
                - 2.0 * muy) / np.pi  # B.10
    fs[slip] = (kT * Xs * (th1 + 0.5 * np.pi) - 2.0 * kT * w1 * c1 - 2.0 * muy * c1
                - 0.5 * kT * Xs * np.sin(2.0 * th1)) / np.pi  # B.11
    return np.zeros_like(X), fc, fs


def force_coefficients(element, X, *, mean=0.0):
    """Fourier coefficients ``(F_0, F_c, F_s)`` of the element force ``f_nl`` (N) over one
    steady cycle of ``x = mean + X sin(theta)``, each of shape (n,) like ``X`` (m):
    ``F_0`` the plain mean, ``F_c, F_s`` the fundamental (A.1-A.2, B.1-B.2).

    ``mean`` (m, scalar or (n,)) is supported for the contact spring only; the cubic and
    Jenkins first orders have no mean (odd laws).
    """
    X = _amplitudes("X", X)
    X0 = np.broadcast_to(np.array(mean, dtype=float), X.shape).copy()
    if not np.all(np.isfinite(X0)):
        raise InputError("mean must be finite")
    if getattr(element, "kind", None) not in PAPER_KINDS:
        raise InputError(f"element must be a {_names(PAPER_KINDS)} (element types {', '.join(PAPER_KINDS)}: "
                         f"the approximations of the paper), got {element!r}")
    if element.kind == "contact":
        return _contact(element, X, X0)
    if np.any(X0 != 0.0):
        raise InputError(f"mean must be 0 for a {element.kind} element (odd force law), got {mean!r}")
    return {"cubic": _cubic, "jenkins": _jenkins}[element.kind](element, X)


def _balance(m, c, k, X, X0, f_c, f_s) -> FirstOrder:
    w2 = (k * X + f_s) / (m * X)
    valid = w2 > 0.0
    omega = np.where(valid, np.sqrt(np.where(valid, w2, 1.0)), np.nan)
    force = c * omega * X + f_c
    zeta = force / (2.0 * m * omega ** 2 * X)
    return FirstOrder(X=X, omega=omega, zeta=zeta, force=force, valid=valid, mean=X0)


def first_order(system: System, X) -> FirstOrder:
    """The paper's first-order backbone of an SDOF system with one element (Sections 5.2-5.4):
    Duffing Eqs. 40-43, contact gap Eqs. 45-48 with A.6-A.12, Jenkins Eqs. 51-54 with B.6-B.11.

    X : m, fundamental amplitudes, scalar or (n,), positive. Undefined (``valid`` False) where
    ``w^2 <= 0``, e.g. the softening Duffing for ``X >= sqrt(4 k / (3 k_nl))``.
    """
    m, c, k, el = _sdof(system, PAPER_KINDS)
    X = _amplitudes("X", X)
    _, f_c, f_s = force_coefficients(el, X)
    return _balance(m, c, k, X, np.zeros_like(X), f_c, f_s)


def contact_first_order_with_mean(system: System, X) -> FirstOrder:
    """First order plus mean for the contact gap (beyond the paper): ``x = X_0 + X sin(w t)``
    with the mean balanced, ``k X_0 + F_0(X_0, X) = 0`` (``X_0 <= 0``: the contact pushes the
    orbit away from the stop), then Eqs. 45-46 with the shifted contact interval.

    X : m, scalar or (n,), positive. ``FirstOrder.mean`` holds ``X_0`` (m).
    """
    m, c, k, el = _sdof(system, ("contact",))
    X = _amplitudes("X", X)
    X0 = np.zeros_like(X)
    for i, a in enumerate(X):
        if a <= el.x_g:
            continue  # the gap stays open: no contact force, no mean
        if k == 0.0:
            X0[i] = el.x_g - a  # any mean with the stop just grazed balances; the limit k -> 0+
            continue

        def mean_residual(x0, a=a):
            return k * x0 + _contact(el, np.array([a]), np.array([x0]))[0][0]

        # bracket: at X0 = x_g - X the contact only grazes (residual k X0 < 0); at 0 it is >= 0
        X0[i] = brentq(mean_residual, el.x_g - a, 0.0, xtol=1e-15 * max(a, el.x_g), rtol=4 * np.finfo(float).eps)
    _, f_c, f_s = _contact(el, X, X0)
    return _balance(m, c, k, X, X0, f_c, f_s)


def duffing_balance13(system: System, omega, X1, X3c, X3s):
    """Eqs. 57-60: the force coefficients ``(F_1s, F_1c, F_3s, F_3c)`` (N) that sustain
    ``x = X1 sin(w t) + X3c cos(3 w t) + X3s sin(3 w t)`` in the Duffing oscillator when
    harmonics 1 and 3 are balanced. ``F_1s`` is the left side of Eq. 57 (zero at phase
    resonance), ``F_1c`` of Eq. 58, ``F_3s`` of Eq. 59, ``F_3c`` of Eq. 60. Arguments broadcast.
    """
    m, c, k, el = _sdof(system, ("cubic",))
    kn = el.k_nl
    w, a, b, d = (np.asarray(v, dtype=float) for v in (omega, X1, X3c, X3s))
    f1s = k * a - m * w ** 2 * a - 0.75 * kn * a ** 3 - 1.5 * kn * a * b ** 2 + 0.75 * kn * a ** 2 * d \
        - 1.5 * kn * a * d ** 2
    f1c = c * w * a + 0.75 * kn * a ** 2 * b
    f3s = 0.25 * kn * a ** 3 - 3.0 * c * w * b + k * d - 9.0 * m * w ** 2 * d - 1.5 * kn * a ** 2 * d \
        - 0.75 * kn * b ** 2 * d - 0.75 * kn * d ** 3
    f3c = 3.0 * c * w * d + (k - 9.0 * m * w ** 2 - 1.5 * kn * a ** 2 - 0.75 * kn * b ** 2
                             - 0.75 * kn * d ** 2) * b
    return f1s, f1c, f3s, f3c


def duffing_second_order(system: System, X1, *, resonant=(1, 3)) -> SecondOrder:
    """Solve Eqs. 57-60 along ``X1`` (m, scalar or (n,), positive), continuing from the first
    element (start: the first-order frequency, Eq. 42, and the linear third harmonic).

    resonant=(1, 3): ``X3c = F3s = 0``; unknowns ``w, X3s`` from Eqs. 57 and 59, then
    ``F1 = c w X1`` and ``F3c = 3 c w X3s``. resonant=(1,): ``F3c = F3s = 0``; unknowns
    ``w, X3c, X3s`` from Eqs. 57, 59 and 60, then ``F1`` from Eq. 58.
    """
    m, c, k, el = _sdof(system, ("cubic",))
    X1 = _amplitudes("X1", X1)
    resonant = tuple(resonant)
    if resonant not in ((1, 3), (1,)):
        raise InputError(f"resonant must be (1, 3) or (1,), got {resonant!r}")
    both = resonant == (1, 3)

    def unpack(z):
        return (z[0], 0.0, z[1]) if both else (z[0], z[1], z[2])

    def residual(z, a):
        w, b, d = unpack(z)
        f1s, _, f3s, f3c = duffing_balance13(system, w, a, b, d)
        return [f1s, f3s] if both else [f1s, f3s, f3c]

    n = X1.size
    out = {key: np.full(n, np.nan) for key in ("omega", "F1", "F3c", "F3s", "X3c", "X3s")}
    converged = np.zeros(n, dtype=bool)
    w_lin = np.sqrt(max(k - 0.75 * el.k_nl * X1[0] ** 2, 1e-3 * k) / m)
    d_lin = el.k_nl * X1[0] ** 3 / (4.0 * (9.0 * m * w_lin ** 2 - k))
    guess = np.array([w_lin, d_lin] if both else [w_lin, 0.0, d_lin])
    for i, a in enumerate(X1):
        sol = root(residual, guess, args=(a,), method="hybr", tol=1e-14)
        r = np.max(np.abs(residual(sol.x, a)))
        if not r <= _RESIDUAL_RTOL * k * a or sol.x[0] <= 0.0:
            continue
        converged[i] = True
        guess = sol.x
        w, b, d = unpack(sol.x)
        f1s, f1c, f3s, f3c = duffing_balance13(system, w, a, b, d)
        out["omega"][i], out["X3c"][i], out["X3s"][i] = w, b, d
        out["F1"][i], out["F3s"][i], out["F3c"][i] = f1c, (0.0 if both else f3s), (f3c if both else 0.0)
    zeta = out["F1"] / (2.0 * m * out["omega"] ** 2 * X1)
    return SecondOrder(X1=X1, zeta=zeta, converged=converged, resonant=resonant, **out)
