"""``nfa pll``: a simulated stepped PLL test from the command line (wired by compare.cli).

``nfa pll SYSTEM --levels START:STOP:COUNT [--mode force|amplitude] [--shaker NAME] [--noise
SNR_DB] [--seed N] [--settle-tol RAD] [--accept-jumps] [--json] [--plot FILE]``: one progress
line per level on stderr, then a table (or the JSON object ``{"system", "mode", "stop",
"message", "jumped", "levels": [...], "gains", "tolerances"}`` where each level has ``level``,
``status``, ``message``, ``periods`` and, when settled, the solution record of
``compare.cli_common.solution_record``; and ``followed``, below). Exit status 0 when every level
settled on the branch of the previous ones, 1 otherwise (a level that jumped branches counts as
a failure unless ``--accept-jumps``).

Without a shaker the run predicts every level from the closed loop's Floquet multipliers
(``ExperimentOptions.closed_loop``, ``shooting.pll.stability``): the table's ``closed loop``
column for a settled record (``pll_stable``), and under a level that did not settle on the
branch of the previous one a line saying whether the previous lock followed to it is stable,
unstable or ends at a fold (``followed`` in the JSON).

Lock tolerances. Without noise the run uses ``ExperimentOptions``' own (settle 1e-6 rad). A noisy
phase estimate cannot settle that tightly: with ``--noise SNR_DB`` the settling, drift and hold
tolerances become ``max(default, 10^(-SNR/20))`` (the relative noise amplitude). The settling
tolerance is a phase error, so it may not exceed ``MAX_LOCK_TOL`` = 0.05 rad (2.9 degrees; a
"converged" level further from 90 degrees is not phase resonance): ``--noise`` below
``MIN_SNR_DB`` = 26.0 dB and ``--settle-tol`` above 0.05 rad are refused. The tolerances used
are printed above the table, written in the JSON (``tolerances``) and in every record's settings.

With ``--shaker NAME`` (or any ``--set shaker.NAME=VALUE``) the structure is driven through the
shaker (paper Section 6, ``shooting.pll.ec_loop``): the levels are DAQ voltages (V) in the default
mode, ``voltage``; ``--mode amplitude`` still takes X1 (m); ``--mode force`` is refused.
"""
from __future__ import annotations

import math
import sys

from systems import SHAKER_PRESETS
from systems.errors import InputError, check_finite, check_int, check_positive
from systems.limits import MAX_LEVELS, PLL_LEVEL_BYTES
from systems.scenarios import amplitude_range

from .cli_common import (add_system_arguments, build_system, collected_warnings, dump_json, parse_range,
                         solution_record, warning_note)
from .outputs import PLOT_EXTENSIONS, check_output_file
from .solvers import REGISTRY

MAX_LOCK_TOL = 0.05  # rad: the largest phase error a settled level may have
MIN_SNR_DB = -20.0 * math.log10(MAX_LOCK_TOL)  # 26.02 dB: the noise whose tolerance is MAX_LOCK_TOL


def add_pll_parser(sub) -> None:
    """Add the ``pll`` subcommand to an argparse subparsers object."""
    p = sub.add_parser("pll", help="simulated stepped PLL test (force or amplitude steps)")
    add_system_arguments(p)
    p.add_argument("--levels", required=True, metavar="START:STOP:COUNT",
                   help="force levels F1 (N), voltages (V) with a shaker, or X1 (m) with --mode amplitude")
    p.add_argument("--mode", choices=("force", "voltage", "amplitude"),
                   help="level type (default: force, voltage with a shaker)")
    p.add_argument("--shaker", choices=sorted(SHAKER_PRESETS),
                   help="drive through this shaker preset (levels are voltages)")
    p.add_argument("--noise", type=float, metavar="SNR_DB",
                   help=f"measurement signal-to-noise ratio, dB (>= {MIN_SNR_DB:.2f}; widens the lock tolerances)")
    p.add_argument("--seed", type=int, default=0, help="noise seed")
    p.add_argument("--settle-tol", type=float,
                   help=f"settling tolerance on the phase error, rad (at most {MAX_LOCK_TOL:g})")
    p.add_argument("--accept-jumps", action="store_true",
                   help="exit 0 also when a level jumped to another branch")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("--plot", metavar="FILE", help="write the backbone and time histories")
    p.set_defaults(func=run_pll_cli)


def run_pll_cli(args) -> int:
    """Run ``nfa pll`` for parsed ``args`` (see :func:`add_pll_parser`)."""
    system, shaker = build_system(args)
    mode = args.mode or ("voltage" if shaker is not None else "force")
    if mode == "voltage" and shaker is None:
        raise InputError("--mode voltage needs a shaker (--shaker NAME): the level is its voltage")
    if mode == "force" and shaker is not None:
        raise InputError("--mode force is not available with a shaker: its levels are voltages "
                         "(--mode voltage) or amplitudes (--mode amplitude)")
    levels = parse_range(args.levels, "--levels", min_count=1, max_count=MAX_LEVELS,
                         bytes_each=PLL_LEVEL_BYTES, what="time histories")
    plot = None if args.plot is None else check_output_file("--plot", args.plot, PLOT_EXTENSIONS)
    seed, lock = check_int("--seed", args.seed, 0), lock_tolerances(args)
    pll = REGISTRY["pll"].load()
    # the closed loop's prediction at every level (ideal exciter: shooting.pll.stability)
    options = pll.ExperimentOptions(seed=seed, closed_loop=shaker is None, **lock)
    tolerances = {k: getattr(options, k) for k in ("settle_tol", "drift_tol", "hold_tol", "max_hold_factor")}
    with collected_warnings() as caught:
        run = pll.run_experiment(system, levels, mode=mode, shaker=shaker, options=options,
                                 progress=lambda line: print(line, file=sys.stderr, flush=True))
    message = "; ".join(m for m in (run.branch.message, warning_note(caught)) if m)
    recs = []
    for lv in run.levels:
        rec = {"level": lv.level, "status": lv.status.value, "message": lv.message,
               "periods": lv.settle_periods + lv.hold_periods, "max_eps": lv.max_eps}
        if lv.solution is not None:
            rec["solution"] = solution_record(lv.solution, system)
        if lv.followed is not None:
            rec["followed"] = dict(lv.followed.summary(), multipliers=None if lv.followed.multipliers is None
                                   else [[float(m.real), float(m.imag)] for m in lv.followed.multipliers])
        recs.append(rec)
    if args.json:
        print(dump_json({"system": system.name, "mode": run.mode, "stop": run.branch.stop.value,
                         "message": message, "jumped": run.jumped, "levels": recs,
                         "gains": run.gains, "tolerances": tolerances}))
    else:
        if args.noise is not None or args.settle_tol is not None:
            why = f" (--noise {args.noise:g} dB: max(default, 10^(-SNR/20)))" if args.noise is not None else ""
            print("lock tolerances: " + ", ".join(f"{k} {v:.3g}" for k, v in tolerances.items()) + why)
        print(f"{'level':>12s} {'status':>10s} {'omega rad/s':>16s} {'X1 m':>14s} {'F1 N':>12s} "
              f"{'zeta EPMC':>12s}" + (f"  {'closed loop':>17s}" if options.closed_loop else ""))
        for lv, rec in zip(run.levels, recs):
            s = rec.get("solution")
            if s is None:
                print(f"{lv.level:12.6g} {lv.status.name:>10s}  {lv.message}")
            else:
                z = s["zeta"].get("epmc", float("nan"))
                print(f"{lv.level:12.6g} {lv.status.name:>10s} {s['omega']:16.10g} {s['amplitude']:14.8g} "
                      f"{s['force_amplitude']:12.6g} {z:12.6g}" + _closed_loop_cell(s))
            if lv.followed is not None:
                print(f"{'':12s} {'':>10s}  {pll.followed_note(lv.followed)}")
        if run.jumped:
            accepted = " (accepted: --accept-jumps)" if args.accept_jumps else ""
            print(f"note: the run jumped between branches at the levels marked JUMPED{accepted}:")
            for lv in run.levels:
                if lv.status.name == "JUMPED":
                    print(f"  level {lv.level:.6g}: {lv.message}")
        if message:
            print(f"note: {message}")
    if plot is not None:
        from .pll_plots import save_pll_figure

        with collected_warnings():  # the reference curve is a picture, not a result
            reference = _reference(system, run, shaker)
        save_pll_figure(run, plot, reference)
    settled = all(lv.status.ok for lv in run.levels)
    return 0 if settled and (args.accept_jumps or not run.jumped) else 1


def _closed_loop_cell(rec) -> str:
    """The table's closed-loop column of a record: ``pll_stable`` and the largest multiplier
    modulus (empty when not computed)."""
    info = rec["settings"].get("pll_stability")
    if info is None:
        return ""
    if rec["pll_stable"] is None:
        return f"  {'n/a':>17s}"
    return f"  {'stable' if rec['pll_stable'] else 'UNSTABLE':>8s} {info['spectral_radius']:8.4f}"


def lock_tolerances(args) -> dict:
    """The ``ExperimentOptions`` tolerances for ``--noise`` and ``--settle-tol`` (module
    docstring); ``{}`` keeps the defaults."""
    kw = {}
    if args.settle_tol is not None:
        tol = check_positive("--settle-tol", args.settle_tol)
        if tol > MAX_LOCK_TOL:
            raise InputError(f"--settle-tol must be in (0, {MAX_LOCK_TOL:g}] rad, got {tol:g}")
        kw["settle_tol"] = tol
    if args.noise is None:
        return kw
    snr = check_finite("--noise", args.noise)
    rel = 10.0 ** (-snr / 20.0)
    if snr < MIN_SNR_DB:
        raise InputError(f"--noise must be >= {MIN_SNR_DB:.2f} dB: the lock tolerance it needs, "
                         f"10^(-SNR/20) = {rel:.3g} rad, would exceed {MAX_LOCK_TOL:g} rad; got {snr:g} dB")
    default = REGISTRY["pll"].load().ExperimentOptions()
    noisy = {k: max(getattr(default, k), rel) for k in ("settle_tol", "drift_tol", "hold_tol")}
    return {**noisy, "snr_db": snr, "max_hold_factor": 1.0, **kw}


def _reference(system, run, shaker):
    """hb's backbone over the amplitudes the run reached, to plot the PLL points on (None when
    nothing settled); no stability verdicts (a line on a plot; with the shaker each costs a
    closed-loop monodromy, ~1 s a point on contact)."""
    amps = [s.amplitude for s in run.branch]
    if not amps:
        return None
    lo = min(amplitude_range(system)[0], min(amps))
    hb = REGISTRY["hb"].load()
    return hb.continuation(system, scenario="ec" if shaker is not None else "baseline", shaker=shaker,
                           start_amplitude=lo, stop_amplitude=1.05 * max(amps), stability=False)
