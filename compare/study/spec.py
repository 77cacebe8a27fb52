"""The study file (TOML, schema in ``docs/studies.md``): one system, one task kind with its fixed
options, and the varied quantities; parsed into a frozen :class:`Study` and checked whole
before anything runs.

Rows: the grids (``values``, ``linspace``, ``geomspace``) are crossed, the first named varying
slowest; the random draws (``normal``, ``lognormal``, ``uniform``) are joint: ``draws`` rows
drawn once from ``numpy.random.default_rng(seed)``, in the file's order of the random names,
and crossed with the grid (the same draws at every grid point, so that a grid input's effect is
not mixed with sampling noise). Row ``i`` of the list is task ``i``.

The system is a preset or a system file (``docs/systems.md``), found relative to the study
file and read by each task (with ``--scheduler``, the workers must see it at the same path).

Every mistake is an ``InputError`` naming the file, the table and the key: an unknown name, an
empty or reversed range, a negative standard deviation, a value its parameter refuses (the
first row, and each varied name at each grid value and at its extreme draws, are built here in
Python before any task runs: :func:`_probes`).
"""
from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

try:  # the standard library from Python 3.11; the studies extra installs tomli before that
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from systems import PRESETS, SHAKER_PRESETS, InputError
from systems.limits import MAX_GRID_POINTS, check_count
from systems.shaker import ShakerParams
from systems.sysfile import is_system_file

TASKS = ("solve", "backbone", "pll", "crosscheck")
MAX_TASKS = 1_000_000  # rows of one study (its parameter rows alone take ~100 bytes each)
MAX_DRAWS = MAX_TASKS

# option name -> type, per task kind; "list" options are [START, STOP, COUNT] and never varied
OPTIONS = {
    "solve": {"solver": str, "scenario": str, "amplitude": float, "force": float, "voltage": float,
              "harmonics": int, "shaker": str},
    "backbone": {"solver": str, "scenario": str, "harmonics": int, "shaker": str, "amplitudes": list},
    "pll": {"levels": list, "mode": str, "shaker": str, "noise": float, "seed": int, "settle_tol": float,
            "harmonics": int},
    "crosscheck": {"scenario": str, "quick": bool},
}
GRIDS = ("values", "linspace", "geomspace")
DRAWS = ("normal", "lognormal", "uniform")
_TOP = {"system", "task", "options", "set", "vary", "draws", "seed"}
_SHAKER_FIELDS = tuple(f for f in ShakerParams.__dataclass_fields__ if f != "name")


@dataclass(frozen=True, kw_only=True)
class Varied:
    """One ``[vary.NAME]`` table: a grid (``values``) or a distribution (``dist`` with its two
    ``params``: mean and std, median and log-std, or low and high)."""

    name: str
    values: tuple = ()
    dist: str = ""
    params: tuple = ()

    @property
    def random(self) -> bool:
        return bool(self.dist)


@dataclass(frozen=True, kw_only=True)
class Study:
    """A checked study file.

    system : preset name.  task : one of :data:`TASKS`.  options : the task's fixed options.
    fixed : fixed parameter overrides (``[set]``; ``shaker.NAME`` for the shaker).
    varied : the ``[vary.NAME]`` tables in file order.  draws, seed : the joint random draws.
    """

    system: str
    task: str
    options: dict
    fixed: dict
    varied: tuple
    draws: int = 0
    seed: int | None = None

    @property
    def names(self) -> tuple:
        """The varied names, the table's input columns."""
        return tuple(v.name for v in self.varied)

    @property
    def n_tasks(self) -> int:
        n = math.prod(len(v.values) for v in self.varied if not v.random)
        return n * (self.draws if self.draws else 1)

    def rows(self) -> list[dict]:
        """Task ``i``'s parameters (a dict of the varied names, plus ``draw`` with random draws)."""
        grids = [v for v in self.varied if not v.random]
        randoms = [v for v in self.varied if v.random]
        drawn = _draw(randoms, self.draws, self.seed) if randoms else None
        rows = []
        for point in itertools.product(*(v.values for v in grids)):
            base = dict(zip((v.name for v in grids), point))
            for d in range(self.draws) if randoms else (None,):
                row = dict(base)
                if d is not None:
                    row.update({v.name: float(drawn[j, d]) for j, v in enumerate(randoms)})
                    row["draw"] = d
                rows.append({n: row[n] for n in (*self.names, *(("draw",) if d is not None else ()))})
        return rows

    def canonical(self) -> str:
        """The study as canonical JSON: two files with the same study (comments, order of
        keys aside) give the same text; ``--resume`` compares it."""
        return json.dumps({"system": self.system, "task": self.task, "options": self.options,
                           "set": self.fixed, "draws": self.draws, "seed": self.seed,
                           "vary": [v.__dict__ for v in self.varied]}, sort_keys=True, default=list)


def _draw(randoms, n, seed) -> np.ndarray:
    rng = np.random.default_rng(seed)
    out = np.empty((len(randoms), n))
    for j, v in enumerate(randoms):
        a, b = v.params
        if v.dist == "normal":
            out[j] = rng.normal(a, b, n)
        elif v.dist == "lognormal":
            out[j] = a * np.exp(rng.normal(0.0, b, n))
        else:
            out[j] = rng.uniform(a, b, n)
    return out


def _flatten(table: dict, where: str, leaf) -> dict:
    """``{"shaker": {"k_s2": x}}`` -> ``{"shaker.k_s2": x}`` (TOML reads ``[vary.shaker.k_s2]``
    and ``[vary."shaker.k_s2"]`` differently); ``leaf(value)`` says a value is an entry."""
    out = {}
    for key, value in table.items():
        if isinstance(value, dict) and not leaf(value):
            for k, v in _flatten(value, f"{where}.{key}", leaf).items():
                out[f"{key}.{k}"] = v
        else:
            out[key] = value
    return out


def _number(where: str, value, kind=float):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{where} must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise InputError(f"{where} must be finite, got {value!r}")
    if kind is int:
        if not x.is_integer():
            raise InputError(f"{where} must be an integer, got {value!r}")
        return int(x)
    return x


def _kind(study_system: str, task: str, name: str, where: str):
    """The type of varied or fixed name ``name``: a system or shaker parameter (float) or an
    option of the task; ``InputError`` for any other name (a system file's dotted keys are
    checked when the rows are built, by :func:`systems.sysfile.load_system`)."""
    if name.startswith("shaker."):
        if task == "crosscheck":
            raise InputError(f"{where}: crosscheck runs the presets as published, without a shaker "
                             f"parameter to vary")
        if name[len("shaker."):] not in _SHAKER_FIELDS:
            raise InputError(f"{where}: unknown shaker parameter {name[len('shaker.'):]!r}; known: "
                             f"{', '.join(sorted(_SHAKER_FIELDS))}")
        return float
    if name in OPTIONS[task]:
        return OPTIONS[task][name]
    if is_system_file(study_system):
        return float
    if name in PRESETS[study_system].defaults:
        if task == "crosscheck":
            raise InputError(f"{where}: crosscheck runs the presets as published "
                             f"(compare.crosscheck); it cannot vary the system parameter {name!r}")
        return float
    raise InputError(f"{where}: unknown name {name!r}: not a parameter of {study_system!r} "
                     f"({', '.join(PRESETS[study_system].defaults)}), not shaker.NAME, and not an "
                     f"option of task {task!r} ({', '.join(OPTIONS[task])})")


def _varied(name: str, table, kind, where: str) -> Varied:
    if not isinstance(table, dict):
        raise InputError(f"{where} must be a table ([vary.{name}] with one of "
                         f"{', '.join(GRIDS + DRAWS)}), got {table!r}")
    keys = [k for k in table if k in GRIDS + DRAWS]
    extra = sorted(set(table) - set(keys))
    if extra:
        raise InputError(f"{where}: unknown key {extra[0]!r}; give one of {', '.join(GRIDS + DRAWS)}")
    if len(keys) != 1:
        raise InputError(f"{where}: give exactly one of {', '.join(GRIDS + DRAWS)}, got "
                         f"{', '.join(keys) or 'none'}")
    key, = keys
    spec = table[key]
    if kind is list:
        raise InputError(f"{where}: the option {name!r} is a range itself and cannot be varied")
    if key == "values":
        if not isinstance(spec, list) or not spec:
            raise InputError(f"{where}.values must be a non-empty list, got {spec!r}")
        check_count(f"{where}.values length", len(spec), 1, MAX_GRID_POINTS, 100, "parameter rows")
        if kind is str:
            bad = [v for v in spec if not isinstance(v, str)]
            if bad:
                raise InputError(f"{where}.values must be names (strings), got {bad[0]!r}")
            vals = tuple(spec)
        elif kind is bool:
            bad = [v for v in spec if not isinstance(v, bool)]
            if bad:
                raise InputError(f"{where}.values must be true or false, got {bad[0]!r}")
            vals = tuple(spec)
        else:
            vals = tuple(_number(f"{where}.values[{i}]", v, kind) for i, v in enumerate(spec))
        if len(set(vals)) != len(vals):
            raise InputError(f"{where}.values repeats a value: {list(vals)!r}")
        return Varied(name=name, values=vals)
    if kind not in (float, int):
        raise InputError(f"{where}: {name!r} takes names or true/false: give values = [...]")
    if not isinstance(spec, list):
        raise InputError(f"{where}.{key} must be a list, got {spec!r}")
    if key in GRIDS:
        if len(spec) != 3:
            raise InputError(f"{where}.{key} must be [start, stop, count], got {spec!r}")
        a, b = (_number(f"{where}.{key}[{i}]", spec[i]) for i in (0, 1))
        n = check_count(f"{where}.{key} count", _number(f"{where}.{key}[2]", spec[2], int), 1,
                        MAX_GRID_POINTS, 100, "parameter rows")
        if n > 1 and a == b:
            raise InputError(f"{where}.{key}: the range is empty (start = stop = {a:g})")
        if key == "geomspace" and (a <= 0 or b <= 0):
            raise InputError(f"{where}.geomspace needs start and stop > 0, got {a:g}, {b:g}")
        vals = (np.linspace if key == "linspace" else np.geomspace)(a, b, n)
        if kind is int:
            if not all(float(v).is_integer() for v in vals):
                raise InputError(f"{where}.{key}: {name!r} takes integers, and the range gives "
                                 f"{vals.tolist()!r}")
            return Varied(name=name, values=tuple(int(v) for v in vals))
        return Varied(name=name, values=tuple(float(v) for v in vals))
    if kind is int:
        raise InputError(f"{where}.{key}: {name!r} takes integers: give values = [...] or linspace")
    if len(spec) != 2:
        what = {"normal": "[mean, std]", "lognormal": "[median, log_std]", "uniform": "[low, high]"}[key]
        raise InputError(f"{where}.{key} must be {what}, got {spec!r}")
    a, b = (_number(f"{where}.{key}[{i}]", spec[i]) for i in (0, 1))
    if key == "normal" and b < 0:
        raise InputError(f"{where}.normal: the standard deviation must be >= 0, got {b:g}")
    if key == "lognormal" and (a <= 0 or b < 0):
        raise InputError(f"{where}.lognormal needs median > 0 and log_std >= 0, got {a:g}, {b:g}")
    if key == "uniform" and not a < b:
        raise InputError(f"{where}.uniform: the range is empty, need low < high, got [{a:g}, {b:g}]")
    return Varied(name=name, dist=key, params=(a, b))


def _options(task: str, raw, where: str) -> dict:
    if not isinstance(raw, dict):
        raise InputError(f"{where} must be a table, got {raw!r}")
    out = {}
    for key, value in raw.items():
        kind = OPTIONS[task].get(key)
        if kind is None:
            raise InputError(f"{where}: unknown option {key!r} of task {task!r}; known: "
                             f"{', '.join(OPTIONS[task])}")
        w = f"{where}.{key}"
        if kind is list:
            if not isinstance(value, list) or len(value) != 3:
                raise InputError(f"{w} must be [start, stop, count], got {value!r}")
            out[key] = [_number(f"{w}[0]", value[0]), _number(f"{w}[1]", value[1]),
                        _number(f"{w}[2]", value[2], int)]
        elif kind is str or kind is bool:
            if not isinstance(value, kind):
                raise InputError(f"{w} must be {'a name' if kind is str else 'true or false'}, got {value!r}")
            out[key] = value
        else:
            out[key] = _number(w, value, kind)
    if "shaker" in out and out["shaker"] not in SHAKER_PRESETS:
        raise InputError(f"{where}.shaker: unknown shaker {out['shaker']!r}; known: {', '.join(SHAKER_PRESETS)}")
    return out


def parse(doc: dict, where: str = "study", base: Path = Path(".")) -> Study:
    """A :class:`Study` from the parsed TOML ``doc`` (``where`` names the file in errors; a
    system file is found relative to ``base``, the study file's directory)."""
    extra = sorted(set(doc) - _TOP)
    if extra:
        raise InputError(f"{where}: unknown key {extra[0]!r}; known: {', '.join(sorted(_TOP))}")
    system, task = doc.get("system"), doc.get("task")
    if isinstance(system, str) and is_system_file(system):
        path = (base / system).resolve()
        if not path.is_file():
            raise InputError(f"{where}: system file {system!r} not found (relative to {base.resolve()})")
        system = str(path)
    elif not isinstance(system, str) or system not in PRESETS:
        raise InputError(f"{where}: system must be one of {', '.join(PRESETS)} or a system file "
                         f"(docs/systems.md), got {system!r}")
    if task not in TASKS:
        raise InputError(f"{where}: task must be one of {', '.join(TASKS)}, got {task!r}")
    options = _options(task, doc.get("options", {}), f"{where}: [options]")
    fixed_raw = doc.get("set", {})
    if not isinstance(fixed_raw, dict):
        raise InputError(f"{where}: [set] must be a table, got {fixed_raw!r}")
    fixed = {}
    for name, value in _flatten(fixed_raw, "set", lambda v: False).items():
        w = f"{where}: [set] {name}"
        if _kind(system, task, name, w) is not float or name in OPTIONS[task]:
            raise InputError(f"{w}: [set] takes system and shaker parameters; put options in [options]")
        fixed[name] = _number(w, value)
    vary_raw = doc.get("vary", {})
    if not isinstance(vary_raw, dict):
        raise InputError(f"{where}: [vary] must be a table of [vary.NAME] tables")
    varied = []
    for name, table in _flatten(vary_raw, "vary", lambda v: bool(set(v) & set(GRIDS + DRAWS))).items():
        w = f"{where}: [vary.{name}]"
        kind = _kind(system, task, name, w)
        if name in options or name in fixed:
            raise InputError(f"{w}: {name!r} is also fixed in [{'options' if name in options else 'set'}]")
        varied.append(_varied(name, table, kind, w))
    randoms = [v.name for v in varied if v.random]
    draws, seed = doc.get("draws"), doc.get("seed")
    if randoms:
        if draws is None or seed is None:
            raise InputError(f"{where}: random [vary.{randoms[0]}] needs draws = N and seed = S at the top level")
        draws = check_count(f"{where}: draws", _number(f"{where}: draws", draws, int), 1, MAX_DRAWS, 100,
                            "parameter rows")
        seed = _number(f"{where}: seed", seed, int)
        if seed < 0:
            raise InputError(f"{where}: seed must be >= 0, got {seed}")
    elif draws is not None or seed is not None:
        raise InputError(f"{where}: draws and seed apply to random [vary.NAME] tables "
                         f"({', '.join(DRAWS)}), and there is none")
    study = Study(system=system, task=task, options=options, fixed=fixed, varied=tuple(varied),
                  draws=draws or 0, seed=seed)
    n = math.prod(len(v.values) for v in varied if not v.random)
    check_count(f"{where}: the number of tasks", n * (draws or 1), 1, MAX_TASKS, 100, "parameter rows")
    return study


def load(path) -> Study:
    """Read, parse and check the study file ``path``: the rows of :func:`_probes` are built
    (system, shaker, levels) so that a bad value fails here, before anything runs."""
    from .tasks import prepare

    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise InputError(f"study file {path}: cannot read it: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise InputError(f"study file {path}: not a text file") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"study file {path}: not valid TOML: {exc}") from None
    study = parse(doc, where=p.name, base=p.parent)
    rows = study.rows()
    for name, value in _probes(study, rows):
        try:
            prepare(study, {**rows[0], **({} if name is None else {name: value})})
        except InputError as exc:
            i = 0 if name is None else next(i for i, r in enumerate(rows) if r[name] == value)
            shown = ", ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in rows[i].items())
            raise InputError(f"{p.name}: task {i} ({shown or 'no varied names'}): {exc}") from None
    return study


def _probes(study, rows):
    """The rows :func:`load` builds: the first, then each varied name at each of its grid values
    and at its smallest and largest draw, the others as in the first row. A parameter's checks
    are ranges (positive, a magnitude bound), so its extremes stand for every value between; a
    million tasks are checked in a second, not an hour."""
    yield None, None
    for v in study.varied:
        if v.random:
            drawn = [r[v.name] for r in rows]
            yield from ((v.name, x) for x in (min(drawn), max(drawn)))
        else:
            yield from ((v.name, x) for x in v.values)
