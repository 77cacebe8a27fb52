"""``nfa report --system FILE``: the validation report of one user structure (issue 14).

On a grid of drive amplitudes over the system's range (``systems.scenarios.amplitude_range``) it
solves the baseline phase-resonant orbit three ways and the nonlinear mode once:

- hb at N_h = 15 (the answer) and N_h = 31 (its refinement: ``|hb15 - hb31|`` estimates hb's
  truncation error);
- shooting, on the structure or its Craig-Bampton model (``systems.reduction``), and for a
  reduced model once more with twice the modes (``|sh - sh2|`` estimates the reduction's error);
- hb's EPMC backbone point (scenario ``epmc``): the damping of the nonlinear mode.

Cross-check per point: ``|omega_sh / omega_hb31 - 1| <= SAFETY (est_hb + est_sh) + FLOOR``; both
estimates are measured at that point, so the tolerance is each solver's own error, with margin.
The identifiers (``compare.identifiers.identify``) and the MAC of the fundamental deflection
shape against the first linear mode are tabulated against the mode's damping: findings, not
checks (``docs/findings.md``, "Where the identifiers part ways").
"""
from __future__ import annotations

import csv
import html
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from compare.identifiers import identify
from compare.solvers import load
from systems import System
from systems.scenarios import amplitude_range

POINTS = 8
SAFETY = 3.0
FLOOR = 1e-9


@dataclass(frozen=True)
class Point:
    amplitude: float
    omega: float
    omega_shooting: float
    difference: float
    tolerance: float
    est_hb: float
    est_shooting: float
    zeta_mode: float
    zeta_epmc: float
    zeta_modal: float
    zeta_frf: float
    mac: float
    passed: bool


@dataclass
class SystemReport:
    system: System
    points: list = field(default_factory=list)
    failed: list = field(default_factory=list)     # one line per amplitude that did not solve
    reduction: dict | None = None

    @property
    def ok(self) -> bool:
        return bool(self.points) and not self.failed and all(p.passed for p in self.points)

    def summary_line(self) -> str:
        good = sum(p.passed for p in self.points)
        return (f"{self.system.name}: {good}/{len(self.points)} cross-checks passed"
                + (f", {len(self.failed)} amplitudes did not solve" if self.failed else "")
                + (" - PASS" if self.ok else " - FAIL"))


def _mac(a, b) -> float:
    return float(abs(a @ b) ** 2 / ((a @ a) * (b @ b)))


def _reduced_twice(shooting, sol):
    """Shooting's options with twice the kept modes (plus one) of a reduced record, or None."""
    red = sol.settings.get("reduction")
    return None if not red else shooting.ShootingOptions(modes=2 * red["modes"] + 1)


def build(system: System, *, points: int = POINTS, progress=None) -> SystemReport:
    say = progress or (lambda line: None)
    hb, shooting = load("hb"), load("shooting")
    lo, hi = amplitude_range(system)
    phi1 = system.linear_modes().phi[:, 0]
    rep = SystemReport(system=system)
    prev = {}
    for X in np.geomspace(lo, hi, points):
        X = float(X)
        sols = {}
        for key, solve in (("hb", lambda g: hb.solve_point(system, amplitude=X, guess=g)),
                           ("hb31", lambda g: hb.solve_point(system, amplitude=X, harmonics=31, guess=g)),
                           ("mode", lambda g: hb.solve_point(system, amplitude=X, scenario="epmc", guess=g)),
                           ("sh", lambda g: shooting.solve_point(system, amplitude=X, guess=g))):
            sol = solve(prev.get(key))
            if not sol.converged and key in prev:     # a step too far for the neighbour's guess
                sol = solve(None)
            sols[key] = sol
        bad = [k for k, s in sols.items() if not s.converged]
        if bad:
            rep.failed.append(f"X1 = {X:.4g} m: " + "; ".join(
                f"{k} {sols[k].status.value}" + (f" ({sols[k].reason})" if getattr(sols[k], "reason", None) else "")
                for k in bad))
            say(rep.failed[-1])
            continue
        prev = sols
        twice = _reduced_twice(shooting, sols["sh"])
        est_sh = 0.0
        if twice is not None:
            rep.reduction = sols["sh"].settings["reduction"]
            sh2 = shooting.solve_point(system, amplitude=X, guess=sols["sh"], options=twice)
            est_sh = abs(sh2.omega / sols["sh"].omega - 1.0) if sh2.converged else float("inf")
        w, w31, ws = sols["hb"].omega, sols["hb31"].omega, sols["sh"].omega
        est_hb = abs(w / w31 - 1.0)
        diff = abs(ws / w31 - 1.0)
        tol = SAFETY * (est_hb + est_sh) + FLOOR
        z = identify(sols["hb"], system)
        s = sols["hb"]
        psi = np.hypot(s.x_cos[1], s.x_sin[1]) * np.sign(s.x_sin[1])
        rep.points.append(Point(amplitude=X, omega=w, omega_shooting=ws, difference=diff, tolerance=tol,
                                est_hb=est_hb, est_shooting=est_sh,
                                zeta_mode=float(sols["mode"].settings["zeta_epmc_mode"]),
                                zeta_epmc=z["epmc"], zeta_modal=z["modal"], zeta_frf=z["frf"],
                                mac=_mac(psi, phi1), passed=diff <= tol))
        say(f"X1 = {X:.4g} m: omega {w:.8g} rad/s, shooting {diff:.2e} from hb (tolerance {tol:.2e})")
    return rep


# --- rendering ------------------------------------------------------------------------------------

def _figure(rep: SystemReport, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    X = np.array([p.amplitude for p in rep.points])
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    a.plot(X, [p.omega for p in rep.points], "o-", label="hb, N_h 15")
    a.plot(X, [p.omega_shooting for p in rep.points], "x", ms=9, label="shooting")
    a.set(xscale="log", xlabel="drive amplitude X1 [m]", ylabel="omega [rad/s]",
          title=f"{rep.system.name}: baseline phase resonance")
    a.legend()
    for key, style, label in (("zeta_mode", "k-", "nonlinear mode (EPMC backbone)"),
                              ("zeta_epmc", "o--", "EPMC identifier (Eq. 9)"),
                              ("zeta_modal", "s--", "modal power (Eq. 25)"),
                              ("zeta_frf", "^--", "drive-point FRF (Eq. 28)")):
        b.plot(X, [getattr(p, key) for p in rep.points], style, label=label)
    b.set(xscale="log", xlabel="drive amplitude X1 [m]", ylabel="zeta",
          title=f"{rep.system.name}: damping ratios (hb, N_h 15)")
    b.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


COLUMNS = [f for f in Point.__dataclass_fields__]


def _markdown(rep: SystemReport) -> str:
    lines = [f"# Validation report: {rep.system.name}", "", f"**{rep.summary_line()}**", ""]
    if rep.failed:
        lines += ["Amplitudes that did not solve:", ""] + [f"- {f}" for f in rep.failed] + [""]
    if rep.reduction:
        lines += [f"shooting ran on a Craig-Bampton model: {rep.reduction['modes']} fixed-interface modes, "
                  f"interface DOFs {rep.reduction['interface']}", ""]
    lines += [f"Cross-check: |omega_shooting / omega_hb31 - 1| <= {SAFETY:g} (hb's estimate |hb15/hb31 - 1| + "
              f"shooting's reduction estimate) + {FLOOR:g}.", "",
              "| X1 [m] | omega hb [rad/s] | shooting - hb31 | tolerance | zeta mode | zeta EPMC | zeta modal "
              "| zeta FRF | MAC | result |", "|" + "---|" * 10]
    for p in rep.points:
        lines.append(f"| {p.amplitude:.4g} | {p.omega:.8g} | {p.difference:.2e} | {p.tolerance:.2e} | "
                     f"{p.zeta_mode:.6f} | {p.zeta_epmc:.6f} | {p.zeta_modal:.6f} | {p.zeta_frf:.6f} | "
                     f"{p.mac:.5f} | {'pass' if p.passed else 'FAIL'} |")
    return "\n".join(lines) + "\n"


def write(rep: SystemReport, target) -> Path:
    """Render into the entered :class:`compare.outputs.ReportDir` ``target``."""
    tmp = target.staging()
    try:
        (tmp / "data").mkdir()
        with open(tmp / "data" / "points.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=COLUMNS)
            w.writeheader()
            for p in rep.points:
                w.writerow(asdict(p))
        if rep.points:
            _figure(rep, tmp / "system.png")
        md = _markdown(rep)
        (tmp / "summary.md").write_text(md)
        img = '<p><img src="system.png" alt="omega and damping against amplitude"></p>' if rep.points else ""
        (tmp / "index.html").write_text(
            "<!DOCTYPE html><html><head><meta charset='utf-8'><title>"
            f"{html.escape(rep.system.name)}</title></head><body><pre>{html.escape(md)}</pre>{img}"
            "<p><a href='summary.md'>summary.md</a> - <a href='data/points.csv'>data/points.csv</a></p>"
            "</body></html>\n")
        return target.commit(tmp)
    except BaseException:
        target.discard(tmp)
        raise
