"""The structure with a voltage-driven electrodynamic shaker attached through a stinger at its
drive DOF (paper Section 6; equations and state in ``shooting.plant._shaker_kernels``,
parameters ``systems.ShakerParams``): the plant of the EC shooting solver
(``shooting.orbit.ec``) and of the PLL with the shaker in the loop (``shooting.pll.ec_loop``).

Step control. The shaker's electrical pole ``R/L`` (1.3e4 rad/s for ``sandia_50lbf``) and its
stinger mode (~4e3 rad/s) are 3-4 decades faster than the structure (1 rad/s), and decay within
a fraction of a period: in the periodic orbit they only follow the slow motion quasi-statically.
An explicit adaptive integrator would sit at its stability boundary, rejecting steps as it
probes it. Instead, fixed steps (events still split steps exactly) are sized from the
linearized coupled system: the largest ``h`` with ``|R(h lambda_k / omega)| <= 1`` for every
eigenvalue ``lambda_k`` (``R`` the tableau's stability function), times ``STABILITY_SAFETY``.
The slow solution is then integrated with ``(omega h)^8`` local error, far below the adaptive
tolerance, and the fast transients are damped as in the exact flow; the cost is set by the
fastest eigenvalue: ``~2 pi |lambda_max| / (omega r_stab STABILITY_SAFETY)`` steps a period
(~1.5e4 for Duffing with sandia_50lbf, 12 stages each).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from systems.errors import InputError
from systems.shaker import ShakerParams

from ..engine.tableaux import TABLEAUX
from . import _layout as L
from .model import StructureModel

STABILITY_SAFETY = 0.8       # fraction of the stability-limited step (0.9 and 0.25 agree to 1e-14)


def _stability_radius(tableau, lam) -> float:
    """Largest ``h`` with ``|R(h lam_k)| <= 1`` for all ``lam`` (a scan, then bisection);
    ``R(z) = 1 + z b^T (I - z A)^-1 1`` over the main stages."""
    tab = TABLEAUX[tableau]
    s = tab.b.shape[0]
    A, b = np.asarray(tab.a)[:s, :s], np.asarray(tab.b)
    one = np.ones(s)

    def stable(h):
        for z in h * lam:
            if abs(1.0 + z * b @ np.linalg.solve(np.eye(s) - z * A, one)) > 1.0 + 1e-12:
                return False
        return True

    rho = float(np.max(np.abs(lam)))
    hs = np.geomspace(1e-3, 20.0, 200) / rho
    ok = [stable(h) for h in hs]
    k = int(np.argmin(ok)) if not all(ok) else len(hs)
    if k == 0:
        raise InputError("no stable explicit step for this shaker (eigenvalue on the imaginary axis)")
    lo, hi = hs[k - 1], hs[min(k, len(hs) - 1)]
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo



@dataclass(frozen=True, kw_only=True)
class ShakerModel:
    """A structure (``StructureModel``) with the shaker attached at its drive DOF."""

    structure: StructureModel
    shaker: ShakerParams
    system_name: str
    # the stability radius in time (s) per tableau, computed once (fixed_step)
    _radius: dict = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def from_system(cls, system, shaker: ShakerParams) -> "ShakerModel":
        if not isinstance(shaker, ShakerParams):
            raise InputError(f"shaker must be a systems.ShakerParams, got {type(shaker).__name__}")
        st = StructureModel.from_system(system)
        return cls(structure=st, shaker=shaker, system_name=system.name)

    @property
    def n_dof(self) -> int:
        return self.structure.n_dof

    @property
    def n_y(self) -> int:
        """``2 n + n_j + 3`` (module docstring of ``shooting.plant._shaker_kernels``)."""
        return self.structure.n_y + 3

    @property
    def drive_dof(self) -> int:
        return self.structure.drive_dof

    def params(self, omega: float, v, harmonics):
        fp, ip = self.structure.params(omega, (), (), harmonics=None, sensitivities=False)
        sh = self.shaker
        # the structure's fp (no forces), then the SH_* block of shooting.plant._layout
        fp = np.concatenate([fp, [getattr(sh, k) for k in L.SHAKER_FIELDS],
                             [float(v[0]), float(v[1])]])
        ip = np.concatenate([ip, [-1 if harmonics is None else int(harmonics)]]).astype(np.int64)
        return np.ascontiguousarray(fp), np.ascontiguousarray(ip)

    def linear_eigenvalues(self) -> np.ndarray:
        """Eigenvalues (1/s) of the coupled system linearized at rest, every element at its
        ``small_amplitude_stiffness`` (sliders stuck, a contact open), sliders and ``L = 0``
        current omitted. (A closed contact's ``k_p`` was added before: the step counts of the
        presets do not change without it, 7519 / 11576 / 56161 a period with modal_shop_100lbf /
        sandia_50lbf / bk4809; the shaker's poles set the step.)"""
        st, sh = self.structure, self.shaker
        n, d = st.n_dof, st.drive_dof
        K = np.array(st.K, dtype=float)
        for e in range(st.n_el):
            b = np.zeros(n)
            b[st.edof[e]] = 1.0
            if st.edof2[e] >= 0:
                b[st.edof2[e]] = -1.0
            K += st.ek0[e] * np.outer(b, b)
        Mi = np.linalg.inv(st.M)
        m = 2 * n + (3 if sh.L > 0 else 2)
        A = np.zeros((m, m))
        # rows: x' = v; v' = Mi(-Kx - Cv + u_d f); s' = sv; sv' = a_a - v_d'; i' = ...
        A[:n, n:2 * n] = np.eye(n)
        A[n:2 * n, :n] = -Mi @ K
        A[n:2 * n, n:2 * n] = -Mi @ st.C
        js, jv = 2 * n, 2 * n + 1
        A[n:2 * n, js] += Mi[:, d] * sh.k_s2
        A[n:2 * n, jv] += Mi[:, d] * sh.c_s2
        A[js, jv] = 1.0
        # armature acceleration a_a = (G i - k_s2 s - c_s2 sv - c_s1 (sv + v_d) - k_s1 (s + x_d)) / m_a
        arm = np.zeros(m)
        arm[js] = -(sh.k_s2 + sh.k_s1) / sh.m_a
        arm[jv] = -(sh.c_s2 + sh.c_s1) / sh.m_a
        arm[d] -= sh.k_s1 / sh.m_a
        arm[n + d] -= sh.c_s1 / sh.m_a
        if sh.L > 0:
            ji = 2 * n + 2
            arm[ji] = sh.G / sh.m_a
            A[ji, ji] = -sh.R / sh.L
            A[ji, jv] = A[ji, n + d] = -sh.G / sh.L
        else:   # i = (G_A e - G (sv + v_d)) / R: back-EMF damping G^2/R on the armature
            arm[jv] -= sh.G**2 / (sh.R * sh.m_a)
            arm[n + d] -= sh.G**2 / (sh.R * sh.m_a)
        A[jv] = arm - A[n + d]
        return np.linalg.eigvals(A)

    def fixed_step(self, omega: float, tableau: str) -> float:
        """Step in ``tau`` (module docstring): an integer number of steps per period. The
        stability radius of the eigenvalues in time is computed once per tableau (a scan and
        bisection, 44 ms: a quarter of an EC point's march when it was redone per period map);
        in ``tau = omega t`` it is ``omega`` times that."""
        r = self._radius.get(tableau)
        if r is None:
            r = self._radius[tableau] = _stability_radius(tableau, self.linear_eigenvalues())
        h = STABILITY_SAFETY * omega * r
        return 2.0 * np.pi / np.ceil(2.0 * np.pi / h)

    def consistent_state(self, y0):
        y = np.array(y0, dtype=float)
        if y.shape != (self.n_y,) or not np.all(np.isfinite(y)):
            raise InputError(f"initial state must be finite with shape ({self.n_y},), got {y.shape}")
        ys, modes = self.structure.consistent_state(y[: self.structure.n_y])
        y[: self.structure.n_y] = ys
        if self.shaker.L == 0.0:
            y[-1] = 0.0
        return y, modes

    def free_mask(self, modes0, modes_end) -> np.ndarray:
        """Bool (n_y,): the structure's (``StructureModel.free_mask``), then the stinger
        deflection, its rate and the current (not an unknown when ``L = 0``)."""
        return np.concatenate([self.structure.free_mask(modes0, modes_end),
                               [True, True, self.shaker.L > 0]])

    def free_to_full(self, modes0, modes_end) -> np.ndarray:
        """``E`` (n_y, n_free): the structure's map (``StructureModel.free_to_full``), then the
        stinger deflection, its rate and (``L > 0``) the current."""
        Es = self.structure.free_to_full(modes0, modes_end)
        k = 3 if self.shaker.L > 0 else 2
        E = np.zeros((self.n_y, Es.shape[1] + k))
        E[: Es.shape[0], : Es.shape[1]] = Es
        E[Es.shape[0]:Es.shape[0] + k, Es.shape[1]:] = np.eye(k)
        return E
