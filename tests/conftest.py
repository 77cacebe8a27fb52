"""Shared test fixtures: the measured constants of a test module (``tests/constants``), and one
quick report for the whole session (the smoke test and the browser test read the same one)."""
import contextlib
import io
import json
import os
from types import SimpleNamespace
from pathlib import Path

import pytest

CONSTANTS = Path(__file__).parent / "constants"

# No curves from an earlier process (compare.curve_store): tests patch solver code and call
# orbits.forget() to follow a curve again; the store's own tests point it at a temporary directory.
os.environ["NFA_CACHE_DIR"] = "off"


@pytest.fixture(scope="module")
def constants(request) -> dict:
    """The measured constants of the requesting test module: ``tests/constants/<module>.json``,
    written (and checked with ``--check``) by ``python tests/constants/regenerate.py``."""
    name = request.module.__name__.rpartition(".")[2]
    return json.loads((CONSTANTS / f"{name}.json").read_text())["values"]


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory):
    """``nfa report --quick --out DIR`` run once (Agg backend): ``out`` (DIR), ``text`` (what it
    printed), ``status`` (its exit status). Read it, do not change it."""
    import matplotlib

    matplotlib.use("Agg")
    from compare.cli import main

    out = tmp_path_factory.mktemp("quick-report") / "rep"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = main(["report", "--out", str(out), "--quick"])
    return SimpleNamespace(out=out, text=buf.getvalue(), status=status)
