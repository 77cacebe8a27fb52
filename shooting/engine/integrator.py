"""Python front end of the numba Runge-Kutta integrator (``shooting.engine._rk``).

:func:`integrate` runs any model written against the kernel contract of ``shooting.engine._rk``
(right-hand side, switching functions and event handler with the signatures ``RHS_SIG`` /
``APPLY_SIG``, parameters in one float and one int array); ``IntegratorOptions`` holds the
tolerances, the tableau and the fixed-step switch. Validation happens here, before any jitted
call. :func:`gauss_panel` gives the quadrature rule of ``shooting.engine._rk.integrate_fourier``.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np

from systems.errors import InputError, check_int, check_positive

from .tableaux import TABLEAUX

# Fourier quadrature on the dense output: a 10-point Gauss-Legendre panel integrates a degree-7
# interpolant times cos(phi theta) to ~4e-16 relative for phi <= 3 (2e-11 with 8 points), so a
# step gets ceil(N h / 3) panels for harmonics up to N.
GAUSS_NODES = 10
MAX_PANEL_PHASE = 3.0


@dataclass(frozen=True, kw_only=True)
class IntegratorOptions:
    """rtol, atol : local error tolerances (adaptive mode).  tableau : ``"DOP853"`` or
    ``"DP54"``.  fixed_step : step in the integration variable, or ``None`` for adaptive steps.
    max_steps : attempted steps before giving up.  locate_events : locate switching events and
    restart the step there (``False`` only to demonstrate the order loss without it).
    first_step : initial step of the adaptive mode (``None``: 1/100 of the interval).
    """

    rtol: float = 1e-12
    atol: float = 1e-12
    tableau: str = "DOP853"
    fixed_step: float | None = None
    max_steps: int = 200_000
    locate_events: bool = True
    first_step: float | None = None

    def __post_init__(self):
        for name in ("rtol", "atol"):
            v = check_positive(name, getattr(self, name))
            if v < 1e-15:
                raise InputError(f"{name} must be >= 1e-15 (below rounding), got {v!r}")
        if self.tableau not in TABLEAUX:
            raise InputError(f"tableau must be one of {', '.join(TABLEAUX)}, got {self.tableau!r}")
        if self.fixed_step is not None:
            check_positive("fixed_step", self.fixed_step)
        if self.first_step is not None:
            check_positive("first_step", self.first_step)
        check_int("max_steps", self.max_steps, 1)

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True, kw_only=True)
class IntegrationStats:
    """steps : accepted steps (event-split steps count once each).  rejected : rejected steps.
    events : switching events handled.  fev : right-hand side evaluations.  status : 0 ok,
    1 step limit, 2 step size underflow or non-finite state."""

    steps: int
    rejected: int
    events: int
    fev: int
    status: int

    @property
    def ok(self) -> bool:
        return self.status == 0


@lru_cache(maxsize=None)
def _tableau_arrays(name: str):
    """Writable contiguous copies (the kernels' signature takes mutable arrays)."""
    tab = TABLEAUX[name]
    arrays = tuple(np.array(getattr(tab, k), order="C")
                   for k in ("a", "c", "b", "e", "e_aux", "dense"))
    return arrays + (float(tab.error_order),)


@lru_cache(maxsize=None)
def gauss_panel():
    """``(nodes, weights)`` of the Gauss-Legendre rule on ``[0, 1]`` (``GAUSS_NODES`` points)."""
    x, w = np.polynomial.legendre.leggauss(GAUSS_NODES)
    return 0.5 * (x + 1.0), 0.5 * w


_ENTRY_POINTS: dict = {}


def _entry_point(dispatcher):
    """The compiled entry of a kernel declared with one explicit signature: it unboxes the
    arguments by that signature without the dispatcher's type resolution of every argument.
    The caller must pass exactly the declared types (prepared arrays, not user input)."""
    key = id(dispatcher)
    if key not in _ENTRY_POINTS:
        (compiled,) = dispatcher.overloads.values()
        _ENTRY_POINTS[key] = (dispatcher, compiled.entry_point)
    return _ENTRY_POINTS[key][1]


def integrate(rhs, events, apply_event, n_events: int, n_event_state: int, t0: float, t1: float,
              u0, fp, ip, modes, *, options: IntegratorOptions, t_out=None, n_lead: int = 0):
    """Integrate ``u' = rhs(t, u)`` from ``t0`` to ``t1`` with event location.

    rhs, events, apply_event : njit functions with the ``shooting.engine._rk`` signatures.
    n_events : number of switching functions written by ``events`` (0: none).
    u0 : shape (n,).  fp, ip, modes : float64 / int64 parameter arrays; ``modes`` is updated
    in place to the discrete state at ``t1``.  t_out : sorted times in ``[t0, t1]`` for dense
    output of the leading ``n_lead`` components.

    Returns ``(u(t1), u_out of shape (len(t_out), n_lead), IntegrationStats)``.
    """
    from . import _rk

    if not t1 > t0:
        raise InputError(f"t1 must exceed t0, got t0={t0!r}, t1={t1!r}")
    t_out = np.ascontiguousarray(np.zeros(0) if t_out is None else t_out, dtype=float)
    if t_out.size and (np.any(np.diff(t_out) < 0) or t_out[0] < t0 or t_out[-1] > t1):
        raise InputError("t_out must be sorted and inside [t0, t1]")
    u_out = np.zeros((t_out.size, n_lead))
    stats = np.zeros(5, dtype=np.int64)
    n_ev = n_events if options.locate_events else 0
    h0 = options.first_step if options.first_step is not None else (t1 - t0) / 100.0
    u_end = _rk.integrate(rhs, events, apply_event, n_ev, n_event_state, float(t0), float(t1),
                          np.ascontiguousarray(u0, dtype=float), fp, ip, modes,
                          *_tableau_arrays(options.tableau), options.rtol, options.atol, h0,
                          options.fixed_step or 0.0, options.max_steps, t_out, u_out, stats)
    return u_end, u_out, IntegrationStats(steps=int(stats[0]), rejected=int(stats[1]),
                                          events=int(stats[2]), fev=int(stats[3]),
                                          status=int(stats[4]))
