"""How the cost of one phase-resonant orbit grows (issue 15 item 6), with fitted exponents.

Three sweeps, each timed for both solvers (best of ``repeats`` of the whole ``solve_point``: hb
with its time check, stability and error estimate, shooting with its record pass, stability and
estimate; each started from the converged orbit of the same level, so Newton does the few
iterations of a continuation step):

- **harmonics** N_h = 5..63 on the Duffing oscillator at X1 = 0.8 m and on the Jenkins
  oscillator at 0.36 m (the large-slip branch);
- **DOFs**: a chain of n = 2..64 unit masses (unit springs, grounded at both ends, C = 0.01 K +
  0.01 M) with a hardening cubic spring at the middle mass, driven and measured there, its first
  mode at X1 = 0.3 sqrt(2 / n) m (the same 1.4 % stiffening at every n), N_h = 15. Shooting integrates every DOF (``reduce=False``: the dense variational
  equations the issue measured) and, as a second line, its default Craig-Bampton model;
- **switching units per period**: the Iwan preset with n = 2..50 sliders at X1 = 3 mm, and the
  smooth, contact and Jenkins presets for reference.

Each sweep prints milliseconds per orbit and the exponent ``p`` of a least-squares fit
``t ~ n^p`` over its sizes. The numbers go into ``docs/performance.md`` with the date and
machine; only the exponents and ratios of one run compare (the machine is shared).

    python benchmarks/bench_scaling.py [--repeats 3] [--quick]
"""
from __future__ import annotations

import argparse
import datetime
import os
import platform

import numpy as np

import hb
import shooting
from shooting import ShootingOptions
from systems import CubicSpring, System, make_system
from systems.generators import chain

try:   # python -m benchmarks.NAME, or the script itself (run_all.py too)
    from ._timing import best
except ImportError:
    from _timing import best

HARMONICS = (5, 7, 15, 31, 63)
CHAIN = (2, 4, 8, 16, 32, 64)
SLIDERS = (2, 5, 10, 20, 50)


def chain_system(n: int) -> System:
    """``n`` unit masses in a chain with a hardening cubic spring (0.5 N/m^3) at the middle mass,
    driven and measured there."""
    M, K = chain(n=n, m=1.0, k=1.0)
    return System(name=f"chain{n}", M=M, C=0.01 * K + 0.01 * M, K=K,
                  elements=(CubicSpring(dof=n // 2, k_nl=-0.5),), drive_dof=n // 2)


def chain_level(n: int) -> float:
    """X1 (m) at which the cubic spring stiffens the first mode by about 1.4 % at every ``n``:
    the modal stiffness seen at the middle mass falls as ~5 / n."""
    return 0.3 * (2.0 / n) ** 0.5


def _time(solver, system, level, repeats, **kw) -> float:
    """Milliseconds of one ``solver.solve_point`` at ``level`` (m) from its own converged orbit
    (the first one started from hb's orbit of the level: shooting's own guess at the Jenkins
    large-slip level lands on another sheet; ``compare.orbits`` follows the curve instead)."""
    start = None if solver is hb else hb.solve_point(system, amplitude=level)
    first = solver.solve_point(system, amplitude=level, guess=start if start is not None and start.converged else None,
                               **kw)
    if not first.converged:
        return float("nan")
    t, sol = best(lambda: solver.solve_point(system, amplitude=level, guess=first, **kw), repeats)
    return 1e3 * t if sol.converged else float("nan")


def exponent(sizes, ms) -> float:
    """``p`` of the least-squares fit ``log t = p log n + c`` over the finite times."""
    n, t = np.asarray(sizes, float), np.asarray(ms, float)
    ok = np.isfinite(t) & (t > 0)
    return float(np.polyfit(np.log(n[ok]), np.log(t[ok]), 1)[0]) if ok.sum() >= 2 else float("nan")


def _row(label, sizes, ms) -> str:
    cells = " ".join(f"{v:9.2f}" for v in ms)
    return f"  {label:34s} {cells}   p = {exponent(sizes, ms):5.2f}"


def _sweep(title, sizes, lines, say):
    say(f"{title}\n  {'':34s} " + " ".join(f"{n:>9d}" for n in sizes) + "   (ms per orbit)")
    out = {}
    for label, fn in lines:
        ms = [fn(n) for n in sizes]
        out[label] = dict(sizes=list(sizes), ms=ms, exponent=exponent(sizes, ms))
        say(_row(label, sizes, ms))
    return out


def main(repeats: int = 3, quick: bool = False, say=print) -> dict:
    harmonics = HARMONICS[:3] if quick else HARMONICS
    dofs = CHAIN[:3] if quick else CHAIN
    sliders = SLIDERS[:3] if quick else SLIDERS
    say(f"bench_scaling: {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
        f"{os.cpu_count()} cores, {platform.processor() or platform.machine()}, load {os.getloadavg()[0]:.2f}")
    duffing, jenkins = make_system("duffing"), make_system("jenkins")
    full = ShootingOptions(reduce=False)
    out = {"harmonics": _sweep("cost against N_h", harmonics, [
        ("hb, Duffing X1 = 0.8 m", lambda n: _time(hb, duffing, 0.8, repeats, harmonics=n)),
        ("hb, Jenkins X1 = 0.36 m", lambda n: _time(hb, jenkins, 0.36, repeats, harmonics=n)),
        ("shooting, Duffing", lambda n: _time(shooting, duffing, 0.8, repeats, harmonics=n)),
        ("shooting, Jenkins", lambda n: _time(shooting, jenkins, 0.36, repeats, harmonics=n)),
    ], say)}
    out["dofs"] = _sweep("cost against DOFs (a chain, N_h = 15, first mode)", dofs, [
        ("hb (condensed)", lambda n: _time(hb, chain_system(n), chain_level(n), repeats)),
        ("shooting, every DOF", lambda n: _time(shooting, chain_system(n), chain_level(n),
                                                max(1, repeats // 3) if n > 16 else repeats, options=full)),
        ("shooting, default reduction", lambda n: _time(shooting, chain_system(n), chain_level(n), repeats)),
    ], say)
    out["sliders"] = _sweep("cost against switching units (Iwan, X1 = 3 mm, N_h = 15)", sliders, [
        ("hb", lambda n: _time(hb, make_system("iwan", n_sliders=n), 0.003, repeats)),
        ("shooting", lambda n: _time(shooting, make_system("iwan", n_sliders=n), 0.003, repeats)),
    ], say)
    say("reference, N_h = 15 (ms per orbit): " + ", ".join(
        f"{name} hb {_time(hb, make_system(name), X, repeats):.2f} / shooting {_time(shooting, make_system(name), X, repeats):.2f}"
        for name, X in (("duffing", 0.8), ("contact", 2.0), ("jenkins", 0.36))))
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="the first three sizes of each sweep")
    args = ap.parse_args()
    main(args.repeats, args.quick)
