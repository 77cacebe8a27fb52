"""Shared vocabulary of the NFA suite: systems, the Fourier convention and result records.

numpy only; imports run one way, ``systems <- {hb, shooting} <- compare``.
"""
from .elements import (ELEMENT_TYPES, ContactSpring, CubicSpring, IwanJoint, JenkinsElement, PolynomialSpring,
                       QuadraticDamper, TanhCoulomb)
from .errors import InputError
from .fourier import eq2_to_mean, mean_to_eq2
from .oscillators import LinearModes, System
from .presets import PAPER_SYSTEMS, PRESETS, make_system
from .shaker import DEFAULT_SHAKER, SHAKER_PRESETS, ShakerParams, make_shaker
from .solution import Branch, PeriodicSolution, Status

__all__ = [
    "Branch", "ContactSpring", "CubicSpring", "DEFAULT_SHAKER", "ELEMENT_TYPES", "InputError",
    "IwanJoint", "JenkinsElement", "LinearModes", "PAPER_SYSTEMS", "PRESETS", "PeriodicSolution",
    "PolynomialSpring", "QuadraticDamper", "SHAKER_PRESETS", "ShakerParams", "Status", "System",
    "TanhCoulomb", "eq2_to_mean", "make_shaker", "make_system", "mean_to_eq2",
]
