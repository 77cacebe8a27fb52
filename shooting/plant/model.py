"""A ``systems.System`` as the float / int parameter arrays of the kernels in
``shooting.plant._structure`` (see its docstring for the equations and the state layout).

The dynamic state is ``y = [x (n), v (n), w (n_j)]``: displacements (m), velocities (m/s) and
one slider position (m) per slider of a slider bank (a Jenkins element has one, an Iwan joint
one per slider). Each element is described by its properties (``systems.elements``): its
registry key picks the kernels' code (``shooting.plant._elements.CODES``; a kind the kernels do not
implement is refused here, before any kernel runs), its ``parameters`` are what the kernels
read, ``smooth == "switching"`` gives it switching units (the contact one, a slider bank one
per slider). ``consistent_state`` projects a state onto the admissible set ``|k_i (x - w_i)|
<= F_i`` and returns the units' modes; ``free_mask`` marks the components that are unknowns of
the periodicity problem; ``state_from_harmonics`` turns a Fourier record into ``y(0)``, each
slider at the position the orbit's own history leaves it (the play operator ``w_j =
clip(w_{j-1}, x_j - F_i/k_i, x_j + F_i/k_i)`` marched through the period from ``w = 0`` and then
to ``tau = 0`` again).
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from systems.errors import InputError, check_int, check_positive
from systems.fourier import to_samples
from systems.elements import check_known
from systems.oscillators import System
from systems.solution import PeriodicSolution

from . import _layout as L
from ._elements import CODES, SLIDER_BANKS

# Samples per period per harmonic of the record when the slider history is marched: 32 puts the
# highest harmonic's extremum within (pi/32)^2/2 = 0.5 % of its amplitude, well inside Newton's
# reach (w(0) is corrected by it, or slaved to x(0) when slipping)
SLIDER_SAMPLES = 32
# A slider within this fraction of the slip force, moving outward, is taken as slipping: a
# Newton iterate approaching an orbit that slips at tau = 0 from the stuck side would otherwise
# converge onto the kink of the period map (stuck for an instant, w an ill-posed unknown).
SLIP_SNAP = 1e-8


def _int(values) -> np.ndarray:
    return np.array(values, dtype=np.int64)


@dataclass(frozen=True, kw_only=True)
class StructureModel:
    """Kernel view of a system (``shooting.plant._layout``). Per element, int arrays (n_el,):
    etype (code), edof, edof2 (second DOF or -1 when grounded: the element acts on ``x[edof] -
    x[edof2]``), eslot (first slider or -1), emode (first switching unit or -1), epoff (offset
    of its parameters in ``epar``), ecount (its count), eunits (switching units); epar : float,
    every element's ``parameters`` one after the other; esmooth : each element's ``smooth``;
    ek0 : each element's ``small_amplitude_stiffness`` (N/m)."""

    name: str
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    etype: np.ndarray
    edof: np.ndarray
    edof2: np.ndarray
    eslot: np.ndarray
    emode: np.ndarray
    epoff: np.ndarray
    ecount: np.ndarray
    eunits: np.ndarray
    epar: np.ndarray
    esmooth: tuple
    ek0: np.ndarray
    drive_dof: int
    response_dof: int

    def __post_init__(self):
        # the constant part of the kernel's float parameters, built once
        object.__setattr__(self, "_structure", np.concatenate(
            [np.linalg.inv(self.M).ravel(), self.C.ravel(), self.K.ravel(), self.epar]))
        banks = [e for e in range(self.n_el) if self.eslot[e] >= 0]
        # per slider: its element, switching unit, stiffness k_i and slip force F_i (N)
        el = [e for e in banks for _ in range(self.ecount[e])]
        unit = [self.emode[e] + i for e in banks for i in range(self.ecount[e])]
        k = [self.epar[self.epoff[e] + i] for e in banks for i in range(self.ecount[e])]
        f = [self.epar[self.epoff[e] + self.ecount[e] + i] for e in banks for i in range(self.ecount[e])]
        object.__setattr__(self, "slider_element", _int(el))
        object.__setattr__(self, "slider_dof", self.edof[_int(el)])
        object.__setattr__(self, "slider_unit", _int(unit))
        object.__setattr__(self, "slider_k", np.array(k, dtype=float))
        object.__setattr__(self, "slider_f", np.array(f, dtype=float))
        object.__setattr__(self, "_n_y", 2 * self.M.shape[0] + len(el))
        # the arrays of the kernel of consistent_state (the forces do not enter)
        object.__setattr__(self, "_static", self.params(1.0, (), (), harmonics=None, sensitivities=False))
        # prepared period maps (shooting.orbit.period.PeriodMap) by their settings, reused by Newton
        object.__setattr__(self, "period_maps", {})

    @classmethod
    def from_system(cls, system: System) -> "StructureModel":
        """The kernels' view of ``system``; ``InputError`` for an element kind the kernels do not
        implement (``systems.elements.check_known``)."""
        rows = []
        nj = nm = npar = 0
        for e in system.elements:
            check_known(e, CODES, "shooting")
            code = CODES[e.kind]
            p = np.asarray(e.parameters, dtype=float)
            bank = code in SLIDER_BANKS
            count = p.size // 2 if bank else p.size
            units = count if bank else (1 if e.smooth == "switching" else 0)
            rows.append((code, e.dof, -1 if e.dof2 is None else e.dof2, nj if bank else -1,
                         nm if units else -1, npar, count, units, p, e.smooth,
                         float(e.small_amplitude_stiffness)))
            nj += count if bank else 0
            nm += units
            npar += p.size
        col = list(zip(*rows)) if rows else [()] * 11
        return cls(name=system.name, M=np.array(system.M), C=np.array(system.C),
                   K=np.array(system.K), etype=_int(col[0]), edof=_int(col[1]), edof2=_int(col[2]),
                   eslot=_int(col[3]), emode=_int(col[4]), epoff=_int(col[5]), ecount=_int(col[6]),
                   eunits=_int(col[7]),
                   epar=np.concatenate(col[8]) if rows else np.zeros(0), esmooth=tuple(col[9]),
                   ek0=np.array(col[10], dtype=float),
                   drive_dof=system.drive_dof, response_dof=system.response_dof)

    @property
    def n_dof(self) -> int:
        return self.M.shape[0]

    @property
    def n_el(self) -> int:
        return self.etype.shape[0]

    @property
    def n_sliders(self) -> int:
        """Slider states ``n_j`` (every slider of every slider bank)."""
        return self.slider_element.shape[0]

    @property
    def n_modes(self) -> int:
        """Switching units ``n_m``: the modes array is ``2 n_m`` long (modes, event counts)."""
        return int(self.eunits.sum())

    @property
    def switching(self) -> bool:
        """An element with ``smooth == "switching"``: events to locate."""
        return "switching" in self.esmooth

    @property
    def smooth(self) -> bool:
        """No switching element: the vector field is smooth everywhere (C1 at least)."""
        return not self.switching

    def element_parameters(self, e: int) -> np.ndarray:
        """Element ``e``'s parameter vector (its ``parameters``)."""
        end = self.epoff[e + 1] if e + 1 < self.n_el else self.epar.size
        return self.epar[self.epoff[e]:end]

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
        ip[L.IP_NDOF], ip[L.IP_NEL], ip[L.IP_NJEN] = n, ne, self.n_sliders
        ip[L.IP_DRIVE], ip[L.IP_NFORCE], ip[L.IP_NHARM] = self.drive_dof, hk.size, N
        ip[L.IP_NPAR] = self.n_par(hk.size) if sensitivities else 0
        ip[L.IP_NMODE], ip[L.IP_NEPAR] = self.n_modes, self.epar.size
        for b, arr in ((L.B_TYPE, self.etype), (L.B_DOF, self.edof), (L.B_SLOT, self.eslot),
                       (L.B_DOF2, self.edof2), (L.B_MODE, self.emode), (L.B_PAR, self.epoff),
                       (L.B_COUNT, self.ecount), (L.B_UNITS, self.eunits)):
            ip[L.IP_HDR + b * ne:L.IP_HDR + (b + 1) * ne] = arr
        ip[hk0:] = hk
        fp = np.concatenate([[omega], self._structure, fc, fs])
        return fp, ip

    @property
    def n_epar(self) -> int:
        """Length of the element parameters block of ``fp`` (``shooting.plant._layout``)."""
        return self.epar.size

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
        w0 = np.zeros(self.n_sliders)
        if self.n_sliders:
            x = to_samples(x_cos, x_sin, SLIDER_SAMPLES * x_cos.shape[0])
            rel = {}
            for s, e in enumerate(self.slider_element.tolist()):
                if e not in rel:
                    rel[e] = self.relative(x, e)
                w0[s] = _play_start(rel[e], self.slider_f[s] / self.slider_k[s])
        return np.concatenate([x0, v0, w0])

    def consistent_state(self, y0):
        """Project ``y0`` (n_y,) onto ``|k_i (x - w_i)| <= F_i`` and return ``(y, modes)``
        (``modes``: (2 n_m,), the unit modes then zeroed event counters;
        ``shooting.plant._elements.consistent``).

        Contact closed iff ``x >= x_g``; a slider slips iff its spring force is at the slip
        limit (within ``SLIP_SNAP``) and the mass moves away from the slider."""
        y = np.array(y0, dtype=float)
        if y.shape != (self.n_y,) or not np.isfinite(y).all():
            raise InputError(f"initial state must be finite with shape ({self.n_y},), got {y.shape}")
        modes = np.zeros(2 * self.n_modes, dtype=np.int64)
        if self.n_modes:
            from . import _structure

            bad = _structure.consistent(y, *self._static, modes, SLIP_SNAP)
            if bad >= 0:
                raise InputError(f"shooting's kernels do not implement element {bad}'s code "
                                 f"{int(self.etype[bad])}")
        return y, modes

    def relative(self, x, e: int):
        """Element ``e``'s displacement from displacements ``x`` (..., n): ``x[..., edof]``,
        minus ``x[..., edof2]`` for an element between two DOFs."""
        d2 = self.edof2[e]
        return x[..., self.edof[e]] - (x[..., d2] if d2 >= 0 else 0.0)

    def _slaved(self, unit: int, modes0, modes_end) -> bool:
        """Slider unit ``unit`` slips at ``tau = 0`` and at ``2 pi`` in the same direction."""
        return modes0[unit] != 0 and modes_end[unit] == modes0[unit]

    def free_mask(self, modes0, modes_end) -> np.ndarray:
        """Bool (n_y,): components of ``y(0)`` that are unknowns of the periodicity problem,
        and of ``y(2 pi) - y(0)`` that are its equations.

        A slider's ``w`` and its periodicity equation leave the problem only where that
        equation holds by itself. Slipping the same way at ``tau = 0`` and at ``2 pi``, the
        slider is at ``w = x -+ F_i/k_i`` at both ends: ``w(2pi) - w(0) = x(2pi) - x(0)``
        repeats x's equation (keeping it would make the Jacobian singular), and ``w(0)`` follows
        ``x(0)``. Stuck for the whole period (no event: ``modes_end[n_m + unit] == 0``),
        ``w(2pi) = w(0)`` for any ``w``, a neutral direction (Floquet multiplier 1) held at its
        value. Any other slider keeps both, also one that slips at ``tau = 0`` and ends the
        period stuck or slipping the other way: its slip at the start says nothing of where it
        ends, and without its equation Newton converged on the others to a state whose slider
        does not return (issue 11: slip at 0, stuck at 2 pi, ``w(2pi) - w(0) = 1.6e-3 m``);
        with it, Newton moves ``w(0)`` off the slip limit to where the orbit has it stuck.
        """
        mask = np.ones(self.n_y, dtype=bool)
        nm = self.n_modes
        for s, m in enumerate(self.slider_unit.tolist()):
            if self._slaved(m, modes0, modes_end) or (modes0[m] == 0 and modes_end[nm + m] == 0):
                mask[2 * self.n_dof + s] = False
        return mask

    def free_to_full(self, modes0, modes_end) -> np.ndarray:
        """``E`` (n_y, n_free) with ``dy(0) = E dz``: a ``w`` slipping at both ends follows its
        ``x`` (``free_mask``)."""
        mask = self.free_mask(modes0, modes_end)
        E = np.eye(self.n_y)[:, mask]
        for s, m in enumerate(self.slider_unit.tolist()):
            if self._slaved(m, modes0, modes_end):
                e = self.slider_element[s]
                E[2 * self.n_dof + s] = E[self.edof[e]] - (E[self.edof2[e]] if self.edof2[e] >= 0 else 0.0)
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
