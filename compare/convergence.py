"""Convergence of hb against shooting in the number of harmonics N_h (baseline scenario).

At one amplitude per system (where the amplitude identifies one orbit and the harmonics are
strong), hb is solved for each N_h of the list, each started from hb at N_h = 15; the
reference is shooting at the same amplitude. The error is the relative difference in omega.
Two models are fitted to the errors above the solvers' floor (N_h >= 3):

- algebraic, ``e ~ C N^-p`` (slope of log e against log N): the non-smooth contact and Jenkins
  forces, whose Fourier coefficients decay algebraically;
- exponential, ``e ~ C exp(-r N)`` (slope of log e against N): the analytic Duffing orbit.

The model with the smaller residual is reported; the algebraic ``p`` sets the truncation factor
of the hb-against-shooting tolerance (``compare.tolerances``).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from systems import make_system

from .cases import _solve
from .metrics import relative
from .solvers import ORBIT_ONLY, load

# One amplitude (m) per system: Duffing and contact high in the paper's range (strong
# harmonics); Jenkins in the slipping regime below the amplitudes where its curve turns back.
AMPLITUDE = {"duffing": 1.0, "contact": 2.0, "jenkins": 0.008}

# Errors below this are at the solvers' floor and carry no rate information.
FIT_FLOOR = 1e-11


@dataclass(frozen=True, kw_only=True)
class Convergence:
    """harmonics (n,), error (n,) relative omega error against the reference; model "algebraic"
    or "exponential" and its rate (p, or r per harmonic); reference: which solver; message."""

    system: str
    amplitude: float
    harmonics: np.ndarray
    error: np.ndarray
    model: str
    rate: float
    algebraic_rate: float
    reference: str
    seconds: float
    message: str = ""


def _fit(x, y):
    A = np.vstack([x, np.ones_like(x)]).T
    coef, res, *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = float(np.sum((A @ coef - y) ** 2))
    return -float(coef[0]), resid


def fit_rates(harmonics, error) -> tuple[str, float, float]:
    """``(model, rate, algebraic_rate)`` from the points with ``N >= 3`` and error above the
    floor (NaN rates when fewer than three such points)."""
    N = np.asarray(harmonics, dtype=float)
    e = np.asarray(error, dtype=float)
    use = (N >= 3) & np.isfinite(e) & (e > FIT_FLOOR)
    if use.sum() < 3:
        return "none", float("nan"), float("nan")
    p, res_alg = _fit(np.log(N[use]), np.log(e[use]))
    r, res_exp = _fit(N[use], np.log(e[use]))
    return ("exponential", r, p) if res_exp < res_alg else ("algebraic", p, p)


def study(system_name: str, harmonics=(1, 3, 5, 7, 9, 11, 15, 21, 31), *, solvers=None,
          progress=None) -> Convergence:
    """Run the study for one system (see the module docstring)."""
    t0 = time.perf_counter()
    system = make_system(system_name)
    X = AMPLITUDE[system_name]
    N = np.array(sorted(harmonics))
    nan = np.full(N.shape, np.nan)
    base = dict(system=system_name, amplitude=X, harmonics=N)
    hb, shoot = load("hb", solvers), load("shooting", solvers)
    start, msg = _solve(hb, system, amplitude=X, harmonics=15, **ORBIT_ONLY["hb"])
    if start is None or not start.converged:
        return Convergence(**base, error=nan, model="none", rate=np.nan, algebraic_rate=np.nan,
                           reference="", seconds=time.perf_counter() - t0,
                           message=f"hb at N_h = 15 failed ({msg})")
    ref, msg = _solve(shoot, system, amplitude=X, harmonics=15, guess=start, **ORBIT_ONLY["shooting"])
    if ref is None or not ref.converged:
        return Convergence(**base, error=nan, model="none", rate=np.nan, algebraic_rate=np.nan,
                           reference="", seconds=time.perf_counter() - t0,
                           message=f"reference failed ({msg})")
    err = []
    for n in N:
        sol, _ = _solve(hb, system, amplitude=X, harmonics=int(n), guess=start, **ORBIT_ONLY["hb"])
        err.append(relative(sol.omega, ref.omega) if sol is not None and sol.converged else np.nan)
    err = np.array(err, dtype=float)
    model, rate, p = fit_rates(N, err)
    res = Convergence(**base, error=err, model=model, rate=rate, algebraic_rate=p, reference="shooting",
                      seconds=time.perf_counter() - t0)
    if progress:
        unit = "per harmonic" if model == "exponential" else ""
        progress(f"  convergence {system_name}: {model} rate {rate:.3g} {unit} against shooting "
                 f"({res.seconds:.1f} s)")
    return res
