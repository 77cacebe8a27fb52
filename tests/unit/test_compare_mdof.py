"""compare.mdof: the identifiers against the nonlinear mode's damping on an MDOF structure."""
import pytest

from compare.mdof import format_table, study


def test_identifiers_part_ways_as_the_shape_changes_on_duffing2dof():
    """At 0.05 m the structure is linear and every identifier gives the mode's 0.01 (proportional
    damping); at 0.8 m (MAC 0.9965) the EPMC identifier stays within 0.1 % of the nonlinear
    mode's damping while modal power (-5 %) and the drive-point FRF (-10 %) drift (measured
    2026-12-21: 0.09 %, 5.2 %, 10.5 %)."""
    rows, failed = study("duffing2dof")
    assert not failed and len(rows) == 4
    low, high = rows[0], rows[-1]
    for key in ("epmc", "modal", "frf", "frf_nc", "epmc_s", "modal_s"):
        assert getattr(low, key) == pytest.approx(low.mode, rel=2e-3)
    assert high.mac < 0.999
    assert abs(high.epmc / high.mode - 1) < 2e-3
    assert 0.03 < 1 - high.modal / high.mode < 0.08
    assert 0.07 < 1 - high.frf / high.mode < 0.14
    assert "largest |identifier / mode - 1|" in format_table("duffing2dof", rows)


def test_summary_rows_name_the_largest_departure_and_the_closest_identifier():
    from compare.mdof import IDENTIFIERS, Row, csv_rows, summary_rows

    def row(X, mac, **z):
        vals = {k: 0.01 for k in IDENTIFIERS} | z
        return Row(amplitude=X, omega=1.0, mode=0.01, mac=mac, **vals)

    cases = {("s", "baseline"): ([row(0.1, 1.0), row(0.2, 0.9, modal=0.012, frf=0.008, epmc=0.0101)], []),
             ("s", "ec"): ([], ["X1 = 0.1 m: ..."])}
    ok, none = summary_rows(cases)
    assert ok[:5] == ["s", "baseline", "0.1 .. 0.2", "0.9000", "frf_nc"]
    assert ok[5:8] == ["1.00%", "20.00%", "20.00%"]
    assert none[2] == "none converged"
    assert len(list(csv_rows(cases))) == 2
