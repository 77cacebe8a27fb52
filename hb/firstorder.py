"""First-order (single-harmonic) approximations used as starting guesses (paper Section 5).

With ``x = X sin(theta)`` and ``f = F cos(theta)`` (Eqs. 36-37), an element's force has the
fundamental coefficients ``F_s = (1/pi) int f sin``, ``F_c = (1/pi) int f cos`` (Eqs. A.1-A.2,
B.1-B.2), given by the ``describing`` function of its law in :mod:`hb.laws` (cubic Eq. 40, contact
Eqs. A.9-A.12, Jenkins Eqs. B.8-B.11, Iwan the sum of its sliders' Jenkins functions, the rate-
dependent laws at ``r' = A omega cos``: the quadratic damper ``F_c = 8 c_q (A omega)^2 / (3 pi)``).

For an MDOF system the orbit is taken along the linear mode ``phi`` of the tracked mode, scaled
to ``X`` at the drive DOF, ``psi = X phi / phi_d``, and the sine and cosine balances are
projected on ``psi`` (Galerkin), which for an SDOF is exactly Eqs. 40-41, 45-46, 51-52::

    omega^2 = (psi^T K psi + sum_e psi_e F_s,e) / (psi^T M psi),
    F       = (omega psi^T C psi + sum_e psi_e F_c,e) / X.

A rate-dependent law's ``F_s`` does not depend on omega for the kit's laws (a function of the
velocity alone is even in ``sin``: ``F_s = 0``), so omega follows from the ``F_s`` evaluated at the
linear frequency and ``F_c`` is then evaluated at that omega.

A negative first amplitude ``psi_e`` is a half-period shift: ``F(-A) = -F(A)`` for both
coefficients.
"""
from __future__ import annotations

import numpy as np

from systems.oscillators import System

from .laws import law_of


def describing(element, A: float, omega: float):
    """Fundamental ``(F_s, F_c)`` in N of ``element``'s force for ``r = A sin(theta)`` (A in m)
    at ``omega`` (rad/s; used by rate-dependent laws only)."""
    fs, fc = law_of(element).describing(element.parameters, abs(A), omega)
    sign = 1.0 if A >= 0 else -1.0
    return sign * fs, sign * fc


def first_order(system: System, X: float, mode: int = 0):
    """``(psi, omega, F)``: shape (n_dof,) in m, rad/s, N (see the module docstring). A
    non-positive ``omega^2`` (a softening system beyond its first-order range) gives a small
    positive omega, a guess Newton can still start from."""
    modes = system.linear_modes()
    phi = modes.phi[:, mode]
    d = system.drive_dof
    psi = X * phi / phi[d]
    kk = psi @ system.K @ psi
    cc = psi @ system.C @ psi
    r = [psi[e.dof] - (0.0 if e.dof2 is None else psi[e.dof2]) for e in system.elements]

    def projected(omega):   # sum_e psi_e (F_s,e, F_c,e)
        parts = [describing(e, re, omega) for e, re in zip(system.elements, r)]
        return sum(re * p[0] for re, p in zip(r, parts)), sum(re * p[1] for re, p in zip(r, parts))

    fs_sum, fc_sum = projected(modes.omega[mode])
    w2 = (kk + fs_sum) / (psi @ system.M @ psi)
    omega = float(np.sqrt(max(w2, 1e-4 * modes.omega[mode] ** 2)))
    if any(e.rate_dependent for e in system.elements):
        fc_sum = projected(omega)[1]
    F = (omega * cc + fc_sum) / X
    return psi, omega, float(F)
