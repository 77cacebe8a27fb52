"""Time per phase-resonant Duffing orbit: numba shooting against a plain scipy shooting baseline.

Both solve the same problem (force form, F_1 given, unknowns ``x(0), v(0), omega``; periodicity
and quadrature ``X_1c = 0``) from the same guess (the orbit of a neighbouring amplitude) to
about 1e-10. The baseline integrates with ``solve_ivp(DOP853, rtol=atol=1e-12)`` and corrects
with ``scipy.optimize.root`` (MINPACK hybrd, finite-difference Jacobian); its ``X_1c`` comes
from 64 uniform samples of the dense output (exact for the smooth Duffing orbit). The numba
compile time is measured in a fresh process with an empty cache.

Run: ``python benchmarks/bench_shooting.py``.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import root

import shooting
from systems import make_system

X_TARGET = 0.8
X_GUESS = 0.78
SAMPLES = 64
REPEAT = 20
# best of ROUNDS timings of each method, the two interleaved: other processes on the machine
# only add time, and a burst of them hits both methods' rounds alike
ROUNDS = 9
# both methods converge to about 1e-10; their omegas must agree to that
OMEGA_AGREEMENT = 1e-10


def baseline_orbit(F, z0, m=1.0, c=0.05, k=1.0, k_nl=0.5):
    """Plain shooting: returns ``(x0, v0, omega)`` solving periodicity + quadrature."""

    def residual(z):
        x0, v0, om = z
        T = 2 * np.pi / om
        sol = solve_ivp(lambda t, u: [u[1], (F * np.cos(om * t) - c * u[1] - k * u[0]
                                             + k_nl * u[0] ** 3) / m],
                        (0.0, T), [x0, v0], method="DOP853", rtol=1e-12, atol=1e-12,
                        dense_output=True)
        xs = sol.sol(np.arange(SAMPLES) * T / SAMPLES)[0]
        x1c = 2.0 * np.mean(xs * np.cos(2 * np.pi * np.arange(SAMPLES) / SAMPLES))
        return [sol.y[0, -1] - x0, sol.y[1, -1] - v0, x1c]

    out = root(residual, z0, method="hybr", options=dict(xtol=1e-12))
    return out.x, out


def compile_time() -> float:
    """Seconds to compile the kernels in a fresh interpreter with an empty numba cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        code = ("import time; t = time.perf_counter(); import shooting.plant._structure; "
                "print(time.perf_counter() - t)")
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, check=True)
    return float(out.stdout.strip())


def pass_times(system, sol):
    """``(label, microseconds, steps)`` of one call of every period map the solves prepared
    (``shooting.orbit.solve.phase_resonance``: Jacobian passes loose / full, the record pass)."""
    from shooting.plant.model import model_of

    y0 = np.array([sol.x_cos[:, 0].sum(), sol.omega * (np.arange(16) * sol.x_sin[:, 0]).sum()])
    out = []
    for pm in model_of(system).period_maps.values():
        best = np.inf
        for _ in range(ROUNDS):
            t = time.perf_counter()
            for _ in range(REPEAT):
                pm.run(y0, sol.omega, [sol.force_amplitude])  # baseline: F_1 only
            best = min(best, (time.perf_counter() - t) / REPEAT)
        kind = "sensitivities" if pm.n_par else "record"
        out.append((f"{kind}, N = {pm.harmonics}, rtol = atol = {pm.options.rtol:g}",
                    best * 1e6, pm.stats.steps))
    return out


def main() -> None:
    sys_ = make_system("duffing")
    t = time.perf_counter()
    target = shooting.solve_point(sys_, amplitude=X_TARGET)
    first_call = time.perf_counter() - t
    guess = shooting.solve_point(sys_, amplitude=X_GUESS)
    F = target.force_amplitude

    z0 = [guess.x_cos[:, 0].sum(), guess.omega * (np.arange(16) * guess.x_sin[:, 0]).sum(),
          guess.omega]
    ours = base = np.inf
    for _ in range(ROUNDS):
        t = time.perf_counter()
        for _ in range(REPEAT):
            sol = shooting.solve_point(sys_, force=F, guess=guess)
        ours = min(ours, (time.perf_counter() - t) / REPEAT)
        t = time.perf_counter()
        z, info = baseline_orbit(F, z0)
        base = min(base, time.perf_counter() - t)
    assert sol.converged

    passes = pass_times(sys_, sol)
    cold = compile_time()
    print(f"Duffing phase-resonant orbit at F1 = {F:.6g} N (X = {X_TARGET} m), guess X = {X_GUESS} m")
    print(f"  shooting (numba, warm):     {ours * 1e3:9.2f} ms per orbit   "
          f"omega = {sol.omega:.14f}  Newton iterations {sol.settings['newton_iterations']}")
    print(f"  baseline (solve_ivp+root):  {base * 1e3:9.2f} ms per orbit   "
          f"omega = {z[2]:.14f}  function evaluations {info.nfev}")
    rel = abs(sol.omega - z[2]) / z[2]
    print(f"  |omega difference| = {abs(sol.omega - z[2]):.2e} rad/s ({rel:.1e} relative)")
    assert info.success and rel < OMEGA_AGREEMENT, "shooting and baseline disagree on omega"
    print(f"  speed-up (baseline / shooting): {base / ours:.0f}x  (target >= 100x)")
    print(f"  per orbit: {sol.settings['steps']} steps in the record pass; "
          f"rhs evaluations {sol.settings['rhs_evaluations']}")
    print("  one period-map pass of each kind the solve uses (kernel call, best of "
          f"{ROUNDS} x {REPEAT}):")
    for label, us, steps in passes:
        print(f"    {label:44s} {us:7.1f} us  {steps:3d} steps  {us / steps:.2f} us/step")
    print(f"  numba compile, cold cache: {cold:.1f} s;  first solve in this process "
          f"(cache load + continuation from the low end): {first_call:.2f} s")


if __name__ == "__main__":
    main()
