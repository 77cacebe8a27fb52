"""No shooting orbit is reported converged unless its whole state is periodic (issue 11): the
failing situation built directly (a Jenkins slider on its slip threshold at tau = 0, stuck at
2 pi), for the ideal exciter and the shaker; the a-posteriori check on its own (with the
slider elimination of before the issue); the sizes it scales by."""
import numpy as np
import pytest

import hb
import shooting
from shooting import ShootingOptions
from shooting.plant._elements import JENKINS
from shooting.orbit.ec import _integrator, ec_period, solve_ec
from shooting.plant.shaker import ShakerModel
from shooting.orbit.ec_api import _guess_from_record
from shooting.plant.model import StructureModel, model_of
from shooting.orbit.period import period_map
from shooting.orbit.periodicity import size_floor, structure_scales, tolerance
from shooting.orbit.solve import OrbitGuess, phase_resonance
from systems import Status, make_shaker, make_system

OPTIONS = ShootingOptions()
TOL = tolerance(OPTIONS.rtol, OPTIONS.atol, OPTIONS.newton_tol)
# the reference orbit found again from the bad guess: Newton's tolerance
SAME_ORBIT = 1e-9
# shooting against hb's EC orbit at N_h = 15, 1.3 V: hb's truncation (|hb(15) - hb(63, 4 S)| =
# 6.5e-7 relative in omega) dominates
HB_EC_OMEGA = 2e-6


def _old_free_mask(self, modes0, modes_end):
    """The elimination before issue 11: a slider slipping at tau = 0 leaves the problem
    whatever its mode at 2 pi."""
    mask = np.ones(self.n_y, dtype=bool)
    for e in range(self.n_el):
        if self.etype[e] == JENKINS and (modes0[e] != 0 or modes_end[self.n_el + e] == 0):
            mask[2 * self.n_dof + self.eslot[e]] = False
    return mask


def _old_free_to_full(self, modes0, modes_end):
    E = np.eye(self.n_y)[:, _old_free_mask(self, modes0, modes_end)]
    for e in range(self.n_el):
        if self.etype[e] == JENKINS and modes0[e] != 0:
            E[2 * self.n_dof + self.eslot[e]] = E[self.edof[e]]
    return E


@pytest.fixture
def old_elimination(monkeypatch):
    monkeypatch.setattr(StructureModel, "free_mask", _old_free_mask)
    monkeypatch.setattr(StructureModel, "free_to_full", _old_free_to_full)


def _assert_the_situation_of_the_issue(first):
    """A pass from the guess slips at tau = 0, ends stuck, and its slider does not return."""
    assert first.modes0[0] == 1 and first.modes_end[0] == 0
    assert abs(first.y_end[2] - first.y0[2]) > 1e-4


def _on_threshold(model: StructureModel, y0):
    """``y0`` with each slider moved onto its slip threshold on the side the mass moves to."""
    y = np.array(y0, dtype=float)
    for s, d in enumerate(model.slider_dof):
        x, v = y[d], y[model.n_dof + d]
        y[2 * model.n_dof + s] = x - np.sign(v) * model.slider_f[s] / model.slider_k[s]
    return y


def _baseline_case(X):
    """Jenkins at X (stuck at tau = 0): its orbit and the bad guess (slider on the threshold)."""
    system = make_system("jenkins")
    model = model_of(system)
    ref = shooting.solve_point(system, amplitude=X)
    y0 = model.state_from_harmonics(ref.omega, ref.x_cos, ref.x_sin)
    guess = OrbitGuess(y0=_on_threshold(model, y0), omega=ref.omega,
                       forces=np.array([ref.force_amplitude]))
    return model, ref, guess


def _newton(model, guess, X):
    return phase_resonance(model, (1,), guess, amplitude=X, integrator=OPTIONS.integrator,
                           newton_tol=OPTIONS.newton_tol, max_iterations=OPTIONS.max_iterations,
                           harmonics=15)


def _full_defect(model, res):
    """The returned point's whole-state defect, integrated again (relative per component)."""
    per = period_map(model, res.point.y0, res.point.omega, (1,), res.point.forces, harmonics=15,
                     sensitivities=False, options=OPTIONS.integrator)
    scale = structure_scales(model, per.x_cos[1:], per.x_sin[1:], res.point.omega)
    return float(np.max(np.abs(per.y_end - per.y0) / (scale + OPTIONS.atol)))


@pytest.mark.parametrize("X", [0.005, 0.0063])
def test_a_guess_slipping_at_zero_and_stuck_at_the_end_is_no_converged_orbit(X):
    model, ref, guess = _baseline_case(X)
    first = period_map(model, guess.y0, guess.omega, (1,), guess.forces, harmonics=1,
                       sensitivities=False, options=OPTIONS.integrator)
    _assert_the_situation_of_the_issue(first)
    res = _newton(model, guess, X)
    # before issue 11: CONVERGED, omega 6.6646 (X = 5 mm), w(2 pi) - w(0) = 2.8e-3 m
    assert res.status is not Status.CONVERGED or (
        _full_defect(model, res) <= TOL
        and res.point.omega == pytest.approx(ref.omega, rel=SAME_ORBIT))


def test_the_whole_state_check_rejects_an_orbit_periodic_in_the_reduced_unknowns_only(
        old_elimination):
    X = 0.005
    model, _, guess = _baseline_case(X)
    res = _newton(model, guess, X)
    per = res.period
    assert res.status is Status.NOT_PERIODIC
    _assert_the_situation_of_the_issue(per)
    # the residual is the whole state's defect: the slider's, relative to the amplitude plus
    # the absolute floor
    dw = abs(per.y_end[2] - per.y0[2])
    floor = size_floor(OPTIONS.atol, OPTIONS.newton_tol)
    assert res.residual == pytest.approx(dw / (structure_scales(
        model, per.x_cos[1:], per.x_sin[1:], res.point.omega)[2] + floor), rel=1e-12)


def _ec_case(V):
    """Jenkins on the shaker at V: hb's orbit and the bad guess built from it."""
    system = make_system("jenkins")
    model = ShakerModel.from_system(system, make_shaker())
    ref = hb.solve_point(system, scenario="ec", voltage=V)
    g = _guess_from_record(model, ref)
    y = g.y0.copy()
    y[:model.structure.n_y] = _on_threshold(model.structure, y[:model.structure.n_y])
    return model, ref, OrbitGuess(y0=y, omega=g.omega, forces=g.forces)


def _solve_ec(model, guess, V):
    return solve_ec(model, guess, level="voltage", value=V, harmonics=15, options=OPTIONS,
                    newton_tol=OPTIONS.newton_tol, max_iterations=OPTIONS.max_iterations,
                    stability_tol=OPTIONS.stability_tol)


def test_ec_guess_slipping_at_zero_and_stuck_at_the_end_is_no_converged_orbit():
    V = 1.3
    model, ref, guess = _ec_case(V)
    first = ec_period(model, guess.y0, guess.omega, guess.forces, harmonics=1,
                      options=_integrator(model, guess.omega, OPTIONS)[0])
    _assert_the_situation_of_the_issue(first)
    res = _solve_ec(model, guess, V)
    # before issue 11: CONVERGED at omega 5.8543 with w(2 pi) - w(0) = 1.6e-3 m (the CLI's
    # answer at 1.3 V)
    per, st = res.period, model.structure
    scale = structure_scales(st, per.x_cos[1:], per.x_sin[1:], res.point.omega) + OPTIONS.atol
    structure_defect = np.max(np.abs(per.y_end - per.y0)[:st.n_y] / scale)
    assert res.status is not Status.CONVERGED or (
        structure_defect <= res.residual <= TOL
        and res.point.omega == pytest.approx(ref.omega, rel=HB_EC_OMEGA))


def test_ec_whole_state_check_rejects_the_orbit_of_the_issue(old_elimination):
    V = 1.3
    model, _, guess = _ec_case(V)
    res = _solve_ec(model, guess, V)
    assert res.status is Status.NOT_PERIODIC
    _assert_the_situation_of_the_issue(res.period)
    assert res.point.omega == pytest.approx(5.854257, rel=1e-6)     # the issue's wrong omega
    assert res.residual > 0.1                                        # w's defect, 0.26 of X


def test_structure_scales_are_the_harmonic_amplitudes_and_a_slider_takes_its_dof_s():
    model = model_of(make_system("jenkins"))
    hc, hs = np.array([[3e-3], [0.0], [1e-4]]), np.array([[4e-3], [0.0], [0.0]])
    s = structure_scales(model, hc, hs, 2.0)
    np.testing.assert_allclose(s, [5e-3 + 1e-4, 2.0 * (5e-3 + 3e-4), 5e-3 + 1e-4], rtol=1e-15)
