"""The validation report: every case, check, finding and figure, written atomically.

``build(plan)`` runs the convergence study (per system), then every system x scenario with every
solver of the registry (:mod:`compare.solvers`, :mod:`compare.crosscheck`), then the findings
(:mod:`compare.findings`). ``write(report, out)`` renders ``index.html`` (self-contained but for
the PNG figures beside it), ``summary.md`` (pass/fail table and the measured discrepancies) and
``data/*.csv`` into a temporary directory next to ``out`` and swaps it in place only when
everything was written, so a failed run never leaves a half-written report where a good one was.
``out`` follows the rules of :class:`compare.outputs.ReportDir` (only an absent, empty or earlier
report directory is replaced; one run at a time); ``nfa report`` checks them before ``build``
starts.

The jobs run in worker processes that are terminated on an interrupt and die with the parent
(:mod:`compare.workers`).

Deterministic: fixed grids, no random numbers, no timestamps in the data files (timings are
reported in the summary only).
"""
from __future__ import annotations

import csv
import html
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from systems.scenarios import SCENARIOS

from . import branches, plots
from .cases import run_curves
from .convergence import study
from .crosscheck import FULL, Plan, evaluate, run_caseset
from .findings import SYSTEMS, all_findings
from .outputs import ReportDir
from .tolerances import REFERENCE_HARMONICS
from .workers import worker_pool


@dataclass(frozen=True, kw_only=True)
class Report:
    plan: Plan
    results: dict  # (system, scenario) -> CaseSet
    convergence: dict  # system -> Convergence
    findings: list
    seconds: dict = field(default_factory=dict)
    curves: object = None  # compare.cases.Curves of the Jenkins baseline curve, or None

    @property
    def checks(self) -> list:
        return [c for cs in self.results.values() for c in cs.checks]

    @property
    def failed(self) -> list:
        return [c for c in self.checks if not c.passed]

    @property
    def ok(self) -> bool:
        """At least one check ran and none failed (the exit status of ``nfa report``)."""
        return bool(self.checks) and not self.failed

    @property
    def notes(self) -> list:
        return [n for cs in self.results.values() for n in cs.notes]

    def summary_line(self) -> str:
        n, bad = len(self.checks), len(self.failed)
        na = sum(1 for n_ in self.notes if "not available" in n_)
        verdict = "FAIL" if bad else ("PASS" if n else "NO CHECKS RAN")
        return (f"nfa report: {verdict}: {n - bad}/{n} cross-checks passed, {bad} failed, "
                f"{na} solver/scenario combinations not available, {self.seconds.get('total', 0):.1f} s")


def _timed(fn, *args, **kw):
    """``fn(*args, **kw)`` in a worker: its result, its progress lines and its wall time."""
    lines = []
    t0 = time.perf_counter()
    out = fn(*args, progress=lines.append, **kw)
    return out, lines, time.perf_counter() - t0


def _pool():
    """Worker processes for the independent cases (one per core, at most two: the machine the
    report is promised on; None on one core: in-process). A context manager
    (:func:`compare.workers.worker_pool`). An injected registry of solvers crosses the process
    boundary: its entries are module paths (:mod:`compare.solvers`)."""
    return worker_pool(min(2, os.cpu_count() or 1))


def _run_all(pool, jobs, say, seconds):
    """Run ``jobs`` (label -> (fn, args, kw)), the costliest first; print each job's progress as
    it completes. Returns label -> result."""
    out = {}
    if pool is None:
        for label, (fn, args, kw) in jobs.items():
            say(label)
            out[label], lines, seconds[label] = _timed(fn, *args, **kw)
            for line in lines:
                say(line)
        return out
    futures = {pool.submit(_timed, fn, *args, **kw): label for label, (fn, args, kw) in jobs.items()}
    from concurrent.futures import as_completed

    for fut in as_completed(futures):
        label = futures[fut]
        out[label], lines, seconds[label] = fut.result()
        say(f"{label} ({seconds[label]:.1f} s)")
        for line in lines:
            say(line)
    return out


def build(plan: Plan = FULL, *, solvers=None, progress=None, systems=SYSTEMS, scenarios=SCENARIOS) -> Report:
    """Compute everything (see the module docstring). ``progress`` takes one line of text.

    The cases, the Jenkins curve organization and the convergence studies run as independent
    jobs in worker processes (two cores: about half the wall time); the checks, which need the
    measured convergence rates, are evaluated when all are in.
    """
    say = progress or (lambda line: None)
    t0 = time.perf_counter()
    seconds = {}
    with _pool() as pool:
        # one batch, the costliest first (measured): the winding Jenkins baseline (the PLL at its
        # light damping), the shaker cases (shooting with the shaker), the curve organization
        jobs = {}
        cost = {("jenkins", "baseline"): 0, "ec": 1}
        for name, scenario in sorted(((n, s) for n in systems for s in scenarios),
                                     key=lambda c: cost.get(c, cost.get(c[1], 3))):
            jobs[f"case {name}/{scenario}"] = (run_caseset, (name, scenario, plan), dict(solvers=solvers))
            if (name, scenario) == ("jenkins", "baseline"):
                jobs["curve organization: jenkins/baseline"] = (run_curves, ("jenkins",), dict(solvers=solvers))
        jobs.update({f"convergence study: {name}": (study, (name, plan.convergence_harmonics), dict(solvers=solvers))
                     for name in systems})
        done = _run_all(pool, jobs, say, seconds)
    convergence = {name: done[f"convergence study: {name}"] for name in systems}
    curves = done.get("curve organization: jenkins/baseline")
    # the checks need the measured convergence rates: evaluated once everything is in
    results = {(n, s): evaluate(done[f"case {n}/{s}"], rate=convergence[n].algebraic_rate,
                                harmonics=plan.harmonics) for n in systems for s in scenarios}
    say("findings")
    t1 = time.perf_counter()
    findings = all_findings(results, solvers, curves)
    seconds["findings"] = time.perf_counter() - t1
    seconds["total"] = time.perf_counter() - t0
    return Report(plan=plan, results=results, convergence=convergence, findings=findings, seconds=seconds,
                  curves=curves)


# ---- rendering -------------------------------------------------------------------------------

FIGURES = [
    ("fig02_duffing_harmonics", lambda r: plots.fig_harmonics(r.results, "duffing", 2)),
    ("fig03_contact_harmonics", lambda r: plots.fig_harmonics(r.results, "contact", 3)),
    ("fig05_jenkins_harmonics", lambda r: plots.fig_harmonics(r.results, "jenkins", 5)),
    ("fig06_identifiers", lambda r: plots.fig_identifiers(r.results)),
    ("fig07_duffing_first_order", lambda r: plots.fig_first_order(r.results, "duffing", 7)),
    ("fig08_contact_first_order", lambda r: plots.fig_first_order(r.results, "contact", 8)),
    ("fig09_jenkins_first_order", lambda r: plots.fig_first_order(r.results, "jenkins", 9)),
    ("fig11_duffing_forces", lambda r: plots.fig_forces(r.results)),
    ("fig12_duffing_scenarios", lambda r: plots.fig_scenarios(r.results, "duffing", 12)),
    ("fig13_contact_scenarios", lambda r: plots.fig_scenarios(r.results, "contact", 13)),
    ("fig14_jenkins_scenarios", lambda r: plots.fig_scenarios(r.results, "jenkins", 14)),
    ("new_jenkins_curve", lambda r: plots.fig_curve_organization(r.curves, r.results)),
    ("fig15_normalized_harmonics", lambda r: plots.fig_normalized(r.results)),
    ("new_solver_disagreement", lambda r: plots.fig_disagreement(r.results)),
    ("new_convergence", lambda r: plots.fig_convergence(r.convergence)),
    ("new_pll_time_history", lambda r: plots.fig_pll_history(r.results)),
]


def _fmt(v, spec=".2e"):
    return "n/a" if v is None or not np.isfinite(v) else format(v, spec)


def hb_shooting_table(report) -> list[dict]:
    """Per system and scenario: largest hb-shooting difference in omega and zeta and the verdict."""
    rows = []
    for (name, scenario), cs in report.results.items():
        by = {c.quantity: c for c in cs.checks if c.kind == "hb-shooting"}
        if not by:
            why = next((n.split(": ", 1)[1] for n in cs.notes if "not available" in n), "no matched points")
            rows.append(dict(system=name, scenario=scenario, omega=None, zeta=None, tol_omega=None,
                             tol_zeta=None, n=0, verdict=f"not available ({why})"))
            continue
        o, z = by["omega"], by["zeta"]
        rows.append(dict(system=name, scenario=scenario, omega=o.value, zeta=z.value, tol_omega=o.tolerance,
                         tol_zeta=z.tolerance, n=o.n_points,
                         verdict="pass" if o.passed and z.passed and by["F1"].passed else "FAIL"))
    return rows


def _md_table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _sections(report):
    """(title, markdown-table or list) pieces shared by the Markdown and HTML renderings."""
    hs = [(r["system"], r["scenario"], _fmt(r["omega"]), _fmt(r["tol_omega"]), _fmt(r["zeta"]),
           _fmt(r["tol_zeta"]), r["n"], r["verdict"]) for r in hb_shooting_table(report)]
    checks = [(c.system, c.scenario, c.kind, c.quantity, _fmt(c.value), _fmt(c.tolerance), f"{c.margin:.2g}",
               _fmt(c.worst_amplitude, ".3g"), c.n_points, "pass" if c.passed else "FAIL", c.rule)
              for c in report.checks]
    conv = [(name, _fmt(c.amplitude, "g"), c.reference or "n/a", c.model, _fmt(c.rate, ".3g"),
             " ".join(f"{int(n)}:{_fmt(e, '.1e')}" for n, e in zip(c.harmonics, c.error)) if c.reference else c.message)
            for name, c in report.convergence.items()]
    return hs, checks, conv


def render_markdown(report) -> str:
    hs, checks, conv = _sections(report)
    out = [f"# NFA cross-validation report\n\n**{report.summary_line()}**\n",
           "## hb against shooting: largest relative difference over the amplitude range\n",
           _md_table(["system", "scenario", "omega", "tol (worst point)", "zeta", "tol (worst point)", "points", "verdict"], hs),
           f"\nTolerance per point: max(1e-8, factor x |hb(N_h={report.plan.harmonics}) - hb(N_h={REFERENCE_HARMONICS}, "
           "more AFT samples)|), hb's own error estimate, the factor from the measured convergence rate "
           "(see `compare/tolerances.py`). `tol` is the tolerance at the point with the worst margin.\n",
           "## Findings\n"]
    out += [f"- [{f.source}] **{ {True: 'holds', False: 'does NOT hold', None: 'not available'}[f.holds] }**: {f.statement}"
            for f in report.findings]
    out += ["\n## Convergence of hb in N_h (relative omega error against the reference)\n",
            _md_table(["system", "X1 [m]", "reference", "model", "rate", "N_h:error"], conv),
            "\n## Every cross-check\n",
            _md_table(["system", "scenario", "kind", "quantity", "max diff", "tol", "margin", "worst X1 [m]",
                       "points", "result", "tolerance rule"], checks)]
    if report.notes:
        out += ["\n## Not available or failed points\n"] + [f"- {n}" for n in report.notes]
    out += ["\n## Time\n", ", ".join(f"{k} {v:.1f} s" for k, v in report.seconds.items()), ""]
    return "\n".join(out)


def _html_table(header, rows) -> str:
    th = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = []
    for row in rows:
        cells = []
        for c in row:
            s = html.escape(str(c))
            cls = ' class="fail"' if s.startswith("FAIL") else (' class="pass"' if s == "pass" else "")
            cells.append(f"<td{cls}>{s}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{th}</tr>{''.join(body)}</table>"


def render_html(report, figures) -> str:
    hs, checks, conv = _sections(report)
    fnd = "".join(f"<li>[{html.escape(f.source)}] <b>{ {True: 'holds', False: 'does NOT hold', None: 'not available'}[f.holds] }</b>: "
                  f"{html.escape(f.statement)}</li>" for f in report.findings)
    figs = "".join(f'<figure><img src="{html.escape(fn)}" alt="{html.escape(cap)}"><figcaption>{html.escape(cap)}'
                   f"</figcaption></figure>" for fn, cap in figures)
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in report.notes)
    style = ("body{font-family:sans-serif;max-width:1300px;margin:2em auto;padding:0 1em}"
             "table{border-collapse:collapse;font-size:13px;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 6px}"
             ".fail{background:#fcc}.pass{background:#cfc}img{max-width:100%}figure{margin:2em 0}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>NFA cross-validation report</title>"
            f"<style>{style}</style></head><body><h1>NFA cross-validation report</h1>"
            f"<p><b>{html.escape(report.summary_line())}</b></p>"
            f"<h2>hb against shooting: largest relative difference</h2>"
            + _html_table(["system", "scenario", "omega", "tol", "zeta", "tol", "points", "verdict"], hs)
            + f"<h2>Findings</h2><ul>{fnd}</ul><h2>Convergence in N_h</h2>"
            + _html_table(["system", "X1 [m]", "reference", "model", "rate", "N_h:error"], conv)
            + f"<h2>Figures</h2>{figs}<h2>Every cross-check</h2>"
            + _html_table(["system", "scenario", "kind", "quantity", "max diff", "tol", "margin", "worst X1",
                           "points", "result", "rule"], checks)
            + (f"<h2>Not available or failed points</h2><ul>{notes}</ul>" if notes else "")
            + "</body></html>\n")


POINT_COLUMNS = ["system", "scenario", "solver", "harmonics", "amplitude", "match", "omega", "X1", "F1",
                 "zeta_epmc", "zeta_modal", "zeta_frf", "distortion", "phase_error"]


def _write_csvs(report, data: Path):
    data.mkdir()
    with open(data / "points.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        n_ratio = report.plan.harmonics + 1
        w.writerow(POINT_COLUMNS + [f"ratio_{n}" for n in range(n_ratio)])
        for (name, scenario), cs in report.results.items():
            for which, label, nh in (("hb", "hb", report.plan.harmonics), ("shooting", "shooting", report.plan.harmonics),
                                     ("hb_ref", "hb", REFERENCE_HARMONICS),
                                     ("pll", "pll", report.plan.harmonics),
                                     ("pll_ref", "shooting", report.plan.harmonics)):
                for r in cs.metrics_of(which):
                    ratios = list(r["ratios"][:n_ratio]) + [""] * (n_ratio - len(r["ratios"][:n_ratio]))
                    w.writerow([name, scenario, label, nh] + [r[k] for k in POINT_COLUMNS[4:]] + ratios)
    with open(data / "checks.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["system", "scenario", "kind", "quantity", "max_difference", "tolerance", "margin",
                    "worst_amplitude", "points", "passed", "rule"])
        for c in report.checks:
            w.writerow([c.system, c.scenario, c.kind, c.quantity, c.value, c.tolerance, c.margin,
                        c.worst_amplitude, c.n_points, c.passed, c.rule])
    with open(data / "convergence.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["system", "amplitude", "harmonics", "error", "reference", "model", "rate"])
        for name, c in report.convergence.items():
            for n, e in zip(c.harmonics, c.error):
                w.writerow([name, c.amplitude, int(n), e, c.reference, c.model, c.rate])


_RENDERING = None  # the report a forked figure worker renders from (inherited, not pickled)


def _render_one(i: int, directory: Path) -> tuple[str, str]:
    stem, make = FIGURES[i]
    fig, caption = make(_RENDERING)
    fig.savefig(directory / f"{stem}.png", dpi=90)
    return f"{stem}.png", caption


def _render_figures(report: Report, directory: Path) -> list[tuple[str, str]]:
    """Every figure of FIGURES as PNG in ``directory``: (file name, caption), in FIGURES order;
    on two cores in two forked workers."""
    global _RENDERING
    _RENDERING = report
    try:
        with _pool() as pool:
            if pool is None:
                return [_render_one(i, directory) for i in range(len(FIGURES))]
            # submit, not map: map cancels its futures on an interrupt, and Python 3.11's executor
            # then fails setting BrokenProcessPool on them (a traceback from its manager thread)
            futures = [pool.submit(_render_one, i, directory) for i in range(len(FIGURES))]
            return [f.result() for f in futures]
    finally:
        _RENDERING = None
        branches.forget()


def write(report: Report, out, *, progress=None) -> Path:
    """Render the report into directory ``out`` (a path, or a :class:`ReportDir` already
    entered, as ``nfa report`` does before :func:`build`), replaced atomically. Returns the
    directory's resolved path."""
    if not isinstance(out, ReportDir):
        with ReportDir(out) as target:
            return write(report, target, progress=progress)
    say = progress or (lambda line: None)
    tmp = out.staging()
    try:
        figures = _render_figures(report, tmp)
        say(f"wrote {len(figures)} figures")
        _write_csvs(report, tmp / "data")
        (tmp / "summary.md").write_text(render_markdown(report))
        (tmp / "index.html").write_text(render_html(report, figures))
        return out.commit(tmp)
    except BaseException:
        out.discard(tmp)
        raise
