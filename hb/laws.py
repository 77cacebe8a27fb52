"""hb's force laws: one :class:`Law` per element type of the kit (``systems.elements``), keyed by
its ``kind`` in :data:`LAWS`. Everything hb knows about an element's physics is here.

Each law receives the element's ``parameters`` vector ``p`` (order documented per class in
``systems.elements``) and provides

``force(p, r, v, E) -> (f, G, dfdv)``
    over the AFT samples of one period: the displacement ``r`` (S,) in m, the velocity ``v``
    (S,) in m/s (None for a law that is not rate dependent) and the basis matrix ``E``
    (S, n_coef) with ``r = E q``. Returns the force ``f`` (S,) in N, ``G = df/dq`` (S, n_coef)
    through the displacement (None: the force does not depend on it), and ``dfdv`` (S,) in
    N s/m, the pointwise derivative in the velocity (None: rate independent). With
    ``v = omega E D q`` the residual's Jacobian (:mod:`hb.residual`) is then
    ``G + omega dfdv (E D)`` in ``q`` and ``FFT(dfdv (E D q))`` in omega.
    A pointwise law has ``G = df/dr E`` (with ``E = I``, G is ``diag(df/dr)``);
    a hysteretic one depends on the history of ``r`` over the period, and ``G`` is not diagonal.

``describing(p, A, omega) -> (F_s, F_c)``
    the fundamental of the force for ``r = A sin(theta)``, ``r' = A omega cos(theta)``,
    ``A >= 0`` (``F_s = (1/pi) int f sin``, ``F_c = (1/pi) int f cos``, paper Eqs. A.1-A.2).

``units(p)``
    the law's pointwise representation in the time domain of :mod:`hb.timeflow`: smooth terms
    ``("power", a, k)`` (``a r^k``), ``("quadratic_damper", c_q)``, ``("tanh_coulomb", f_s, v_reg)``,
    evaluated by :func:`smooth_unit_force` (the codes ``SMOOTH_UNITS``: a new smooth law adds its
    unit here), and switching ones ``("gap", k_p, x_g)``, ``("slider", k, F_s)`` (a Jenkins
    slider: its position is a state of the flow).

``sliders(p) -> (k, F_s)`` (hysteretic laws only): the stiffness and slip force of each Jenkins
slider, in the order of their positions in the flow's state (:func:`slider_positions`).

``degree(p)`` (polynomial laws only): the highest power, for alias-free sampling.

Hysteretic laws march the samples of one period twice from rest (sliders at ``w = 0``), each
slider ``i`` with trial force ``k_i (r_j - w_i)``: stuck while ``|trial| <= F_s,i``, else
slipping with ``f = +-F_s,i`` and ``w_i = r_j - f / k_i``. The first pass erases the initial
state once a slider has slipped, so the second is the periodic steady state (``w_i = 0``
persists only for a slider that never slips). Derivatives follow the second pass: a slipping
sample contributes 0; a stuck one ``k_i (E_j - E_k)``, ``k`` the sample of the slider's last slip
(``k_i E_j`` if there was none). Jenkins is the one-slider case (paper Eqs. 33-35).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from numba import njit

from systems.elements import check_known

# Trapezoid samples of the tanh law's first harmonic (a periodic integrand: spectral for a
# smooth tanh; for A omega >> v_reg the kink at v = 0 leaves ~1/S^2 ~ 4e-7 relative, a guess)
TANH_QUADRATURE = 2048


@dataclass(frozen=True)
class Law:
    """One element type's physics for hb (module docstring)."""

    force: Callable
    describing: Callable
    units: Callable
    sliders: Callable | None = None
    degree: Callable | None = None


# --- cubic spring, paper Table 1 row 1: f = -k_nl r^3 ---------------------------------------------

def _cubic(p, r, v, E):
    k_nl = p[0]
    return -k_nl * r**3, (-3.0 * k_nl * r**2)[:, None] * E, None


def _cubic_describing(p, A, omega):
    return -0.75 * p[0] * A**3, 0.0       # Eq. 40


# --- polynomial spring: f = sum_k a_k r^k -----------------------------------------------------------

def _polynomial(p, r, v, E):
    f = np.zeros_like(r)
    df = np.zeros_like(r)
    for a in (*p[::-1], 0.0):             # Horner on (a_K, .., a_1, 0), with the derivative
        df = df * r + f
        f = f * r + a
    return f, df[:, None] * E, None


def _polynomial_describing(p, A, omega):
    """Odd powers only: ``(1/pi) int sin^(k+1) = 2 C(k+1, (k+1)/2) / 2^(k+1)``; even powers
    give a mean and even harmonics, no fundamental."""
    from math import comb

    fs = sum(a * A**k * 2.0 * comb(k + 1, (k + 1) // 2) / 2.0 ** (k + 1)
             for k, a in enumerate(p, start=1) if k % 2 == 1)
    return fs, 0.0


def _polynomial_degree(p):
    return max(k + 1 for k, a in enumerate(p) if a != 0.0)


# --- contact spring, paper Table 1 row 2: f = k_p max(r - x_g, 0) ------------------------------------

def _contact(p, r, v, E):
    k_p, x_g = p
    closed = r > x_g
    return np.where(closed, k_p * (r - x_g), 0.0), (k_p * closed)[:, None] * E, None


def _contact_describing(p, A, omega):
    """Eqs. A.9, A.12 without the linear ``k X``."""
    k_p, x_g = p
    if A <= x_g:
        return 0.0, 0.0
    th1 = np.arcsin(x_g / A)
    fs = k_p * A / np.pi * (0.5 * np.pi - th1 + 0.5 * np.sin(2 * th1)) - 2.0 * k_p * x_g * np.cos(th1) / np.pi
    return fs, 0.0


# --- quadratic damper: f = c_q |v| v ------------------------------------------------------------------

def _quadratic_damper(p, r, v, E):
    c_q = p[0]
    return c_q * np.abs(v) * v, None, 2.0 * c_q * np.abs(v)


def _quadratic_damper_describing(p, A, omega):
    """``(1/pi) int |cos|^3 = 8 / (3 pi)``: ``F_c = 8 c_q (A omega)^2 / (3 pi)``."""
    return 0.0, 8.0 * p[0] * (A * omega) ** 2 / (3.0 * np.pi)


# --- regularized Coulomb friction: f = f_s tanh(v / v_reg) ------------------------------------------

def _tanh_coulomb(p, r, v, E):
    f_s, v_reg = p
    t = np.tanh(v / v_reg)
    return f_s * t, None, (f_s / v_reg) * (1.0 - t * t)


def _tanh_coulomb_describing(p, A, omega):
    """Trapezoid quadrature of ``(1/pi) int f_s tanh(A omega cos / v_reg) cos`` (F_s = 0)."""
    f_s, v_reg = p
    c = np.cos(2.0 * np.pi * np.arange(TANH_QUADRATURE) / TANH_QUADRATURE)
    return 0.0, float(2.0 * f_s * np.mean(np.tanh(A * omega * c / v_reg) * c))


# --- Jenkins sliders: the Jenkins element (one) and the Iwan joint (n in parallel) --------------------

@njit(cache=True)
def _march(x, E, k, f_s, f, G, w_out):
    """Two passes of every slider over the samples (module docstring): ``f`` (S,) the total
    force, ``G`` (S, n_coef) its derivative, ``w_out`` (S, n) the positions of the second pass.
    Sliders outer, so that one slider's operations and their order are those of a Jenkins
    element alone."""
    S, nc = E.shape
    for j in range(S):
        f[j] = 0.0
        for c in range(nc):
            G[j, c] = 0.0
    for i in range(k.shape[0]):
        ki, fi = k[i], f_s[i]
        w = 0.0
        last = -1
        for sweep in range(2):
            for j in range(S):
                trial = ki * (x[j] - w)
                if trial > fi:
                    trial = fi
                    w = x[j] - fi / ki
                    last = j
                    stuck = False
                elif trial < -fi:
                    trial = -fi
                    w = x[j] + fi / ki
                    last = j
                    stuck = False
                else:
                    stuck = True
                if sweep == 1:
                    f[j] += trial
                    w_out[j, i] = w
                    if stuck:
                        for c in range(nc):
                            G[j, c] += ki * E[j, c]
                        if last >= 0:
                            for c in range(nc):
                                G[j, c] -= ki * E[last, c]


def march(k, f_s, r, E):
    """The sliders ``(k, f_s)`` (N/m, N; shape (n,)) marched over the samples ``r``: ``(f, G,
    w)`` with the slider positions ``w`` (S, n) in m."""
    r = np.ascontiguousarray(r, dtype=float)
    E = np.ascontiguousarray(E, dtype=float)
    k = np.ascontiguousarray(k, dtype=float)
    f_s = np.ascontiguousarray(f_s, dtype=float)
    f = np.empty(r.shape[0])
    G = np.empty((r.shape[0], E.shape[1]))
    w = np.empty((r.shape[0], k.shape[0]))
    _march(r, E, k, f_s, f, G, w)
    return f, G, w


def _jenkins_describing_one(k_T, F_s, A):
    """Eqs. B.8-B.11 with ``mu k_N y0 = -F_s``; stuck below ``k_T A = F_s``."""
    if k_T * A <= F_s:
        return k_T * A, 0.0
    w1 = A - F_s / k_T                                   # Eq. B.9
    th1 = np.arcsin(-w1 / A + F_s / (A * k_T))           # Eq. B.8
    s1, c1 = np.sin(th1), np.cos(th1)
    fc = (k_T * A * s1**2 + 2 * (k_T * w1 - F_s) * s1 - k_T * A + 2 * k_T * w1 + 2 * F_s) / np.pi  # B.10
    fs = (k_T * A * (th1 + 0.5 * np.pi) - 2 * k_T * w1 * c1 + 2 * F_s * c1
          - 0.5 * k_T * A * np.sin(2 * th1)) / np.pi                                          # B.11
    return fs, fc


def _split(p):
    """``[k_1 .. k_n, F_1 .. F_n]`` -> ``(k, F)``."""
    n = len(p) // 2
    return np.asarray(p[:n], dtype=float), np.asarray(p[n:], dtype=float)


def _sliders_force(p, r, v, E):
    k, f_s = _split(p)
    f, G, _ = march(k, f_s, r, E)
    return f, G, None


def _sliders_describing(p, A, omega):
    """The sum of the sliders' Jenkins describing functions."""
    k, f_s = _split(p)
    parts = [_jenkins_describing_one(ki, fi, A) for ki, fi in zip(k, f_s)]
    return sum(a for a, _ in parts), sum(b for _, b in parts)


def _sliders_units(p):
    return tuple(("slider", ki, fi) for ki, fi in zip(*_split(p)))


# --- the smooth units pointwise, for the time check (hb.timeflow): their codes and force ----------

SMOOTH_UNITS = {"power": 0, "quadratic_damper": 1, "tanh_coulomb": 2}


@njit(cache=True, inline="always")
def smooth_unit_force(code, a, b, k, r, v):
    """The force of a smooth unit (``SMOOTH_UNITS``) at displacement ``r`` (m) and velocity
    ``v`` (m/s): ``a r^k``, ``a |v| v`` or ``a tanh(v / b)``; NaN for any other code (it stops
    the integration, never another law's physics)."""
    if code == 0:
        return a * r**k
    elif code == 1:
        return a * abs(v) * v
    elif code == 2:
        return a * np.tanh(v / b)
    return np.nan


LAWS: dict[str, Law] = {
    "cubic": Law(_cubic, _cubic_describing, lambda p: (("power", -p[0], 3),), degree=lambda p: 3),
    "polynomial": Law(_polynomial, _polynomial_describing,
                      lambda p: tuple(("power", a, k) for k, a in enumerate(p, start=1) if a != 0.0),
                      degree=_polynomial_degree),
    "contact": Law(_contact, _contact_describing, lambda p: (("gap", p[0], p[1]),)),
    "quadratic_damper": Law(_quadratic_damper, _quadratic_damper_describing,
                            lambda p: (("quadratic_damper", p[0]),)),
    "tanh_coulomb": Law(_tanh_coulomb, _tanh_coulomb_describing, lambda p: (("tanh_coulomb", p[0], p[1]),)),
    "jenkins": Law(_sliders_force, _sliders_describing, _sliders_units, sliders=_split),
    "iwan": Law(_sliders_force, _sliders_describing, _sliders_units, sliders=_split),
}


def law_of(e) -> Law:
    """The law of element ``e``; ``InputError`` for a type hb does not implement."""
    check_known(e, LAWS, "hb")
    return LAWS[e.kind]


def check_elements(system) -> None:
    """hb's guard before any numerics: every element of ``system`` has a law here."""
    for e in system.elements:
        law_of(e)


def element_force(e, r, v) -> np.ndarray:
    """Force samples (S,) of element ``e`` at displacement samples ``r`` and velocity samples
    ``v`` (m/s; used, and required, only by a rate-dependent element) over one period."""
    return law_of(e).force(e.parameters, r, v if e.rate_dependent else None, np.zeros((r.shape[0], 0)))[0]


def slider_positions(e, r) -> np.ndarray:
    """The positions (S, n) in m of a hysteretic element's sliders over the samples ``r`` of one
    period, from the march of its law (the flow's slider states at the samples)."""
    law = law_of(e)
    k, f_s = law.sliders(e.parameters)
    return march(k, f_s, r, np.zeros((r.shape[0], 0)))[2]


def polynomial_degree(system) -> int | None:
    """The highest power of the system's elements when every one is ``smooth == "polynomial"``
    (the degree of its law), else None; 3 (the cubic's) for a linear system, as it always was."""
    if not all(e.smooth == "polynomial" for e in system.elements):
        return None
    return max((law_of(e).degree(e.parameters) for e in system.elements), default=3)
