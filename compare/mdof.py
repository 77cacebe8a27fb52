"""Where the damping identifiers part ways (issue 14, item 4): on MDOF structures, the three
identifiers of the paper against the damping of the nonlinear mode itself.

For each amplitude of a structure's phase-resonance backbone (hb) this tabulates

- ``epmc``, ``modal``, ``frf``: the identifiers with the model's data (``identify``: the full
  mass matrix, every linear mode; FRF at the drive point);
- ``frf_nc``: the FRF identifier with a non-collocated output (the ``phi_i phi_o`` variant);
- ``epmc_s``, ``modal_s``: the same two from a test's view, ``SENSORS`` measured DOFs and the
  first ``MODES`` linear modes at them (experimental mass of Eq. 10, modal filter of Eq. 13),
  where the filter leaks the unmeasured modes;
- ``mode``: the damping ratio of the nonlinear mode at the same drive amplitude, by the EPMC
  (``hb``, scenario ``epmc``: the reference the identifiers try to measure), solved from the
  forced orbit of the row so that it is that orbit's mode (:func:`_mode_of`);
- ``mac``: the MAC of the fundamental deflection shape against the first linear mode, the
  measure of how far the mode shape has changed.

Run ``python -m compare.mdof`` (prints the tables; docs/findings.md quotes them); ``nfa report``
has them as its MDOF section (:func:`run_all`, :func:`summary_rows`).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from compare.identifiers import identify, zeta_epmc, zeta_frf, zeta_modal
from compare.solvers import ORBIT_ONLY, load
from systems import PeriodicSolution, System, make_system

# preset -> (amplitudes of the drive DOF (m), non-collocated output DOF, sensor DOFs)
CASES = {
    "duffing2dof": (np.linspace(0.05, 0.8, 4), 1, (0, 1)),
    "chain3_joint": (np.array([0.01, 0.05, 0.2, 0.5]), 2, (0, 1, 2)),
    "beam_cubic": (np.array([2e-4, 1e-3, 2e-3, 3e-3]), 18, (38, 18, 8)),
}
MODES = 2
# the shaker in the loop (hb's EC balance is not condensed: the 40-DOF beam's point takes
# 0.3-1.4 s, its time check on the beam's Craig-Bampton model)
EC_CASES = ("duffing2dof", "chain3_joint", "beam_cubic")
# The lowest MAC of a forced orbit's fundamental shape against its mode's (the EPMC orbit at the
# same drive amplitude) that is one mode: measured at least 0.97 over every case (beam_cubic EC
# at 3 mm: the stinger's harmonics), 0.007 .. 0.02 for the fourth mode found there by a bad guess.
SAME_MODE_MAC = 0.9


@dataclass(frozen=True)
class Row:
    amplitude: float
    omega: float
    epmc: float
    modal: float
    frf: float
    frf_nc: float
    epmc_s: float
    modal_s: float
    mode: float
    mac: float


def _mac(a: np.ndarray, b: np.ndarray) -> float:
    return float(abs(a @ b) ** 2 / ((a @ a) * (b @ b)))


def _shape(sol: PeriodicSolution) -> np.ndarray:
    """The fundamental deflection shape (n_dof,), signed by the sine part."""
    return np.hypot(sol.x_cos[1], sol.x_sin[1]) * np.sign(sol.x_sin[1])


def _mode_of(hb, system: System, sol: PeriodicSolution, X: float) -> tuple[PeriodicSolution | None, str]:
    """The EPMC orbit of the nonlinear mode that ``sol`` (a converged forced orbit) sits on, at its
    drive amplitude ``X`` (m), and ``""``; or None and why there is none.

    Newton starts from ``sol`` itself: the forced orbit is the mode's nearest known point (beam_cubic
    at 3 mm: baseline omega 415.456 against the mode's 415.495 rad/s, MAC 0.99999; EC 379.67, MAC
    0.973). Started from the mode at the previous amplitude instead (2 mm, 282.8 rad/s, across
    the 3:1 internal resonance with the second mode, where the backbone folds twice between 1.5
    and 2.65 mm), Newton wandered for 39-40 iterations to the fourth mode (5127 rad/s, zeta
    0.00997 against the first mode's 0.00714), and whether it stopped there within the iteration
    limit depended on the round-off of the BLAS's thread count. A result whose fundamental shape
    is not the orbit's (MAC below :data:`SAME_MODE_MAC`) is another mode, never tabulated."""
    mode = hb.solve_point(system, amplitude=X, scenario="epmc", guess=sol, **ORBIT_ONLY["hb"])
    if not mode.converged:
        return None, f"the epmc orbit did not converge ({mode.status.value})"
    mac = _mac(_shape(mode), _shape(sol))
    if mac < SAME_MODE_MAC:
        return None, (f"the epmc orbit found (omega {mode.omega:.5g} rad/s) is another mode than the "
                      f"{sol.scenario} orbit's (MAC {mac:.3f} of their fundamental shapes)")
    return mode, ""


def _sensor_view(sol: PeriodicSolution, sensors) -> PeriodicSolution:
    """The record at the sensor DOFs only (the drive DOF first among them)."""
    idx = list(sensors)
    return replace(sol, x_cos=sol.x_cos[:, idx], x_sin=sol.x_sin[:, idx], f_cos=sol.f_cos[:, idx],
                   f_sin=sol.f_sin[:, idx], drive_dof=idx.index(sol.drive_dof),
                   response_dof=idx.index(sol.drive_dof))


def study(name: str, system: System | None = None, scenario: str = "baseline") -> tuple[list[Row], list[str]]:
    """The rows of preset ``name`` in ``scenario`` (``baseline`` or ``ec``: the default shaker)
    and a line per amplitude without a row: an orbit did not converge, or the EPMC orbit found is
    another mode than the forced orbit's (``system``: overrides the preset)."""
    amplitudes, nc, sensors = CASES[name]
    system = make_system(name) if system is None else system
    modes = system.linear_modes()
    phi1 = modes.phi[:, 0]
    phi_s = modes.phi[list(sensors), :MODES]
    hb = load("hb")
    rows, failed = [], []
    guess = None
    for X in amplitudes:
        sol = hb.solve_point(system, amplitude=float(X), scenario=scenario, guess=guess, **ORBIT_ONLY["hb"])
        if not sol.converged and guess is not None:   # a step too far for the neighbour's guess
            sol = hb.solve_point(system, amplitude=float(X), scenario=scenario, **ORBIT_ONLY["hb"])
        if not sol.converged:
            failed.append(f"X1 = {X:g} m: the {scenario} orbit did not converge ({sol.status.value})")
            continue
        guess = sol
        mode, why = _mode_of(hb, system, sol, float(X))
        if why:
            failed.append(f"X1 = {X:g} m: {why}")
            continue
        z = identify(sol, system)
        view = _sensor_view(sol, sensors)
        rows.append(Row(amplitude=float(X), omega=sol.omega, epmc=z["epmc"], modal=z["modal"], frf=z["frf"],
                        frf_nc=zeta_frf(sol, phi=modes.phi, output_dof=nc),
                        epmc_s=zeta_epmc(view, phi=phi_s), modal_s=zeta_modal(view, phi=phi_s),
                        mode=float(mode.settings["zeta_epmc_mode"]), mac=_mac(_shape(sol), phi1)))
    return rows, failed


def format_table(name: str, rows: list[Row], failed=(), scenario: str = "baseline") -> str:
    head = (f"{'X1 m':>9s} {'omega':>10s} {'mode':>9s} {'epmc':>9s} {'modal':>9s} {'frf':>9s} "
            f"{'frf_nc':>9s} {'epmc_s':>9s} {'modal_s':>9s} {'MAC':>8s}")
    what = "baseline phase resonance" if scenario == "baseline" else "the shaker in the loop (EC, sandia_50lbf)"
    lines = [f"{name}: {what} by hb (N_h 15); mode = the nonlinear mode's damping "
             f"(EPMC backbone) at the same drive amplitude", head]
    for r in rows:
        lines.append(f"{r.amplitude:9.3g} {r.omega:10.5g} {r.mode:9.5f} {r.epmc:9.5f} {r.modal:9.5f} "
                     f"{r.frf:9.5f} {r.frf_nc:9.5f} {r.epmc_s:9.5f} {r.modal_s:9.5f} {r.mac:8.5f}")
    worst = {k: max(abs(getattr(r, k) / r.mode - 1.0) for r in rows)
             for k in ("epmc", "modal", "frf", "frf_nc", "epmc_s", "modal_s")} if rows else {}
    lines.append("largest |identifier / mode - 1|: " + ", ".join(f"{k} {v:.2%}" for k, v in worst.items()))
    lines.extend(f"not in the table: {f}" for f in failed)
    return "\n".join(lines)


IDENTIFIERS = ("epmc", "modal", "frf", "frf_nc", "epmc_s", "modal_s")


def run_all(progress=None) -> dict:
    """Every case: ``(name, scenario) -> (rows, failed)``, baseline for :data:`CASES`, EC for
    :data:`EC_CASES`."""
    say = progress or (lambda line: None)
    out = {}
    for name, scenario in [(n, "baseline") for n in CASES] + [(n, "ec") for n in EC_CASES]:
        out[(name, scenario)] = study(name, scenario=scenario)
        say(f"mdof {name}/{scenario}: {len(out[(name, scenario)][0])} amplitudes")
    return out


SUMMARY_HEADER = ["system", "scenario", "X1 range [m]", "lowest MAC", "closest to the mode"] + [
    f"{k} (largest |zeta / mode - 1|)" for k in IDENTIFIERS]


def summary_rows(cases: dict) -> list[list[str]]:
    """One row per case: the largest relative departure of each identifier from the nonlinear
    mode's damping over the amplitudes, the lowest MAC, and the identifier closest to the mode."""
    rows = []
    for (name, scenario), (rs, failed) in cases.items():
        if not rs:
            rows.append([name, scenario, "none converged", "", ""] + [""] * len(IDENTIFIERS))
            continue
        worst = {k: max(abs(getattr(r, k) / r.mode - 1.0) for r in rs) for k in IDENTIFIERS}
        X = [r.amplitude for r in rs]
        rows.append([name, scenario, f"{min(X):.3g} .. {max(X):.3g}", f"{min(r.mac for r in rs):.4f}",
                     min(worst, key=worst.get)] + [f"{worst[k]:.2%}" for k in IDENTIFIERS])
    return rows


CSV_COLUMNS = ["system", "scenario", "amplitude", "omega", "mode", *IDENTIFIERS, "mac"]


def csv_rows(cases: dict):
    for (name, scenario), (rs, _) in cases.items():
        for r in rs:
            yield [name, scenario, r.amplitude, r.omega, r.mode, *(getattr(r, k) for k in IDENTIFIERS), r.mac]


def main() -> int:
    for name in CASES:
        print(format_table(name, *study(name)), end="\n\n", flush=True)
    for name in EC_CASES:
        print(format_table(name, *study(name, scenario="ec"), scenario="ec"), end="\n\n", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
