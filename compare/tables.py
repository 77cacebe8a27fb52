"""The tables of the validation report, shared by ``index.html``, ``summary.md`` and the
generated part of ``docs/findings.md`` (:mod:`compare.findings_doc`): each a header and rows of
strings, built from a :class:`compare.report.Report`.

A cross-check's largest difference and its worst margin lie at different points in general,
each point with its own tolerance, so both are given, each with its tolerance and amplitude
(:class:`compare.metrics.Check`).
"""
from __future__ import annotations

import numpy as np

from .tolerances import MIDDLE_HARMONICS, REFERENCE_HARMONICS, SAMPLE_REFINEMENT


def _fmt(v, spec=".2e"):
    return "n/a" if v is None or not np.isfinite(v) else format(v, spec)


def _verdict(c) -> str:
    return "pass" if c.passed else "FAIL"


# Every table of the report: (column header, cell of one row). The headers say what each number
# is: a check's largest difference and its worst margin lie at different points in general,
# each point with its own tolerance, so both are given with their tolerance and amplitude.
CHECK_COLUMNS = [
    ("largest rel. difference", lambda c: _fmt(c.value)),
    ("tolerance at that point", lambda c: _fmt(c.value_tolerance)),
    ("at X1 [m]", lambda c: _fmt(c.value_amplitude, ".4g")),
    ("worst margin (difference / tolerance)", lambda c: _fmt(c.margin, ".2g")),
    ("at X1 [m]", lambda c: _fmt(c.worst_amplitude, ".4g")),
    ("points", lambda c: c.n_points),
    ("result", _verdict),
]

ESTIMATE_COLUMNS = [
    ("largest rel. difference hb - shooting (hb's error)", lambda e: _fmt(e.measured)),
    ("hb's own estimate at that point", lambda e: _fmt(e.estimate)),
    ("at X1 [m]", lambda e: _fmt(e.amplitude, ".4g")),
    ("measured / estimate (range over the points)", lambda e: _ratio_text(e)),
    ("points", lambda e: e.n_points),
]

HEADLINE_QUANTITIES = ("omega", "zeta")


def _ratio_text(e) -> str:
    lo, hi = e.ratio_range
    if not np.isfinite(lo):
        return f"estimate below {e.floor:g} everywhere (both at the solvers' accuracy)"
    return f"{lo:.3g}" if f"{lo:.3g}" == f"{hi:.3g}" else f"{lo:.3g} .. {hi:.3g}"


def _ordered(checks):
    """Failed checks first, each group in the report's order."""
    return sorted(checks, key=lambda c: c.passed)


def _why_missing(cs) -> str:
    return next((n.split(": ", 1)[1] for n in cs.notes if "not available" in n), "no matched points")


def reference_table(report) -> tuple[list[str], list[tuple]]:
    """Shooting against the refined hb, per system, scenario and headline quantity."""
    header = ["system", "scenario", "quantity"] + [h for h, _ in CHECK_COLUMNS]
    rows = []
    for (name, scenario), cs in report.results.items():
        by = {c.quantity: c for c in cs.checks if c.kind == "shooting-refined-hb"}
        if not by:
            rows.append((name, scenario, "all", f"not available ({_why_missing(cs)})") + ("",) * (len(CHECK_COLUMNS) - 1))
            continue
        rows += [(name, scenario, q) + tuple(f(by[q]) for _, f in CHECK_COLUMNS) for q in HEADLINE_QUANTITIES if q in by]
    return header, rows


def truncation_table(report) -> tuple[list[str], list[tuple]]:
    """hb at the report's N_h against shooting: hb's truncation error beside its own estimate."""
    header = ["system", "scenario", "quantity"] + [h for h, _ in ESTIMATE_COLUMNS]
    rows = [(e.system, e.scenario, e.quantity) + tuple(f(e) for _, f in ESTIMATE_COLUMNS)
            for cs in report.results.values() for e in cs.estimates if e.quantity in HEADLINE_QUANTITIES]
    return header, rows


def checks_table(checks) -> tuple[list[str], list[tuple]]:
    header = ["system", "scenario", "kind", "quantity"] + [h for h, _ in CHECK_COLUMNS] + ["tolerance rule"]
    rows = [(c.system, c.scenario, c.kind, c.quantity) + tuple(f(c) for _, f in CHECK_COLUMNS) + (c.rule,)
            for c in _ordered(checks)]
    return header, rows


def convergence_table(report) -> tuple[list[str], list[tuple]]:
    header = ["system", "X1 [m]", "reference", "model", "rate", "N_h: relative omega error"]
    rows = [(name, _fmt(c.amplitude, "g"), c.reference or "n/a", c.model, _fmt(c.rate, ".3g"),
             " ".join(f"{int(n)}:{_fmt(e, '.1e')}" for n, e in zip(c.harmonics, c.error)) if c.reference else c.message)
            for name, c in report.convergence.items()]
    return header, rows


def findings_rows(report):
    word = {True: "holds", False: "does NOT hold", None: "not available"}
    return [(f.source, word[f.holds], f.statement) for f in report.findings]


def md_table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return "\n".join(lines)


def reference_text(report) -> str:
    n = report.plan.harmonics
    return (f"Shooting against hb refined to N_h = {REFERENCE_HARMONICS} with {SAMPLE_REFINEMENT}x the AFT "
            f"samples, at matched points, within the refined hb's own error estimate: the share of hb's "
            f"error at N_h = {n} and at N_h = {MIDDLE_HARMONICS} (each |hb - refined hb|) that survives the "
            f"refinement at the measured convergence rate, plus the refined hb's measured AFT sampling error "
            f"(non-smooth laws), at least 1e-8 (`compare/tolerances.py`). Each point has its own tolerance: "
            f"the largest difference is given with the tolerance at that point, the worst margin "
            f"(difference / tolerance; above 1 fails) with the point where it occurs.")


def truncation_text(report) -> str:
    n = report.plan.harmonics
    return (f"Not a check, a measurement: hb at the report's N_h = {n} differs from shooting by its truncation "
            f"error (shooting sits on the refined hb, previous table). hb's own estimate of that error, "
            f"from hb alone, is |hb(N_h = {n}) - refined hb| / (1 - ({n}/{REFERENCE_HARMONICS})^p), p the "
            f"measured convergence rate; a ratio measured / estimate near 1 means hb knows its own error.")
