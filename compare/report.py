"""The validation report: every case, check, finding and figure, written atomically.

``build(plan)`` runs the convergence study (per system), then every system x scenario with every
solver of the registry (:mod:`compare.solvers`, :mod:`compare.crosscheck`), then the findings
(:mod:`compare.findings`). ``write(report, out)`` renders ``index.html`` (self-contained but for
the PNG figures beside it), ``summary.md`` (pass/fail table and the measured discrepancies) and
``findings.md`` (the generated part of ``docs/findings.md``, :mod:`compare.findings_doc`) and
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

from . import branches, findings_doc, mdof, plots
from .cases import run_curves
from .convergence import study
from .crosscheck import FULL, Plan, evaluate, run_caseset
from .findings import SYSTEMS, all_findings
from .outputs import ReportDir
from .tables import (checks_table, convergence_table, findings_rows, md_table, reference_table, reference_text,
                     truncation_table, truncation_text)
from .tolerances import MIDDLE_HARMONICS, REFERENCE_HARMONICS
from .workers import worker_pool


@dataclass(frozen=True, kw_only=True)
class Report:
    plan: Plan
    results: dict  # (system, scenario) -> CaseSet
    convergence: dict  # system -> Convergence
    findings: list
    seconds: dict = field(default_factory=dict)
    curves: object = None  # compare.cases.Curves of the Jenkins baseline curve, or None
    mdof: dict | None = None  # compare.mdof.run_all: where the identifiers part ways on MDOF structures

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


# CPU seconds of the report's jobs (warm numba cache, one BLAS thread; 2026-12-21, the 2-core
# machine of benchmarks/bench_report.py): the order in which they are handed to the workers
JOB_SECONDS = {"case jenkins/baseline": 9.2, "curve organization: jenkins/baseline": 8.0, "case contact/ec": 3.1,
               "mdof: where the identifiers part ways": 2.9, "case duffing/ec": 2.3, "case jenkins/ec": 2.0,
               "case contact/mppr": 1.8, "case contact/baseline": 1.7, "case jenkins/mppr": 1.1,
               "case duffing/baseline": 0.9, "case duffing/mppr": 0.3}


def build(plan: Plan = FULL, *, solvers=None, progress=None, systems=SYSTEMS, scenarios=SCENARIOS,
          mdof_section: bool = True) -> Report:
    """Compute everything (see the module docstring). ``progress`` takes one line of text;
    ``mdof_section``: add the MDOF identifiers study (:mod:`compare.mdof`, hb only).

    The cases, the Jenkins curve organization and the convergence studies run as independent
    jobs in worker processes (two cores: about half the wall time); the checks, which need the
    measured convergence rates, are evaluated when all are in.
    """
    say = progress or (lambda line: None)
    t0 = time.perf_counter()
    seconds = {}
    jobs = {}
    for name, scenario in ((n, s) for n in systems for s in scenarios):
        jobs[f"case {name}/{scenario}"] = (run_caseset, (name, scenario, plan), dict(solvers=solvers))
    if "jenkins" in systems and "baseline" in scenarios:
        jobs["curve organization: jenkins/baseline"] = (run_curves, ("jenkins",), dict(solvers=solvers))
    jobs.update({f"convergence study: {name}": (study, (name, plan.convergence_harmonics), dict(solvers=solvers))
                 for name in systems})
    if mdof_section:
        jobs["mdof: where the identifiers part ways"] = (mdof.run_all, (), {})
    # one batch, the costliest first, so that the two workers end together
    jobs = dict(sorted(jobs.items(), key=lambda job: -JOB_SECONDS.get(job[0], 0.0)))
    with _pool() as pool:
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
                  curves=curves, mdof=done.get("mdof: where the identifiers part ways"))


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
    ("new_mdof_identifiers", lambda r: plots.fig_mdof(r.mdof)),
]


def _pll_history(report):
    for cs in report.results.values():
        if cs.pll is not None and cs.pll.available and "history" in cs.pll.extra:
            return cs.pll.extra["history"]
    return None


DATA_FILES = {
    "points.csv": "every solved point: system, scenario, solver, N_h, X1, omega, F1, the three zetas, "
                  "distortion, phase error, harmonic ratios",
    "checks.csv": "every cross-check: largest difference with its tolerance and X1, worst margin with "
                  "its tolerance and X1, points, result, tolerance rule",
    "estimates.csv": "hb's truncation error at the report's N_h (against shooting) beside its own estimate",
    "convergence.csv": "hb's convergence in N_h per system",
    "curves.csv": "the Jenkins baseline curve organization: every branch point of hb and shooting",
    "pll_history.csv": "the PLL time history of the figure",
    "mdof.csv": "the MDOF structures: the identifiers and the nonlinear mode's damping per amplitude, the MAC",
}


def figure_data(stem: str) -> list[str]:
    """The data files (``data/``) a figure is drawn from."""
    if "convergence" in stem:
        return ["convergence.csv"]
    if "curve" in stem:
        return ["curves.csv", "points.csv"]
    if "pll" in stem:
        return ["pll_history.csv"]
    if "mdof" in stem:
        return ["mdof.csv"]
    return ["points.csv"]


MDOF_TEXT = ("On SDOF systems the three identifiers agree to round-off; on these MDOF structures the "
             "changing mode shape (MAC of the fundamental deflection shape against the first linear mode), "
             "the modal filter and non-collocated measurement separate them. Each identifier against the "
             "damping ratio of the nonlinear mode itself (hb's EPMC backbone at the same drive amplitude), "
             "hb at N_h = 15: the model's data (epmc, modal, frf at the drive point, frf_nc non-collocated) "
             "and a test's view (epmc_s, modal_s: three sensors, the first two linear modes).")


def render_markdown(report) -> str:
    out = [f"# NFA cross-validation report\n\n**{report.summary_line()}**\n",
           "Data: " + ", ".join(f"[`data/{f}`](data/{f})" for f in DATA_FILES) + "; the page: [index.html](index.html).\n"]
    if report.failed:
        out += [f"## Failed checks ({len(report.failed)})\n", md_table(*checks_table(report.failed)), ""]
    out += ["## Shooting against the refined hb\n", reference_text(report) + "\n",
            md_table(*reference_table(report)),
            f"\n## hb at N_h = {report.plan.harmonics} against shooting: hb's truncation error\n",
            truncation_text(report) + "\n", md_table(*truncation_table(report)),
            "\n## Findings\n"]
    out += [f"- [{src}] **{word}**: {text}" for src, word, text in findings_rows(report)]
    if report.mdof:
        out += ["\n## Where the identifiers part ways: MDOF structures\n", MDOF_TEXT + "\n",
                md_table(mdof.SUMMARY_HEADER, mdof.summary_rows(report.mdof))]
    out += ["\n## Convergence of hb in N_h (relative omega error against the reference)\n",
            md_table(*convergence_table(report)),
            "\n## Every cross-check (failed first)\n", md_table(*checks_table(report.checks))]
    if report.notes:
        out += ["\n## Not available or failed points\n"] + [f"- {n}" for n in report.notes]
    out += ["\n## Time\n", ", ".join(f"{k} {v:.1f} s" for k, v in report.seconds.items()), ""]
    return "\n".join(out)


def _html_table(header, rows) -> str:
    th = "".join(f'<th scope="col">{html.escape(h)}</th>' for h in header)
    body = []
    for row in rows:
        cells = []
        for c in row:
            s = html.escape(str(c))
            cls = ' class="fail"' if s.startswith(("FAIL", "not available")) else (' class="pass"' if s == "pass" else "")
            cells.append(f"<td{cls}>{s}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{th}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _data_links(files) -> str:
    return ", ".join(f'<a href="data/{html.escape(f)}">{html.escape(f)}</a>' for f in files)


STYLE = ("body{font-family:sans-serif;max-width:1300px;margin:2em auto;padding:0 1em;color:#111}"
         "table{border-collapse:collapse;font-size:13px;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 6px}"
         "th{background:#f2f2f2;vertical-align:bottom}.fail{background:#fcc}.pass{background:#cfc}"
         ".verdict{font-size:1.2em;padding:.5em 1em;border-radius:4px}.verdict.ok{background:#cfc}"
         ".verdict.bad{background:#fcc}img{max-width:100%}figure{margin:2em 0}nav{font-size:14px}"
         "nav ul{margin:.2em 0}nav ul ul li{display:inline-block;margin-right:1em}p.data{font-size:13px;margin:.3em 0}")


def render_html(report, figures) -> str:
    """``index.html``: the verdict and the failed checks first, a table of contents, links to
    ``summary.md`` and every CSV, each figure with a link to its data. No network resources:
    the figures are the PNG files beside it."""
    sections = []  # (id, title, html)
    if report.failed:
        sections.append(("failed", f"Failed checks ({len(report.failed)})", _html_table(*checks_table(report.failed))))
    sections += [
        ("shooting-refined-hb", "Shooting against the refined hb",
         f"<p>{html.escape(reference_text(report))}</p>" + _html_table(*reference_table(report))),
        ("truncation", f"hb at N_h = {report.plan.harmonics} against shooting: hb's truncation error",
         f"<p>{html.escape(truncation_text(report))}</p>" + _html_table(*truncation_table(report))
         + f'<p class="data">Data: {_data_links(["estimates.csv"])}</p>'),
    ]
    if report.notes:  # after the headline tables: failed points, not failed checks
        sections.append(("notes", "Not available or failed points",
                         "<ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in report.notes) + "</ul>"))
    sections += [
        ("findings", "Findings", "<ul>" + "".join(
            f"<li>[{html.escape(src)}] <b>{word}</b>: {html.escape(text)}</li>" for src, word, text in findings_rows(report))
         + "</ul>"),
    ]
    if report.mdof:
        sections.append(("mdof", "Where the identifiers part ways: MDOF structures",
                         f"<p>{html.escape(MDOF_TEXT)}</p>" + _html_table(mdof.SUMMARY_HEADER, mdof.summary_rows(report.mdof))
                         + f'<p class="data">Data: {_data_links(["mdof.csv"])}; figure: '
                         '<a href="#new_mdof_identifiers">new_mdof_identifiers</a></p>'))
    sections += [
        ("convergence", "Convergence of hb in N_h", _html_table(*convergence_table(report))
         + f'<p class="data">Data: {_data_links(["convergence.csv"])}</p>'),
        ("figures", "Figures", "".join(
            f'<figure id="{html.escape(Path(fn).stem)}"><img src="{html.escape(fn)}" alt="{html.escape(cap)}">'
            f"<figcaption>{html.escape(cap)}</figcaption>"
            f'<p class="data">Data: {_data_links(figure_data(Path(fn).stem))}</p></figure>'
            for fn, cap in figures)),
        ("checks", "Every cross-check (failed first)", _html_table(*checks_table(report.checks))
         + f'<p class="data">Data: {_data_links(["checks.csv"])}</p>'),
        ("files", "Files", "<ul>" + '<li><a href="summary.md">summary.md</a>: this report in Markdown</li>'
         + "".join(f'<li><a href="data/{f}">data/{f}</a>: {html.escape(d)}</li>' for f, d in DATA_FILES.items())
         + "</ul>"),
        ("time", "Time", "<p>" + html.escape(", ".join(f"{k} {v:.1f} s" for k, v in report.seconds.items())) + "</p>"),
    ]
    toc = "".join(f'<li><a href="#{sid}">{html.escape(title)}</a>'
                  + ("<ul>" + "".join(f'<li><a href="#{html.escape(Path(fn).stem)}">{html.escape(Path(fn).stem)}</a></li>'
                                      for fn, _ in figures) + "</ul>" if sid == "figures" else "")
                  + "</li>" for sid, title, _ in sections)
    body = "".join(f'<section id="{sid}"><h2>{html.escape(title)}</h2>{content}</section>'
                   for sid, title, content in sections)
    verdict = f'<p class="verdict {"ok" if report.ok else "bad"}"><b>{html.escape(report.summary_line())}</b></p>'
    files = ('<p>Files: <a href="summary.md">summary.md</a>, ' + _data_links(DATA_FILES) + "</p>")
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>NFA cross-validation report</title>"
            f"<style>{STYLE}</style></head><body><h1>NFA cross-validation report</h1>{verdict}{files}"
            f"<nav><h2>Contents</h2><ul>{toc}</ul></nav>{body}</body></html>\n")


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
                                     ("hb_ref", "hb", REFERENCE_HARMONICS), ("hb_mid", "hb", MIDDLE_HARMONICS),
                                     ("pll", "pll", report.plan.harmonics),
                                     ("pll_ref", "shooting", report.plan.harmonics)):
                for r in cs.metrics_of(which):
                    ratios = list(r["ratios"][:n_ratio]) + [""] * (n_ratio - len(r["ratios"][:n_ratio]))
                    w.writerow([name, scenario, label, nh] + [r[k] for k in POINT_COLUMNS[4:]] + ratios)
    _csv(data / "checks.csv",
         ["system", "scenario", "kind", "quantity", "max_difference", "tolerance_at_max_difference",
          "amplitude_of_max_difference", "margin", "tolerance_at_worst_margin", "worst_amplitude", "points",
          "passed", "rule"],
         ([c.system, c.scenario, c.kind, c.quantity, c.value, c.value_tolerance, c.value_amplitude, c.margin,
           c.tolerance, c.worst_amplitude, c.n_points, c.passed, c.rule] for c in report.checks))
    _csv(data / "estimates.csv",
         ["system", "scenario", "quantity", "max_difference_hb_shooting", "estimate_at_max", "amplitude_of_max",
          "ratio_min", "ratio_max", "points", "rule"],
         ([e.system, e.scenario, e.quantity, e.measured, e.estimate, e.amplitude, *e.ratio_range, e.n_points, e.rule]
          for cs in report.results.values() for e in cs.estimates))
    _csv(data / "convergence.csv", ["system", "amplitude", "harmonics", "error", "reference", "model", "rate"],
         ([name, c.amplitude, int(n), e, c.reference, c.model, c.rate]
          for name, c in report.convergence.items() for n, e in zip(c.harmonics, c.error)))
    curves = report.curves
    _csv(data / "curves.csv", ["system", "solver", "branch", "index", "amplitude", "omega", "force_amplitude"],
         ([] if curves is None else
          ([curves.system, solver, branch, i, s.amplitude, s.omega, s.force_amplitude]
           for solver in ("hb", "shooting") for branch, b in getattr(curves, solver).items()
           for i, s in enumerate(b))))
    _csv(data / "mdof.csv", mdof.CSV_COLUMNS, mdof.csv_rows(report.mdof or {}))
    history = _pll_history(report) or {}
    keys = [k for k in ("t", "omega", "eps", "amplitude", "force") if k in history]
    _csv(data / "pll_history.csv", keys or ["t", "omega", "eps", "amplitude", "force"],
         zip(*(np.asarray(history[k]) for k in keys)) if keys else [])


def _csv(path: Path, header, rows):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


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
        (tmp / "findings.md").write_text(findings_doc.render(report))
        (tmp / "index.html").write_text(render_html(report, figures))
        return out.commit(tmp)
    except BaseException:
        out.discard(tmp)
        raise
