"""What the ``nfa`` subcommands share (``compare.cli``, ``compare.pll_cli``): the system from
the command line, the ``START:STOP:COUNT`` ranges, the ``--json`` record of a solution and its
writer, and the warnings a solver raised, collected into one line."""
from __future__ import annotations

import contextlib
import json
import math
import warnings

import numpy as np

from systems import DEFAULT_SHAKER, PRESETS, InputError, make_shaker, make_system
from systems.limits import MAX_GRID_POINTS, check_count, check_level, record_bytes
from systems.sysfile import is_system_file, load_system


def add_system_arguments(p) -> None:
    """The positional preset name or system file and ``--set NAME=VALUE`` of a subcommand parser."""
    p.add_argument("system", help=f"preset name ({', '.join(PRESETS)}) or a system file FILE.toml "
                                  f"(docs/systems.md)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override a system parameter (a preset's name, or a file's dotted key such as "
                        "elements.0.k_nl; shaker.NAME for the shaker); repeatable")


def _parse_set(pairs):
    """``NAME=VALUE`` pairs -> (system overrides, shaker overrides); ``shaker.NAME`` goes to the shaker."""
    system, shaker = {}, {}
    for pair in pairs or ():
        name, sep, value = pair.partition("=")
        if not sep or not name:
            raise InputError(f"--set expects NAME=VALUE, got {pair!r}")
        try:
            v = float(value)
        except ValueError:
            raise InputError(f"--set {name}: value must be a number, got {value!r}") from None
        if not math.isfinite(v):
            raise InputError(f"--set {name}: value must be finite, got {value!r}")
        if name.startswith("shaker."):
            shaker[name[len("shaker."):]] = v
        else:
            system[name] = v
    return system, shaker


def parse_range(text: str, option: str = "--amplitudes", min_count: int = 2,
                max_count: int = MAX_GRID_POINTS, bytes_each: float = record_bytes(1, 15),
                what: str = "solution records") -> np.ndarray:
    """``START:STOP:COUNT`` -> ``COUNT`` values from START to STOP, 0 < START < STOP
    (START alone when COUNT is 1); ``COUNT <= max_count``, checked before anything is allocated
    (the error gives the memory of ``COUNT`` times ``bytes_each`` of ``what``)."""
    parts = text.split(":")
    if len(parts) != 3:
        raise InputError(f"{option} must be START:STOP:COUNT, got {text!r}")
    try:
        start, stop, count = float(parts[0]), float(parts[1]), float(parts[2])
    except ValueError:
        raise InputError(f"{option} must be START:STOP:COUNT of numbers, got {text!r}") from None
    start = check_level(f"{option} START", start)
    stop = check_level(f"{option} STOP", stop)
    count = check_count(f"{option} COUNT", count, min_count, max_count, bytes_each, what)
    if count > 1 and stop <= start:
        raise InputError(f"{option} STOP must exceed START, got {start}:{stop}")
    return np.linspace(start, stop, count)


def build_system(args):
    """``(system, shaker)`` of a subcommand's preset, ``--set`` overrides and ``--shaker`` (the
    shaker also for scenario ``ec`` or any ``shaker.NAME`` override; else None)."""
    sys_over, shaker_over = _parse_set(args.set)
    if is_system_file(args.system):
        system = load_system(args.system, **sys_over)
    else:
        system = make_system(args.system, **sys_over)
    shaker = None
    if getattr(args, "scenario", "baseline") == "ec" or shaker_over or getattr(args, "shaker", None):
        shaker = make_shaker(getattr(args, "shaker", None) or DEFAULT_SHAKER, **shaker_over)
    return system, shaker


def _series(cos, sin, dof):
    return {"mean": float(cos[0, dof]), "cos": cos[1:, dof].tolist(), "sin": sin[1:, dof].tolist()}


def solution_record(sol, system) -> dict:
    """The ``--json`` object of one solution (documented in docs/cli.md)."""
    from compare.identifiers import identify, zeta_multiharmonic

    d = sol.drive_dof
    # an EPMC orbit has no force for the identifiers: its damping is the mode's own (below)
    measurable = sol.amplitude > 0 and sol.omega > 0 and sol.scenario != "epmc"
    zeta = identify(sol, system) if measurable else {}
    rec = {
        "system": sol.system, "solver": sol.solver, "scenario": sol.scenario,
        "harmonics": sol.harmonics, "omega": sol.omega, "amplitude": sol.amplitude,
        "force_amplitude": sol.force_amplitude,
        "displacement": _series(sol.x_cos, sol.x_sin, d), "force": _series(sol.f_cos, sol.f_sin, d),
        "zeta": {k: float(v) for k, v in zeta.items()},
        "zeta_multiharmonic": float(zeta_multiharmonic(sol, mass=system.M)) if measurable else None,
        "converged": sol.converged, "status": sol.status.value, "residual": sol.residual,
        "stable": sol.stable,
        "floquet": None if sol.floquet is None else [[float(m.real), float(m.imag)] for m in sol.floquet],
        "error_estimate": sol.error_estimate, "settings": dict(sol.settings),
        "parameters": dict(system.parameters),
        "pll_stable": sol.pll_stable,
        "pll_floquet": (None if sol.pll_floquet is None
                        else [[float(m.real), float(m.imag)] for m in sol.pll_floquet]),
    }
    if sol.scenario == "epmc":
        rec["xi"] = sol.settings.get("xi")
        rec["zeta_epmc_mode"] = sol.settings.get("zeta_epmc_mode")
    for name, (c, s) in sol.signals.items():
        rec.setdefault("signals", {})[name] = {"mean": float(c[0]), "cos": c[1:].tolist(), "sin": s[1:].tolist()}
    return rec


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


def dump_json(obj) -> str:
    """``obj`` as indented JSON, numpy values as Python ones and NaN/inf as null."""
    def clean(v):  # JSON has no NaN/inf: write null
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v
    return json.dumps(clean(json.loads(json.dumps(obj, default=_json_default))), indent=2)


# warnings Python hides by default stay hidden; the others are what a solver ran into
_QUIET_WARNINGS = (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning)


@contextlib.contextmanager
def collected_warnings():
    """Collect the warnings raised in the block (numpy's ``RuntimeWarning`` on an overflow, a
    singular matrix, ...) instead of printing them; yields a list that :func:`warning_note`
    turns into one line."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield caught


def warning_note(caught) -> str:
    """``"numerical warnings: overflow encountered in multiply (x3), ..."``, or ``""``."""
    counts = {}
    for w in caught:
        if not issubclass(w.category, _QUIET_WARNINGS):
            text = str(w.message).splitlines()[0] if str(w.message) else w.category.__name__
            counts[text] = counts.get(text, 0) + 1
    if not counts:
        return ""
    parts = [t if n == 1 else f"{t} (x{n})" for t, n in counts.items()]
    more = f", and {len(parts) - 3} more" if len(parts) > 3 else ""
    return "numerical warnings: " + ", ".join(parts[:3]) + more
