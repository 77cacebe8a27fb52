"""Gain scheduling of the PLL from the measured, amplitude-dependent plant.

The closed-form design (``shooting.pll.design``) uses the linear mode. A nonlinear structure
changes its plant with the amplitude: the Jenkins element moves from the stuck mode
(``omega = 7.14 rad/s``, ``delta = zeta omega = 0.005 1/s``) to ``omega ~ 2.6``,
``delta ~ 2 1/s`` at ``X1 = 0.02 m`` (quality factor below 1). Gains designed for the stuck mode
are then 0.1x too weak in the phase loop and wrong by 10x in the amplitude loop; the run falls
to the band edge. After each settled level the experiment therefore redesigns the gains from
what the test measured at the locked orbit (as NLtest-style backbone trackers do):

- ``omega`` : the locked frequency; the filter cut-off follows it, ``omega_LP = r omega``
  (``r = pll_design.DEFAULT_LP_RATIO``), so the filter stays a low-pass of the slow flow;
- phase loop: at fixed amplitude the lag has the slope ``d theta / d Omega = 1 / delta`` with the
  secant decay rate ``delta = phi^2 F1 / (2 omega X1)`` (the equivalent damping at phase
  resonance, from the measured force and response fundamentals);
- amplitude loop: the slow flow ``X' = -delta X + b F``, ``b = phi^2 / (2 omega)``, linearized
  about the locked orbit relaxes at the *incremental* rate ``delta_inc = b dF1/dX1`` (from the
  last two settled levels), clipped to ``[DELTA_INC_FLOOR delta, delta]``. It differs from the
  secant rate by up to 35x for Jenkins near slip saturation, where the force hardly changes
  with the amplitude.

Pole placement in the dimensionless time ``omega_LP t`` (characteristic polynomial of
``shooting.pll.design``, ideal exciter): ``(s + c)(s + a)^2`` with
``a = min((dbar + 1)/3, A_MAX)`` and ``c = dbar + 1 - 2 a`` (the sum of the poles is fixed by the
plant). For ``dbar <= 1/2`` this is the conservative triple pole; for a heavily damped plant
(``dbar >> 1``) the triple pole ``-(dbar + 1)/3`` would make the loop faster than its own filter
(unstable in simulation), so the two slow poles stay at ``-A_MAX`` and the fast one follows
the plant:

    kbar_p = a^2 + 2 a c - dbar,   kbar_i = c a^2,
    k_p = kbar_p omega_LP,  k_i = kbar_i omega_LP^2,  k_pa = kbar_p / chi,  k_ia = kbar_i omega_LP / chi,

``chi = b / omega_LP``. A redesign happens only when the measured omega or either rate left
the current design point by more than ``RETUNE_RATIO`` (a weakly nonlinear structure such as
the Duffing oscillator keeps its linear design).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .design import DEFAULT_LP_RATIO, LinearPlant, PLLGains, design_gains

# The slow closed-loop poles at most at -A_MAX omega_LP: about 2/omega_LP = 3 periods.
A_MAX = 0.5
# A decreasing F1(X1) (past a force maximum) makes the open amplitude loop unstable; the PI
# loop still holds it, designed for a slow plant.
DELTA_INC_FLOOR = 0.01
# Redesign when omega or a decay rate moved by more than this factor (either way).
RETUNE_RATIO = 1.5


@dataclass(frozen=True, kw_only=True)
class MeasuredPlant:
    """The plant measured at a locked orbit: ``omega`` (rad/s), the secant decay rate
    ``delta`` and the incremental decay rate ``delta_inc`` of the amplitude (1/s)."""

    omega: float
    delta: float
    delta_inc: float

    def far_from(self, other: "MeasuredPlant", *, amplitude_loop: bool) -> bool:
        """True when omega or a rate of an active loop (the amplitude loop's only when
        ``amplitude_loop``) differs from ``other``'s by more than ``RETUNE_RATIO``."""
        pairs = [(self.omega, other.omega), (self.delta, other.delta)]
        if amplitude_loop:
            pairs.append((self.delta_inc, other.delta_inc))
        return any(abs(math.log(a / b)) > math.log(RETUNE_RATIO) for a, b in pairs)


def linear_design_point(plant: LinearPlant) -> MeasuredPlant:
    """The design point of the linear gains."""
    return MeasuredPlant(omega=plant.omega_s, delta=plant.delta_p, delta_inc=plant.delta_p)


def measure(plant: LinearPlant, omega: float, force: float, amplitude: float,
            previous: tuple | None) -> MeasuredPlant | None:
    """The measured plant at a locked orbit of frequency ``omega`` (rad/s), force and response
    fundamentals ``force`` (N) and ``amplitude`` (m); ``previous`` is ``(force, amplitude)`` of
    the settled level before on the same branch (None: the incremental rate is the secant one).
    None when the orbit gives no positive rate (no force, no response)."""
    b = plant.phi_p ** 2 / (2.0 * omega)
    if not (force > 0.0 and amplitude > 0.0 and omega > 0.0):
        return None
    delta = b * force / amplitude
    delta_inc = delta
    if previous is not None and previous[1] != amplitude:
        slope = (force - previous[0]) / (amplitude - previous[1])
        delta_inc = min(max(b * slope, DELTA_INC_FLOOR * delta), delta)
    return MeasuredPlant(omega=omega, delta=delta, delta_inc=delta_inc)


def _place(dbar: float) -> tuple:
    a = min((dbar + 1.0) / 3.0, A_MAX)
    c = dbar + 1.0 - 2.0 * a
    return a * a + 2.0 * a * c - dbar, c * a * a, a


def scheduled_gains(plant: LinearPlant, m: MeasuredPlant, design: str = "optimal") -> PLLGains:
    """Gains of both loops for the measured plant ``m`` (module docstring); ``plant`` gives
    the drive-point shape ``phi_p`` (ideal exciter). Where the phase loop's ``dbar <= 1/2`` it
    keeps ``design`` (``shooting.pll.design.design_gains`` at the measured omega and rate)."""
    wl = DEFAULT_LP_RATIO * m.omega
    dbar = m.delta / wl
    kbp, kbi, a = _place(dbar)
    kp, ki, lam_i = kbp * wl, kbi * wl ** 2, 0.0
    if dbar <= 0.5:
        z = m.delta / m.omega
        g = design_gains(replace(plant, omega_s=m.omega, zeta_s=z, omega_p=m.omega, zeta_p=z,
                                 m_ex=0.0), omega_lp=wl, design=design)
        kp, ki, lam_i = g.kp, g.ki, g.lambda_I
    kbpa, kbia, _ = _place(m.delta_inc / wl)
    chi = plant.phi_p ** 2 / (2.0 * m.omega * wl)
    return PLLGains(kp=kp, ki=ki, kp_amp=kbpa / chi, ki_amp=kbia * wl / chi,
                    omega_lp=wl, lambda_R=-a, lambda_I=lam_i, design="scheduled")
