"""The refined hb's own AFT sampling error is within compare.tolerances.REFERENCE_SAMPLING with
its margin: hb at N_h = 63 with 4x the default samples (the reference of the shooting check)
against 16x, at the points of the full report where it is largest (slow: ~1 min)."""
import pytest

import hb
from compare.identifiers import identify
from compare.tolerances import REFERENCE_SAMPLING, REFERENCE_HARMONICS, SAMPLE_REFINEMENT, TRUNCATION_MARGIN
from hb import HBOptions
from hb.basis import default_samples
from systems import make_system
from systems.scenarios import resonant_set

POINTS = [("contact", "baseline", 1.025), ("contact", "baseline", 3.0), ("contact", "ec", 3.0),
          ("jenkins", "baseline", 0.2599), ("jenkins", "mppr", 0.0349), ("jenkins", "ec", 0.5)]


@pytest.mark.slow
@pytest.mark.parametrize("name, scenario, X", POINTS)
def test_reference_sampling_error_is_within_its_allowance(name, scenario, X):
    system = make_system(name)
    guess = hb.solve_point(system, amplitude=X, scenario=scenario, harmonics=15)
    S = SAMPLE_REFINEMENT * default_samples(REFERENCE_HARMONICS, smooth=False)
    kw = dict(amplitude=X, scenario=scenario, harmonics=REFERENCE_HARMONICS,
              resonant=resonant_set(system, scenario, 15))
    ref = hb.solve_point(system, options=HBOptions(n_samples=S), guess=guess, **kw)
    fine = hb.solve_point(system, options=HBOptions(n_samples=4 * S), guess=ref, **kw)
    assert ref.converged and fine.converged
    for a, b in ((ref.omega, fine.omega), (ref.force_amplitude, fine.force_amplitude),
                 (identify(ref, system)["epmc"], identify(fine, system)["epmc"])):
        assert abs(a / b - 1.0) <= REFERENCE_SAMPLING / TRUNCATION_MARGIN
