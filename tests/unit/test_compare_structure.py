"""The structure of ``compare``: its modules import one another one way (no cycle, lazy imports
inside functions included), and only the solver registry (``compare.solvers``) names the
solvers' modules."""
import ast
from pathlib import Path

import compare
from compare.solvers import REGISTRY

PACKAGE = Path(compare.__file__).parent


def _imports(path: Path) -> set:
    """The ``compare`` modules that ``path`` imports anywhere in its source."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and (node.level == 1 or (node.module or "").startswith("compare")):
            parts = (node.module or "").split(".")[0 if node.level == 1 else 1:]
            out.update(parts[:1] if parts and parts[0] else (a.name for a in node.names))
        elif isinstance(node, ast.Import):
            out.update(a.name.split(".")[1] for a in node.names if a.name.startswith("compare."))
    return out - {path.stem}


def _graph() -> dict:
    return {p.stem: _imports(p) for p in PACKAGE.glob("*.py")}


def _cycle(graph: dict):
    """One import cycle of ``graph`` as a list of modules, or None."""
    state = {}

    def visit(node, path):
        state[node] = "open"
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == "open":
                return path[path.index(dep):] + [dep]
            if dep not in state and (found := visit(dep, path + [dep])):
                return found
        state[node] = "done"
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node, [node])):
            return found
    return None


def test_the_cycle_finder_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_compare_imports_have_no_cycle():
    graph = _graph()
    assert graph["cli"] >= {"pll_cli", "cli_common"} and "cli" not in graph["pll_cli"]
    assert _cycle(graph) is None, " -> ".join(_cycle(graph))


def test_only_the_registry_names_the_solver_modules():
    pll_module = REGISTRY["pll"].module
    for path in PACKAGE.rglob("*.py"):   # compare/study too
        if path.stem == "solvers":
            continue
        text = path.read_text()
        assert f'"{pll_module}"' not in text and f"from {pll_module} " not in text, path.name
        for node in ast.walk(ast.parse(text)):  # the orbit solvers are reached through the registry
            if isinstance(node, ast.ImportFrom) and node.level == 0:
                assert node.module.split(".")[0] != "shooting", (path.name, node.module)
            elif isinstance(node, ast.Import):
                assert all(a.name.split(".")[0] not in ("shooting", "importlib") for a in node.names), path.name
