"""The issue-14 presets by both solvers: hb on the full structure (condensed exactly) against
shooting on its Craig-Bampton model (the default band: 5 fixed-interface modes on beam_cubic)."""
import json

import pytest

from compare.cli import main

# Craig-Bampton truncation at the default band, measured at F1 = 0.5 N: omega 1.4e-5, X1 1.5e-5,
# the identified zetas 3e-5 relative (2026-12-21)
BEAM_AGREEMENT = 5e-5


def _solve(capsys, *argv):
    assert main(["solve", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.slow
def test_beam_cubic_at_a_force_level_hb_and_shooting_agree(capsys):
    hb = _solve(capsys, "beam_cubic", "--solver", "hb", "--force", "0.5")
    sh = _solve(capsys, "beam_cubic", "--solver", "shooting", "--force", "0.5")
    assert hb["converged"] and sh["converged"]
    assert sh["settings"]["reduction"]["modes"] == 5 and hb["settings"]["condensed_onto"] == [38]
    assert sh["omega"] == pytest.approx(hb["omega"], rel=BEAM_AGREEMENT)
    assert sh["amplitude"] == pytest.approx(hb["amplitude"], rel=BEAM_AGREEMENT)
    for key in ("epmc", "modal", "frf"):
        assert sh["zeta"][key] == pytest.approx(hb["zeta"][key], rel=2 * BEAM_AGREEMENT)
    # phase resonance of the first bending mode at the tip, far above its linear 148.7 rad/s
    assert 200.0 < hb["omega"] < 300.0


@pytest.mark.slow
def test_chain3_joint_hb_and_shooting_agree(capsys):
    """The joint slips at 0.3 m (4 events a period); hb's truncation at N_h 31 is the difference
    (measured 8.3e-8)."""
    hb = _solve(capsys, "chain3_joint", "--solver", "hb", "--amplitude", "0.3", "--harmonics", "31")
    sh = _solve(capsys, "chain3_joint", "--solver", "shooting", "--amplitude", "0.3")
    assert hb["converged"] and sh["converged"] and sh["settings"]["events"] >= 4
    assert sh["omega"] == pytest.approx(hb["omega"], rel=1e-6)
