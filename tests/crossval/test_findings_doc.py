"""docs/findings.md's generated block is what the full report writes (compare.findings_doc):
the quick report writes the same structure with its own numbers; the full report (slow) the
same text."""
import re
from pathlib import Path

import pytest

from compare import findings_doc
from compare.crosscheck import FULL

# the repository's page (the tests run from a checkout; the package may be installed elsewhere)
DOC = (Path(__file__).resolve().parents[2] / "docs" / "findings.md").read_text()


def _shape(block: str) -> list[str]:
    """Headings and table headers of a block: its structure without its numbers."""
    return [line for line in block.splitlines() if line.startswith("#") or line.startswith("| system |")]


def test_the_document_holds_one_generated_block_of_the_full_plan():
    block = findings_doc.block(DOC)
    assert f"({findings_doc.plan_text(FULL)})" in block
    assert findings_doc.splice(DOC, block) == DOC
    assert not re.search(r"\b\d+(\.\d+)? s\b", block)  # no timings in the block


def test_the_quick_report_writes_the_block_the_document_holds(quick_report):
    written = (quick_report.out / "findings.md").read_text()
    assert findings_doc.block(written) == written
    assert _shape(written) == _shape(findings_doc.block(DOC))
    # every finding of the report is in it, stated as in summary.md
    summary = (quick_report.out / "summary.md").read_text()
    for line in summary.split("## Findings", 1)[1].split("\n## ", 1)[0].strip().splitlines():
        statement = line.split("**: ", 1)[1]
        assert statement in written


def test_the_check_command_reports_a_difference(tmp_path, capsys):
    rep = tmp_path / "rep"
    rep.mkdir()
    doc = tmp_path / "findings.md"
    doc.write_text(DOC)
    (rep / "findings.md").write_text(findings_doc.block(DOC))
    assert findings_doc.main([str(rep), "--doc", str(doc), "--check"]) == 0
    (rep / "findings.md").write_text(findings_doc.block(DOC).replace("pass", "FAIL", 1))
    assert findings_doc.main([str(rep), "--doc", str(doc), "--check"]) == 1
    assert findings_doc.main([str(rep), "--doc", str(doc)]) == 0 and "FAIL" in doc.read_text()


@pytest.mark.slow
def test_the_document_matches_a_full_report():
    from compare.report import build

    assert findings_doc.render(build(FULL)) == findings_doc.block(DOC)
