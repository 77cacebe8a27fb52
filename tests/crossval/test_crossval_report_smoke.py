"""``nfa report --quick`` (Agg backend) passes every cross-check and writes every file; its
write is atomic."""
import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

from compare import report as report_mod  # noqa: E402
from compare.report import DATA_FILES, FIGURES  # noqa: E402


def test_quick_report_passes_and_writes_every_figure_table_and_summary(quick_report):
    out = quick_report.out
    last = quick_report.text.strip().splitlines()[-1]
    assert last.startswith("nfa report: PASS: "), last
    assert " 0 failed, 0 solver/scenario combinations not available" in last and quick_report.status == 0
    for stem, _ in FIGURES:
        assert (out / f"{stem}.png").stat().st_size > 1000
    for name in ("index.html", "summary.md", *(f"data/{f}" for f in DATA_FILES)):
        assert (out / name).is_file(), name
    summary = (out / "summary.md").read_text()
    assert last in summary and "Shooting against the refined hb" in summary
    assert not list(out.parent.glob(".rep.*"))  # no temporary or backup directory left behind


def test_no_progress_line_is_cut(quick_report):
    # every line ends a statement: no "leapt from X = " left hanging by a length cut
    for line in quick_report.text.splitlines():
        assert not line.rstrip().endswith(("=", ",", "from X", "(")), line


def test_the_headline_table_gives_each_number_its_own_point(quick_report):
    """The largest difference comes with the tolerance at that same point, the worst margin with
    its own point; on every row the difference is within the tolerance beside it."""
    from compare.tables import CHECK_COLUMNS

    header = [h for h, _ in CHECK_COLUMNS]
    assert header[:5] == ["largest rel. difference", "tolerance at that point", "at X1 [m]",
                          "worst margin (difference / tolerance)", "at X1 [m]"]
    summary = (quick_report.out / "summary.md").read_text()
    table = summary.split("## Shooting against the refined hb", 1)[1].split("\n## ", 1)[0]
    rows = [r.strip("|").split("|") for r in table.splitlines() if r.startswith("| ") and "---" not in r][1:]
    assert len(rows) == 18  # 3 systems x 3 scenarios x (omega, zeta)
    for r in rows:
        diff, tol, margin = float(r[3]), float(r[4]), float(r[6])
        assert diff <= tol and margin <= 1.0, r


def test_failed_write_leaves_the_previous_report_in_place(tmp_path, monkeypatch):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "summary.md").write_text("the good report")
    (out / ".nfa-report").write_text("")  # written by nfa report: it may be replaced

    def broken(_report):
        raise RuntimeError("figure failed")

    monkeypatch.setattr(report_mod, "FIGURES", [("broken", broken)])
    rep = report_mod.Report(plan=report_mod.FULL, results={}, convergence={}, findings=[])
    with pytest.raises(RuntimeError):
        report_mod.write(rep, out)
    assert (out / "summary.md").read_text() == "the good report"
    assert not list(tmp_path.glob(".rep.*"))


def test_a_failed_check_is_listed_first_on_the_page_and_in_the_summary():
    from types import SimpleNamespace

    from compare.metrics import make_check

    def check(quantity, diff):
        return make_check(system="duffing", scenario="baseline", kind="shooting-refined-hb", quantity=quantity,
                          diffs=[diff], tolerances=[1e-8], amplitudes=[0.5], rule="r")

    cs = SimpleNamespace(checks=(check("omega", 1e-9), check("zeta", 3e-8)), estimates=(), notes=())
    rep = report_mod.Report(plan=report_mod.FULL, results={("duffing", "baseline"): cs}, convergence={}, findings=[])
    page = report_mod.render_html(rep, [])
    failed = page.index('id="failed"')
    assert page.index('class="verdict bad"') < page.index("<nav") < failed < page.index('id="shooting-refined-hb"')
    assert "3.00e-08" in page[failed:page.index('id="shooting-refined-hb"')]
    summary = report_mod.render_markdown(rep)
    assert summary.index("## Failed checks (1)") < summary.index("## Shooting against the refined hb")
    every = summary[summary.index("## Every cross-check"):]
    assert every.index("| zeta |") < every.index("| omega |")  # failed first there too
