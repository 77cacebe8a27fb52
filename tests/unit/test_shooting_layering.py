"""The import direction of the packages, read from the source (``ast``, nothing imported):
``shooting``'s rooms import one way, engine <- plant <- {orbit, pll}, the PLL never the orbit
solver; ``hb`` and ``shooting`` never each other (GUIDE principle 1)."""
import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
# what each room may not import
FORBIDDEN = {
    "shooting.engine": ("shooting.plant", "shooting.orbit", "shooting.pll"),
    "shooting.plant": ("shooting.orbit", "shooting.pll"),
    "shooting.pll": ("shooting.orbit",),
    "shooting.orbit": ("shooting.pll",),
    "shooting": ("hb",),
    "hb": ("shooting",),
}
ROOMS = ("engine", "plant", "orbit", "pll")


def _module_name(path: pathlib.Path, root: pathlib.Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path: pathlib.Path, root: pathlib.Path = ROOT) -> set[str]:
    """Absolute names of every module ``path`` imports, at any depth (lazy imports included);
    ``from pkg import name`` counts as ``pkg.name`` as well as ``pkg``."""
    name = _module_name(path, root)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            found.add(mod)
            found.update(f"{mod}.{a.name}" for a in node.names)
    return found


def _within(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def violations(package: str, root: pathlib.Path = ROOT) -> list[str]:
    out = []
    for path in sorted((root / package.replace(".", "/")).rglob("*.py")):
        for mod in sorted(imports(path, root)):
            if any(_within(mod, bad) for bad in FORBIDDEN[package]):
                out.append(f"{path.relative_to(root)} imports {mod}")
    return out


def test_every_shooting_module_sits_in_a_room():
    loose = [p.name for p in (ROOT / "shooting").glob("*.py") if p.name != "__init__.py"]
    assert not loose
    assert sorted(p.name for p in (ROOT / "shooting").iterdir()
                  if p.is_dir() and p.name != "__pycache__") == sorted(ROOMS)


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_imports_run_one_way(package):
    assert violations(package) == []


def test_the_checker_sees_a_violation(tmp_path):
    """The check can fail: a relative import two levels up, a lazy one inside a function."""
    fake = tmp_path / "shooting" / "pll"
    fake.mkdir(parents=True)
    (fake / "bad.py").write_text("def f():\n    from ..orbit import solve\n")
    assert violations("shooting.pll", tmp_path) == ["shooting/pll/bad.py imports shooting.orbit",
                                          "shooting/pll/bad.py imports shooting.orbit.solve"]
