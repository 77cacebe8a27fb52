"""``nfa report --out`` (issue 18, items 1 and 4): only an absent, empty or earlier report
directory is replaced, checked before any work; one atomic swap; stale directories of killed
runs cleaned up by the next run; one run at a time."""
import os

import pytest

from compare import outputs
from compare import report as report_mod
from compare.cli import main
from compare.outputs import MARKER, ReportDir
from systems import InputError


@pytest.fixture
def no_work(monkeypatch):
    """``nfa report`` that fails the test if the computation starts."""
    monkeypatch.setattr(report_mod, "build", lambda *a, **k: pytest.fail("the report computation started"))


@pytest.fixture
def tiny(monkeypatch):
    """A report of nothing (no figures): renders in milliseconds; ``nfa report`` builds it."""
    monkeypatch.setattr(report_mod, "FIGURES", [])
    empty = report_mod.Report(plan=report_mod.FULL, results={}, convergence={}, findings=[])
    monkeypatch.setattr(report_mod, "build", lambda *a, **k: empty)
    return empty


def _refused(argv, capsys, *needles):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith("nfa: error: --out")
    for n in needles:
        assert n in err


def _tree(d):
    return sorted(str(p.relative_to(d)) for p in d.rglob("*"))


def test_the_current_directory_and_its_parents_are_refused(tmp_path, monkeypatch, capsys, no_work):
    project = tmp_path / "myproject"
    project.mkdir()
    (project / "notes.txt").write_text("mine")
    monkeypatch.chdir(project)
    for out in (".", "..", str(project), "/"):
        _refused(["report", "--quick", "--out", out], capsys, "current directory or one of its parents")
    assert (project / "notes.txt").read_text() == "mine"


def test_an_empty_name_is_refused(capsys, no_work):
    _refused(["report", "--out", ""], capsys, "must name a directory, got ''")


def test_a_regular_file_is_refused_and_left_alone(tmp_path, capsys, no_work):
    f = tmp_path / "results"
    f.write_text("mine")
    _refused(["report", "--out", str(f)], capsys, "exists and is not a directory")
    assert _tree(tmp_path) == ["results"] and f.read_text() == "mine"


def test_a_directory_of_the_users_files_is_refused_and_left_alone(tmp_path, capsys, no_work):
    d = tmp_path / "rep"
    (d / "sub").mkdir(parents=True)
    (d / "notes.txt").write_text("mine")
    before = _tree(tmp_path)
    _refused(["report", "--out", str(d)], capsys, "non-empty directory not written by nfa report")
    assert _tree(tmp_path) == before


def test_an_unwritable_place_is_refused_before_any_work(tmp_path, capsys, no_work):
    (tmp_path / "afile").write_text("")
    _refused(["report", "--out", str(tmp_path / "afile" / "rep")], capsys, "cannot create")
    if os.path.isdir("/proc"):
        _refused(["report", "--out", "/proc/rep"], capsys, "cannot write in /proc")


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2-exchange", "two-renames"])
def test_a_report_directory_is_replaced_by_the_next_report(tmp_path, monkeypatch, capsys, tiny, exchange):
    if not exchange:
        monkeypatch.setattr(outputs, "_exchange", lambda a, b: False)
    out = tmp_path / "rep"
    for state in ("absent", "report"):
        assert main(["report", "--out", str(out)]) == 1  # no checks ran: not ok
        assert (out / MARKER).is_file() and (out / "summary.md").is_file(), state
        (out / "summary.md").write_text("stale")
    assert main(["report", "--out", str(out)]) == 1
    assert (out / "summary.md").read_text() != "stale"
    assert _tree(tmp_path) == ["rep", "rep/.nfa-report", "rep/data", "rep/data/checks.csv",
                               "rep/data/convergence.csv", "rep/data/curves.csv", "rep/data/estimates.csv",
                               "rep/data/mdof.csv", "rep/data/pll_history.csv", "rep/data/points.csv",
                               "rep/findings.md",
                               "rep/index.html", "rep/summary.md"]
    assert "report in" in capsys.readouterr().out


def test_the_swap_is_one_exchange_of_complete_directories(tmp_path, monkeypatch, tiny):
    out = tmp_path / "rep"
    report_mod.write(tiny, out)
    seen = []
    real = outputs._exchange

    def spy(a, b):
        seen.append((sorted(os.listdir(a)), sorted(os.listdir(b))))
        return real(a, b)

    monkeypatch.setattr(outputs, "_exchange", spy)
    report_mod.write(tiny, out)
    complete = [".nfa-report", "data", "findings.md", "index.html", "summary.md"]
    if seen and seen != [(complete, complete)]:
        pytest.fail(f"exchanged incomplete directories: {seen}")
    assert sorted(os.listdir(out)) == complete


def test_an_empty_directory_and_an_unmarked_earlier_report_are_used(tmp_path, tiny):
    empty = tmp_path / "empty"
    empty.mkdir()
    report_mod.write(tiny, empty)
    assert (empty / MARKER).is_file()
    legacy = tmp_path / "legacy"
    (legacy / "data").mkdir(parents=True)
    for name in ("index.html", "summary.md", "fig02_duffing_harmonics.png"):
        (legacy / name).write_text("old")
    report_mod.write(tiny, legacy)
    assert (legacy / MARKER).is_file() and not (legacy / "fig02_duffing_harmonics.png").exists()


def test_stale_directories_of_killed_runs_are_removed_by_the_next_run(tmp_path, tiny):
    for name in (".rep.partial-abc", ".rep.old-123", ".other.partial-x"):
        (tmp_path / name / "data").mkdir(parents=True)
    report_mod.write(tiny, tmp_path / "rep")
    assert sorted(p.name for p in tmp_path.iterdir()) == [".other.partial-x", "rep"]


def test_a_second_run_into_the_same_directory_fails_at_once(tmp_path, capsys, no_work):
    out = tmp_path / "rep"
    with ReportDir(out):
        _refused(["report", "--out", str(out)], capsys, "another nfa report is writing it")
        with pytest.raises(InputError, match="another nfa report"):
            ReportDir(tmp_path / "sub" / ".." / "rep").__enter__()
    with ReportDir(out):  # released: the next run goes ahead
        pass
    assert list(tmp_path.iterdir()) == []  # the lock file goes with the lock


def test_files_added_to_the_report_during_the_run_are_kept(tmp_path, tiny):
    out = tmp_path / "rep"
    report_mod.write(tiny, out)
    with ReportDir(out) as target:
        (out / "my_notes.txt").write_text("mine")
        with pytest.raises(InputError, match=r"holds files nfa report did not write \(my_notes.txt\)"):
            report_mod.write(tiny, target)
    # the swap is refused: the new file survives, and so does the previous report
    assert (out / "my_notes.txt").read_text() == "mine" and (out / "summary.md").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_a_report_holding_the_users_files_is_refused_before_any_work(tmp_path, capsys, tiny, monkeypatch):
    out = tmp_path / "rep"
    report_mod.write(tiny, out)
    (out / "data" / "my_fit.py").write_text("mine")
    monkeypatch.setattr(report_mod, "build", lambda *a, **k: pytest.fail("the report computation started"))
    _refused(["report", "--out", str(out)], capsys, "holds files nfa report did not write (data/my_fit.py)")
    assert (out / "data" / "my_fit.py").read_text() == "mine"
