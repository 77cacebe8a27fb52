"""The task of a study: one pure function of one parameter row (:func:`run_task`).

A row's system and shaker are built the way ``nfa ... --set NAME=VALUE`` builds them
(:func:`compare.cli_common.build_system`), so an unknown name or a refused value fails with the
same message; the solves call the same library functions as ``nfa solve``, ``nfa backbone``,
``nfa pll`` and ``nfa crosscheck``. :func:`prepare` does everything but the solve; it also runs
in Python on the probe rows before the study starts (:func:`compare.study.spec.load`).

Each task returns its output rows: one for ``solve`` and ``crosscheck``, one per point of the
backbone (the point that stopped it included) and per PLL level. A solution that did not
converge keeps its status, residual and message and leaves omega, X1, F1 and zeta empty (a number
from a failed solve is not an answer); a task that raised is one row with status ``error: ...``.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

from systems import InputError
from systems.errors import check_int
from systems.limits import MAX_LEVELS, PLL_LEVEL_BYTES, check_harmonics, check_level, record_bytes
from systems.scenarios import SCENARIOS, amplitude_range

from ..cli_common import build_system, collected_warnings, parse_range, solution_record, warning_note
from ..solvers import REGISTRY

_SOLUTION = ("X1", "omega", "F1", "zeta_epmc", "zeta_modal", "zeta_frf")
_VERDICT = ("converged", "status", "residual", "message", "warnings")
# the output columns of each task kind, after the inputs
OUTPUTS = {
    "solve": _SOLUTION + _VERDICT,
    "backbone": ("point",) + _SOLUTION + _VERDICT,
    "pll": ("point", "level") + _SOLUTION + _VERDICT,
    "crosscheck": ("checks", "failed", "converged", "status", "message"),
}
LEVELS = ("amplitude", "force", "voltage")
PAPER = ("duffing", "contact", "jenkins")


@dataclass(frozen=True, kw_only=True)
class Prepared:
    """One row made ready: the system and shaker, the solver's name and its keywords."""

    system: object
    shaker: object
    options: dict
    call: dict


def _choice(name, value, allowed):
    if value not in allowed:
        raise InputError(f"{name} must be one of {', '.join(allowed)}, got {value!r}")
    return value


def _merged(study, row) -> tuple[dict, dict]:
    """``(options, overrides)`` of a row: the fixed options with the varied ones on top, and the
    ``[set]`` overrides with the varied parameters on top."""
    from .spec import OPTIONS

    varied = {k: v for k, v in row.items() if k != "draw"}
    options = {**study.options, **{k: v for k, v in varied.items() if k in OPTIONS[study.task]}}
    overrides = {**study.fixed, **{k: v for k, v in varied.items() if k not in OPTIONS[study.task]}}
    return options, overrides


def _harmonics(solver: str, value) -> int:
    if solver == "pll":
        steps = REGISTRY["pll"].load().ExperimentOptions().pll.steps_per_period
        return check_int("harmonics", value, 1, steps // 2 - 1)
    return check_harmonics("harmonics", value)


def _range(name, value, min_count, max_count, bytes_each, what):
    a, b, n = value
    return parse_range(f"{a!r}:{b!r}:{n}", name, min_count=min_count, max_count=max_count,
                       bytes_each=bytes_each, what=what)


def prepare(study, row: dict) -> Prepared:
    """Check and build ``row`` of ``study`` (``InputError`` naming the option or parameter)."""
    o, overrides = _merged(study, row)
    task = study.task
    if task == "crosscheck":
        if study.system not in PAPER:
            raise InputError(f"crosscheck covers the paper's systems {', '.join(PAPER)}; got {study.system!r}")
        scenario = _choice("scenario", o.get("scenario", "baseline"), SCENARIOS)
        return Prepared(system=None, shaker=None, options=o,
                        call=dict(scenario=scenario, quick=bool(o.get("quick", True))))
    scenario = _choice("scenario", o.get("scenario", "baseline"), SCENARIOS) if task != "pll" else "baseline"
    args = SimpleNamespace(system=study.system, scenario=scenario, shaker=o.get("shaker"),
                           set=[f"{k}={v!r}" for k, v in overrides.items()])
    system, shaker = build_system(args)
    if task == "solve":
        solver = _choice("solver", o.get("solver", "hb"), tuple(REGISTRY))
        given = [k for k in LEVELS if k in o]
        if len(given) != 1:
            raise InputError("give exactly one of amplitude, force, voltage (in [options] or [vary])")
        level, = given
        if not REGISTRY[solver].supports(scenario, level):
            raise InputError(f"solver {solver!r} does not take {level} in scenario {scenario!r}")
        call = dict(solver=solver, scenario=scenario, harmonics=_harmonics(solver, o.get("harmonics", 15)),
                    **{level: check_level(level, o[level])})
    elif task == "backbone":
        solver = _choice("solver", o.get("solver", "hb"), tuple(REGISTRY))
        harmonics = _harmonics(solver, o.get("harmonics", 15))
        grid = None
        if "amplitudes" in o:
            grid = tuple(float(x) for x in _range("amplitudes", o["amplitudes"], 2, 10_000,
                                                   record_bytes(system.n_dof, harmonics), "solution records"))
        elif not REGISTRY[solver].continuation:
            raise InputError(f"solver {solver!r} has no continuation: give amplitudes = [start, stop, count]")
        call = dict(solver=solver, scenario=scenario, harmonics=harmonics, grid=grid)
    else:
        call = _prepare_pll(o, shaker)
    return Prepared(system=system, shaker=shaker, options=o, call=call)


def _prepare_pll(o: dict, shaker) -> dict:
    from ..pll_cli import lock_tolerances

    mode = _choice("mode", o.get("mode", "voltage" if shaker is not None else "force"),
                   ("force", "voltage", "amplitude"))
    if mode == "voltage" and shaker is None:
        raise InputError("mode voltage needs a shaker (shaker = NAME): the level is its voltage")
    if mode == "force" and shaker is not None:
        raise InputError("mode force is not available with a shaker: use mode voltage or amplitude")
    if "levels" not in o:
        raise InputError("task pll needs levels = [start, stop, count] in [options]")
    levels = tuple(float(x) for x in _range("levels", o["levels"], 1, MAX_LEVELS, PLL_LEVEL_BYTES,
                                            "time histories"))
    lock = lock_tolerances(SimpleNamespace(noise=o.get("noise"), settle_tol=o.get("settle_tol")))
    pll = REGISTRY["pll"].load()
    options = pll.ExperimentOptions(seed=check_int("seed", o.get("seed", 0), 0),
                                    harmonics=_harmonics("pll", o.get("harmonics", 15)), **lock)
    return dict(mode=mode, levels=levels, options=options)


def _why(sol) -> str:
    why = sol.settings.get("time_check", "")
    return "" if why == "passed" or why.startswith("not run") else why


def _solution_row(sol, system, caught=()) -> dict:
    rec = solution_record(sol, system)
    row = {"converged": bool(sol.converged), "status": rec["status"], "residual": rec["residual"],
           "message": _why(sol), "warnings": warning_note(caught)}
    if sol.converged:  # the numbers of a failed solve are not an answer
        z = rec["zeta"]
        row.update(X1=rec["amplitude"], omega=rec["omega"], F1=rec["force_amplitude"],
                   zeta_epmc=z.get("epmc"), zeta_modal=z.get("modal"), zeta_frf=z.get("frf"))
    return row


def _solve(p: Prepared) -> list[dict]:
    c = dict(p.call)
    solver = REGISTRY[c.pop("solver")].load()
    with collected_warnings() as caught:
        sol = solver.solve_point(p.system, shaker=p.shaker, **c)
        row = _solution_row(sol, p.system)
    row["warnings"] = warning_note(caught)
    return [row]


def _backbone(p: Prepared) -> list[dict]:
    c = p.call
    solver = REGISTRY[c["solver"]].load()
    kw = dict(scenario=c["scenario"], harmonics=c["harmonics"], shaker=p.shaker)
    rows = []
    with collected_warnings() as caught:
        if c["grid"] is None:
            lo, hi = amplitude_range(p.system)
            branch = solver.continuation(p.system, start_amplitude=lo, stop_amplitude=hi, **kw)
            rows = [_solution_row(s, p.system) for s in branch]
            if not branch.stop.ok:  # why the branch ended, as a row of its own
                rows.append({"converged": False, "status": branch.stop.value, "message": branch.message})
        else:
            guess = None
            for X in c["grid"]:
                sol = solver.solve_point(p.system, amplitude=X, guess=guess, **kw)
                rows.append(_solution_row(sol, p.system))
                if not sol.converged:  # as nfa backbone: the grid stops at the first failure
                    break
                guess = sol
    note = warning_note(caught)
    for i, r in enumerate(rows):
        r.update(point=i, warnings=note)
    return rows


def _pll(p: Prepared) -> list[dict]:
    c = p.call
    pll = REGISTRY["pll"].load()
    with collected_warnings() as caught:
        run = pll.run_experiment(p.system, list(c["levels"]), mode=c["mode"], shaker=p.shaker,
                                 options=c["options"])
        rows = []
        for i, lv in enumerate(run.levels):
            row = {"converged": bool(lv.status.ok), "status": lv.status.value, "message": lv.message}
            if lv.solution is not None:
                sol_row = _solution_row(lv.solution, p.system)
                sol_row.update(converged=bool(lv.status.ok), status=lv.status.value, message=lv.message)
                row = sol_row
            row.update(point=i, level=lv.level)
            rows.append(row)
    note = warning_note(caught)
    for r in rows:
        r["warnings"] = note
    return rows


def _crosscheck(study, p: Prepared) -> list[dict]:
    from ..convergence import study as convergence_study
    from ..crosscheck import FULL, QUICK, run_caseset

    plan = QUICK if p.call["quick"] else FULL
    rate = convergence_study(study.system, plan.convergence_harmonics).algebraic_rate
    cs = run_caseset(study.system, p.call["scenario"], plan, rate=rate)
    bad = [c for c in cs.checks if not c.passed]
    return [{"checks": len(cs.checks), "failed": len(bad), "converged": not bad,
             "status": "passed" if not bad else f"{len(bad)} of {len(cs.checks)} cross-checks failed",
             "message": "; ".join(f"{c.kind} {c.quantity}" for c in bad)}]


def run_task(study, row: dict) -> list[dict]:
    """The output rows of task ``row`` of ``study`` (module docstring); never raises for a
    failed computation: that is a row with status ``error: <type>: <message>``."""
    try:
        p = prepare(study, row)
        if study.task == "solve":
            return _solve(p)
        if study.task == "backbone":
            return _backbone(p)
        if study.task == "pll":
            return _pll(p)
        return _crosscheck(study, p)
    except Exception as exc:  # noqa: BLE001 - a study records the failure and goes on
        text = str(exc).splitlines()[0] if str(exc) else ""
        return [{"converged": False, "status": f"error: {type(exc).__name__}" + (f": {text}" if text else "")}]


def warm(study) -> None:
    """Compile (or load from numba's cache) the kernels the study's solvers run: one small solve
    each on the Duffing preset."""
    from systems import make_system

    solvers = {study.options.get("solver", "hb")}
    solvers |= {s for v in study.varied if v.name == "solver" for s in v.values}
    if study.task == "pll":
        solvers = {"pll"}
    elif study.task == "crosscheck":
        solvers = {"hb", "shooting", "pll"}
    duffing = make_system("duffing")
    for name in sorted(solvers):
        if name == "pll":
            REGISTRY["pll"].load().run_experiment(duffing, [0.01])
        else:
            REGISTRY[name].load().solve_point(duffing, amplitude=0.1, harmonics=3)
