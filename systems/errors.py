"""Error types and argument validators shared by every package.

Validation happens in Python before any solver (or jitted kernel) runs, and every message names
the parameter, its value and the allowed range, e.g. ``mass must be positive, got -1.0``.
"""
from __future__ import annotations

import math
import numbers

import numpy as np


class InputError(ValueError):
    """A parameter is outside its physical or numerical range."""


def _is_real(value) -> bool:
    """A real number: Python or numpy, or a 0-d numeric array; not a bool or a string (``"1"``
    would be stored as text)."""
    if isinstance(value, np.ndarray):
        return value.ndim == 0 and value.dtype.kind in "iuf"
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def check_finite(name: str, value) -> float:
    """Return ``value`` as a float, or raise if it is not a finite real number."""
    if not _is_real(value):
        raise InputError(f"{name} must be a finite real number, got {value!r}")
    try:
        x = float(value)
    except OverflowError:  # an int beyond the float range
        raise InputError(f"{name} must be finite, got {value!r}") from None
    if not math.isfinite(x):
        raise InputError(f"{name} must be finite, got {x!r}")
    return x


def check_positive(name: str, value) -> float:
    """Finite and > 0."""
    x = check_finite(name, value)
    if x <= 0.0:
        raise InputError(f"{name} must be positive, got {x!r}")
    return x


def check_nonnegative(name: str, value) -> float:
    """Finite and >= 0."""
    x = check_finite(name, value)
    if x < 0.0:
        raise InputError(f"{name} must be non-negative, got {x!r}")
    return x


def format_int(n: int) -> str:
    """``n`` in digits, or as ``1.23e+400`` when longer than 15 digits (an error message)."""
    d = str(abs(n))
    if len(d) <= 15:
        return str(n)
    return f"{'-' if n < 0 else ''}{d[0]}.{d[1:3]}e+{len(d) - 1}"


def check_int(name: str, value, lo: int, hi: int | None = None) -> int:
    """An integer in ``[lo, hi]`` (``hi=None``: no upper bound)."""
    integral = _is_real(value) and (isinstance(value, numbers.Integral)
                                    or (math.isfinite(float(value)) and float(value).is_integer()))
    if not integral:
        raise InputError(f"{name} must be an integer, got {value!r}")
    n = int(value)
    if n < lo or (hi is not None and n > hi):
        rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise InputError(f"{name} must be {rng}, got {format_int(n)}")
    return n


def check_matrix(name: str, value, n: int | None = None) -> np.ndarray:
    """A finite square float matrix (``n x n`` when ``n`` is given)."""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a matrix of real numbers, got {value!r}") from None
    if a.ndim != 2 or a.shape[0] != a.shape[1] or (n is not None and a.shape[0] != n):
        want = "square" if n is None else f"{n} x {n}"
        raise InputError(f"{name} must be a {want} matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite, got non-finite entries")
    return a
