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

All frequencies in rad/s; force-level gains in N/m (N/(m s)) for an ideal exciter.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from systems import InputError, System
from systems.errors import check_finite, check_nonnegative, check_positive

DESIGNS = ("optimal", "conservative")

# The adaptive filter's cut-off as a fraction of the linear natural frequency (NLtest default):
# high enough to lock in tens of periods, low enough that the 2 Omega ripple stays small.
DEFAULT_LP_RATIO = 0.1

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

    n = 0 if (dbar < 0.5 or dbar > 2.0) else 1

    def phase_error_ratio(i):
        return lam_r ** 2 / (lam_r ** 2 + i ** 2) * math.exp(-2.0 * (lam_r / i) * math.atan(i / lam_r) + 2.0)

    def overshoot(i):
        eta = i * (i ** 2 + 3 * lam_r ** 2 - dbar) / (lam_r * (2 * lam_r ** 2 - dbar))
        q = 1.0 + lam_r ** 2 / i ** 2
        c2, s2 = (1 - eta ** 2) / (1 + eta ** 2), 2 * eta / (1 + eta ** 2)
        return (math.exp(2 * lam_r / i * (n * math.pi - math.atan(eta))) / (lam_r ** 2 + i ** 2)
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
    chi = (1.0 + plant.mu_ex) * plant.phi_p ** 2 / (2.0 * plant.omega_s * wl)
    return PLLGains(kp=kbar_p * wl / (1.0 + plant.mu_ex), ki=kbar_i * wl ** 2 / (1.0 + plant.mu_ex),
                    kp_amp=(3.0 * lam_r ** 2 - dbar) / chi, ki_amp=(-lam_r ** 3) / chi * wl,
                    omega_lp=wl, lambda_R=lam_r, lambda_I=lam_i, design=design)


def ramp_time(plant: LinearPlant) -> float:
    """Half-cosine ramp duration (s): the 5 % settling time ``-ln(0.05)/delta_p`` of the plant."""
    return LN_FIVE_PERCENT / plant.delta_p


def override_gains(gains: PLLGains, *, kp=None, ki=None, kp_amp=None, ki_amp=None) -> PLLGains:
    """``gains`` with any of the four gains replaced (each finite, >= 0)."""
    from dataclasses import replace

    new = {}
    for name, v in (("kp", kp), ("ki", ki), ("kp_amp", kp_amp), ("ki_amp", ki_amp)):
        if v is not None:
            new[name] = check_nonnegative(name, check_finite(name, v))
    return replace(gains, **new, design=gains.design if not new else "override")
