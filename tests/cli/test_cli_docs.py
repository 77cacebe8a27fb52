"""docs/cli.md documents every ``--json`` key that exists and no key that does not: each table of
keys (``| key | content |``) under a heading is compared with real output of that command.
A key whose content starts with "(only ..." is conditional: it must appear in some real output,
and the others in every one."""
import json
import re
import warnings
from pathlib import Path

import pytest

from compare import cli
from compare.cli import main

DOC = Path(__file__).resolve().parents[2] / "docs" / "cli.md"


def _tables() -> dict:
    """heading -> (always, conditional) key sets of the first key table after it."""
    out, heading, rows = {}, None, None
    for line in DOC.read_text().splitlines() + [""]:
        if line.startswith("#"):
            heading, rows = line.lstrip("#").strip(), None
        elif line.startswith("| key | content |"):
            rows = []
        elif rows is not None and line.startswith("|"):
            if not line.startswith("| ---"):
                key, content = line.strip("|").split("|", 1)
                rows.append((re.findall(r"`([a-zA-Z_0-9]+)`", key), content.strip()))
        elif rows is not None:  # the table ended
            name = heading if heading not in out else heading + " levels"
            always = {k for keys, c in rows if not c.startswith("(only") for k in keys}
            cond = {k for keys, c in rows if c.startswith("(only") for k in keys}
            out[name] = (always, cond)
            rows = None
    return out


TABLES = _tables()


def _run(argv, capsys, status=0):
    assert main(argv) == status
    return json.loads(capsys.readouterr().out)


def _compare(name, records, every_conditional=True):
    always, cond = TABLES[name]
    for rec in records:
        keys = set(rec)
        assert always <= keys, f"{name}: documented but missing: {sorted(always - keys)}"
        assert keys <= always | cond, f"{name}: not documented: {sorted(keys - always - cond)}"
    seen = set().union(*map(set, records))
    assert not every_conditional or cond <= seen, f"{name}: documented conditional keys never seen: {sorted(cond - seen)}"


def _warning(fn):
    """``fn`` that runs into a numpy warning first."""
    def warned(*a, **kw):
        warnings.warn("overflow encountered in multiply", RuntimeWarning)
        return fn(*a, **kw)
    return warned


def test_every_table_is_checked():
    assert set(TABLES) == {"`--json` record of a solution", "`nfa analytic --json`", "`nfa backbone --json`",
                           "`nfa orbits --json`", "`nfa pll --json`", "`nfa pll --json` levels"}


def test_solution_record_keys_are_documented(capsys, monkeypatch):
    base = _run(["solve", "duffing", "--solver", "hb", "--amplitude", "0.5", "--json"], capsys)
    ec = _run(["solve", "duffing", "--solver", "hb", "--scenario", "ec", "--amplitude", "0.5", "--json"], capsys)
    epmc = _run(["solve", "duffing", "--solver", "hb", "--scenario", "epmc", "--amplitude", "0.5", "--json"], capsys)
    monkeypatch.setattr(cli, "solution_record", _warning(cli.solution_record))
    noisy = _run(["solve", "duffing", "--solver", "hb", "--amplitude", "0.5", "--json"], capsys)
    assert noisy["warnings"].startswith("numerical warnings: overflow")
    point = _run(["backbone", "duffing", "--amplitudes", "0.1:0.2:2", "--json", "--quiet"], capsys)["points"][0]
    _compare("`--json` record of a solution", [base, ec, epmc, noisy, point])


def test_analytic_keys_are_documented(capsys, monkeypatch):
    argv = [["analytic", name, "--amplitude", "0.5", "--approximation", a, "--json"]
            for name, a in (("duffing", "first"), ("contact", "with-mean"), ("duffing", "second"))]
    recs = [_run(a, capsys) for a in argv]
    monkeypatch.setattr(cli, "_approximation", _warning(cli._approximation))
    recs.append(_run(argv[0], capsys))
    _compare("`nfa analytic --json`", recs)


def test_backbone_keys_are_documented(capsys):
    rec = _run(["backbone", "duffing", "--solver", "hb", "--amplitudes", "0.1:0.2:2", "--json", "--quiet"], capsys)
    curve = _run(["backbone", "duffing", "--solver", "hb", "--json", "--quiet"], capsys)
    _compare("`nfa backbone --json`", [rec, curve])
    _compare("`--json` record of a solution", rec["points"] + curve["points"], every_conditional=False)


def test_orbits_keys_are_documented(capsys, monkeypatch):
    two = _run(["orbits", "duffing", "--force", "0.0422", "--json"], capsys)
    none = _run(["orbits", "duffing", "--force", "0.05", "--json"], capsys, status=1)
    monkeypatch.setattr(cli, "_orbit_record", _warning(cli._orbit_record))
    noisy = _run(["orbits", "duffing", "--force", "0.0422", "--json"], capsys)
    _compare("`nfa orbits --json`", [two, none, noisy])
    _compare("`--json` record of a solution", two["orbits"], every_conditional=False)


@pytest.fixture(scope="module")
def pll_json():
    """One settled level and one that is not (Jenkins past its force saturation)."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
        assert main(["pll", "jenkins", "--levels", "0.2:0.5:2", "--json"]) == 1
    return json.loads(buf.getvalue())


def test_pll_keys_are_documented(pll_json):
    _compare("`nfa pll --json`", [pll_json])
    _compare("`nfa pll --json` levels", pll_json["levels"])
    assert [("solution" in lv) for lv in pll_json["levels"]] == [True, False]
