"""The experimental-conditions problem of ``hb``: scales, guesses, level conditions and records
around :class:`hb.shaker.ECResidual` (paper Section 6; model in :mod:`hb.shaker`).

A point is fixed by one extra condition: the drive-DOF ``X_{1,s} = amplitude`` (m),
``F_{st,1,c} = force`` (the stinger-force fundamental, N) or ``hypot(V_c, V_s) = voltage`` (V;
the voltage phase is free, the time origin is fixed by ``X_{1,c} = 0``).

Guesses: the shaker is linear, so from any structural orbit ``(x, f)`` (a first-order guess, a
baseline record, a shooting record) the shaker unknowns follow exactly, per harmonic
(complex amplitudes, ``w = n omega``)::

    u = F / S,   x_a = X_d + u,   G i = (k_s1 + i w c_s1 - w^2 m_a) x_a + F,
    G_A V_1 = (R + i w L) i_1 + i w G x_a1

Scaling, in the spirit of :mod:`hb.api`: structure, armature and quadrature rows are forces,
measured against ``k_ref A``; coil rows are volts, measured against ``k_ref A R / G`` (the
voltage error whose current error ``/R`` gives that force through ``G``). Unknowns are measured
against their natural sizes at the current point: ``A`` for displacements, ``F_ref / |S|`` for
the stinger deflection, ``(|D_m| A + F_ref) / G`` for the current, ``|V|`` for the voltage.
"""
from __future__ import annotations

from dataclasses import asdict

import numpy as np

from systems.errors import InputError
from systems.shaker import ShakerParams
from systems.solution import PeriodicSolution, Status

from .basis import HBBasis
from .firstorder import first_order
from .newton import newton
from .shaker import ECResidual, impedances
from .timecheck import TimeCheck, check as check_orbit, record_entries

LEVELS = ("amplitude", "force", "voltage")


def _complex(cos, sin):
    return np.asarray(cos) - 1j * np.asarray(sin)


class ECProblem:
    """EC residual of ``system`` with ``shaker`` in ``basis``; the same interface as the baseline
    problem of :mod:`hb.api` (``res``, ``i_amp``, ``z_scale``, ``r_scale``, ``solve``,
    ``first_order_guess``, ``from_solution``, ``record``)."""

    def __init__(self, system, scenario, basis: HBBasis, shaker: ShakerParams, options):
        if not isinstance(shaker, ShakerParams):
            raise InputError(f"shaker must be a systems.ShakerParams, got {type(shaker).__name__}")
        self.system, self.scenario, self.options, self.shaker = system, scenario, options, shaker
        self.basis = basis
        self.res = ECResidual(system, basis, shaker)
        self.check = ECResidual(system, HBBasis(system.n_dof, basis.harmonics, 2 * basis.n_samples,
                                                basis.odd_only), shaker)
        K0 = system.small_amplitude_stiffness()
        self.k_abs, self.m_abs = float(np.abs(K0).max()), float(np.abs(system.M).max())
        self.i_amp = self.res.amplitude_index()
        r = self.res
        self._rows_force = np.r_[np.arange(r.n_x + r.nc), r.n_equations - 1]
        self._rows_coil = np.arange(r.n_x + r.nc, r.n_x + 2 * r.nc)

    # --- scales -------------------------------------------------------------------------------
    def _amp(self, z) -> float:
        return max(abs(z[self.i_amp]), 1e-12)

    def _k_ref(self, z) -> float:
        return max(self.k_abs, z[-1] ** 2 * self.m_abs)

    def _f_ref(self, z) -> float:
        _, u, _, _, w = self.res.unpack(z)
        f1 = self.res.stinger(u, w)[self.res.c1]
        return max(abs(f1), 1e-3 * self.k_abs * self._amp(z))

    def r_scale(self, z) -> np.ndarray:
        s = np.empty(self.res.n_equations)
        base = self._k_ref(z) * self._amp(z)
        s[self._rows_force] = base
        s[self._rows_coil] = base * self.shaker.R / self.shaker.G
        return s

    def z_scale(self, z) -> np.ndarray:
        r, sh = self.res, self.shaker
        A, w, F = self._amp(z), max(abs(z[-1]), 1e-12), self._f_ref(z)
        S, _, _, _ = impedances(sh, w)
        Dm = abs(sh.k_s1 - w**2 * sh.m_a + 1j * w * sh.c_s1)
        s = np.full(r.n_unknowns, A)
        s[r.i_u:r.i_u + r.nc] = F / abs(S)
        s[r.i_i:r.i_i + r.nc] = (Dm * A + F) / sh.G
        s[r.i_v:r.i_v + 2] = max(float(np.hypot(*z[r.i_v:r.i_v + 2])), 1e-300)
        s[-1] = w
        return s

    # --- guesses ------------------------------------------------------------------------------
    def _from_structure(self, q, f, omega) -> np.ndarray:
        """``z`` from displacement coefficients ``q`` (n_coef, n_dof) and the drive-point force
        coefficients ``f`` (n_coef,) at ``omega`` (rad/s) by the exact linear shaker relations (module docstring)."""
        sh, b, r = self.shaker, self.basis, self.res
        d = self.system.drive_dof
        orders = np.concatenate([[0.0] if b.dc else [], b.orders.astype(float)])
        off = int(b.dc)

        def cplx(a):
            c = np.empty(orders.size, dtype=complex)
            if b.dc:
                c[0] = a[0]
            c[off:] = _complex(a[off::2], a[off + 1::2])
            return c

        def real(c):
            a = np.empty(b.n_coef)
            if b.dc:
                a[0] = c[0].real
            a[off::2], a[off + 1::2] = c[off:].real, -c[off:].imag
            return a

        w = orders * omega
        X, F = cplx(q[:, d]), cplx(f)
        S, _, _, _ = impedances(sh, w)
        U = F / S
        Xa = X + U
        Icur = ((sh.k_s1 + 1j * w * sh.c_s1 - w**2 * sh.m_a) * Xa + F) / sh.G
        k1 = off   # position of the fundamental in the per-order arrays
        V1 = ((sh.R + 1j * omega * sh.L) * Icur[k1] + 1j * omega * sh.G * Xa[k1]) / sh.G_A
        return r.pack(q, real(U), real(Icur), [V1.real, -V1.imag], omega)

    def first_order_guess(self, X: float) -> np.ndarray:
        psi, omega, F = first_order(self.system, X, self.options.mode)
        q = np.zeros((self.basis.n_coef, self.system.n_dof))
        q[self.basis.sin_index(1)] = psi
        fc = np.zeros(self.basis.n_coef)
        fc[self.basis.cos_index(1)] = F
        return self._from_structure(q, fc, omega)

    def from_solution(self, sol: PeriodicSolution) -> np.ndarray:
        """Structural orbit and drive-point force of any record -> ``z``; the force's higher
        harmonics (EC records) carry over, a baseline record gives a fundamental-only force."""
        if sol.n_dof != self.system.n_dof:
            raise InputError(f"guess has {sol.n_dof} DOFs, system {self.system.n_dof}")
        b, d = self.basis, self.system.drive_dof
        q = b.from_record(sol.x_cos, sol.x_sin)
        f = b.from_record(sol.f_cos[:, [d]], sol.f_sin[:, [d]])[:, 0]
        q[b.cos_index(1), d] = 0.0
        return self._from_structure(q, f, sol.omega)

    # --- solves -------------------------------------------------------------------------------
    def level_row(self, kind: str, z):
        """Value and gradient (n_unknowns,) of the level quantity ``kind`` at ``z``."""
        r = self.res
        row = np.zeros(r.n_unknowns)
        if kind == "amplitude":
            row[self.i_amp] = 1.0
            return z[self.i_amp], row
        if kind == "force":
            sh = self.shaker
            j = r.i_u + r.c1
            row[j] = sh.k_s2
            row[r.i_u + r.s1] = z[-1] * sh.c_s2 * r.D[r.c1, r.s1]
            row[-1] = sh.c_s2 * r.D[r.c1, r.s1] * z[r.i_u + r.s1]
            return row[:-1] @ z[:-1], row
        if kind == "voltage":
            vc, vs = z[r.i_v], z[r.i_v + 1]
            V = float(np.hypot(vc, vs))
            row[r.i_v], row[r.i_v + 1] = (vc / V, vs / V) if V > 0 else (1.0, 0.0)
            return V, row
        raise InputError(f"level must be one of {', '.join(LEVELS)}, got {kind!r}")

    def solve(self, z0, index, value: float):
        """Newton on ``[R(z); level(z) - value] = 0``; ``index`` is a level name or the position
        of an unknown held at ``value`` (the interface of the baseline problem)."""
        def fun(z):
            R, J = self.res(z)
            if isinstance(index, str):
                lv, row = self.level_row(index, z)
            else:
                lv, row = z[index], np.eye(self.res.n_unknowns)[index]
            return np.append(R, lv - value), np.vstack([J, row])

        z0 = np.array(z0, dtype=float)
        if not isinstance(index, str):
            z0[index] = value
        elif index == "amplitude":
            z0[self.i_amp] = value
        o = self.options
        s = self.z_scale(z0)
        rs = np.append(self.r_scale(z0), abs(value))
        return newton(fun, z0, z_scale=s, r_scale=rs, tol=o.tol, step_tol=o.step_tol,
                      max_iter=o.max_iterations)

    # --- the a-posteriori check and records ----------------------------------------------------
    def sample_check(self, z) -> float:
        """Scaled residual of ``z`` with twice the AFT samples."""
        return float(np.max(np.abs(self.check(z)[0] / self.r_scale(z))))

    def verify(self, z) -> TimeCheck:
        """The check of :mod:`hb.timecheck`: the structure driven by the stinger force."""
        q, f, omega = self._structure(z)
        return check_orbit(self.system, self.basis, self.check.basis, q, f, omega,
                           sample_check=self.sample_check(z), step_tol=self.options.step_tol)

    def _structure(self, z):
        """``(q, f, omega)``: displacement and external force coefficients (n_coef, n_dof)."""
        q, u, _, _, omega = self.res.unpack(z)
        f = np.zeros_like(q)
        f[:, self.system.drive_dof] = self.res.stinger(u, omega)
        return q, f, omega

    def record(self, z, status: Status, residual: float, iterations: int,
               verified: TimeCheck | None = None, reference: bool = False) -> PeriodicSolution:
        """The record of ``z``; a CONVERGED point is verified (``verified``: its check, if done)
        and becomes NOT_AN_ORBIT when it fails."""
        r, b = self.res, self.basis
        _, u, cur, v, _ = r.unpack(z)
        q, f, omega = self._structure(z)
        N = b.harmonics
        d = self.system.drive_dof
        xc, xs = b.to_record(q, N)
        fc, fs = b.to_record(f, N)
        vq = np.zeros(b.n_coef)
        vq[r.c1], vq[r.s1] = v
        signals = {}
        for name, a in (("voltage", vq), ("armature", q[:, d] + u), ("current", cur)):
            c, s = b.to_record(a[:, None], N)
            signals[name] = (c[:, 0], s[:, 0])
        o = self.options
        status, checked = record_entries(self, z, status, verified, reference)
        settings = dict(harmonics=N, n_samples=b.n_samples, odd_only=b.odd_only, resonant=[1],
                        tol=o.tol, step_tol=o.step_tol, max_iterations=o.max_iterations, mode=o.mode,
                        iterations=int(iterations), continuation=asdict(o.continuation),
                        formulation="explicit stinger deflection and current harmonics",
                        shaker=asdict(self.shaker), **checked)
        return PeriodicSolution(system=self.system.name, solver="hb", scenario=self.scenario, omega=omega,
                                x_cos=xc, x_sin=xs, f_cos=fc, f_sin=fs, drive_dof=d,
                                response_dof=self.system.response_dof, status=status, residual=residual,
                                settings=settings, signals=signals)
