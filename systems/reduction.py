"""Craig-Bampton reduction of a structure onto its interface DOFs plus a few fixed-interface
modes: the modal truncation with static correction that lets an explicit time integrator run a
finite-element model (issue 14; a beam's highest mode sets an explicit step ~1e4 times shorter
than its first mode's period needs).

Partition the DOFs into the interface ``R`` (every element's DOFs, the drive and the response:
``System.interface_dofs``) and the rest ``E``. With the static constraint modes
``Psi = -K_EE^-1 K_ER`` (the exact static response of ``E`` to interface motion: the residual
flexibility correction) and the ``n_m`` lowest fixed-interface modes ``Phi`` of
``(K_EE, M_EE)`` (mass-normalized), ``x = T u``,

    T = [[I, 0], [Psi, Phi]]   (rows R, E),      u = [x_R, eta],

and ``M_r = T^T M T`` (likewise ``C``, ``K``). The interface DOFs stay physical, so every element
acts on the same coordinates as before; nothing else is approximated, and the error is the
dynamic amplification of the dropped fixed-interface modes, of order ``(Omega / omega_j)^2`` for
a harmonic at ``Omega`` and the first dropped mode ``omega_j``. The number of modes kept is
given, or every mode below a cutoff frequency (the caller's band: e.g. a few times the highest
harmonic it resolves).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .errors import InputError, check_int, check_positive
from .generators import accurate_modes
from .memo import by_content
from .oscillators import System


@dataclass(frozen=True)
class Reduction:
    """A Craig-Bampton model of ``full`` (module docstring).

    system : the reduced :class:`System` (its first ``n_interface`` DOFs are the interface DOFs
    of ``full`` in ascending order, then the modal coordinates).  T : (n_full, n_reduced),
    ``x = T u``.  interface : the interface DOFs of ``full``.  omega_kept : rad/s, the kept
    fixed-interface modes.  omega_dropped : rad/s, the first mode left out (inf: none).
    """

    full: System
    system: System
    T: np.ndarray
    interface: np.ndarray
    omega_kept: np.ndarray
    omega_dropped: float

    @property
    def modes(self) -> int:
        return int(self.omega_kept.size)

    def expand(self, coeffs: np.ndarray) -> np.ndarray:
        """Reduced coordinates ``(..., n_reduced)`` -> physical DOFs ``(..., n_full)``."""
        return np.asarray(coeffs, dtype=float) @ self.T.T

    def project(self, coeffs: np.ndarray) -> np.ndarray:
        """Physical DOFs ``(..., n_full)`` -> reduced coordinates, the M-orthogonal projection
        onto the span of ``T`` (exact for motions in that span)."""
        M = self.full.M
        A = self.T.T @ M @ self.T
        return np.linalg.solve(A, self.T.T @ M @ np.asarray(coeffs, dtype=float).T).T

    def settings(self) -> dict:
        """What a record says of the reduction."""
        return dict(method="craig_bampton", interface=self.interface.tolist(), modes=self.modes,
                    omega_kept=self.omega_kept.tolist(),
                    omega_first_dropped=None if not np.isfinite(self.omega_dropped) else self.omega_dropped)


def craig_bampton(system: System, *, modes: int | None = None, cutoff: float | None = None) -> Reduction:
    """The reduction of ``system`` keeping ``modes`` fixed-interface modes, or every one below
    ``cutoff`` rad/s (exactly one of them). ``K_EE`` must be positive definite (the structure,
    held at its interface DOFs, must not move freely)."""
    if (modes is None) == (cutoff is None):
        raise InputError(f"give exactly one of modes or cutoff, got modes={modes!r}, cutoff={cutoff!r}")
    R = system.interface_dofs
    E = np.setdiff1d(np.arange(system.n_dof), R)
    if modes is not None:
        modes = check_int("modes", modes, 0, E.size)
    else:
        cutoff = check_positive("cutoff", cutoff)
    M, C, K = (np.asarray(a, dtype=float) for a in (system.M, system.C, system.K))
    omega = _fixed_interface(M, K, R)[0]
    keep = modes if modes is not None else int(np.searchsorted(omega, cutoff, side="right"))
    T, Mr, Cr, Kr = _reduced(M, C, K, R, keep)
    local = {int(d): i for i, d in enumerate(R)}
    els = tuple(replace(e, dof=local[e.dof], dof2=None if e.dof2 is None else local[e.dof2])
                for e in system.elements)
    reduced = System(name=system.name, M=Mr, C=Cr, K=Kr, elements=els,
                     drive_dof=local[system.drive_dof], response_dof=local[system.response_dof],
                     parameters=dict(system.parameters), amplitude_range=system.amplitude_range)
    dropped = float(omega[keep]) if keep < omega.size else float("inf")
    return Reduction(full=system, system=reduced, T=T, interface=R, omega_kept=omega[:keep].copy(),
                     omega_dropped=dropped)


@by_content
def _fixed_interface(M: np.ndarray, K: np.ndarray, R: np.ndarray):
    """``(omega, Psi, Phi)``: the fixed-interface modes (rad/s, ascending; mass-normalized
    shapes) and the static constraint modes of the interface ``R`` (module docstring); memoized
    by content, as a point's time check and monodromy and a backbone's points ask again."""
    E = np.setdiff1d(np.arange(M.shape[0]), R)
    if not E.size:
        return np.zeros(0), np.zeros((0, R.size)), np.zeros((0, 0))
    try:
        Psi = -np.linalg.solve(K[np.ix_(E, E)], K[np.ix_(E, R)])
    except np.linalg.LinAlgError:
        raise InputError("the structure held at its interface DOFs must be restrained "
                         "(K_EE singular): no Craig-Bampton reduction") from None
    omega, Phi = accurate_modes(M[np.ix_(E, E)], K[np.ix_(E, E)])
    return omega, Psi, Phi


@by_content
def _reduced(M: np.ndarray, C: np.ndarray, K: np.ndarray, R: np.ndarray, keep: int):
    """``(T, M_r, C_r, K_r)`` of the reduction keeping ``keep`` fixed-interface modes (memoized by
    content)."""
    _, Psi, Phi = _fixed_interface(M, K, R)
    E = np.setdiff1d(np.arange(M.shape[0]), R)
    nR = R.size
    T = np.zeros((M.shape[0], nR + keep))
    T[R, np.arange(nR)] = 1.0
    T[np.ix_(E, np.arange(nR))] = Psi
    T[np.ix_(E, np.arange(nR, nR + keep))] = Phi[:, :keep]

    def congruent(a):
        b = T.T @ a @ T
        b = 0.5 * (b + b.T)
        b[np.abs(b) < 1e-300] = 0.0     # no denormal round-off (System bounds magnitudes)
        return b

    return T, congruent(M), congruent(C), congruent(K)
