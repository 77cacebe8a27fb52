"""``nfa pll``: a simulated stepped PLL test from the command line (wired by compare.cli).

``nfa pll SYSTEM --levels START:STOP:COUNT [--mode force|amplitude] [--shaker NAME] [--noise
SNR_DB] [--seed N] [--json] [--plot FILE]``: one progress line per level on stderr, then a table (or
the JSON object ``{"system", "mode", "stop", "message", "levels": [...], "gains"}`` where each
level has ``level``, ``status``, ``message``, ``periods`` and, when settled, the solution
record of ``compare.cli.solution_record``). Exit status 0 when every level settled, 1 otherwise.

With ``--shaker NAME`` (or any ``--set shaker.NAME=VALUE``) the structure is driven through the
shaker (paper Section 6, ``shooting.pll_ec``): the levels are DAQ voltages (V) in the default
mode, ``voltage``; ``--mode amplitude`` still takes X1 (m); ``--mode force`` is refused.
"""
from __future__ import annotations

import sys

from systems.errors import check_int, check_positive
from systems.scenarios import amplitude_range


def add_pll_parser(sub) -> None:
    """Add the ``pll`` subcommand to an argparse subparsers object."""
    from systems import SHAKER_PRESETS

    from .cli import PRESETS

    p = sub.add_parser("pll", help="simulated stepped PLL test (force or amplitude steps)")
    p.add_argument("system", help=f"preset name: {', '.join(PRESETS)}")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override a system parameter (shaker.NAME for the shaker); repeatable")
    p.add_argument("--levels", required=True, metavar="START:STOP:COUNT",
                   help="force levels F1 (N), voltages (V) with a shaker, or X1 (m) with --mode amplitude")
    p.add_argument("--mode", choices=("force", "voltage", "amplitude"),
                   help="level type (default: force, voltage with a shaker)")
    p.add_argument("--shaker", choices=sorted(SHAKER_PRESETS),
                   help="drive through this shaker preset (levels are voltages)")
    p.add_argument("--noise", type=float, metavar="SNR_DB", help="measurement noise, dB")
    p.add_argument("--seed", type=int, default=0, help="noise seed")
    p.add_argument("--settle-tol", type=float, help="settling tolerance on the phase error, rad")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("--plot", metavar="FILE", help="write the backbone and time histories")
    p.set_defaults(func=run_pll_cli)


def run_pll_cli(args) -> int:
    """Run ``nfa pll`` for parsed ``args`` (see :func:`add_pll_parser`)."""
    from shooting.experiment import ExperimentOptions, run_experiment

    from .cli import _build, _dump, parse_range, solution_record

    system, shaker = _build(args)
    mode = args.mode or ("voltage" if shaker is not None else "force")
    levels = parse_range(args.levels, "--levels", min_count=1)
    kw = {}
    if args.noise is not None:
        # a noisy phase estimate cannot settle to the noise-free default: scale the settling
        # and drift tolerances with the noise level (relative amplitude 10^(-SNR/20))
        rel = 10.0 ** (-args.noise / 20.0)
        kw.update(snr_db=args.noise, settle_tol=rel, drift_tol=rel, hold_tol=rel, max_hold_factor=1.0)
    if args.settle_tol is not None:
        kw["settle_tol"] = check_positive("--settle-tol", args.settle_tol)
    options = ExperimentOptions(seed=check_int("--seed", args.seed, 0), **kw)
    run = run_experiment(system, levels, mode=mode, shaker=shaker, options=options,
                         progress=lambda line: print(line, file=sys.stderr, flush=True))
    recs = []
    for lv in run.levels:
        rec = {"level": lv.level, "status": lv.status.value, "message": lv.message,
               "periods": lv.settle_periods + lv.hold_periods, "max_eps": lv.max_eps}
        if lv.solution is not None:
            rec["solution"] = solution_record(lv.solution, system)
        recs.append(rec)
    if args.json:
        print(_dump({"system": system.name, "mode": run.mode, "stop": run.branch.stop.value,
                     "message": run.branch.message, "jumped": run.jumped, "levels": recs,
                     "gains": run.gains}))
    else:
        print(f"{'level':>12s} {'status':>10s} {'omega rad/s':>16s} {'X1 m':>14s} {'F1 N':>12s} "
              f"{'zeta EPMC':>12s}")
        for lv, rec in zip(run.levels, recs):
            s = rec.get("solution")
            if s is None:
                print(f"{lv.level:12.6g} {lv.status.name:>10s}  {lv.message}")
            else:
                z = s["zeta"].get("epmc", float("nan"))
                print(f"{lv.level:12.6g} {lv.status.name:>10s} {s['omega']:16.10g} {s['amplitude']:14.8g} "
                      f"{s['force_amplitude']:12.6g} {z:12.6g}")
        if run.jumped:
            print("note: the run jumped between branches at the levels marked JUMPED:")
            for lv in run.levels:
                if lv.status.name == "JUMPED":
                    print(f"  level {lv.level:.6g}: {lv.message}")
    if args.plot:
        from .pll_plots import save_pll_figure

        save_pll_figure(run, args.plot, _reference(system, run, shaker))
    return 0 if all(lv.status.ok for lv in run.levels) else 1


def _reference(system, run, shaker):
    """hb's backbone over the amplitudes the run reached, to plot the PLL points on (None when
    nothing settled)."""
    import hb

    amps = [s.amplitude for s in run.branch]
    if not amps:
        return None
    lo = min(amplitude_range(system)[0], min(amps))
    return hb.continuation(system, scenario="ec" if shaker is not None else "baseline", shaker=shaker,
                           start_amplitude=lo, stop_amplitude=1.05 * max(amps))
