"""compare.mdof: the identifiers against the nonlinear mode's damping on an MDOF structure."""
import os
import subprocess
import sys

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


# beam_cubic at X1 = 3 mm: the first mode's damping by hb's EPMC (N_h 15; 25 harmonics give
# the same to 1e-6; hb's own error estimate 3e-9) and the fourth mode's, which a bad guess found
# there (5127 rad/s); a row is the first mode's to well within their 40 % difference.
BEAM_3MM_MODE1_ZETA = 0.007136
BEAM_3MM_MODE4_ZETA = 0.00997
BEAM_ZETA_RTOL = 1e-3

_BEAM_EC_ROW = """
from compare.mdof import study
rows, failed = study("beam_cubic", scenario="ec")
r = next(r for r in rows if r.amplitude == 3e-3)
print(repr(r.mode), repr(r.omega), len(failed))
"""


def test_beam_mode_at_3mm_is_the_first_modes_whatever_the_blas_thread_count():
    """The beam's EC row at 3 mm (the report's data/mdof.csv) with one and with two OpenBLAS
    threads, each in its own process (the count is read when numpy loads): the same first-mode
    damping. When the mode was solved from the previous amplitude's, Newton reached the fourth
    mode (zeta 0.00997) after 39 iterations with two threads and stopped at the limit of 40 with
    one, so the row was 0.00997 or 0.00714 by the threads' round-off."""
    got = {}
    for threads in ("1", "2"):
        env = {**os.environ, "MPLBACKEND": "Agg",
               **dict.fromkeys(("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"), threads)}
        out = subprocess.run([sys.executable, "-c", _BEAM_EC_ROW], env=env, capture_output=True, text=True,
                             check=True)
        mode, omega, n_failed = out.stdout.split()
        got[threads] = float(mode)
        assert n_failed == "0", f"{threads} BLAS thread(s): a row failed ({out.stdout})"
    for threads, mode in got.items():
        assert mode == pytest.approx(BEAM_3MM_MODE1_ZETA, rel=BEAM_ZETA_RTOL), f"{threads} BLAS thread(s): {got}"
    assert got["1"] == pytest.approx(got["2"], rel=1e-9)


def test_another_mode_at_the_same_amplitude_is_not_tabulated():
    """``_mode_of`` keeps the EPMC orbit of the forced orbit's own mode: from the beam's baseline
    orbit at 3 mm it finds the first mode (MAC ~1); handed the fourth mode's EPMC orbit at the
    same amplitude (solved from the fourth linear mode, HBOptions(mode=3)), it says so instead."""
    from compare.mdof import _mode_of
    from compare.solvers import ORBIT_ONLY, load
    from systems import make_system

    hb, beam = load("hb"), make_system("beam_cubic")
    sol = hb.solve_point(beam, amplitude=3e-3, **ORBIT_ONLY["hb"])
    mode, why = _mode_of(hb, beam, sol, 3e-3)
    assert not why and mode.settings["zeta_epmc_mode"] == pytest.approx(BEAM_3MM_MODE1_ZETA, rel=BEAM_ZETA_RTOL)
    fourth = hb.solve_point(beam, amplitude=3e-3, scenario="epmc", options=hb.HBOptions(mode=3), **ORBIT_ONLY["hb"])
    assert fourth.converged
    assert fourth.settings["zeta_epmc_mode"] == pytest.approx(BEAM_3MM_MODE4_ZETA, rel=BEAM_ZETA_RTOL)

    class Fourth:   # hb whose EPMC solve lands on the fourth mode
        def solve_point(self, *args, **kw):
            return fourth

    mode, why = _mode_of(Fourth(), beam, sol, 3e-3)
    assert mode is None and "another mode" in why and "5127" in why
