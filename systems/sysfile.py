"""Systems from a TOML file (schema: ``docs/systems.md``).

The smallest file, identical to the ``duffing`` preset::

    name = "my_duffing"
    [linear]
    M = [[1.0]]
    C = [[0.05]]
    K = [[1.0]]
    [[elements]]
    type = "cubic"
    dof = 0
    k_nl = 0.5
    [excitation]
    drive_dof = 0
    response_dof = 0

Every error names the key (``linear.M``, ``elements[1].dof``) and raises ``InputError``.
"""
from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import numpy as np

from .errors import InputError, check_finite, check_int
from .generators import beam, chain, modal_damping, rayleigh_damping
from .elements import ELEMENT_TYPES, JenkinsElement
from .oscillators import System

TOP_KEYS = {"name", "linear", "elements", "excitation"}
LINEAR_KEYS = {"M", "C", "K", "zeta", "alpha", "beta", "generator"}
# a modal model instead of matrices: omega (rad/s) or frequency (Hz), shapes, zeta; or a UFF file
MODAL_KEYS = {"omega", "frequency", "shapes", "zeta", "uff", "uff_direction"}
GENERATORS = {"chain": {"n", "m", "k"}, "beam": {"length", "width", "height", "E", "rho", "elements"}}
EXCITATION_KEYS = {"drive_dof", "response_dof", "amplitude_range"}


def _keys(cls) -> tuple[set, set]:
    """(required, optional) keys of an element type besides ``type`` and ``dof``/``dofs``: its
    dataclass fields; a Jenkins element takes ``y0``, or ``k_2`` and ``preload`` (Eq. 31)."""
    if cls is JenkinsElement:
        return {"k_T", "mu", "k_N"}, {"y0", "k_2", "preload"}
    fields = [f for f in dataclasses.fields(cls) if f.name not in ("dof", "dof2")]
    return ({f.name for f in fields if f.default is dataclasses.MISSING},
            {f.name for f in fields if f.default is not dataclasses.MISSING})


# type -> (required keys, optional keys), for every type of the element kit
ELEMENTS = {kind: _keys(cls) for kind, cls in ELEMENT_TYPES.items()}


def _unknown(where: str, got, known) -> None:
    extra = sorted(set(got) - set(known))
    if extra:
        raise InputError(f"{where}: unknown key {extra[0]!r}; known: {', '.join(sorted(known))}")


def _matrix(key: str, value, base: Path) -> np.ndarray:
    """An inline list of rows, or a file next to the system file: ``.npy``, ``name.npz:ARRAY``,
    MatrixMarket ``.mtx``, or ``.csv`` (comma-separated rows)."""
    if isinstance(value, list):
        try:
            a = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{key} must be a list of rows of numbers") from None
        if a.ndim != 2:
            raise InputError(f"{key} must be a list of rows (2-D), got {a.ndim}-D")
        return a
    if not isinstance(value, str):
        raise InputError(f"{key} must be a list of rows or a file name, got {type(value).__name__}")
    name, _, member = value.partition(":")
    path = base / name
    if not path.is_file():
        raise InputError(f"{key}: file {str(path)!r} not found")
    try:
        if path.suffix == ".npz":
            with np.load(path) as z:
                if member not in z:
                    raise InputError(f"{key}: {name} has no array {member!r}; it has {', '.join(z.files)}")
                a = np.asarray(z[member], dtype=float)
        elif path.suffix == ".npy":
            a = np.asarray(np.load(path), dtype=float)
        elif path.suffix == ".mtx":
            from scipy.io import mmread

            m = mmread(path)
            a = np.asarray(m.toarray() if hasattr(m, "toarray") else m, dtype=float)
        elif path.suffix == ".csv":
            with open(path, newline="") as f:
                a = np.array([[float(x) for x in row] for row in csv.reader(f) if row], dtype=float)
        else:
            raise InputError(f"{key}: file type {path.suffix!r} not readable; use .npy, .npz:ARRAY, .mtx or .csv")
    except InputError:
        raise
    except (OSError, ValueError) as e:
        raise InputError(f"{key}: cannot read {name}: {e}") from None
    if a.ndim != 2:
        raise InputError(f"{key}: {name} must hold a 2-D array, got {a.ndim}-D")
    return a


def _linear(lin: dict, base: Path):
    """``(M, C, K, tip)`` of the ``[linear]`` table; ``tip`` is a generator's natural drive DOF."""
    if not isinstance(lin, dict):
        raise InputError("linear must be a table")
    gen, tip = lin.get("generator"), None
    if "shapes" in lin or "uff" in lin:
        _unknown("linear", lin, MODAL_KEYS)
        return (*_modal(lin, base), None)
    _unknown("linear", lin, LINEAR_KEYS | GENERATORS.get(gen, set()))
    if gen is not None:
        if gen not in GENERATORS:
            raise InputError(f"linear.generator must be one of {', '.join(GENERATORS)}, got {gen!r}")
        needed = GENERATORS[gen]
        missing = sorted(needed - set(lin))
        if missing:
            raise InputError(f"linear.{missing[0]} is required by generator {gen!r}")
        if "M" in lin or "K" in lin:
            raise InputError("linear: give either a generator or M and K, not both")
        args = {k: lin[k] for k in needed}
        if gen == "chain":
            M, K = chain(**args)
            tip = args["n"] - 1
        else:
            b = beam(**args)
            M, K, tip = b.M, b.K, b.tip
    else:
        for k in ("M", "K"):
            if k not in lin:
                raise InputError(f"linear.{k} is required (or a linear.generator)")
        M, K = _matrix("linear.M", lin["M"], base), _matrix("linear.K", lin["K"], base)
    damping = [k for k in ("C", "zeta", "alpha") if k in lin]
    if "beta" in lin and "alpha" not in lin:
        damping.append("alpha")
    if len(damping) > 1:
        raise InputError(f"linear: give one damping model (C, zeta, or alpha and beta), got {', '.join(damping)}")
    if M.shape[0] != M.shape[1] or K.shape != M.shape:
        raise InputError(f"linear.M and linear.K must be square and of one size, got {M.shape} and {K.shape}")
    if "C" in lin:
        C = _matrix("linear.C", lin["C"], base)
    elif "zeta" in lin:
        C = modal_damping(M, K, lin["zeta"])
    elif "alpha" in lin or "beta" in lin:
        C = rayleigh_damping(M, K, lin.get("alpha", 0.0), lin.get("beta", 0.0))
    else:
        C = np.zeros_like(M)
    return M, C, K, tip


def _numbers(key: str, value, n: int | None = None) -> np.ndarray:
    """A list of finite numbers (``n`` of them when given); one number stands for all ``n``."""
    a = np.atleast_1d(np.asarray(value, dtype=float)) if not isinstance(value, str) else None
    if a is None or a.ndim != 1 or not np.all(np.isfinite(a)):
        raise InputError(f"{key} must be a list of finite numbers, got {value!r}")
    if n is not None and a.size == 1:
        a = np.full(n, a[0])
    if n is not None and a.size != n:
        raise InputError(f"{key} must have {n} entries (one per mode), got {a.size}")
    return a


def _uff_modes(key: str, lin: dict, base: Path):
    """``(omega, zeta, shapes)`` of the normal-mode datasets 55 of a Universal File (pyuff):
    frequency (Hz), viscous damping ratio and the shape at every node in one direction
    (``uff_direction``, 1-6, default 3: z), scaled by the modal mass to unit modal mass."""
    try:
        import pyuff
    except ModuleNotFoundError:
        raise InputError(f"{key}: UFF files need pyuff: pip install '.[uff]'") from None
    path = base / str(lin["uff"])
    if not path.is_file():
        raise InputError(f"{key}: file {str(path)!r} not found")
    direction = check_int("linear.uff_direction", lin.get("uff_direction", 3), 1, 6)
    try:
        sets = [d for d in pyuff.UFF(str(path)).read_sets() if d.get("type") == 55 and d.get("analysis_type") == 2]
    except Exception as e:  # pyuff raises bare Exceptions on malformed files
        raise InputError(f"{key}: cannot read {path.name} as UFF: {e}") from None
    if not sets:
        raise InputError(f"{key}: {path.name} has no normal-mode dataset 55")
    nodes = list(sets[0]["node_nums"])
    shapes, omega, zeta = [], [], []
    for d in sorted(sets, key=lambda d: d.get("mode_n", 0)):
        if list(d["node_nums"]) != nodes:
            raise InputError(f"{key}: the datasets 55 of {path.name} list different nodes")
        m = float(d.get("modal_m") or 1.0)
        shapes.append(np.asarray(d[f"r{direction}"], dtype=float) / np.sqrt(m))
        omega.append(2.0 * np.pi * float(d["freq"]))
        zeta.append(float(d.get("modal_damp_vis") or 0.0))
    return np.array(omega), np.array(zeta), np.array(shapes).T


def _modal(lin: dict, base: Path):
    """``(M, C, K)`` of a modal model: ``n`` mass-normalized shapes at ``n`` DOFs (``Phi``,
    columns the modes), frequencies and damping ratios. With ``Phi`` square, the structure at
    those DOFs is ``M = Phi^-T Phi^-1`` (the experimental mass of Eq. 10), ``K = Phi^-T
    diag(omega^2) Phi^-1``, ``C = Phi^-T diag(2 zeta omega) Phi^-1``."""
    if "uff" in lin:
        if {"shapes", "omega", "frequency"} & set(lin):
            raise InputError("linear: give uff, or shapes with omega or frequency, not both")
        omega, zeta, phi = _uff_modes("linear.uff", lin, base)
        if "zeta" in lin:
            zeta = _numbers("linear.zeta", lin["zeta"], omega.size)
    else:
        phi = _matrix("linear.shapes", lin["shapes"], base)
        if ("omega" in lin) == ("frequency" in lin):
            raise InputError("linear: a modal model needs omega (rad/s) or frequency (Hz), one of them")
        omega = (_numbers("linear.omega", lin["omega"], phi.shape[1]) if "omega" in lin
                 else 2.0 * np.pi * _numbers("linear.frequency", lin["frequency"], phi.shape[1]))
        zeta = _numbers("linear.zeta", lin.get("zeta", 0.0), phi.shape[1])
    n, modes = phi.shape
    if n != modes:
        raise InputError(f"linear.shapes: a modal model needs as many modes as DOFs ({n} DOFs, "
                         f"{modes} modes): with fewer modes Eq. 10's experimental mass is singular")
    if np.any(omega <= 0.0) or np.any(zeta < 0.0):
        raise InputError("linear: a modal model needs omega > 0 and zeta >= 0 for every mode")
    try:
        P = np.linalg.inv(phi)
    except np.linalg.LinAlgError:
        raise InputError("linear.shapes: the mode shapes are linearly dependent (singular)") from None

    def physical(d):
        a = P.T @ np.diag(d) @ P
        return 0.5 * (a + a.T)

    return physical(np.ones(n)), physical(2.0 * zeta * omega), physical(omega**2)


def _number(key: str, v):
    """A finite number, or a list of them (a polynomial's coefficients)."""
    if isinstance(v, list):
        return tuple(check_finite(f"{key}[{k}]", x) for k, x in enumerate(v))
    return check_finite(key, v)


def _element(i: int, e, n: int):
    where = f"elements[{i}]"
    if not isinstance(e, dict):
        raise InputError(f"{where} must be a table")
    kind = e.get("type")
    if kind not in ELEMENTS:
        raise InputError(f"{where}.type must be one of {', '.join(ELEMENTS)}, got {kind!r}")
    required, optional = ELEMENTS[kind]
    _unknown(where, e, required | optional | {"type", "dof", "dofs"})
    missing = sorted(required - set(e))
    if missing:
        raise InputError(f"{where}.{missing[0]} is required for type {kind!r}")
    if "dofs" in e:   # between two DOFs: the law acts on x[i] - x[j]
        if "dof" in e:
            raise InputError(f"{where}: give dof (grounded) or dofs = [i, j] (between two DOFs), not both")
        pair = e["dofs"]
        if not (isinstance(pair, list) and len(pair) == 2):
            raise InputError(f"{where}.dofs must be [i, j], two DOFs, got {pair!r}")
        dof, dof2 = (check_int(f"{where}.dofs[{k}]", d, 0, n - 1) for k, d in enumerate(pair))
    else:
        dof, dof2 = check_int(f"{where}.dof", e.get("dof", 0), 0, n - 1), None
    vals = {k: _number(f"{where}.{k}", v) for k, v in e.items() if k not in ("type", "dof", "dofs")}
    try:
        if kind != "jenkins":
            return ELEMENT_TYPES[kind](dof=dof, dof2=dof2, **vals)
        if "y0" in vals:
            if {"k_2", "preload"} & set(vals):
                raise InputError(f"{where}: give y0, or k_2 and preload, not both")
            return JenkinsElement(dof=dof, dof2=dof2, **vals)
        if not {"k_2", "preload"} <= set(vals):
            raise InputError(f"{where}: a jenkins element needs y0, or k_2 and preload")
        return JenkinsElement.from_preload(dof=dof, dof2=dof2, **vals)
    except InputError as err:
        msg = str(err)
        raise InputError(msg if msg.startswith(where) else f"{where}.{msg}") from None


def parse_system(data: dict, base: Path = Path("."), default_name: str = "system") -> System:
    """The :class:`System` of a parsed system file (``base``: the folder its files are in)."""
    if not isinstance(data, dict):
        raise InputError("a system file must be a table")
    _unknown("system file", data, TOP_KEYS)
    if "linear" not in data:
        raise InputError("linear is required (the M, C, K table)")
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise InputError(f"name must be a non-empty string, got {name!r}")
    M, C, K, tip = _linear(data["linear"], base)
    n = M.shape[0]
    els = data.get("elements", [])
    if not isinstance(els, list):
        raise InputError("elements must be an array of tables ([[elements]])")
    elements = tuple(_element(i, e, n) for i, e in enumerate(els))
    exc = data.get("excitation", {})
    if not isinstance(exc, dict):
        raise InputError("excitation must be a table")
    _unknown("excitation", exc, EXCITATION_KEYS)
    default = 0 if tip is None else tip
    drive = check_int("excitation.drive_dof", exc.get("drive_dof", default), 0, n - 1)
    resp = check_int("excitation.response_dof", exc.get("response_dof", drive), 0, n - 1)
    rng = exc.get("amplitude_range")
    if rng is not None:
        if not (isinstance(rng, list) and len(rng) == 2):
            raise InputError(f"excitation.amplitude_range must be [low, high] in m, got {rng!r}")
        lo, hi = (check_finite(f"excitation.amplitude_range[{i}]", v) for i, v in enumerate(rng))
        if not 0.0 < lo < hi:
            raise InputError(f"excitation.amplitude_range must satisfy 0 < low < high, got {rng!r}")
        rng = (lo, hi)
    return System(name=name, M=M, C=C, K=K, elements=elements, drive_dof=drive, response_dof=resp,
                  amplitude_range=rng, parameters=dict(_scalars(data)))


def _scalars(node, prefix=""):
    """``(dotted key, number)`` of every scalar number in the file: the names ``--set`` takes."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        dotted = f"{prefix}{key}"
        if isinstance(value, (dict, list)):
            # a matrix's entries are not parameters; a table's or an array of tables' are
            if not (isinstance(value, list) and value and isinstance(value[0], list)):
                yield from _scalars(value, dotted + ".")
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            yield dotted, float(value)


def _override(data: dict, dotted: str, value: float) -> None:
    """Set ``linear.zeta`` or ``elements.0.k_nl`` (a list index as a number) in ``data``."""
    node, parts = data, dotted.split(".")
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise InputError(f"--set {dotted}: {part!r} is not an index of {'.'.join(parts[:i])} "
                                 f"(0..{len(node) - 1})")
            key = int(part)
        elif isinstance(node, dict):
            if part not in node:
                raise InputError(f"--set {dotted}: the file has no key {'.'.join(parts[:i + 1])!r}")
            key = part
        else:
            raise InputError(f"--set {dotted}: {'.'.join(parts[:i])} is a value, not a table")
        if last:
            if isinstance(node[key], (dict, list)):
                raise InputError(f"--set {dotted}: it is a table or array; set one of its numbers")
            node[key] = value
        else:
            node = node[key]


def load_system(path, **overrides: float) -> System:
    """The system in TOML file ``path``; ``overrides`` set numbers by dotted key
    (``{"elements.0.k_nl": 0.3}``) before the system is built."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10: the same parser as the package tomli
        try:
            import tomli as tomllib
        except ModuleNotFoundError:
            raise InputError("system files need Python >= 3.11 (tomllib) or the tomli package") from None
    p = Path(path)
    if not p.is_file():
        raise InputError(f"system file {str(p)!r} not found")
    try:
        with open(p, "rb") as f:
            data = tomllib.load(f)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise InputError(f"system file {p.name}: not valid TOML: {e}") from None
    for key, value in overrides.items():
        _override(data, key, value)
    return parse_system(data, p.parent, default_name=p.stem)


def is_system_file(name: str) -> bool:
    """True when ``name`` names a system file rather than a preset."""
    return name.endswith(".toml") or "/" in name
