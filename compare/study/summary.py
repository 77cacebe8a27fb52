"""The summary of a study in ``--out``: the identified damping against amplitude for each varied
input, a sensitivity ranking of the inputs, and ``index.html`` showing both, in the report's
style (``compare.plots``: figures on ``matplotlib.figure.Figure``, no pyplot state).

Only converged rows enter the statistics. Rows are grouped by *level*: the PLL level, the
backbone's grid point, the level of a solve (its amplitude, force or voltage), or for a
continuation one of ``X1_BINS`` logarithmic bins of X1; a group is drawn at its median X1.

- ``zeta_<input>.png``: per value of the input (or per quartile of a drawn or finely gridded
  one), the median of zeta (EPMC, Eq. 9) over every other input, and its 5-95 % band, against X1.
  With a single level the x axis is the input itself.
- Sensitivity (``sensitivity.png``, ``sensitivity.csv``): for each input and identifier, the
  share of the variance of zeta within a level that the input explains alone (the correlation
  ratio ``eta^2 = SS_between / SS_total`` over ``SENSITIVITY_BINS`` bins of the input, a
  first-order Sobol index for independent inputs), adjusted for what ``k`` bins explain of pure
  scatter (``epsilon^2 = (SS_between - (k - 1) SS_within / (n - k)) / SS_total``, 0 when not
  above chance), averaged over the levels weighted by their rows; for the input that sets the
  level, across the levels. And the swing: the range of the binned medians over the overall
  median. Ranked by the EPMC share.
"""
from __future__ import annotations

import csv
import html
import json
import re
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .outdir import LOG, TABLE
from .table import read

X1_BINS = 12
GROUP_BINS = 4  # quartiles of an input with more values than MAX_LINES
MAX_LINES = 6
SENSITIVITY_BINS = 10
IDENTIFIERS = {"zeta_epmc": "EPMC (Eq. 9)", "zeta_modal": "modal power (Eq. 25)", "zeta_frf": "FRF (Eq. 28)"}
STYLE = ("body{font-family:sans-serif;max-width:1300px;margin:2em auto;padding:0 1em}"
         "table{border-collapse:collapse;font-size:13px;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 6px}"
         ".fail{background:#fcc}.pass{background:#cfc}img{max-width:100%}figure{margin:2em 0}")


def _float(s: str) -> float:
    return float(s) if s not in ("", None) else np.nan


def _level_input(study) -> str | None:
    """The varied name that sets a solve's level (amplitude, force or voltage), if any."""
    if study.task != "solve":
        return None
    return next((k for k in ("amplitude", "force", "voltage") if k in study.names), None)


def _level_key(study, rows) -> np.ndarray:
    """The level group of each row (module docstring)."""
    if study.task == "pll":
        return np.array([_float(r["level"]) for r in rows])
    if study.task == "backbone" and "amplitudes" in study.options:
        return np.array([_float(r["point"]) for r in rows])
    if study.task == "solve":
        level = next((k for k in ("amplitude", "force", "voltage") if k in study.options or k in study.names))
        if level in study.names:
            return np.array([_float(r[level]) for r in rows])
        return np.zeros(len(rows))
    x = np.array([_float(r["X1"]) for r in rows])
    edges = np.geomspace(np.nanmin(x), np.nanmax(x) * (1 + 1e-12), X1_BINS + 1) if len(x) else np.array([0, 1])
    return np.digitize(x, edges).astype(float)


def _bins(values: list, n_bins: int) -> tuple[np.ndarray, list]:
    """Bin index of each value and the bins' labels: one bin per distinct value when there are
    at most ``n_bins``, else quantile bins (names, true/false: one bin per value)."""
    distinct = sorted(set(values), key=lambda v: (isinstance(v, str), v))
    if len(distinct) <= n_bins or not all(isinstance(v, float) for v in distinct):
        index = {v: i for i, v in enumerate(distinct)}
        return np.array([index[v] for v in values]), [f"{v:.4g}" if isinstance(v, float) else str(v) for v in distinct]
    x = np.array(values)
    edges = np.quantile(x, np.linspace(0, 1, n_bins + 1))
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, n_bins - 1)
    return idx, [f"[{edges[b]:.4g}, {edges[b + 1]:.4g}]" for b in range(n_bins)]


def _typed(column: list[str]) -> list:
    try:
        return [float(v) for v in column]
    except ValueError:
        return column


def _eta2(y: np.ndarray, groups: np.ndarray, bins: np.ndarray) -> float:
    """Share of the variance of ``y`` that ``bins`` explain, within each of ``groups``, weighted
    by rows; adjusted for the number of bins (module docstring), 0 at or below chance."""
    num = den = 0.0
    for g in np.unique(groups):
        sel = groups == g
        yg, bg = y[sel], bins[sel]
        n, k = len(yg), len(np.unique(bg))
        total = np.sum((yg - yg.mean()) ** 2)
        if n < 2 or total == 0.0:
            continue
        between = sum(np.sum(bg == b) * (yg[bg == b].mean() - yg.mean()) ** 2 for b in np.unique(bg))
        within = total - between
        # epsilon^2: the between-bin sum less what k bins would explain of pure scatter
        adjusted = (between - (k - 1) * within / (n - k)) / total if n > k else between / total
        num += n * max(adjusted, 0.0)
        den += n
    return num / den if den else float("nan")


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]+", "_", name)


def sensitivity(study, rows) -> list[dict]:
    """The sensitivity rows (module docstring), ranked."""
    groups = _level_key(study, rows)
    level = _level_input(study)
    out = []
    for name in study.names:
        bins, _ = _bins(_typed([r[name] for r in rows]), SENSITIVITY_BINS)
        g = np.zeros(len(rows)) if name == level else groups  # the level itself: across the levels
        rec = {"input": name, "within": "across levels" if name == level or len(np.unique(groups)) == 1
               else "within a level"}
        for col in IDENTIFIERS:
            y = np.array([_float(r[col]) for r in rows])
            ok = np.isfinite(y)
            rec[f"eta2_{col}"] = _eta2(y[ok], g[ok], bins[ok]) if ok.any() else float("nan")
        y = np.array([_float(r["zeta_epmc"]) for r in rows])
        meds = [np.median(y[bins == b]) for b in np.unique(bins)]
        rec["swing_zeta_epmc"] = float((max(meds) - min(meds)) / abs(np.median(y))) if len(meds) else float("nan")
        out.append(rec)
    return sorted(out, key=lambda r: -np.nan_to_num(r["eta2_zeta_epmc"], nan=-1.0))


def _by_level(x1, z, groups, sel):
    """For the rows ``sel``: each level's median X1 and its zeta percentiles 5, 50, 95, in X1 order."""
    keys = np.unique(groups[sel])
    xm = np.array([np.median(x1[sel & (groups == g)]) for g in keys])
    st = np.array([np.percentile(z[sel & (groups == g)], (5, 50, 95)) for g in keys])
    order = np.argsort(xm)
    return keys[order], xm[order], st[order]


def fig_zeta(study, rows, name):
    """zeta against X1 per value (or quartile) of input ``name``: median and 5-95 % band; below,
    the same relative to the median of every row at that level, as error bars."""
    groups = _level_key(study, rows)
    values = _typed([r[name] for r in rows])
    lines, labels = _bins(values, MAX_LINES if len(set(values)) <= MAX_LINES else GROUP_BINS)
    x1 = np.array([_float(r["X1"]) for r in rows])
    z = np.array([_float(r["zeta_epmc"]) for r in rows])
    single = len(np.unique(groups)) == 1
    fig = Figure(figsize=(6.4, 4.2 if single else 6.4))
    if single:  # one level: the input on the x axis
        ax = fig.add_subplot()
        numeric = all(isinstance(v, float) for v in values)
        bins, blabels = _bins(values, SENSITIVITY_BINS)
        centers = [np.median(np.array(values)[bins == b]) if numeric else b for b in range(len(blabels))]
        stats = [np.percentile(z[bins == b], (5, 50, 95)) for b in range(len(blabels))]
        lo, med, hi = (np.array(s) for s in zip(*stats))
        if numeric:
            ax.plot(values, z, ".", color="0.7", ms=3, label="each task")
        ax.fill_between(centers, lo, hi, color="C0", alpha=0.25, label="5-95 %")
        ax.plot(centers, med, "o-", color="C0", lw=1.6, label="median")
        if not numeric:
            ax.set_xticks(range(len(blabels)), blabels)
        ax.set_xlabel(name)
        what = f"X1 = {np.median(x1):.4g} m"
    else:
        ax, rel = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": (3, 2)})
        all_keys, _, all_st = _by_level(x1, z, groups, np.ones(len(z), bool))
        median_of = dict(zip(all_keys, all_st[:, 1]))
        log = np.nanmax(x1) > 10 * np.nanmin(x1)
        for b, label in enumerate(labels):
            keys, xm, st = _by_level(x1, z, groups, lines == b)
            ax.fill_between(xm, st[:, 0], st[:, 2], color=f"C{b}", alpha=0.2)
            ax.plot(xm, st[:, 1], "o-", color=f"C{b}", lw=1.6, ms=4, label=f"{name} {label}")
            ref = np.array([median_of[k] for k in keys])
            shift = 1.0 + 0.025 * (b - (len(labels) - 1) / 2)  # side by side, not on top of each other
            xs = xm * shift if log else xm + (shift - 1.0) * (np.nanmax(x1) - np.nanmin(x1))
            mid = 100 * (st[:, 1] / ref - 1)
            rel.errorbar(xs, mid, yerr=[mid - 100 * (st[:, 0] / ref - 1), 100 * (st[:, 2] / ref - 1) - mid],
                         fmt="o", color=f"C{b}", ms=4, capsize=3, lw=1.2)
        rel.axhline(0.0, color="0.5", lw=0.8)
        rel.set_ylabel("zeta / median at\nthe level - 1 [%]")
        rel.set_xlabel("X1 [m]")
        rel.grid(alpha=0.3)
        if log:
            ax.set_xscale("log")
        what = "against amplitude"
    ax.set_ylabel("zeta (EPMC, Eq. 9)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    caption = (f"{study.system}, task {study.task}: identified damping {what} for each {name}; line the "
               f"median over the other inputs, band 5-95 % ({len(rows)} converged rows)"
               + ("" if single else "; below, relative to the median of all rows at the same level, "
                  "error bars 5-95 %"))
    return fig, caption


def fig_sensitivity(study, sens):
    fig = Figure(figsize=(6.4, 0.6 + 0.45 * max(len(sens), 2)))
    ax = fig.add_subplot()
    names = [s["input"] + ("" if s["within"] == "within a level" else f"\n({s['within']})") for s in sens][::-1]
    for k, (col, label) in enumerate(IDENTIFIERS.items()):
        vals = [s[f"eta2_{col}"] for s in sens][::-1]
        ax.barh(np.arange(len(names)) + (k - 1) * 0.27, vals, height=0.27, color=f"C{k}", label=label)
    ax.set_yticks(range(len(names)), names)
    ax.set_xlabel("share of the variance of zeta the input explains (epsilon^2)")
    ax.set_xlim(0, 1)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    return fig, f"{study.system}: which input moves zeta most (correlation ratio within a level, by identifier)"


def _table(header, rows) -> str:
    th = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{th}</tr>{body}</table>"


def write_summary(out, study, columns) -> dict:
    """Write the figures, ``sensitivity.csv`` and ``index.html`` into ``out`` from its table;
    returns ``{"rows", "failed", "figures"}``."""
    out = Path(out)
    rows = read(out / TABLE)
    ok = [r for r in rows if r["converged"] == "True" and r.get("zeta_epmc", "") != ""]
    failed = [r for r in rows if r["converged"] != "True"]
    figures, sens = [], []
    if ok and study.task != "crosscheck" and study.names:
        for name in study.names:
            fig, cap = fig_zeta(study, ok, name)
            fn = f"zeta_{_slug(name)}.png"
            fig.savefig(out / fn, dpi=110)
            figures.append((fn, cap))
        sens = sensitivity(study, ok)
        fig, cap = fig_sensitivity(study, sens)
        fig.savefig(out / "sensitivity.png", dpi=110)
        figures.append(("sensitivity.png", cap))
        with open(out / "sensitivity.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(sens[0]), lineterminator="\n")
            w.writeheader()
            w.writerows(sens)
    statuses = {}
    for r in rows:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    try:
        runs = json.loads((out / LOG).read_text())["runs"]
    except (OSError, ValueError, KeyError):
        runs = []
    line = (f"{study.system}, task {study.task}: {len({r['task'] for r in rows})} of {study.n_tasks} tasks "
            f"in the table, {len(rows) - len(failed)} of {len(rows)} rows converged")
    figs = "".join(f'<figure><img src="{html.escape(fn)}" alt="{html.escape(c)}"><figcaption>{html.escape(c)}'
                   f"</figcaption></figure>" for fn, c in figures)
    page = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>NFA study</title><style>{STYLE}</style>"
            f"</head><body><h1>NFA study: {html.escape(study.system)}, {html.escape(study.task)}</h1>"
            f"<p><b>{html.escape(line)}</b></p><p>Varied: {html.escape(', '.join(study.names) or 'nothing')}; "
            f"table <a href='{TABLE}'>{TABLE}</a>.</p><h2>Sensitivity</h2>"
            + (_table(["input", "share of the variance", *(f"eta^2 {v}" for v in IDENTIFIERS.values()),
                       "swing of median zeta (EPMC)"],
                      [[s["input"], s["within"], *(f"{s[f'eta2_{c}']:.3f}" for c in IDENTIFIERS),
                        f"{s['swing_zeta_epmc']:.3g}"]
                       for s in sens]) if sens else "<p>No converged rows with a damping to rank.</p>")
            + f"<h2>Figures</h2>{figs}<h2>Statuses</h2>"
            + _table(["status", "rows"], sorted(statuses.items(), key=lambda kv: -kv[1]))
            + "<h2>Runs</h2>"
            + _table(["run", "started", "tasks", "skipped", "submitted", "failed", "seconds", "finished", "scheduler"],
                     [[r.get(k, "") for k in ("run", "started", "tasks", "skipped", "submitted", "failed", "seconds",
                                              "finished", "scheduler")] for r in runs])
            + "</body></html>\n")
    (out / "index.html").write_text(page)
    return {"rows": len(rows), "failed": len(failed), "figures": [fn for fn, _ in figures]}
