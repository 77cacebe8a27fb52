"""First-order (single-harmonic) approximations used as starting guesses (paper Section 5).

With ``x = X sin(theta)`` and ``f = F cos(theta)`` (Eqs. 36-37), an element's force has the
fundamental coefficients ``F_s = (1/pi) int f sin``, ``F_c = (1/pi) int f cos`` (Eqs. A.1-A.2,
B.1-B.2):

- cubic: ``F_s = -3/4 k_nl X^3``, ``F_c = 0`` (Eq. 40, hence Eq. 42);
- contact, ``X >= x_g``: ``F_s = k_p X/pi (pi/2 - th1 + sin(2 th1)/2) - 2 k_p x_g cos(th1)/pi``,
  ``th1 = asin(x_g/X)`` (Eqs. A.9, A.12 without the linear ``k X``), else 0;
- Jenkins, ``k_T X >= F_s``: Eqs. B.8-B.11 with ``mu k_N y0 = -F_s``, else ``F_s = k_T X``.

For an MDOF system the orbit is taken along the linear mode ``phi`` of the tracked mode, scaled
to ``X`` at the drive DOF, ``psi = X phi / phi_d``, and the sine and cosine balances are
projected on ``psi`` (Galerkin), which for an SDOF is exactly Eqs. 40-41, 45-46, 51-52::

    omega^2 = (psi^T K psi + sum_e psi_e F_s,e) / (psi^T M psi),
    F       = (omega psi^T C psi + sum_e psi_e F_c,e) / X.

A negative first amplitude ``psi_e`` is a half-period shift: ``F(-A) = -F(A)`` for both
coefficients.
"""
from __future__ import annotations

import numpy as np

from systems.elements import ContactSpring, CubicSpring, JenkinsElement
from systems.oscillators import System


def _positive(e, A: float):
    if isinstance(e, CubicSpring):
        return -0.75 * e.k_nl * A**3, 0.0
    if isinstance(e, ContactSpring):
        if A <= e.x_g:
            return 0.0, 0.0
        th1 = np.arcsin(e.x_g / A)
        fs = e.k_p * A / np.pi * (0.5 * np.pi - th1 + 0.5 * np.sin(2 * th1)) \
            - 2.0 * e.k_p * e.x_g * np.cos(th1) / np.pi
        return fs, 0.0
    if isinstance(e, JenkinsElement):
        kT, Fs = e.k_T, e.slip_force
        if kT * A <= Fs:
            return kT * A, 0.0
        w1 = A - Fs / kT                                   # Eq. B.9
        th1 = np.arcsin(-w1 / A + Fs / (A * kT))           # Eq. B.8
        s1, c1 = np.sin(th1), np.cos(th1)
        fc = (kT * A * s1**2 + 2 * (kT * w1 - Fs) * s1 - kT * A + 2 * kT * w1 + 2 * Fs) / np.pi  # B.10
        fs = (kT * A * (th1 + 0.5 * np.pi) - 2 * kT * w1 * c1 + 2 * Fs * c1
              - 0.5 * kT * A * np.sin(2 * th1)) / np.pi                                      # B.11
        return fs, fc
    raise TypeError(f"no first-order law for {e!r}")


def describing(element, A: float):
    """Fundamental ``(F_s, F_c)`` in N of ``element``'s force for ``x = A sin(theta)`` (A in m)."""
    fs, fc = _positive(element, abs(A))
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
    fs_sum = fc_sum = 0.0
    for e in system.elements:
        r = psi[e.dof] - (0.0 if e.dof2 is None else psi[e.dof2])   # the element's displacement
        fs, fc = describing(e, r)
        fs_sum += r * fs
        fc_sum += r * fc
    w2 = (kk + fs_sum) / (psi @ system.M @ psi)
    omega = float(np.sqrt(max(w2, 1e-4 * modes.omega[mode] ** 2)))
    F = (omega * cc + fc_sum) / X
    return psi, omega, float(F)
