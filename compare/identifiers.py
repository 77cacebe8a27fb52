"""Damping-ratio identifiers from a phase-resonant record (paper Section 3).

Coefficients follow :mod:`systems.fourier`: ``x(t) = sum_n c_n cos(n w t) + s_n sin(n w t)``
per DOF. The complex fundamental deflection shape is ``psi_1 = c_1 - i s_1`` (so that
``x_1 = Re(psi_1 e^{i w t})``) and, for a symmetric mass matrix,
``psi_1^H M psi_1 = c_1^T M c_1 + s_1^T M s_1``. The fundamental active power (Eq. 7 truncated
to n = 1) is ``P_1 = (w/2) sum_dofs (F_1c X_1s - F_1s X_1c)``.

- EPMC (Scheel et al.; Eqs. 8-9): ``zeta = P_1 / (w^3 psi_1^H M psi_1)``. Without a model the
  mass is the experimental mass ``M ~ (Phi^T)^+ Phi^+`` of Eq. 10; for an SDOF the identifier
  reduces to Eq. 30, ``(F_1c X_1s - X_1c F_1s) / (2 m w^2 (X_1c^2 + X_1s^2))``.
- Modal power (Eq. 25): modal filter ``q = Phi^+ x`` (Eq. 13), modal force ``f_q = Phi^T f``
  (Eq. 15), modal velocity ``V = d q_k / dt``, ``zeta = (F_q1c V_1c + F_q1s V_1s) /
  (2 w (V_1c^2 + V_1s^2))``.
- Linearized FRF (Eqs. 28-29): ``zeta = |phi_ik phi_ok| / (2 |H|)`` with the accelerance
  magnitude ``|H| = |A_o,1| / |F_i,1|`` at the fundamental; ``i`` is the drive DOF, ``o`` the
  output DOF (the drive point by default). The paper writes ``phi_ik phi_ok`` (``phi_dp,k^2``
  for the drive point); its magnitude is used because ``|H|`` is a magnitude.
- Multi-harmonic diagnostic (beyond the paper): the untruncated active power of Eq. 7,
  ``P = sum_n (n w/2) sum_dofs (F_nc X_ns - F_ns X_nc)``, over the EPMC norm of every harmonic,
  ``zeta = P / (w^3 sum_n n^2 psi_n^H M psi_n)`` (the self-excitation ``xi M x'`` of Eq. 5 acts
  on all harmonics alike), or over the fundamental norm of Eq. 8 (``normalization="fundamental"``),
  which shows how much dissipation the higher harmonics carry relative to the fundamental.

Meaning of the arguments shared by every identifier:

- ``mass`` : the structure's mass matrix, kg, shape (n_dof, n_dof) (a scalar is accepted for an
  SDOF record).
- ``phi`` : mass-normalized mode shapes, shape (n_dof, n_modes), column r is mode r
  (``phi^T M phi = I``), units kg^-1/2.
- ``mode`` : column of ``phi`` tracked (0-based).

Each identifier takes a :class:`systems.PeriodicSolution` (returns a float) or a
:class:`systems.Branch` (returns an ndarray of shape (n,)).
"""
from __future__ import annotations

import numpy as np

from systems.errors import InputError, check_int, check_matrix, check_positive
from systems.oscillators import System
from systems.solution import Branch, PeriodicSolution


def _records(sol) -> tuple[PeriodicSolution, ...]:
    if isinstance(sol, PeriodicSolution):
        return (sol,)
    if isinstance(sol, Branch):
        return sol.solutions
    raise InputError(f"sol must be a PeriodicSolution or a Branch, got {type(sol).__name__}")


def _n_dof(sol) -> int | None:
    recs = _records(sol)
    return recs[0].n_dof if recs else None


def _per_record(sol, fn):
    values = np.array([fn(s) for s in _records(sol)], dtype=float)
    return float(values[0]) if isinstance(sol, PeriodicSolution) else values


def _omega(s: PeriodicSolution) -> float:
    return check_positive("sol.omega", s.omega)


def _as_float_array(name: str, value) -> np.ndarray:
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be an array of real numbers, got {value!r}") from None


def _check_phi(phi, n_dof: int | None) -> np.ndarray:
    p = _as_float_array("phi", phi)
    if p.ndim == 1:
        p = p[:, None]
    if p.ndim != 2 or p.shape[1] < 1 or (n_dof is not None and p.shape[0] != n_dof):
        want = "(n_dof, n_modes)" if n_dof is None else f"({n_dof}, n_modes)"
        raise InputError(f"phi must have shape {want} with n_modes >= 1, got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise InputError("phi must be finite, got non-finite entries")
    return p


def experimental_mass(phi) -> np.ndarray:
    """Eq. 10: ``M ~ (Phi^T)^+ Phi^+`` from mass-normalized shapes ``phi`` (n_dof, n_modes), kg.

    Exact (equal to ``M``) when ``phi`` holds every mode; rank ``n_modes`` otherwise.
    """
    p = _check_phi(phi, None)
    pinv = np.linalg.pinv(p)
    return pinv.T @ pinv


def _mass(sol, mass, phi) -> np.ndarray:
    n = _n_dof(sol)
    if mass is not None and phi is not None:
        raise InputError("give mass or phi (for the experimental mass of Eq. 10), not both")
    if mass is None and phi is None:
        raise InputError("mass is required when phi is not given (EPMC needs a mass matrix)")
    if phi is not None:
        return experimental_mass(_check_phi(phi, n))
    m = _as_float_array("mass", mass)
    if m.ndim == 0:
        if n not in (None, 1):
            raise InputError(f"a scalar mass only fits an SDOF record, got n_dof = {n}")
        m = m.reshape(1, 1)
    m = check_matrix("mass", m, n)
    if not np.allclose(m, m.T, rtol=1e-12, atol=0.0):
        raise InputError("mass must be symmetric")
    lam = float(np.linalg.eigvalsh(m).min())
    if lam <= 0.0:
        raise InputError(f"mass must be positive definite, smallest eigenvalue {lam!r}")
    return m


def _norm(psi_c: np.ndarray, psi_s: np.ndarray, M: np.ndarray) -> float:
    """``psi^H M psi`` for ``psi = c - i s`` and symmetric ``M``."""
    return float(psi_c @ M @ psi_c + psi_s @ M @ psi_s)


def _check_amplitude(value: float, what: str) -> float:
    if not value > 0.0:
        raise InputError(f"sol must have a nonzero fundamental {what}, got {value!r}")
    return value


def active_power(sol, *, harmonics: int | None = 1):
    """Active power of the record (Eq. 7), W: ``sum_n (n w/2) sum_dofs (F_nc X_ns - F_ns X_nc)``
    over ``n = 1..harmonics`` (1: the fundamental ``P_1``; ``None``: every stored harmonic)."""

    def one(s: PeriodicSolution) -> float:
        w = _omega(s)
        top = s.harmonics if harmonics is None else check_int("harmonics", harmonics, 1, s.harmonics)
        n = np.arange(1, top + 1)[:, None]
        cross = s.f_cos[1:top + 1] * s.x_sin[1:top + 1] - s.f_sin[1:top + 1] * s.x_cos[1:top + 1]
        return float(0.5 * w * np.sum(n * cross))

    return _per_record(sol, one)


def zeta_epmc(sol, *, mass=None, phi=None):
    """EPMC damping ratio, Eqs. 8-9 (Eq. 30 for an SDOF): ``P_1 / (w^3 psi_1^H M psi_1)``.

    ``mass`` (kg, (n_dof, n_dof)) or ``phi`` (mass-normalized, (n_dof, n_modes); the experimental
    mass of Eq. 10 is used), exactly one of them.
    """
    M = _mass(sol, mass, phi)

    def one(s: PeriodicSolution) -> float:
        w = _omega(s)
        d = _check_amplitude(_norm(s.x_cos[1], s.x_sin[1], M), "amplitude (psi_1^H M psi_1)")
        return active_power(s) / (w ** 3 * d)

    return _per_record(sol, one)


def zeta_multiharmonic(sol, *, mass=None, phi=None, normalization: str = "all"):
    """Untruncated active-power damping ratio (diagnostic beyond the paper).

    ``normalization="all"``: ``P / (w^3 sum_n n^2 psi_n^H M psi_n)``, the EPMC self-excitation
    ratio of the whole multi-harmonic motion; for a linear viscous damper ``C = c`` on an SDOF it
    is ``c / (2 m w)`` whatever the harmonic content. ``"fundamental"``: ``P / (w^3 psi_1^H M
    psi_1)``, Eq. 8 with the untruncated power. ``mass``/``phi`` as in :func:`zeta_epmc`.
    """
    if normalization not in ("all", "fundamental"):
        raise InputError(f"normalization must be 'all' or 'fundamental', got {normalization!r}")
    M = _mass(sol, mass, phi)

    def one(s: PeriodicSolution) -> float:
        w = _omega(s)
        top = s.harmonics if normalization == "all" else 1
        d = sum(n * n * _norm(s.x_cos[n], s.x_sin[n], M) for n in range(1, top + 1))
        _check_amplitude(d, "amplitude (sum_n n^2 psi_n^H M psi_n)")
        return active_power(s, harmonics=None) / (w ** 3 * d)

    return _per_record(sol, one)


def _check_mode(phi: np.ndarray, mode) -> int:
    return check_int("mode", mode, 0, phi.shape[1] - 1)


def zeta_modal(sol, *, phi, mode=0):
    """Modal-power damping ratio, Eq. 25, with the modal filter of Eqs. 13 and 15.

    phi : mass-normalized shapes (n_dof, n_modes); mode : the tracked column.
    """
    p = _check_phi(phi, _n_dof(sol))
    k = _check_mode(p, mode)
    filt = np.linalg.pinv(p)[k]
    shape = p[:, k]

    def one(s: PeriodicSolution) -> float:
        w = _omega(s)
        q_c, q_s = filt @ s.x_cos[1], filt @ s.x_sin[1]
        fq_c, fq_s = shape @ s.f_cos[1], shape @ s.f_sin[1]
        v_c, v_s = w * q_s, -w * q_c  # velocity of q_c cos + q_s sin
        d = _check_amplitude(v_c * v_c + v_s * v_s, "modal velocity (V_1c^2 + V_1s^2)")
        return (fq_c * v_c + fq_s * v_s) / (2.0 * w * d)

    return _per_record(sol, one)


def zeta_frf(sol, *, phi, mode=0, output_dof=None):
    """Linearized-FRF damping ratio, Eqs. 28-29: ``|phi_ik phi_ok| |F_i,1| / (2 w^2 |X_o,1|)``.

    The input ``i`` is the record's drive DOF; ``output_dof=None`` uses the drive point, else the
    acceleration at ``output_dof`` (the ``phi_i phi_o`` variant after Eq. 29).
    """
    n = _n_dof(sol)
    p = _check_phi(phi, n)
    k = _check_mode(p, mode)
    if output_dof is not None:
        output_dof = check_int("output_dof", output_dof, 0, p.shape[0] - 1)

    def one(s: PeriodicSolution) -> float:
        w = _omega(s)
        i = s.drive_dof
        o = i if output_dof is None else output_dof
        accel = w * w * np.hypot(s.x_cos[1, o], s.x_sin[1, o])
        _check_amplitude(accel, f"acceleration at DOF {o}")
        force = np.hypot(s.f_cos[1, i], s.f_sin[1, i])
        h = accel / force if force > 0.0 else np.inf
        return abs(p[i, k] * p[o, k]) / (2.0 * h)

    return _per_record(sol, one)


def identify(sol, system: System, *, mode=0) -> dict:
    """The three identifiers of the paper with the model's data: EPMC with ``system.M``, modal
    power and FRF with ``system.linear_modes().phi``; the FRF uses the record's response DOF as
    output (the drive point when they coincide).

    Returns ``{"epmc", "modal", "frf"}``: floats for a PeriodicSolution, arrays (n,) for a Branch.
    """
    if not isinstance(system, System):
        raise InputError(f"system must be a systems.System, got {type(system).__name__}")
    n = _n_dof(sol)
    if n is not None and n != system.n_dof:
        raise InputError(f"sol has {n} DOFs but system {system.name!r} has {system.n_dof}")
    phi = system.linear_modes().phi
    outputs = {s.response_dof for s in _records(sol)}
    if len(outputs) > 1:
        raise InputError(f"every record of a branch must share one response_dof, got {sorted(outputs)}")
    out = outputs.pop() if outputs else None
    return {
        "epmc": zeta_epmc(sol, mass=system.M),
        "modal": zeta_modal(sol, phi=phi, mode=mode),
        "frf": zeta_frf(sol, phi=phi, mode=mode, output_dof=out),
    }
