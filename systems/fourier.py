"""THE Fourier convention of the suite.

A periodic signal of fundamental frequency ``omega`` (rad/s) truncated at ``N`` harmonics is

    x(t) = cos[0] + sum_{n=1..N} cos[n] cos(n omega t) + sin[n] sin(n omega t)

with coefficient arrays ``cos, sin`` of shape ``(N + 1, ...)`` (trailing axes: DOFs, signals).
``cos[0]`` is the **plain mean** of the signal, not the paper's ``X_0/sqrt(2)`` of Eq. 2; use
:func:`mean_to_eq2` / :func:`eq2_to_mean` to convert. ``sin[0]`` is always zero.

Time samples are uniform over one period, ``t_j = j T / S`` for ``j = 0..S-1`` with
``S >= 2 N + 1`` (no Nyquist ambiguity). The phase of harmonic n is defined by
``cos[n] cos(n w t) + sin[n] sin(n w t) = A_n cos(n w t - phi_n)``,
``A_n = hypot(cos[n], sin[n])``, ``phi_n = atan2(sin[n], cos[n])``: for ``f = F cos(w t)`` and
``x = X sin(w t)`` (paper Eqs. 36-37) the displacement lags the force by ``pi/2``, i.e. phase
resonance (Eq. 4).
"""
from __future__ import annotations

import numpy as np

from .errors import InputError, check_int

SQRT2 = np.sqrt(2.0)


def mean_to_eq2(mean):
    """Plain mean -> the paper's DC coefficient ``X_{0,c}`` of Eq. 2 (``x = X_{0,c}/sqrt 2 + ...``)."""
    return SQRT2 * np.asarray(mean)


def eq2_to_mean(x0c):
    """The paper's ``X_{0,c}`` (Eq. 2) -> plain mean."""
    return np.asarray(x0c) / SQRT2


def check_samples(n_samples: int, n_harmonics: int) -> int:
    """``n_samples`` as an int, at least ``2 N + 1``."""
    check_int("n_harmonics", n_harmonics, 0)
    return check_int("n_samples", n_samples, 2 * n_harmonics + 1)


def to_samples(cos, sin, n_samples: int) -> np.ndarray:
    """Coefficients ``(N+1, ...)`` -> samples ``(S, ...)`` at ``t_j = j T / S``."""
    cos = np.asarray(cos, dtype=float)
    sin = np.asarray(sin, dtype=float)
    if cos.shape != sin.shape:
        raise InputError(f"cos and sin must have one shape, got {cos.shape} and {sin.shape}")
    N = cos.shape[0] - 1
    S = check_samples(n_samples, N)
    spec = np.zeros((S // 2 + 1,) + cos.shape[1:], dtype=complex)
    spec[0] = S * cos[0]
    spec[1:N + 1] = 0.5 * S * (cos[1:] - 1j * sin[1:])
    return np.fft.irfft(spec, n=S, axis=0)


def from_samples(samples, n_harmonics: int):
    """Samples ``(S, ...)`` over one period -> ``(cos, sin)``, each ``(N+1, ...)``.

    Exact for a signal band-limited to ``N < S/2`` harmonics; otherwise the higher content
    aliases, as with any discrete transform.
    """
    x = np.asarray(samples, dtype=float)
    S = x.shape[0]
    check_samples(S, n_harmonics)
    spec = np.fft.rfft(x, axis=0)[: n_harmonics + 1]
    cos = 2.0 * spec.real / S
    sin = -2.0 * spec.imag / S
    cos[0] *= 0.5
    sin[0] = 0.0
    return cos, sin


def time_points(omega: float, n_samples: int) -> np.ndarray:
    """The sample times ``t_j = j (2 pi / omega) / S`` in s."""
    return np.arange(n_samples) * (2.0 * np.pi / omega) / n_samples


def derivative(cos, sin, omega: float, order: int = 1):
    """Coefficients of the ``order``-th time derivative (velocity: 1, acceleration: 2)."""
    c = np.array(cos, dtype=float)
    s = np.array(sin, dtype=float)
    n = (np.arange(c.shape[0]) * omega).reshape((-1,) + (1,) * (c.ndim - 1))
    for _ in range(order):
        c, s = n * s, -n * c
    return c, s


def time_shift(cos, sin, omega: float, tau: float):
    """Coefficients of ``x(t + tau)``."""
    c = np.asarray(cos, dtype=float)
    s = np.asarray(sin, dtype=float)
    a = (np.arange(c.shape[0]) * omega * tau).reshape((-1,) + (1,) * (c.ndim - 1))
    return c * np.cos(a) + s * np.sin(a), s * np.cos(a) - c * np.sin(a)


def amplitude(cos, sin) -> np.ndarray:
    """``A_n = hypot(cos[n], sin[n])`` (the mean's magnitude at n = 0)."""
    return np.hypot(cos, sin)


def phase(cos, sin) -> np.ndarray:
    """``phi_n = atan2(sin[n], cos[n])`` in rad (see the module docstring)."""
    return np.arctan2(sin, cos)
