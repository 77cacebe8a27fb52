"""Multi-harmonic balance for phase-resonant orbits (paper Section 2).

Entry points per ``docs/dev/solver-api.md``: :func:`solve_point`, :func:`continuation`, options
:class:`HBOptions` (step control in :class:`ContinuationOptions`). The pieces: :mod:`hb.basis`
(layout, real-FFT AFT), :mod:`hb.laws` (one law per element type), :mod:`hb.residual` (one class
per formulation), :mod:`hb.newton`, :mod:`hb.arclength` (generic pseudo-arclength),
:mod:`hb.firstorder` (first-order guesses, paper Section 5), :mod:`hb.epmc` (the
autonomous nonlinear mode, scenario ``"epmc"``), :mod:`hb.timecheck` with
:mod:`hb.timeflow` (the a-posteriori check of every converged point against a time integration
of the equations of motion), :mod:`hb.refine` (the error estimate of a converged point, and
``harmonics="auto"``), :mod:`hb.hill` and :mod:`hb.monodromy` (the stability of every
converged point: Hill's method for smooth laws, the monodromy of hb's time flow for switching
ones, for EC orbits on the closed loop of :mod:`hb.closedloop` and for EPMC orbits on the
autonomous flow; ``hb.api.with_stability``).
"""
from .api import HBOptions, continuation, solve_point
from .arclength import ContinuationOptions, pseudo_arclength
from .residual import PhaseResonanceResidual

__all__ = ["ContinuationOptions", "HBOptions", "PhaseResonanceResidual", "continuation",
           "pseudo_arclength", "solve_point"]
