"""``solve_point(..., estimate=False)`` (both solvers) and hb's ``stability=False``: the same
orbit, bit for bit, without the error estimate's extra solve or hb's stability verdict (what
``nfa report`` asks for, ``compare.solvers.ORBIT_ONLY``)."""
import numpy as np
import pytest

import hb
import shooting
from compare.solvers import ORBIT_ONLY
from systems import make_system
from systems.errors import InputError


def _same_orbit(a, b):
    assert a.status is b.status and a.omega == b.omega
    for k in ("x_cos", "x_sin", "f_cos", "f_sin"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))


@pytest.mark.parametrize("name", ["duffing", "jenkins"])  # Hill's method; the monodromy (a slider)
def test_hb_orbit_only_is_the_same_orbit_without_estimate_or_stability(name):
    system = make_system(name)
    X = 0.3 if name == "duffing" else 0.01
    full = hb.solve_point(system, amplitude=X)
    lean = hb.solve_point(system, amplitude=X, **ORBIT_ONLY["hb"])
    _same_orbit(full, lean)
    assert full.error_estimate is not None and full.stable is not None
    assert lean.error_estimate is None and lean.stable is None and lean.floquet is None
    assert "not asked for" in lean.settings["error_estimate_method"]
    assert "not asked for" in lean.settings["stability"]


def test_hb_continuation_without_stability_has_the_same_points():
    system = make_system("jenkins")
    kw = dict(start_amplitude=0.002, stop_amplitude=0.01)
    full, lean = hb.continuation(system, **kw), hb.continuation(system, **kw, stability=False)
    assert len(full) == len(lean) > 2
    for a, b in zip(full, lean):
        _same_orbit(a, b)
        assert a.stable is not None and b.stable is None
        assert "not asked for" in b.settings["stability"]


def test_shooting_orbit_only_is_the_same_orbit_without_estimate():
    system = make_system("duffing")
    full = shooting.solve_point(system, amplitude=0.3)
    lean = shooting.solve_point(system, amplitude=0.3, **ORBIT_ONLY["shooting"])
    _same_orbit(full, lean)
    assert full.error_estimate is not None and lean.error_estimate is None
    assert lean.stable == full.stable   # from the Newton's monodromy: no extra cost, kept
    assert "not asked for" in lean.settings["error_estimate_method"]


def test_no_estimate_does_not_apply_to_auto_harmonics():
    with pytest.raises(InputError, match="estimate=False"):
        hb.solve_point(make_system("duffing"), amplitude=0.3, harmonics="auto", estimate=False)
