"""The ``nfa`` command line: a public interface (see ``docs/cli.md``).

Exit status: 0 success, 1 a solver did not converge (the output still says what it got),
2 bad input (one line on stderr, never a traceback), 130 / 143 interrupted by SIGINT / SIGTERM
(one line ``nfa: interrupted``), 141 the reader of the output went away (a broken pipe; quiet).

Every size is bounded and every output path checked before the computation starts
(:mod:`systems.limits`, :mod:`compare.outputs`); numpy and scipy warnings raised inside a solver
are collected into the result's message instead of being printed.
"""
from __future__ import annotations

import argparse
from dataclasses import replace
import contextlib
import os
import re
import signal
import sys

# nfa runs its parallel work in processes (compare.workers, the studies' Dask workers); a
# multi-threaded BLAS in each, on top of them, oversubscribes the cores, and OpenBLAS's threads
# spin while they wait (an 80 x 80 generalized eigh: 1.2 ms on one thread, 212 ms with two while
# three other processes ran, 2026-12-21). Unless the user chose a thread count: one BLAS thread
# per process, set before numpy is first imported.
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
if not any(v in os.environ for v in BLAS_THREAD_VARIABLES):
    os.environ.update(dict.fromkeys(BLAS_THREAD_VARIABLES, "1"))

import numpy as np  # noqa: E402

from systems import PRESETS, SHAKER_PRESETS, InputError  # noqa: E402
from systems.errors import check_int  # noqa: E402
from systems.limits import check_harmonics, check_level, record_bytes  # noqa: E402
from systems.scenarios import ALL_SCENARIOS, SCENARIOS  # noqa: E402

from .cli_common import (add_system_arguments, build_system, collected_warnings, dump_json,  # noqa: E402
                         parse_range, solution_record, warning_note)
from .orbits import SYMBOLS, UNITS, orbits_at  # noqa: E402
from .outputs import check_output_file  # noqa: E402
from .pll_cli import add_pll_parser  # noqa: E402
from .solvers import REGISTRY  # noqa: E402
from .study.cli import add_study_parser  # noqa: E402

SOLVERS = tuple(REGISTRY)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        # a value like -1e300 or -inf is a (bad) number, not an unknown option: argparse's own
        # pattern knows only -12 and -1.5
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$",
                                                   re.IGNORECASE)

    def error(self, message):
        raise InputError(message)


def _note_warnings(rec: dict, caught) -> None:
    note = warning_note(caught)
    if note:
        rec["warnings"] = note


def _supported(args) -> None:
    """The solver runs the scenario (the registry's entry), else one line."""
    if not REGISTRY[args.solver].supports(args.scenario):
        have = ", ".join(REGISTRY[args.solver].levels)
        raise InputError(f"--solver {args.solver} does not run --scenario {args.scenario} (it runs {have})")


def _level(args) -> dict:
    given = {k: getattr(args, k) for k in ("amplitude", "force", "voltage") if getattr(args, k) is not None}
    if len(given) != 1:
        raise InputError("give exactly one of --amplitude, --force, --voltage")
    (key, value), = given.items()
    given[key] = check_level(f"--{key}", value)
    if key == "voltage" and args.scenario != "ec":
        raise InputError("--voltage is the level of the ec scenario only (use --scenario ec)")
    if args.scenario == "epmc" and key != "amplitude":
        raise InputError("--scenario epmc is autonomous (no force): give --amplitude")
    return given


def _harmonics_arg(text: str):
    """``--harmonics``: ``auto`` or an integer (checked against the solver's bound later)."""
    if text == "auto":
        return text
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer or 'auto', got {text!r}") from None


def _harmonics(args, auto: bool = False):
    """``--harmonics`` within the solver's bound (the PLL's is its sampling, 63 by default);
    ``auto`` only where ``auto`` says it applies (``nfa solve --solver hb``). ``--tol`` (when the
    subcommand has it) only with ``auto``."""
    from hb.refine import AUTO_TOL, check_tol

    tol = getattr(args, "tol", None)
    if tol is not None:
        check_tol("--tol", tol)
    if args.harmonics == "auto":
        if not auto:
            raise InputError(f"--harmonics auto applies to nfa solve --solver hb only (shooting and the PLL "
                             f"extract N_h harmonics from a time history: their error does not depend on "
                             f"it), got nfa {args.command} --solver {args.solver}")
        return "auto", AUTO_TOL if tol is None else tol
    if tol is not None:
        raise InputError(f"--tol applies only with --harmonics auto, got --harmonics {args.harmonics}")
    if args.solver == "pll":
        steps = REGISTRY["pll"].load().ExperimentOptions().pll.steps_per_period
        return check_int("--harmonics", args.harmonics, 1, steps // 2 - 1)
    return check_harmonics("--harmonics", args.harmonics)


def _harmonics_and_tol(args) -> tuple:
    """``(harmonics, extra)``: ``--harmonics`` (``"auto"`` for hb) and, with ``auto``, the
    solve keyword ``tol``."""
    harmonics = _harmonics(args, auto=args.solver == "hb")
    if isinstance(harmonics, tuple):
        return harmonics[0], {"tol": harmonics[1]}
    return harmonics, {}


def cmd_systems(args) -> int:
    for name, p in PRESETS.items():
        params = ", ".join(f"{k}={v:g}" for k, v in p.defaults.items())
        tag = "paper Table 2" if p.paper else "beyond the paper"
        print(f"{name:12s} {p.description} [{tag}]\n{'':12s} {params}")
    print("\nshakers (--shaker NAME, override with --set shaker.NAME=VALUE):")
    for name, s in SHAKER_PRESETS.items():
        vals = ", ".join(f"{k}={getattr(s, k):g}" for k in ("m_a", "k_s1", "c_s1", "R", "L", "G", "k_s2", "c_s2", "G_A"))
        print(f"{name:18s} {vals}")
    return 0


APPROXIMATIONS = {
    "first": "first order (paper Section 5)",
    "with-mean": "first order plus mean (contact gap; beyond the paper)",
    "second": "second order, phase resonance at harmonics 1 and 3 (Duffing, Eqs. 57-60)",
    "second-fundamental": "second order, phase resonance at the fundamental only (Duffing, Eqs. 57-60)",
}


def cmd_analytic(args) -> int:
    system, _ = build_system(args)
    X = check_level("--amplitude", args.amplitude)
    rec = {"system": system.name, "approximation": APPROXIMATIONS[args.approximation], "amplitude": X}
    with collected_warnings() as caught:
        rec.update(_approximation(system, X, args.approximation))
    _note_warnings(rec, caught)
    rec["parameters"] = dict(system.parameters)
    if args.json:
        print(dump_json(rec))
    else:
        state = "" if rec["valid"] else "  (outside the formula's range of validity)"
        note = f"  ({rec['warnings']})" if "warnings" in rec else ""
        print(f"{system.name}, {rec['approximation']}: X1 = {X:g} m  omega = {rec['omega']:.10g} rad/s  "
              f"zeta = {rec['zeta']:.10g}  F = {rec['force']:.10g} N{state}{note}")
    return 0


def _approximation(system, X: float, approximation: str) -> dict:
    """The ``nfa analytic`` values of ``approximation`` (a key of APPROXIMATIONS) at X1 = ``X``."""
    from compare import analytic

    Xa = np.array([X])
    if approximation.startswith("second"):
        resonant = (1, 3) if approximation == "second" else (1,)
        so = analytic.duffing_second_order(system, Xa, resonant=resonant)
        return dict(omega=float(so.omega[0]), zeta=float(so.zeta[0]), force=float(so.F1[0]),
                    valid=bool(so.converged[0]), F3c=float(so.F3c[0]), F3s=float(so.F3s[0]),
                    X3c=float(so.X3c[0]), X3s=float(so.X3s[0]))
    solve = analytic.first_order if approximation == "first" else analytic.contact_first_order_with_mean
    fo = solve(system, Xa)
    return dict(omega=float(fo.omega[0]), zeta=float(fo.zeta[0]), force=float(fo.force[0]),
                valid=bool(fo.valid[0]), mean=float(fo.mean[0]))


def _num(v, spec=".3g") -> str:
    return "n/a" if v is None or not np.isfinite(v) else format(v, spec)


# nfa solve warns when a record's error estimate exceeds this (relative, omega or zeta)
WARN_ESTIMATE = 1e-3


def _print_estimate(rec) -> None:
    """The error estimate line of ``nfa solve``, and a warning line when it exceeds WARN_ESTIMATE."""
    est, how = rec.get("error_estimate"), rec["settings"].get("error_estimate_method")
    if est is None:
        if how:
            print(f"  error estimate: {how}")
        return
    print(f"  error estimate (relative): omega {_num(est['omega'], '.2e')}  zeta {_num(est['zeta'], '.2e')}"
          f"  ({how})")
    big = {k: v for k, v in est.items() if v is None or not v <= WARN_ESTIMATE}
    if big:
        hint = "; --harmonics auto --tol T raises N_h until it is below T" if rec["solver"] == "hb" else ""
        print(f"  warning: the error estimate exceeds {WARN_ESTIMATE:g} in "
              + " and ".join(f"{k} ({_num(v, '.2e')})" for k, v in big.items()) + hint)


# What "stable" is of, where it is not the structure under a fixed drive
STABILITY_OF = {"ec": " (the closed loop with the shaker, voltage held)",
                "epmc": " (the orbit of the EPMC's self-excited autonomous flow)"}


def _print_solution(rec, why=""):
    """The human output of ``nfa solve``; ``why``: the failed solve's reason beyond its status."""
    z = rec["zeta"]
    head = f"{rec['system']} [{rec['solver']}, {rec['scenario']}, N_h={rec['harmonics']}]"
    if not rec["converged"]:   # the verdict first; the numbers are the last iterate, not an answer
        print(f"{head}: NOT CONVERGED: {rec['status']}" + (f": {why}" if why else ""))
        if rec["omega"] is None or not np.isfinite(rec["omega"]):
            print("  no last iterate: the solver ended without an orbit")
        else:
            print(f"  last iterate (not an answer): X1 = {_num(rec['amplitude'], '.10g')} m  omega = "
                  f"{rec['omega']:.12g} rad/s  F1 = {_num(rec['force_amplitude'], '.10g')} N  "
                  f"residual {_num(rec['residual'])}")
            _print_estimate(rec)
        return
    print(f"{head}: X1 = {rec['amplitude']:.10g} m  omega = {rec['omega']:.12g} rad/s  "
          f"F1 = {rec['force_amplitude']:.10g} N")
    if "zeta_epmc_mode" in rec:
        print(f"  zeta: EPMC mode {rec['zeta_epmc_mode']:.10g}  (xi = {rec['xi']:.10g} 1/s)")
    if z:
        print(f"  zeta: EPMC {z['epmc']:.10g}  modal {z['modal']:.10g}  FRF {z['frf']:.10g}")
    note = f"  ({rec['warnings']})" if "warnings" in rec else ""
    of = STABILITY_OF.get(rec["scenario"], "")
    print(f"  status: {rec['status']}  residual {rec['residual']:.3g}  stable {rec['stable']}{of}{note}")
    _print_estimate(rec)
    info = rec["settings"].get("pll_stability")
    if info is not None:
        held = "amplitude" if info["mode"] == "amplitude" else "force"
        verdict = (f"None ({info['message']})" if rec["pll_stable"] is None else
                   f"{rec['pll_stable']}  max |mu| {info['spectral_radius']:.6g}")
        design = f" ({info['gains']['design']} gains)" if "gains" in info else ""
        print(f"  PLL holding the {held}{design}: pll_stable {verdict}")


def cmd_solve(args) -> int:
    _supported(args)
    system, shaker = build_system(args)
    level = _level(args)
    harmonics, extra = _harmonics_and_tol(args)
    if not REGISTRY[args.solver].continuation:   # the PLL: the orbit its stepped test locks onto
        if args.branch is not None or args.near_omega is not None:
            raise InputError(f"--branch and --near-omega choose an orbit of a curve; --solver {args.solver} has none")
        solver = REGISTRY[args.solver].load()
        with collected_warnings() as caught:
            sol = solver.solve_point(system, scenario=args.scenario, harmonics=harmonics, shaker=shaker, **level)
            rec = solution_record(sol, system)
        _note_warnings(rec, caught)
        print(dump_json(rec)) if args.json else _print_solution(rec, sol.reason)
        return 0 if sol.converged else 1
    if args.branch is not None:
        check_int("--branch", args.branch, 1)
    if args.near_omega is not None:
        check_level("--near-omega", args.near_omega)
    (kind, value), = level.items()
    with collected_warnings() as caught:
        cat = orbits_at(args.solver, system, kind, value, scenario=args.scenario, harmonics=harmonics,
                        shaker=shaker, announce=_announce, **extra)
        if not cat.orbits:
            return _no_orbit(args, system, cat)
        orbit = cat.pick(args.branch, args.near_omega)
        sol = orbit.solution
        if args.solver == "shooting" and args.scenario == "baseline" and sol.converged:
            # would a PLL holding this level hold this orbit (the closed loop's multipliers)
            sol = _with_pll(system, sol, kind)
            orbit = replace(orbit, solution=sol)
        rec = _orbit_record(cat, orbit, system)
    _note_warnings(rec, caught)
    print(dump_json(rec)) if args.json else _print_solution(rec, sol.reason)
    return 0 if sol.converged else 1


def _with_pll(system, sol, kind: str):
    """``sol`` with the closed-loop multipliers of a PLL holding its level (``kind``: X1 with the
    amplitude loop, else F1; ``shooting.pll.stability``)."""
    mode = "amplitude" if kind == "amplitude" else "force"
    return REGISTRY["pll"].load().with_pll_stability(system, sol, mode=mode)


def _announce(line: str) -> None:
    """Where a command follows a whole curve first (seconds, minutes on a large structure), say
    so on stderr when it is a terminal (a script reading stderr gets errors only)."""
    if sys.stderr.isatty():
        print(f"nfa: {line}", file=sys.stderr, flush=True)


def _orbit_record(cat, orbit, system) -> dict:
    """``solution_record`` of one orbit of a level, with its place among them."""
    rec = solution_record(orbit.solution, system)
    rec.update(multiplicity=cat.multiplicity, branch=orbit.branch)
    return rec


def _no_orbit(args, system, cat) -> int:
    """A level no orbit reaches: one line that says so and the reachable range; exit 1."""
    line = cat.unreachable()
    if args.json:
        print(dump_json({"system": system.name, "solver": args.solver, "scenario": args.scenario,
                         "converged": False, "status": "no orbit at this level", "message": line,
                         "multiplicity": 0}))
    else:
        print(f"{system.name} [{args.solver}, {args.scenario}]: NO ORBIT: {line}")
    return 1


def cmd_orbits(args) -> int:
    """``nfa orbits``: every phase-resonant orbit of one level."""
    _supported(args)
    if not REGISTRY[args.solver].continuation:
        raise InputError(f"--solver {args.solver} has no curve to list orbits on (use hb or shooting)")
    system, shaker = build_system(args)
    level = _level(args)
    harmonics, extra = _harmonics_and_tol(args)
    (kind, value), = level.items()
    with collected_warnings() as caught:
        cat = orbits_at(args.solver, system, kind, value, scenario=args.scenario, harmonics=harmonics,
                        shaker=shaker, announce=_announce, **extra)
        listed = [replace(o, solution=_with_pll(system, o.solution, kind))
                  if args.solver == "shooting" and args.scenario == "baseline" and o.solution.converged else o
                  for o in cat.orbits]
        recs = [_orbit_record(cat, o, system) for o in listed]
    note = warning_note(caught)
    if args.json:
        out = {"system": system.name, "solver": args.solver, "scenario": args.scenario, "level": {kind: value},
               "multiplicity": cat.multiplicity, "curve": cat.curve.describe(), "covered": cat.curve.covered,
               "orbits": recs}
        if not recs:
            out["message"] = cat.unreachable()
        if note:
            out["warnings"] = note
        print(dump_json(out))
    else:
        print(f"{system.name} [{args.solver}, {args.scenario}, N_h={harmonics}]: {cat.multiplicity} "
              f"phase-resonant orbit(s) with {SYMBOLS[kind]} = {value:g} {UNITS[kind]}")
        print(f"  curve: {cat.curve.describe()}")
        if not recs:
            print(f"  {cat.unreachable()}")
        else:
            print(f"  {'branch':>6s} {'X1 [m]':>12s} {'omega [rad/s]':>14s} {'F1 [N]':>12s} {'zeta EPMC':>11s} "
                  f"{'zeta modal':>11s} {'zeta FRF':>11s} {'stable':>7s} {'PLL':>6s}  status")
        for r in recs:
            # an EPMC orbit has no force for the identifiers: its own modal damping under "zeta EPMC"
            z = r["zeta"] or ({"epmc": r["zeta_epmc_mode"]} if r.get("zeta_epmc_mode") is not None else {})
            print(f"  {r['branch']:6d} {r['amplitude']:12.6g} {r['omega']:14.8g} {r['force_amplitude']:12.6g} "
                  f"{z.get('epmc', float('nan')):11.4g} {z.get('modal', float('nan')):11.4g} "
                  f"{z.get('frf', float('nan')):11.4g} {str(r['stable']):>7s} {str(r['pll_stable']):>6s}  {r['status']}")
        if note:
            print(f"  ({note})")
    return 0 if recs and all(r["converged"] for r in recs) else 1


def _backbone(args, system, shaker, harmonics, grid):
    """The whole curve (``grid`` None: :func:`compare.orbits.curve`, both ends joined) or one
    point solve per amplitude of ``grid``; returns ``(branch, pieces, curve)``: ``pieces`` names
    the continuation each point came from ("up", "down" reversed; "grid")."""
    from systems import Branch, Status

    from .orbits import curve

    progress = (lambda line: print(line, file=sys.stderr, flush=True)) if not args.quiet else None
    if grid is None:
        c = curve(args.solver, system, scenario=args.scenario, harmonics=harmonics, shaker=shaker,
                  progress=progress)
        sols = c.orbits()
        n_up = sum(s.converged for s in c.up)
        stop = Status.TARGET_REACHED if c.covered else (c.down or c.up).stop
        return (Branch(solutions=tuple(sols), stop=stop, message=c.describe()),
                ["up"] * n_up + ["down"] * (len(sols) - n_up), c)
    solver = REGISTRY[args.solver].load()
    sols, guess, failed, first_why = [], None, [], ""
    for i, X in enumerate(grid):
        sol = solver.solve_point(system, amplitude=float(X), scenario=args.scenario,
                                 harmonics=harmonics, shaker=shaker, guess=guess)
        why = "" if sol.converged else sol.reason
        if progress:  # a failed point: its verdict and reason, not its last iterate's numbers
            progress(f"[{i + 1}/{len(grid)}] X1 = {X:.6g} m: "
                     + (f"omega = {sol.omega:.8g} rad/s, {sol.status.value}" if sol.converged else
                        f"NOT CONVERGED: {sol.status.value}" + (f": {why}" if why else "")))
        sols.append(sol)
        if sol.converged:
            guess = sol
        else:   # marked in the table; the next point starts from the last orbit that converged
            failed.append(f"{X:g}")
            first_why = first_why or why
    message = ("all grid amplitudes solved" if not failed else
               f"{len(failed)} of {len(grid)} grid points did not converge (X1 = {', '.join(failed)} m)"
               + (f"; at X1 = {failed[0]} m: {first_why}" if first_why else ""))
    return (Branch(solutions=tuple(sols), stop=Status.TARGET_REACHED if not failed else Status.MAX_ITERATIONS,
                   message=message), ["grid"] * len(sols), None)


def cmd_backbone(args) -> int:
    if not REGISTRY[args.solver].continuation and args.amplitudes is None:  # the PLL
        raise InputError("--solver pll has no continuation: give --amplitudes START:STOP:COUNT "
                         "(one PLL test per amplitude), or run a stepped test with nfa pll")
    _supported(args)
    system, shaker = build_system(args)
    harmonics = _harmonics(args)
    grid = (None if args.amplitudes is None
            else parse_range(args.amplitudes, bytes_each=record_bytes(system.n_dof, harmonics)))
    csv_path = check_output_file("--csv", args.csv, (".csv",)) if args.csv is not None else None
    with collected_warnings() as caught:
        branch, pieces, c = _backbone(args, system, shaker, harmonics, grid)
        recs = [dict(solution_record(s, system), piece=p) for s, p in zip(branch, pieces)]
    message = "; ".join(m for m in (branch.message, warning_note(caught)) if m)
    ok = all(r["converged"] for r in recs) and (c.covered if c is not None else True)
    junction = None if c is None or c.junction is None else {"amplitude": c.junction.amplitude,
                                                             "omega": c.junction.omega}
    if csv_path is not None:
        _write_csv(csv_path, recs)
    if args.json:
        print(dump_json({"system": system.name, "solver": args.solver, "scenario": args.scenario,
                         "stop": branch.stop.value, "message": message, "covered": ok,
                         "junction": junction, "harmonics": c.harmonics if c is not None else harmonics,
                         "points": recs}))
    else:
        print(f"{'X1 [m]':>12s} {'omega [rad/s]':>14s} {'F1 [N]':>12s} {'zeta EPMC':>12s} "
              f"{'zeta modal':>12s} {'zeta FRF':>12s}  status")
        for k, r in enumerate(recs):
            if k and r["piece"] == "down" and recs[k - 1]["piece"] == "up":
                print("  --- " + ("the junction: from here the continuation from the large-amplitude end, "
                                  "reversed" if junction else "a gap: the continuation from the "
                                  "large-amplitude end, reversed, does not meet the one above") + " ---")
            if not r["converged"]:   # its numbers are a last iterate, not an answer
                X = f"{grid[k]:12.6g}" if grid is not None else f"{'':12s}"
                print(f"{X} NOT CONVERGED: {r['status']}")
                continue
            z = r["zeta"] or {"epmc": r.get("zeta_epmc_mode", float("nan"))}
            print(f"{r['amplitude']:12.6g} {r['omega']:14.8g} {r['force_amplitude']:12.6g} "
                  f"{z.get('epmc', float('nan')):12.6g} {z.get('modal', float('nan')):12.6g} "
                  f"{z.get('frf', float('nan')):12.6g}  {r['status']}")
        if c is not None and c.harmonics != harmonics:
            print(f"followed at N_h = {c.harmonics}: at N_h = {harmonics} the two ends of the curve do not meet")
        print(f"stopped: {branch.stop.value}. {message}")
    return 0 if ok else 1


def cmd_report(args) -> int:
    from .outputs import ReportDir

    say = lambda line: print(line, flush=True)  # noqa: E731
    if args.system is not None:
        return _system_report(args, say)
    if args.set:
        raise InputError("--set applies to nfa report --system only")
    with ReportDir(args.out) as target:  # checked and locked before the minutes of work
        from compare.crosscheck import FULL, QUICK
        from compare.report import build, write

        report = build(QUICK if args.quick else FULL, progress=say)
        out = write(report, target, progress=say)
    print(f"report in {out}/index.html and {out}/summary.md")
    print(report.summary_line())
    return 0 if report.ok else 1


def _system_report(args, say) -> int:
    from compare import system_report
    from .outputs import ReportDir

    system, _ = build_system(args)   # the file (or preset) is checked before the directory
    with ReportDir(args.out) as target:
        rep = system_report.build(system, points=4 if args.quick else system_report.POINTS, progress=say)
        out = system_report.write(rep, target)
    print(f"report in {out}/index.html and {out}/summary.md")
    print(rep.summary_line())
    return 0 if rep.ok else 1


def cmd_crosscheck(args) -> int:
    from compare.crosscheck import FULL, QUICK, run_caseset
    from compare.convergence import study

    if args.system not in ("duffing", "contact", "jenkins"):
        raise InputError(f"crosscheck covers the paper's systems duffing, contact, jenkins; got {args.system!r}")
    plan = QUICK if args.quick else FULL
    rate = study(args.system, plan.convergence_harmonics).algebraic_rate
    cs = run_caseset(args.system, args.scenario, plan, rate=rate)
    # the largest difference with the tolerance at that same point; the worst margin and its X1
    print(f"{'kind':22s} {'quantity':34s} {'max diff':>10s} {'tol there':>10s} {'at X1 [m]':>10s} "
          f"{'worst margin':>12s} {'at X1 [m]':>10s} {'points':>6s}  result")
    for c in cs.checks:
        print(f"{c.kind:22s} {c.quantity:34s} {c.value:10.3g} {c.value_tolerance:10.3g} {c.value_amplitude:10.4g} "
              f"{c.margin:12.3g} {c.worst_amplitude:10.4g} {c.n_points:6d}  {'pass' if c.passed else 'FAIL'}")
    for e in cs.estimates:
        print(f"hb truncation error ({e.quantity}, not a check): hb - shooting {e.measured:.3g} at X1 = "
              f"{e.amplitude:.4g} m, hb's own estimate there {e.estimate:.3g}")
    for note in cs.notes:
        print(f"note: {note}")
    bad = sum(not c.passed for c in cs.checks)
    print(f"{args.system}/{args.scenario}: {len(cs.checks) - bad}/{len(cs.checks)} cross-checks passed")
    return 0 if bad == 0 else 1


def _write_csv(path, recs):
    import csv

    cols = ["amplitude", "omega", "force_amplitude", "zeta_epmc", "zeta_modal", "zeta_frf", "converged", "residual"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in recs:
            z = r["zeta"]
            w.writerow([r["amplitude"], r["omega"], r["force_amplitude"], z.get("epmc"), z.get("modal"),
                        z.get("frf"), r["converged"], r["residual"]])


def _common(p, solver: bool):
    add_system_arguments(p)
    p.add_argument("--json", action="store_true", help="machine-readable output")
    if solver:
        p.add_argument("--solver", choices=SOLVERS, default="hb")
        p.add_argument("--scenario", choices=ALL_SCENARIOS, default="baseline")
        p.add_argument("--harmonics", type=_harmonics_arg, default=15,
                       help="harmonics N_h (default 15, as in the paper); nfa solve --solver hb: also auto")
        p.add_argument("--shaker", choices=sorted(SHAKER_PRESETS), help="shaker preset for --scenario ec")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="nfa", description="Nonlinear force appropriation: phase-resonant orbits, "
                     "simulated PLL tests and damping identification.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("systems", help="list presets and their parameters").set_defaults(func=cmd_systems)

    p = sub.add_parser("analytic", help="first-order approximation (paper Section 5) at one amplitude")
    _common(p, solver=False)
    p.add_argument("--amplitude", type=float, required=True, help="fundamental amplitude X1, m")
    p.add_argument("--approximation", choices=APPROXIMATIONS, default="first",
                   help="first (default), with-mean (contact gap), second or second-fundamental (Duffing)")
    p.set_defaults(func=cmd_analytic)

    p = sub.add_parser("solve", help="one phase-resonant orbit")
    _common(p, solver=True)
    p.add_argument("--amplitude", type=float, help="fundamental displacement amplitude X1 at the drive DOF, m")
    p.add_argument("--force", type=float, help="fundamental force amplitude F1, N")
    p.add_argument("--voltage", type=float, help="fundamental voltage amplitude, V (ec scenario)")
    p.add_argument("--tol", type=float, help="with --harmonics auto: hb's relative error estimate in omega "
                   "and zeta to reach (default 1e-5; 1e-10..0.1)")
    p.add_argument("--branch", type=int, metavar="K",
                   help="the K-th orbit of this level (nfa orbits lists them; default 1, the primary)")
    p.add_argument("--near-omega", type=float, metavar="W", help="the orbit of this level nearest to W rad/s")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("orbits", help="every phase-resonant orbit of one level, with its branch number")
    _common(p, solver=True)
    p.add_argument("--amplitude", type=float, help="fundamental displacement amplitude X1 at the drive DOF, m")
    p.add_argument("--force", type=float, help="fundamental force amplitude F1, N")
    p.add_argument("--voltage", type=float, help="fundamental voltage amplitude, V (ec scenario)")
    p.add_argument("--tol", type=float, help="with --harmonics auto (hb): as for nfa solve")
    p.set_defaults(func=cmd_orbits)

    p = sub.add_parser("backbone", help="phase-resonance backbone (continuation, or a grid of amplitudes)")
    _common(p, solver=True)
    p.add_argument("--amplitudes", metavar="START:STOP:COUNT", help="grid of X1 values (default: continuation)")
    p.add_argument("--csv", metavar="FILE", help="also write the table as CSV")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=cmd_backbone)

    add_pll_parser(sub)

    p = sub.add_parser("report", help="the validation report: every case, cross-check, finding and figure")
    p.add_argument("--out", default="report",
                   help="output directory: absent, empty, or an earlier report (replaced atomically; "
                        "default ./report)")
    p.add_argument("--quick", action="store_true", help="smaller grids")
    p.add_argument("--system", metavar="FILE",
                   help="the report of one structure instead (a system file or preset name): hb, its "
                        "refinement and shooting on a grid of amplitudes, the identifiers against the "
                        "nonlinear mode (compare/system_report.py)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="with --system: as for solve")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("crosscheck", help="the cross-check table of one system and scenario")
    p.add_argument("system", help="duffing, contact or jenkins")
    p.add_argument("--scenario", choices=SCENARIOS, default="baseline")
    p.add_argument("--quick", action="store_true", help="smaller grids")
    p.set_defaults(func=cmd_crosscheck)

    add_study_parser(sub)
    return parser


class Interrupted(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C's KeyboardInterrupt so that the same cleanup runs."""

    signum = signal.SIGTERM


def _raise_interrupted(signum, frame):
    raise Interrupted()


@contextlib.contextmanager
def _sigterm_interrupts():
    """SIGTERM raises :class:`Interrupted` in the main thread while ``main`` runs."""
    try:
        previous = signal.signal(signal.SIGTERM, _raise_interrupted)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _quiet_stdout() -> None:
    """After a broken pipe: send what Python still flushes at exit to /dev/null."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # no real file descriptor (a test's capture)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


def _one_line(exc) -> str:
    """The message of ``exc`` on one line (an argument can hold a newline)."""
    return str(exc).replace("\r", "\\r").replace("\n", "\\n")


def main(argv=None) -> int:
    try:
        with _sigterm_interrupts():
            args = build_parser().parse_args(argv)
            return args.func(args)
    except InputError as exc:
        print(f"nfa: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print("nfa: interrupted", file=sys.stderr)
        return 128 + int(getattr(exc, "signum", signal.SIGINT))
    except BrokenPipeError:
        _quiet_stdout()
        return 128 + signal.SIGPIPE
    except (np.linalg.LinAlgError, ArithmeticError) as exc:
        # a solver step numpy could not take (a singular linear guess without damping, ...):
        # an honest failure, exit 1, not a traceback
        print(f"nfa: the computation failed: {type(exc).__name__}: {_one_line(exc)}", file=sys.stderr)
        return 1
    except SystemExit as exc:  # --help
        return int(exc.code or 0)


if __name__ == "__main__":
    sys.exit(main())
