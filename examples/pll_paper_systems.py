"""Simulated stepped PLL tests on the paper's three systems, plotted over shooting continuation.

    python examples/pll_paper_systems.py [--out DIR]

Duffing and contact gap force-stepped, Jenkins force-stepped up to 0.2 N (past that the
phase-resonant force saturates near 4 F_s / pi), and the Duffing amplitude-controlled past its
force maximum. Writes one PNG per run into ``DIR`` (created; default ``examples/out/`` beside
this script, which git ignores).
"""
import argparse
from pathlib import Path

import numpy as np

import shooting
from compare.pll_plots import save_pll_figure
from shooting.pll.experiment import run_experiment
from systems import make_system

RUNS = [
    ("duffing", "force", np.linspace(0.0035, 0.042, 12)),
    ("duffing", "amplitude", np.linspace(0.1, 1.3, 12)),
    ("contact", "force", np.linspace(0.01, 0.22, 12)),
    ("jenkins", "force", np.linspace(0.01, 0.2, 12)),
]


def _reference(system):
    """Shooting continuation, or hb's where shooting's does not get through."""
    try:
        return shooting.continuation(system)
    except Exception as exc:  # an example: report and fall back, do not stop
        print(f"  shooting continuation failed ({exc}); using hb")
        import hb

        return hb.continuation(system)


DEFAULT_OUT = Path(__file__).resolve().parent / "out"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT,
                    help=f"directory for the PNGs, created if missing (default {DEFAULT_OUT})")
    out = ap.parse_args(argv).out
    out.mkdir(parents=True, exist_ok=True)
    for name, mode, levels in RUNS:
        system = make_system(name)
        print(f"{name} ({mode} steps)")
        run = run_experiment(system, levels, mode=mode, progress=lambda s: print("  " + s))
        ref = _reference(system)
        path = out / f"pll_{name}_{mode}.png"
        save_pll_figure(run, path, reference=ref)
        print(f"  wrote {path}")


if __name__ == "__main__":
    main()
