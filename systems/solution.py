"""Results every solver returns: :class:`PeriodicSolution` and :class:`Branch`.

Coefficients follow :mod:`systems.fourier` (``cos[0]`` is the mean). ``x_*`` are displacements
(m) of every DOF, ``f_*`` the external force (N) applied to every DOF (in the EC scenario: the
stinger force); both have shape ``(N + 1, n_dof)``. ``signals`` holds further periodic signals
of the solution by name (e.g. ``"voltage"``, ``"armature"``, ``"current"``) as ``(cos, sin)``
pairs of shape ``(N + 1,)``.

Every solution carries its :class:`Status`, its residual norm and the settings that produced
it; a branch also says why it stopped.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from enum import Enum
from pathlib import Path
from typing import Iterator, Mapping

import numpy as np

from .errors import InputError, check_int


class Status(str, Enum):
    """Outcome of a solve, a continuation or a PLL level; the value is the user-facing message."""

    CONVERGED = "converged"
    MAX_ITERATIONS = "Newton iteration limit reached without convergence"
    SINGULAR = "singular Jacobian"
    NOT_FINITE = "the iteration produced non-finite values"
    STEP_TOO_SMALL = "continuation step fell below the minimum step size"
    TARGET_REACHED = "target reached"
    MAX_POINTS = "maximum number of points reached"
    BOUNDARY = "left the allowed parameter range"
    NOT_SETTLED = "did not settle within the time budget"
    OUT_OF_BAND = "frequency left the allowed band"
    JUMPED = "settled on a different branch (jump)"
    NOT_AN_ORBIT = "the harmonic balance does not match a time integration of its orbit (an artifact of the truncation)"
    NOT_PERIODIC = "the state is not periodic: y(T) - y(0) exceeds the tolerance in some component"
    TOLERANCE_NOT_MET = "the error estimate did not fall below the requested tolerance"

    @property
    def ok(self) -> bool:
        return self in (Status.CONVERGED, Status.TARGET_REACHED, Status.MAX_POINTS, Status.JUMPED)


def _coeffs(name: str, a, shape=None) -> np.ndarray:
    a = np.array(a, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] < 2:
        raise InputError(f"{name} must have shape (N + 1, n_dof) with N >= 1, got {a.shape}")
    if shape is not None and a.shape != shape:
        raise InputError(f"{name} must have shape {shape}, got {a.shape}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, kw_only=True)
class PeriodicSolution:
    """One periodic orbit, as a force appropriation test would measure it.

    omega : rad/s, fundamental frequency.  x_cos, x_sin, f_cos, f_sin : shape (N + 1, n_dof).
    status, residual : outcome and final residual norm of the solver.  settings : the solver's
    options (JSON-serializable).  stable, floquet : stability flag and Floquet multipliers when
    the solver computed them (open loop: the plant at this frequency and force).  error_estimate :
    the solver's own estimate of its relative error, ``{"omega": ..., "zeta": ...}``
    (:mod:`systems.accuracy`), or None when it was not computed (the settings say why).
    pll_stable, pll_floquet : whether a phase-locked loop holding this orbit's level is stable
    about it, and the closed loop's multipliers (``shooting.pll.stability``; its mode and gains
    in ``settings["pll_stability"]``), when computed.
    """

    system: str
    solver: str
    scenario: str
    omega: float
    x_cos: np.ndarray
    x_sin: np.ndarray
    f_cos: np.ndarray
    f_sin: np.ndarray
    drive_dof: int = 0
    response_dof: int = 0
    status: Status = Status.CONVERGED
    residual: float = float("nan")
    settings: Mapping = field(default_factory=dict)
    signals: Mapping[str, tuple] = field(default_factory=dict)
    stable: bool | None = None
    floquet: np.ndarray | None = None
    error_estimate: Mapping | None = None
    pll_stable: bool | None = None
    pll_floquet: np.ndarray | None = None

    def __post_init__(self):
        xc = _coeffs("x_cos", self.x_cos)
        for name in ("x_cos", "x_sin", "f_cos", "f_sin"):
            object.__setattr__(self, name, _coeffs(name, getattr(self, name), xc.shape))
        object.__setattr__(self, "omega", float(self.omega))
        object.__setattr__(self, "residual", float(self.residual))
        object.__setattr__(self, "status", Status(self.status))
        n = xc.shape[0]
        sig = {}
        for key, (c, s) in dict(self.signals).items():
            c = np.array(c, dtype=float)
            s = np.array(s, dtype=float)
            if c.shape != s.shape or c.shape[0] != n:
                raise InputError(f"signal {key!r} must have {n} harmonics (0..N) in cos and sin")
            sig[key] = (c, s)
        object.__setattr__(self, "signals", sig)
        for name in ("floquet", "pll_floquet"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=complex))
        for name in ("stable", "pll_stable"):  # a numpy bool would not survive the JSON of save()
            if getattr(self, name) is not None:
                object.__setattr__(self, name, bool(getattr(self, name)))
        if self.error_estimate is not None:
            est = dict(self.error_estimate)
            if set(est) != {"omega", "zeta"}:
                raise InputError(f"error_estimate must have the keys omega and zeta, got {sorted(est)}")
            object.__setattr__(self, "error_estimate", {k: float(est[k]) for k in ("omega", "zeta")})
        for name in ("drive_dof", "response_dof"):
            object.__setattr__(self, name, check_int(name, getattr(self, name), 0, self.n_dof - 1))

    @property
    def harmonics(self) -> int:
        """N, the highest harmonic index stored."""
        return self.x_cos.shape[0] - 1

    @property
    def n_dof(self) -> int:
        return self.x_cos.shape[1]

    @property
    def converged(self) -> bool:
        return self.status is Status.CONVERGED

    @property
    def reason(self) -> str:
        """Why the solve failed beyond its status, or "": the settings' ``time_check`` when it
        is neither ``"passed"`` nor ``"not run..."`` (hb's a-posteriori check), else their
        ``message`` (shooting's continuation, the PLL's level)."""
        why = str(self.settings.get("time_check", ""))
        if why == "passed" or why.startswith("not run"):
            why = ""
        return why or str(self.settings.get("message", ""))

    @property
    def amplitude(self) -> float:
        """Fundamental displacement amplitude at the drive DOF, m."""
        d = self.drive_dof
        return float(np.hypot(self.x_cos[1, d], self.x_sin[1, d]))

    @property
    def force_amplitude(self) -> float:
        """Fundamental force amplitude at the drive DOF, N."""
        d = self.drive_dof
        return float(np.hypot(self.f_cos[1, d], self.f_sin[1, d]))

    @property
    def phase_lag(self) -> float:
        """Lag (rad) of the drive-point displacement fundamental behind the force fundamental;
        ``pi/2`` at phase resonance (Eq. 4)."""
        d = self.drive_dof
        lag = np.arctan2(self.x_sin[1, d], self.x_cos[1, d]) - np.arctan2(self.f_sin[1, d], self.f_cos[1, d])
        return float(np.mod(lag + np.pi, 2.0 * np.pi) - np.pi)


_ARRAYS = ("x_cos", "x_sin", "f_cos", "f_sin")


@dataclass(frozen=True, kw_only=True)
class Branch:
    """A sequence of solutions of one system, solver and scenario (e.g. a backbone), plus why
    the computation stopped. Stacked arrays: ``omega`` (n,), ``x_cos`` (n, N + 1, n_dof), ...
    """

    solutions: tuple = ()
    stop: Status = Status.TARGET_REACHED
    message: str = ""

    def __post_init__(self):
        sols = tuple(self.solutions)
        if sols:
            first = sols[0]
            for s in sols[1:]:
                if s.x_cos.shape != first.x_cos.shape:
                    raise InputError("all solutions of a branch must have one shape (N + 1, n_dof)")
        object.__setattr__(self, "solutions", sols)
        object.__setattr__(self, "stop", Status(self.stop))

    def __len__(self) -> int:
        return len(self.solutions)

    def __iter__(self) -> Iterator[PeriodicSolution]:
        return iter(self.solutions)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return replace(self, solutions=self.solutions[i])
        return self.solutions[i]

    def _stack(self, fn) -> np.ndarray:
        return np.array([fn(s) for s in self.solutions])

    @property
    def omega(self) -> np.ndarray:
        return self._stack(lambda s: s.omega)

    @property
    def amplitude(self) -> np.ndarray:
        return self._stack(lambda s: s.amplitude)

    @property
    def force_amplitude(self) -> np.ndarray:
        return self._stack(lambda s: s.force_amplitude)

    @property
    def residual(self) -> np.ndarray:
        return self._stack(lambda s: s.residual)

    def stacked(self, name: str) -> np.ndarray:
        """One of ``x_cos, x_sin, f_cos, f_sin`` stacked to shape (n, N + 1, n_dof)."""
        if name not in _ARRAYS:
            raise InputError(f"name must be one of {_ARRAYS}, got {name!r}")
        return self._stack(lambda s: getattr(s, name))

    def save(self, path) -> None:
        """Write the branch to ``path`` (``.npz``: arrays plus JSON metadata)."""
        arrays, meta = {}, []
        for i, s in enumerate(self.solutions):
            for name in _ARRAYS:
                arrays[f"{i}/{name}"] = getattr(s, name)
            for key, (c, si) in s.signals.items():
                arrays[f"{i}/signal/{key}/cos"] = c
                arrays[f"{i}/signal/{key}/sin"] = si
            for name in ("floquet", "pll_floquet"):
                if getattr(s, name) is not None:
                    arrays[f"{i}/{name}"] = getattr(s, name)
            meta.append(dict(system=s.system, solver=s.solver, scenario=s.scenario, omega=s.omega,
                             drive_dof=s.drive_dof, response_dof=s.response_dof,
                             status=s.status.name, residual=s.residual, settings=dict(s.settings),
                             signals=sorted(s.signals), stable=s.stable, error_estimate=s.error_estimate,
                             pll_stable=s.pll_stable))
        header = dict(stop=self.stop.name, message=self.message, solutions=meta)
        # through a file handle: numpy would append ".npz" to a bare path, which load() then misses
        with open(Path(path), "wb") as fh:
            np.savez_compressed(fh, meta=np.array(json.dumps(header)), **arrays)

    @classmethod
    def load(cls, path) -> "Branch":
        with np.load(Path(path), allow_pickle=False) as z:
            header = json.loads(str(z["meta"]))
            sols = []
            for i, m in enumerate(header["solutions"]):
                sig = {k: (z[f"{i}/signal/{k}/cos"], z[f"{i}/signal/{k}/sin"]) for k in m.pop("signals")}
                floq = {k: z[f"{i}/{k}"] if f"{i}/{k}" in z else None
                        for k in ("floquet", "pll_floquet")}
                sols.append(PeriodicSolution(**{k: z[f"{i}/{k}"] for k in _ARRAYS}, signals=sig,
                                             **floq, status=Status[m.pop("status")], **m))
        return cls(solutions=tuple(sols), stop=Status[header["stop"]], message=header["message"])

