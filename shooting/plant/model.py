"""A ``systems.System`` as the float / int parameter arrays of the kernels in
``shooting.plant._structure`` (see its docstring for the equations and the state layout).

The dynamic state is ``y = [x (n), v (n), w (n_j)]``: displacements (m), velocities (m/s) and
one slider position (m) per Jenkins element. ``consistent_state`` projects a state onto the
admissible set ``|k_T (x - w)| <= F_s`` and returns its modes; ``free_mask`` marks the
components that are unknowns of the periodicity problem; ``state_from_harmonics`` turns a
Fourier record into ``y(0)``, each slider at the position the orbit's own history leaves it
(the play operator ``w_j = clip(w_{j-1}, x_j - F_s/k_T, x_j + F_s/k_T)`` marched through the
period from ``w = 0`` and then to ``tau = 0`` again).
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from systems.errors import InputError, check_int, check_positive
from systems.fourier import to_samples
from systems.elements import ContactSpring, CubicSpring, JenkinsElement
from systems.oscillators import System
from systems.solution import PeriodicSolution

from . import _layout as L

# Samples per period per harmonic of the record when the slider history is marched: 32 puts the
# highest harmonic's extremum within (pi/32)^2/2 = 0.5 % of its amplitude, well inside Newton's
# reach (w(0) is corrected by it, or slaved to x(0) when slipping)
SLIDER_SAMPLES = 32
# A slider within this fraction of the slip force, moving outward, is taken as slipping: a
# Newton iterate approaching an orbit that slips at tau = 0 from the stuck side would otherwise
# converge onto the kink of the period map (stuck for an instant, w an ill-posed unknown).
SLIP_SNAP = 1e-8


@dataclass(frozen=True, kw_only=True)
class StructureModel:
    """Kernel view of a system. etype, edof, eslot, edof2 : int arrays (n_el,) (type code, DOF,
    slider slot or -1, second DOF or -1 when grounded: the element acts on ``x[edof] -
    x[edof2]``).  epar : float (n_el, 2) (cubic ``[k_nl, 0]``, contact ``[k_p, x_g]``, Jenkins
    ``[k_T, F_s]``)."""

    name: str
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    etype: np.ndarray
    edof: np.ndarray
    eslot: np.ndarray
    epar: np.ndarray
    drive_dof: int
    response_dof: int
    edof2: np.ndarray | None = None

    def __post_init__(self):
        if self.edof2 is None:
            object.__setattr__(self, "edof2", np.full(self.etype.shape, -1, dtype=np.int64))
        # the constant part of the kernel's float parameters, built once
        object.__setattr__(self, "_structure", np.concatenate(
            [np.linalg.inv(self.M).ravel(), self.C.ravel(), self.K.ravel(), self.epar.ravel()]))
        object.__setattr__(self, "_n_jenkins", int(np.sum(self.etype == L.JENKINS)))
        object.__setattr__(self, "_n_y", 2 * self.M.shape[0] + self._n_jenkins)
        # the elements that switch (contact, Jenkins), as Python scalars for consistent_state
        object.__setattr__(self, "_switching", tuple(
            (e, int(self.etype[e]), int(self.edof[e]), int(self.edof2[e]), int(self.eslot[e]),
             float(self.epar[e, 0]), float(self.epar[e, 1]))
            for e in range(self.etype.shape[0]) if self.etype[e] != L.CUBIC))
        # prepared period maps (shooting.orbit.period.PeriodMap) by their settings, reused by Newton
        object.__setattr__(self, "period_maps", {})

    @classmethod
    def from_system(cls, system: System) -> "StructureModel":
        et, dof, dof2, slot, par = [], [], [], [], []
        nj = 0
        for e in system.elements:
            dof.append(e.dof)
            dof2.append(-1 if e.dof2 is None else e.dof2)
            if isinstance(e, CubicSpring):
                et.append(L.CUBIC)
                par.append((e.k_nl, 0.0))
                slot.append(-1)
            elif isinstance(e, ContactSpring):
                et.append(L.CONTACT)
                par.append((e.k_p, e.x_g))
                slot.append(-1)
            elif isinstance(e, JenkinsElement):
                et.append(L.JENKINS)
                par.append((e.k_T, e.slip_force))
                slot.append(nj)
                nj += 1
            else:  # System validates its elements; a new type must be taught to the kernels
                raise InputError(f"shooting does not implement element {type(e).__name__}")
        return cls(name=system.name, M=np.array(system.M), C=np.array(system.C),
                   K=np.array(system.K), etype=np.array(et, dtype=np.int64),
                   edof=np.array(dof, dtype=np.int64), eslot=np.array(slot, dtype=np.int64),
                   epar=np.array(par, dtype=float).reshape(-1, 2),
                   drive_dof=system.drive_dof, response_dof=system.response_dof,
                   edof2=np.array(dof2, dtype=np.int64))

    @property
    def n_dof(self) -> int:
        return self.M.shape[0]

    @property
    def n_el(self) -> int:
        return self.etype.shape[0]

    @property
    def n_jenkins(self) -> int:
        return self._n_jenkins

    @property
    def smooth(self) -> bool:
        """No switching element (contact, Jenkins): the vector field is smooth everywhere."""
        return not self._switching

    @property
    def n_y(self) -> int:
        """Dynamic states ``2 n + n_j``."""
        return self._n_y

    def n_base(self, harmonics: int) -> int:
        """Dynamic states plus the ``(2N + 1) n`` Fourier quadratures."""
        return self.n_y + (2 * harmonics + 1) * self.n_dof

    def n_par(self, n_forces: int) -> int:
        """Sensitivity columns: ``y(0)``, omega and each forced harmonic's amplitude."""
        return self.n_y + 1 + n_forces

    def params(self, omega: float, force_harmonics, f_cos, f_sin=None, *, harmonics: int,
               sensitivities: bool):
        """Kernel arrays ``(fp, ip)``.

        omega : rad/s (> 0).  force_harmonics : harmonic indices h_k >= 1 of the drive force
        ``sum_k f_cos[k] cos(h_k tau) + f_sin[k] sin(h_k tau)`` (N).  harmonics : N of the
        Fourier quadratures (>= 0; ``None``: none).  sensitivities : add the variational equations.
        """
        omega = check_positive("omega", omega)
        hk = np.array([check_int("force harmonic", h, 1) for h in force_harmonics], dtype=np.int64)
        fc = np.asarray(f_cos, dtype=float).reshape(-1)
        fs = np.zeros_like(fc) if f_sin is None else np.asarray(f_sin, dtype=float).reshape(-1)
        if fc.shape != hk.shape or fs.shape != hk.shape:
            raise InputError(f"f_cos and f_sin must have one entry per forced harmonic "
                             f"({hk.size}), got {fc.size} and {fs.size}")
        if not (np.all(np.isfinite(fc)) and np.all(np.isfinite(fs))):
            raise InputError("force amplitudes must be finite")
        N = -1 if harmonics is None else check_int("harmonics", harmonics, 0)
        n, ne = self.n_dof, self.n_el
        hk0 = L.ip_harmonics(ne)
        ip = np.zeros(L.ip_end(ne, hk.size), dtype=np.int64)
        ip[L.IP_NDOF], ip[L.IP_NEL], ip[L.IP_NJEN] = n, ne, self.n_jenkins
        ip[L.IP_DRIVE], ip[L.IP_NFORCE], ip[L.IP_NHARM] = self.drive_dof, hk.size, N
        ip[L.IP_NPAR] = self.n_par(hk.size) if sensitivities else 0
        ip[L.IP_HDR:L.IP_HDR + ne] = self.etype
        ip[L.IP_HDR + ne:L.IP_HDR + 2 * ne] = self.edof
        ip[L.IP_HDR + 2 * ne:L.IP_HDR + 3 * ne] = self.eslot
        ip[L.IP_HDR + 3 * ne:hk0] = self.edof2
        ip[hk0:] = hk
        fp = np.concatenate([[omega], self._structure, fc, fs])
        return fp, ip

    def state_from_harmonics(self, omega: float, x_cos, x_sin) -> np.ndarray:
        """``y(0)`` (n_y,) of the orbit ``x(tau) = sum_h x_cos[h] cos h tau + x_sin[h] sin h tau``
        (coefficients (N+1, n) in m, ``systems.fourier`` convention; omega rad/s): ``x(0)``,
        ``v(0) = omega dx/dtau(0)`` and each slider's ``w(0)`` in the periodic stick/slip state
        the orbit imposes (module docstring; ``w = 0`` if it never slips, the stuck orbit about
        the rest position). A slider left at ``w(0) = 0`` instead would start an orbit that
        slips at ``tau = 0`` as stuck, a start whose first period leaves the orbit."""
        x_cos = np.asarray(x_cos, dtype=float)
        x_sin = np.asarray(x_sin, dtype=float)
        h = np.arange(x_cos.shape[0])[:, None]
        x0 = x_cos.sum(axis=0)
        v0 = omega * (h * x_sin).sum(axis=0)
        w0 = np.zeros(self.n_jenkins)
        if self.n_jenkins:
            x = to_samples(x_cos, x_sin, SLIDER_SAMPLES * x_cos.shape[0])
            for e in np.flatnonzero(self.etype == L.JENKINS):
                k_T, f_s = self.epar[e]
                w0[self.eslot[e]] = _play_start(self.relative(x, e), f_s / k_T)
        return np.concatenate([x0, v0, w0])

    def consistent_state(self, y0):
        """Project ``y0`` (n_y,) onto ``|k_T (x - w)| <= F_s`` and return ``(y, modes)``
        (``modes``: (2 n_el,), the element modes then zeroed event counters).

        Contact closed iff ``x >= x_g``; a Jenkins element slips iff its spring force is at the
        slip limit (within ``SLIP_SNAP``) and the mass moves away from the slider."""
        y = np.array(y0, dtype=float)
        if y.shape != (self.n_y,) or not np.isfinite(y).all():
            raise InputError(f"initial state must be finite with shape ({self.n_y},), got {y.shape}")
        modes = np.zeros(2 * self.n_el, dtype=np.int64)
        n = self.M.shape[0]
        for e, etype, dof, dof2, slot, p0, p1 in self._switching:
            x = float(y[dof] - (y[dof2] if dof2 >= 0 else 0.0))
            v = float(y[n + dof] - (y[n + dof2] if dof2 >= 0 else 0.0))
            if etype == L.CONTACT:
                modes[e] = 1 if x >= p1 else 0
            else:  # Jenkins
                iw = 2 * n + slot
                f = p0 * (x - y[iw])
                if abs(f) >= p1 or (abs(f) >= p1 * (1.0 - SLIP_SNAP) and v * f > 0.0):
                    y[iw] = x - np.sign(f) * p1 / p0
                    if v * f > 0.0:
                        modes[e] = 1 if f > 0 else -1
        return y, modes

    def relative(self, x, e: int):
        """Element ``e``'s displacement from displacements ``x`` (..., n): ``x[..., edof]``,
        minus ``x[..., edof2]`` for an element between two DOFs."""
        d2 = self.edof2[e]
        return x[..., self.edof[e]] - (x[..., d2] if d2 >= 0 else 0.0)

    def _slaved(self, e: int, modes0, modes_end) -> bool:
        """Jenkins element ``e`` slips at ``tau = 0`` and at ``2 pi`` in the same direction."""
        return modes0[e] != 0 and modes_end[e] == modes0[e]

    def free_mask(self, modes0, modes_end) -> np.ndarray:
        """Bool (n_y,): components of ``y(0)`` that are unknowns of the periodicity problem,
        and of ``y(2 pi) - y(0)`` that are its equations.

        A slider's ``w`` and its periodicity equation leave the problem only where that
        equation holds by itself. Slipping the same way at ``tau = 0`` and at ``2 pi``, the
        slider is at ``w = x -+ F_s/k_T`` at both ends: ``w(2pi) - w(0) = x(2pi) - x(0)``
        repeats x's equation (keeping it would make the Jacobian singular), and ``w(0)`` follows
        ``x(0)``. Stuck for the whole period (no event: ``modes_end[n_el + e] == 0``),
        ``w(2pi) = w(0)`` for any ``w``, a neutral direction (Floquet multiplier 1) held at its
        value. Any other slider keeps both, also one that slips at ``tau = 0`` and ends the
        period stuck or slipping the other way: its slip at the start says nothing of where it
        ends, and without its equation Newton converged on the others to a state whose slider
        does not return (issue 11: slip at 0, stuck at 2 pi, ``w(2pi) - w(0) = 1.6e-3 m``);
        with it, Newton moves ``w(0)`` off the slip limit to where the orbit has it stuck.
        """
        mask = np.ones(self.n_y, dtype=bool)
        ne = self.n_el
        for e in range(ne):
            if self.etype[e] == L.JENKINS and (self._slaved(e, modes0, modes_end)
                                               or (modes0[e] == 0 and modes_end[ne + e] == 0)):
                mask[2 * self.n_dof + self.eslot[e]] = False
        return mask

    def free_to_full(self, modes0, modes_end) -> np.ndarray:
        """``E`` (n_y, n_free) with ``dy(0) = E dz``: a ``w`` slipping at both ends follows its
        ``x`` (``free_mask``)."""
        mask = self.free_mask(modes0, modes_end)
        E = np.eye(self.n_y)[:, mask]
        for e in range(self.n_el):
            if self.etype[e] == L.JENKINS and self._slaved(e, modes0, modes_end):
                E[2 * self.n_dof + self.eslot[e]] = E[self.edof[e]] - (E[self.edof2[e]] if self.edof2[e] >= 0 else 0.0)
        return E


def check_guess(sol, model: StructureModel) -> None:
    """A guess is a finite PeriodicSolution of the model's DOFs (``InputError`` otherwise)."""
    if not isinstance(sol, PeriodicSolution):
        raise InputError(f"guess must be a PeriodicSolution, got {type(sol).__name__}")
    if sol.n_dof != model.n_dof:
        raise InputError(f"guess has {sol.n_dof} DOFs, the system has {model.n_dof}")
    if not (sol.omega > 0.0 and np.isfinite(sol.omega)):
        raise InputError(f"guess omega must be positive and finite (rad/s), got {sol.omega!r}")


_MODELS: dict = {}


def model_of(system: System) -> StructureModel:
    """The :class:`StructureModel` of ``system``, built once per ``System`` object (a System is
    immutable: frozen, read-only arrays), so its prepared period maps serve every solve on it."""
    key = id(system)
    hit = _MODELS.get(key)
    if hit is not None and hit[0]() is system:
        return hit[1]
    model = StructureModel.from_system(system)
    _MODELS[key] = (weakref.ref(system, lambda _, key=key: _MODELS.pop(key, None)), model)
    return model


def _play_start(x, delta: float) -> float:
    """Slider position at sample 0 of the periodic play operator of half-width ``delta`` (m)
    under the period's samples ``x`` (S,): one pass from ``w = 0`` passes both extrema, so it
    ends in the periodic state if the slider slipped at all, then one more step to sample 0."""
    lo, hi = (x - delta).tolist(), (x + delta).tolist()
    w = 0.0
    for j in (*range(len(lo)), 0):
        w = min(max(w, lo[j]), hi[j])
    return w
