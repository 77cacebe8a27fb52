"""The extended periodic motion concept (EPMC, Krack 2015) by harmonic balance.

The nonlinear mode of a damped structure is the family of periodic motions of the autonomous
system with an artificial negative damping term (no external force)::

    M q'' + (C - xi M) q' + K q + f_nl(q) = 0,     zeta = xi / (2 omega)            (EPMC)

``xi`` (1/s) is the self-excitation factor that balances the dissipation over one period and
``zeta`` the amplitude-dependent modal damping ratio. Balancing harmonics as in
:mod:`hb.residual` (``x' = omega D q``) gives per order ``n``

    (K - n^2 w^2 M) c_n + n w (C - xi M) s_n + F^nl_{n,c} = 0
    (K - n^2 w^2 M) s_n - n w (C - xi M) c_n + F^nl_{n,s} = 0,    mean: K c_0 + F^nl_0 = 0.

Normalizations, in the suite's quadrature convention (``x = X sin`` at the drive DOF, as every
phase-resonance record): the phase by ``X_{1,c} = 0`` at the drive DOF (eliminated, as in
:class:`hb.residual.PhaseResonanceResidual`), the amplitude by ``X_{1,s} = amplitude`` at the
drive DOF. NLvib normalizes the amplitude over all harmonics and DOFs (the modal amplitude);
the drive-DOF fundamental used here makes EPMC points comparable with the phase-resonance
backbones point by point (same ``X1``). The unknowns are

    z = [x without the drive-DOF X_{1,c} ; xi ; omega]

one more than equations, so the solutions form a curve: the problem has the interface of the
baseline problem of :mod:`hb.api` (``res``, ``i_amp``, ``solve``, ``record``, ...), and point
solves and continuation run unchanged on it.

Why EPMC equals MPPR on an SDOF with viscous damping and a conservative element: MPPR cancels
the damping force in every harmonic, ``F_n = n w c X_n`` in quadrature, i.e. ``f = c x'``; then
``m x'' + k x + f_nl = 0``, the conservative orbit, and EPMC with ``xi = c / m`` gives
``(c - xi m) x' = 0``, the same equation at the same ``X1``. On an MDOF system the suite's
MPPR forces the drive DOF only, while EPMC distributes ``xi M q'`` over all DOFs: they part ways
(with mass-proportional damping ``C = alpha M`` the EPMC has ``xi = alpha`` at every amplitude,
the conservative nonlinear normal mode, which a single drive point does not reproduce).

The a-posteriori check (:mod:`hb.timecheck`) integrates the same autonomous equation, with
``C - xi M`` as the damping matrix and no force, over one period in windows: an EPMC point is
CONVERGED only when it is an orbit of its equation.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from systems.errors import InputError
from systems.oscillators import System
from systems.solution import PeriodicSolution, Status

from .basis import HBBasis, problem_basis
from .firstorder import first_order
from .newton import solve_at
from .residual import PhaseResonanceResidual
from .timecheck import TimeCheck, check as check_orbit, record_entries
from .timeflow import Flow

# xi is measured against max(|xi|, XI_FLOOR omega): below it changes are absolute (zeta 5e-4),
# so an undamped conservative system (xi = 0 on the whole branch) keeps a finite scale
XI_FLOOR = 1e-3


class EPMCResidual:
    """The EPMC balance (module docstring) of ``system`` in ``basis``.

    ``__call__(z)`` returns ``R`` (n_x,) in N and ``J = dR/dz`` (n_x, n_x + 1), the analytic
    Jacobian: the linear part, the AFT Jacobian of the elements (:mod:`hb.laws`, via
    :meth:`hb.residual.PhaseResonanceResidual.nonlinear`), ``dR/dxi = -w (D (x) M) x`` and
    ``dR/dw = (D (x) (C - xi M) - 2 w N^2 (x) M) x + dF_nl/dw``.
    """

    def __init__(self, system: System, basis: HBBasis):
        self.system, self.basis = system, basis
        # the element forces and the linear operator of the baseline balance (resonant = (1,))
        self._pr = PhaseResonanceResidual(system, basis, (1,))
        nd, d = system.n_dof, system.drive_dof
        self._LM = np.kron(basis.derivative_matrix(), system.M)
        self._L1 = np.kron(basis.derivative_matrix(), system.C)
        self._L2 = -np.kron(np.diag(basis.order_vector() ** 2), system.M)
        self._fixed = basis.cos_index(1) * nd + d
        self._free = np.setdiff1d(np.arange(basis.n_x), [self._fixed])
        self.n_free = self._free.size
        self.n_unknowns = self.n_free + 2
        self.n_equations = basis.n_x
        self.xi_index = self.n_free

    def amplitude_index(self) -> int:
        """Position of the drive-DOF ``X_{1,s}`` in ``z``."""
        full = self.basis.sin_index(1) * self.system.n_dof + self.system.drive_dof
        return int(np.searchsorted(self._free, full))

    def unpack(self, z):
        """``z`` -> ``(q (n_coef, n_dof), xi, omega)``."""
        x = np.zeros(self.basis.n_x)
        x[self._free] = z[: self.n_free]
        return x.reshape(self.basis.n_coef, self.system.n_dof), float(z[-2]), float(z[-1])

    def pack(self, q, xi: float, omega: float) -> np.ndarray:
        """``(q, xi, omega)`` -> ``z``; the drive-DOF ``X_{1,c}`` is dropped (projected out)."""
        x = np.asarray(q, dtype=float).ravel()
        return np.concatenate([x[self._free], [xi, omega]])

    def linear_operator(self, xi: float, omega: float) -> np.ndarray:
        """``L0 + w (L1 - xi LM) + w^2 L2`` (n_x, n_x)."""
        return self._pr.linear_operator(omega) - xi * omega * self._LM

    def __call__(self, z):
        z = np.asarray(z, dtype=float)
        q, xi, omega = self.unpack(z)
        x = q.ravel()
        L = self.linear_operator(xi, omega)
        Fnl, Jnl, dFw = self._pr.nonlinear(q, omega)
        R = L @ x + Fnl
        J = np.empty((self.n_equations, self.n_unknowns))
        J[:, : self.n_free] = (L + Jnl)[:, self._free]
        J[:, -2] = -omega * (self._LM @ x)
        J[:, -1] = (self._L1 - xi * self._LM + 2.0 * omega * self._L2) @ x + dFw
        return R, J

    def balance(self, q, xi: float, omega: float) -> np.ndarray:
        """``R`` at coefficients ``q`` (the sample check evaluates it with another basis)."""
        return self.linear_operator(xi, omega) @ q.ravel() + self._pr.nonlinear(q, omega)[0]


@dataclass(frozen=True)
class Autonomous(Flow):
    """The EPMC flow as the structure the time check integrates: damping ``C - xi M``, no
    force (:class:`systems.System` would refuse the indefinite damping matrix). ``structure``
    and ``xi`` are what it was made of, so that the check can reduce the structure
    (:func:`hb.timecheck.check_model`) and make the reduced model's flow (:meth:`reduced`)."""

    structure: System
    xi: float

    @classmethod
    def of(cls, system: System, xi: float) -> "Autonomous":
        return cls(system.name, np.asarray(system.M), np.asarray(system.C) - xi * np.asarray(system.M),
                   np.asarray(system.K), system.elements, system.drive_dof, system, float(xi))

    def reduced(self, model: System) -> "Autonomous":
        """The same flow on ``model`` (a reduction of ``structure``)."""
        return Autonomous.of(model, self.xi)


def check_resonant(resonant) -> None:
    if resonant is not None:
        raise InputError(f"scenario 'epmc' is autonomous (no force, no resonant set); resonant must "
                         f"be None, got {resonant!r}")


class EPMCProblem:
    """The EPMC residual with its scales, guesses and records; the interface of the baseline
    problem of :mod:`hb.api` (``res``, ``i_amp``, ``z_scale``, ``r_scale``, ``solve``,
    ``first_order_guess``, ``from_solution``, ``verify``, ``record``)."""

    def __init__(self, system: System, harmonics: int, options):
        self.system, self.scenario, self.options = system, "epmc", options
        self.basis = problem_basis(system, harmonics, options)
        odd, S = self.basis.odd_only, self.basis.n_samples
        self.res = EPMCResidual(system, self.basis)
        self.check = EPMCResidual(system, HBBasis(system.n_dof, harmonics, 2 * S, odd))
        K0 = system.small_amplitude_stiffness()
        self.k_abs, self.m_abs = float(np.abs(K0).max()), float(np.abs(system.M).max())
        self.i_amp = self.res.amplitude_index()
        self.i_xi = self.res.xi_index

    # --- scales (those of hb.api; xi against itself or XI_FLOOR omega) ------------------------
    def _amp(self, z) -> float:
        return max(abs(z[self.i_amp]), 1e-12)

    def r_scale(self, z) -> np.ndarray:
        k_ref = max(self.k_abs, z[-1] ** 2 * self.m_abs)
        return np.full(self.res.n_equations, k_ref * self._amp(z))

    def z_scale(self, z) -> np.ndarray:
        s = np.full(self.res.n_unknowns, self._amp(z))
        w = max(abs(z[-1]), 1e-12)
        s[self.i_xi] = max(abs(z[self.i_xi]), XI_FLOOR * w)
        s[-1] = w
        return s

    # --- guesses and solves -------------------------------------------------------------------
    def first_order_guess(self, X: float) -> np.ndarray:
        """The first-order phase-resonance guess (:mod:`hb.firstorder`) with the ``xi`` whose
        dissipated power equals that of its force: ``xi w^2 psi^T M psi / 2 = F w X / 2``."""
        psi, omega, F = first_order(self.system, X, self.options.mode)
        q = np.zeros((self.basis.n_coef, self.system.n_dof))
        q[self.basis.sin_index(1)] = psi
        xi = F * X / (omega * (psi @ self.system.M @ psi))
        return self.res.pack(q, xi, omega)

    def from_solution(self, sol: PeriodicSolution) -> np.ndarray:
        """Any record -> ``z``: an EPMC record's ``xi`` (``settings["xi"]``), else the ``xi`` of
        its fundamental drive-point power (as :meth:`first_order_guess`)."""
        if sol.n_dof != self.system.n_dof:
            raise InputError(f"guess has {sol.n_dof} DOFs, system {self.system.n_dof}")
        q = self.basis.from_record(sol.x_cos, sol.x_sin)
        xi = sol.settings.get("xi") if sol.scenario == "epmc" else None
        if xi is None:
            d = sol.drive_dof
            v1 = sol.omega * np.hypot(sol.x_cos[1], sol.x_sin[1])
            power = 0.5 * sol.omega * (sol.f_cos[1, d] * sol.x_sin[1, d] - sol.f_sin[1, d] * sol.x_cos[1, d])
            xi = 2.0 * power / max(v1 @ self.system.M @ v1, 1e-300)
        return self.res.pack(q, float(xi), sol.omega)

    def solve(self, z0, index: int, value: float):
        """Newton on ``[R(z); z[index] - value] = 0``."""
        return solve_at(self.res, z0, index, value, z_scale=self.z_scale, r_scale=self.r_scale,
                        options=self.options)

    # --- the a-posteriori check and records ----------------------------------------------------
    def sample_check(self, z) -> float:
        """Scaled residual of ``z`` with twice the AFT samples."""
        q, xi, omega = self.res.unpack(z)
        return float(np.max(np.abs(self.check.balance(q, xi, omega) / self.r_scale(z))))

    def verify(self, z) -> TimeCheck:
        """:mod:`hb.timecheck` on the autonomous flow with damping ``C - xi M``, no force."""
        q, xi, omega = self.res.unpack(z)
        return check_orbit(Autonomous.of(self.system, xi), self.basis, self.check.basis, q,
                           np.zeros_like(q), omega, sample_check=self.sample_check(z),
                           step_tol=self.options.step_tol)

    def record(self, z, status: Status, residual: float, iterations: int,
               verified: TimeCheck | None = None, reference: bool = False) -> PeriodicSolution:
        """The record of ``z`` (no force: ``force_amplitude = 0``); ``settings["xi"]`` (1/s)
        and ``settings["zeta_epmc_mode"] = xi / (2 omega)`` carry the modal damping. A CONVERGED
        point is verified and becomes NOT_AN_ORBIT when it fails."""
        q, xi, omega = self.res.unpack(z)
        N = self.basis.harmonics
        xc, xs = self.basis.to_record(q, N)
        o = self.options
        status, checked = record_entries(self, z, status, verified, reference)
        settings = dict(harmonics=N, n_samples=self.basis.n_samples, odd_only=self.basis.odd_only,
                        resonant=[], tol=o.tol, step_tol=o.step_tol, max_iterations=o.max_iterations,
                        mode=o.mode, iterations=int(iterations), continuation=asdict(o.continuation),
                        xi=xi, zeta_epmc_mode=xi / (2.0 * omega), normalization="drive-DOF X_1s",
                        **checked)
        zeros = np.zeros_like(xc)
        return PeriodicSolution(system=self.system.name, solver="hb", scenario="epmc", omega=omega,
                                x_cos=xc, x_sin=xs, f_cos=zeros, f_sin=zeros, drive_dof=self.system.drive_dof,
                                response_dof=self.system.response_dof, status=status, residual=residual,
                                settings=settings)
