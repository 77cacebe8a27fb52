"""Closed-form PI gain design of a phase-locked loop and its amplitude loop, and time budgets.

Hippold, Scheel, Renson, Krack, MSSP 220 (2024) 111670 (implemented in NLtest,
``SRC/controllerDesignBackboneTracker.m``). Near phase resonance the lag ``theta`` of a single
mode obeys the slow flow ``theta' = -delta_p theta + (delta_p/delta_s) Omega`` (deviations), the
adaptive filter is a first-order low-pass with cut-off ``omega_LP`` and the PI law is
``Omega = Omega_0 + k_p eps + k_i int eps``. In the dimensionless time ``omega_LP t`` the closed
loop has the characteristic polynomial

    s^3 + (dbar_p + 1) s^2 + (dbar_p + kbar_p delta_p/delta_s) s + kbar_i delta_p/delta_s = 0,

``dbar_p = delta_p / omega_LP``. Placing the poles at ``lambda_R`` and ``lambda_R +- i lambda_I``
with ``lambda_R = -(dbar_p + 1)/3`` gives

    kbar_p = (delta_s/delta_p)(3 lambda_R^2 + lambda_I^2 - dbar_p),
    kbar_i = (delta_s/delta_p)(-lambda_R (lambda_R^2 + lambda_I^2)),
    k_p = kbar_p omega_LP / (1 + mu_ex),   k_i = kbar_i omega_LP^2 / (1 + mu_ex),

``mu_ex = phi_ex^2 m_ex``. ``design="conservative"`` takes ``lambda_I = 0`` (a triple real pole,
no frequency overshoot); ``design="optimal"`` solves for the ``lambda_I`` at which the relative
maximum phase error equals the relative maximum frequency overshoot (Hippold et al. Eq. C.34).
The amplitude PI loop (level from the response-amplitude error) uses the same real part with
``lambda_I = 0`` and the plant constant ``chi = (1 + mu_ex) phi_p^2 / (2 omega_s omega_LP)``.

The amplitude loop's plant is the slow flow ``X' = -delta_p X + b U`` of the level ``U``; for an
ideal exciter ``b = (1 + mu_ex) phi_p^2 / (2 omega_s)`` and ``chi = b / omega_LP``.

With the shaker in the loop (:func:`shaker_plant`; paper Section 6) the phase is measured
between the *stinger force* and the response, so the structure alone relates them: the
steady-state slope ``d theta / d Omega = 1 / delta_s`` holds exactly and the armature mass does
not enter it (``mu_ex = 0``). What the shaker changes is the rate at which the lag relaxes after
a change: the slowest decay rate ``delta_p = -max Re(lambda)`` of the coupled
structure-stinger-shaker system (3.3 1/s for ``sandia_50lbf`` on the 1 kg, 1 N/m structure,
where the structure alone has 0.025 1/s: the back-EMF damper ``G^2/R`` dominates). The level is
the voltage, ``b = delta_p |H_v(omega_s)|`` with ``H_v`` the voltage-to-displacement transfer
(``shared/reference/shaker.md``), so the amplitude gains are in V/m (V/(m s)).

A plant that fast (``dbar_p = 33`` for ``sandia_50lbf``, 1200 for ``modal_shop_100lbf``) puts the
designed poles at ``(dbar_p + 1)/3`` filter cut-offs, at or above the excitation frequency,
where the filter is no longer a first-order low-pass of the phase: simulated, the
``sandia_50lbf`` loop rings at those gains and diverges at twice them. :func:`design_plant` caps
``dbar_p`` at ``DBAR_MAX`` for the design (the plant is then quasi-static for the loop);
measured, the settling rate is set by the filter for every ``dbar_p`` from 4 to 24, so nothing
is lost. The optimal ``lambda_I`` has no solution for ``dbar_p >= 2``; the design is then
conservative (:func:`shaker_gains`). For gain scheduling at a locked nonlinear orbit
(``shooting.pll.ec_loop``) :func:`equivalent_shaker_plant` is the coupled plant of the single-mode
equivalent linear structure (measured ``omega`` and structural rate ``delta_s``).

All frequencies in rad/s; level gains in N/m (N/(m s)) for an ideal exciter.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from systems import InputError, System
from systems.errors import check_finite, check_nonnegative, check_positive

DESIGNS = ("optimal", "conservative")

# The adaptive filter's cut-off as a fraction of the linear natural frequency (NLtest default):
# high enough to lock in tens of periods, low enough that the 2 Omega ripple stays small.
DEFAULT_LP_RATIO = 0.1

# Largest plant decay rate, in filter cut-offs, the phase-loop design takes at face value (a
# faster plant is designed for as quasi-static at this rate; module docstring).
DBAR_MAX = 10.0

# The 5 % settling time of a first-order decay, -ln(0.05), used for the half-cosine ramps.
LN_FIVE_PERCENT = -math.log(0.05)


@dataclass(frozen=True, kw_only=True)
class LinearPlant:
    """Linear modal parameters of the tracked mode: ``omega`` (rad/s), ``zeta`` (-), ``phi_ex``
    (mass-normalized shape at the drive DOF, 1/sqrt(kg)), and the plant's own (with an exciter
    they differ; an ideal exciter makes them equal)."""

    omega_s: float
    zeta_s: float
    phi_ex: float
    omega_p: float
    zeta_p: float
    phi_p: float
    m_ex: float = 0.0
    input_gain: float | None = None

    @property
    def delta_s(self) -> float:
        return self.zeta_s * self.omega_s

    @property
    def mu_ex(self) -> float:
        return self.phi_ex ** 2 * self.m_ex

    @property
    def delta_p(self) -> float:
        """Plant decay rate ``zeta_p omega_p (1 + mu_ex)`` in 1/s."""
        return self.zeta_p * self.omega_p * (1.0 + self.mu_ex)

    @property
    def amplitude_gain(self) -> float:
        """``b`` of the amplitude slow flow (module docstring), m/s per unit level:
        ``input_gain`` when given, else the ideal exciter's ``(1 + mu_ex) phi_p^2 / (2 omega_s)``."""
        if self.input_gain is not None:
            return self.input_gain
        return (1.0 + self.mu_ex) * self.phi_p ** 2 / (2.0 * self.omega_s)


def linear_plant(system: System, mode: int = 0) -> LinearPlant:
    """The ideal-exciter plant of ``system``'s linear mode ``mode`` at its drive DOF."""
    modes = system.linear_modes()
    if not 0 <= mode < system.n_dof:
        raise InputError(f"mode must be in [0, {system.n_dof - 1}], got {mode}")
    w, z = float(modes.omega[mode]), float(modes.zeta[mode])
    if not w > 0.0:
        raise InputError(f"the linear natural frequency of mode {mode} must be positive, got {w!r}")
    if not z > 0.0:
        raise InputError(f"the linear damping ratio of mode {mode} must be positive for a PLL "
                         f"design, got {z!r}")
    phi = float(modes.phi[system.drive_dof, mode])
    return LinearPlant(omega_s=w, zeta_s=z, phi_ex=phi, omega_p=w, zeta_p=z, phi_p=phi)


def design_plant(plant: LinearPlant, omega_lp: float | None = None) -> LinearPlant:
    """``plant`` with its decay rate capped at ``DBAR_MAX omega_LP`` (module docstring);
    ``omega_lp`` defaults as in :func:`design_gains`."""
    wl = DEFAULT_LP_RATIO * plant.omega_s if omega_lp is None else check_positive("omega_lp", omega_lp)
    cap = DBAR_MAX * wl
    if plant.delta_p <= cap:
        return plant
    return replace(plant, zeta_p=cap / (plant.omega_p * (1.0 + plant.mu_ex)))


def _coupled_matrix(M, K0, C, d: int, shaker) -> np.ndarray:
    """:func:`shaker_state_matrix` of the structure ``M x'' + C x' + K0 x = f e_d``."""
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    sh = shaker
    m = 2 * n + (3 if sh.L > 0.0 else 2)
    A = np.zeros((m, m))
    ja, jv = 2 * n, 2 * n + 1
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n] = -Mi @ K0
    A[n:2 * n, n:2 * n] = -Mi @ C
    # stinger force f = k_s2 (x_a - x_d) + c_s2 (x_a' - x_d') on the structure, -f on the armature
    A[n:2 * n, ja] += Mi[:, d] * sh.k_s2
    A[n:2 * n, jv] += Mi[:, d] * sh.c_s2
    A[n:2 * n, d] -= Mi[:, d] * sh.k_s2
    A[n:2 * n, n + d] -= Mi[:, d] * sh.c_s2
    A[ja, jv] = 1.0
    A[jv, ja] = -(sh.k_s1 + sh.k_s2) / sh.m_a
    A[jv, jv] = -(sh.c_s1 + sh.c_s2) / sh.m_a
    A[jv, d] = sh.k_s2 / sh.m_a
    A[jv, n + d] = sh.c_s2 / sh.m_a
    if sh.L > 0.0:
        ji = 2 * n + 2
        A[jv, ji] = sh.G / sh.m_a
        A[ji, ji] = -sh.R / sh.L
        A[ji, jv] = -sh.G / sh.L
    else:
        A[jv, jv] -= sh.G ** 2 / (sh.R * sh.m_a)
    return A


def _coupled_transfer(M, K0, C, d: int, shaker, omega: float) -> complex:
    """:func:`voltage_transfer` of the structure ``M x'' + C x' + K0 x = f e_d``."""
    sh, w = shaker, omega
    S = sh.k_s2 + 1j * w * sh.c_s2
    E = sh.R + 1j * w * sh.L
    Da = -w ** 2 * sh.m_a + 1j * w * sh.c_s1 + sh.k_s1 + 1j * w * sh.G ** 2 / E
    Z, T = S * Da / (S + Da), S * sh.G * sh.G_A / (E * (S + Da))
    D = K0 - w ** 2 * M + 1j * w * C
    D = D.astype(complex)
    D[d, d] += Z
    e = np.zeros(M.shape[0], dtype=complex)
    e[d] = T
    return complex(np.linalg.solve(D, e)[d])


def _matrices(system: System):
    return (np.asarray(system.M, dtype=float), system.small_amplitude_stiffness(),
            np.asarray(system.C, dtype=float), system.drive_dof)


def shaker_state_matrix(system: System, shaker) -> np.ndarray:
    """The small-amplitude coupled system ``y' = A y`` with ``y = [x (n), x' (n), x_a, x_a', i]``
    (``i`` omitted when ``L = 0``: then ``i = (G_A v - G x_a') / R``), elements at their
    small-amplitude tangent (``System.small_amplitude_stiffness``)."""
    return _coupled_matrix(*_matrices(system), shaker)


def voltage_transfer(system: System, shaker, omega: float) -> complex:
    """``H_v = X_d / V`` (m/V) at ``omega`` (rad/s), small amplitude: ``[K_0 - w^2 M + i w C +
    Z(w) e_d e_d^T] X = T(w) V e_d`` with the shaker impedance ``Z`` and voltage-to-force
    transfer ``T`` of ``shared/reference/shaker.md``."""
    return _coupled_transfer(*_matrices(system), shaker, omega)


def _coupled_plant(M, K0, C, d, shaker, omega_s, zeta_s, phi) -> LinearPlant:
    lam = np.linalg.eigvals(_coupled_matrix(M, K0, C, d, shaker))
    slow = lam[np.argmax(lam.real)]
    if not slow.real < 0.0:
        raise InputError(f"the structure on the shaker must be asymptotically stable for a PLL "
                         f"design, got the eigenvalue {slow!r}")
    w_p = float(abs(slow))
    delta_p = float(-slow.real)
    return LinearPlant(omega_s=omega_s, zeta_s=zeta_s, phi_ex=phi, omega_p=w_p,
                       zeta_p=delta_p / w_p, phi_p=phi,
                       input_gain=delta_p * abs(_coupled_transfer(M, K0, C, d, shaker, omega_s)))


def shaker_plant(system: System, shaker, mode: int = 0) -> LinearPlant:
    """The plant of a PLL that drives ``system`` through ``shaker`` (a ``systems.ShakerParams``)
    with the voltage and measures the stinger force (module docstring): the structure's mode
    ``mode`` for ``delta_s``, the coupled system's slowest eigenvalue ``lambda`` for
    ``omega_p = |lambda|``, ``zeta_p = -Re(lambda) / |lambda|``, ``mu_ex = 0``, and
    ``input_gain = delta_p |H_v(omega_s)|`` (m/(V s))."""
    s = linear_plant(system, mode)
    return _coupled_plant(*_matrices(system), shaker, s.omega_s, s.zeta_s, s.phi_ex)


def equivalent_shaker_plant(shaker, *, omega: float, delta_s: float, phi: float) -> LinearPlant:
    """:func:`shaker_plant` of the single-mode equivalent linear structure of a locked orbit:
    modal mass ``1/phi^2`` (kg; ``phi`` the mass-normalized shape at the drive DOF), stiffness
    ``omega^2/phi^2`` and damping ``2 delta_s/phi^2`` (the measured frequency ``omega``, rad/s,
    and structural rate ``delta_s = phi^2 F_1 / (2 omega X_1)``, 1/s). For a single-DOF system
    at its linear mode it is :func:`shaker_plant` itself."""
    m = 1.0 / check_positive("phi", abs(phi)) ** 2
    omega, delta_s = check_positive("omega", omega), check_positive("delta_s", delta_s)
    one = np.ones((1, 1))
    return _coupled_plant(m * one, m * omega ** 2 * one, 2.0 * m * delta_s * one, 0, shaker,
                          omega, delta_s / omega, phi)


@dataclass(frozen=True, kw_only=True)
class PLLGains:
    """PI gains: phase loop ``kp`` (1/s), ``ki`` (1/s^2); amplitude loop ``kp_amp`` (N/m),
    ``ki_amp`` (N/(m s)); the filter cut-off ``omega_lp`` (rad/s) they were designed for and the
    placed pole real part ``lambda_R`` and imaginary part ``lambda_I`` (dimensionless)."""

    kp: float
    ki: float
    kp_amp: float
    ki_amp: float
    omega_lp: float
    lambda_R: float
    lambda_I: float
    design: str

    def closed_loop_poles(self, plant: LinearPlant) -> np.ndarray:
        """Roots (1/s) of the phase loop's characteristic polynomial with these gains; the
        design places them at ``omega_lp (lambda_R, lambda_R +- i lambda_I)``."""
        wl = self.omega_lp
        g = plant.delta_p / plant.delta_s * (1.0 + plant.mu_ex)
        dbar = plant.delta_p / wl
        coeffs = [1.0, dbar + 1.0, dbar + g * self.kp / wl, g * self.ki / wl ** 2]
        return np.roots(coeffs) * wl


def _optimal_lambda_I(dbar: float, lam_r: float) -> float:
    """Hippold et al. Eq. C.34: the imaginary part where the maximum phase error relative to its
    ``lambda_I -> 0`` limit (Eq. C.28/C.33) equals the maximum frequency overshoot (Eq. 31)."""
    from scipy.optimize import brentq

    def phase_error_ratio(i):
        return lam_r ** 2 / (lam_r ** 2 + i ** 2) * math.exp(-2.0 * (lam_r / i) * math.atan(i / lam_r) + 2.0)

    def overshoot(i):
        # Eq. C.34 writes theta = n pi - atan(eta), eta = num/den, n = 1 for 0.5 <= dbar <= 2.
        # num > 0 for every i > 0 and den changes sign at dbar = 0.5 and 2, so theta is
        # atan2(num, -den): the same value, without the 0/0 at dbar = 0.5 (the default
        # omega_LP = 0.1 omega_s meets it at zeta = 0.05).
        num = i * (i ** 2 + 3 * lam_r ** 2 - dbar)
        den = lam_r * (2 * lam_r ** 2 - dbar)
        theta = math.atan2(num, -den)
        q = 1.0 + lam_r ** 2 / i ** 2
        c2, s2 = math.cos(2 * theta), -math.sin(2 * theta)
        return (math.exp(2 * lam_r / i * theta) / (lam_r ** 2 + i ** 2)
                * (q * (2 * lam_r ** 2 - dbar) + (q * (dbar - 2 * lam_r ** 2) - lam_r ** 2 - i ** 2) * c2
                   - lam_r * (lam_r ** 2 / i + i) * s2))

    def g(i):
        return phase_error_ratio(i) - overshoot(i)

    grid = np.linspace(0.05, 3.0, 60)
    vals = [g(i) for i in grid]
    for a, b, ga, gb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if np.isfinite(ga) and np.isfinite(gb) and ga * gb <= 0.0:
            return float(brentq(g, a, b, xtol=1e-12))
    raise InputError(f"no optimal lambda_I found for the dimensionless plant decay rate {dbar!r}; "
                     f"use design='conservative'")


def design_gains(plant: LinearPlant, *, omega_lp: float | None = None,
                 design: str = "optimal") -> PLLGains:
    """Closed-form PI gains of the phase and amplitude loops (module docstring).

    ``omega_lp`` defaults to ``DEFAULT_LP_RATIO * plant.omega_s``.

    Raises
    ------
    InputError
        ``omega_lp`` not positive or ``design`` unknown.
    """
    if design not in DESIGNS:
        raise InputError(f"design must be one of {', '.join(DESIGNS)}, got {design!r}")
    wl = DEFAULT_LP_RATIO * plant.omega_s if omega_lp is None else check_positive("omega_lp", omega_lp)
    dbar = plant.delta_p / wl
    lam_r = -(dbar + 1.0) / 3.0
    lam_i = 0.0 if design == "conservative" else _optimal_lambda_I(dbar, lam_r)
    ratio = plant.delta_s / plant.delta_p
    kbar_p = ratio * (3.0 * lam_r ** 2 + lam_i ** 2 - dbar)
    kbar_i = ratio * (-lam_r * (lam_r ** 2 + lam_i ** 2))
    chi = plant.amplitude_gain / wl
    return PLLGains(kp=kbar_p * wl / (1.0 + plant.mu_ex), ki=kbar_i * wl ** 2 / (1.0 + plant.mu_ex),
                    kp_amp=(3.0 * lam_r ** 2 - dbar) / chi, ki_amp=(-lam_r ** 3) / chi * wl,
                    omega_lp=wl, lambda_R=lam_r, lambda_I=lam_i, design=design)


def shaker_gains(plant: LinearPlant, *, omega_lp: float | None = None,
                 design: str = "optimal") -> PLLGains:
    """Gains of a shaker plant (:func:`shaker_plant`, :func:`equivalent_shaker_plant`):
    :func:`design_gains` of :func:`design_plant` (the decay rate capped at ``DBAR_MAX
    omega_LP``); ``"optimal"`` falls back to ``"conservative"`` where the optimal ``lambda_I``
    does not exist (``gains.design`` records the one used)."""
    capped = design_plant(plant, omega_lp)
    try:
        return design_gains(capped, omega_lp=omega_lp, design=design)
    except InputError:
        if design != "optimal":
            raise
        return design_gains(capped, omega_lp=omega_lp, design="conservative")


def ramp_time(plant: LinearPlant) -> float:
    """Half-cosine ramp duration (s): the 5 % settling time ``-ln(0.05)/delta_p`` of the plant."""
    return LN_FIVE_PERCENT / plant.delta_p


def override_gains(gains: PLLGains, *, kp=None, ki=None, kp_amp=None, ki_amp=None) -> PLLGains:
    """``gains`` with any of the four gains replaced (each finite, >= 0)."""
    new = {}
    for name, v in (("kp", kp), ("ki", ki), ("kp_amp", kp_amp), ("ki_amp", ki_amp)):
        if v is not None:
            new[name] = check_nonnegative(name, check_finite(name, v))
    return replace(gains, **new, design=gains.design if not new else "override")
