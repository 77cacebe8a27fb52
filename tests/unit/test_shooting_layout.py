"""The parameter arrays written by ``StructureModel.params`` and ``ShakerModel.params`` hold
every value where the named offsets of ``shooting.plant._layout`` say (the kernels read them
only through those names)."""
import numpy as np
import pytest

from shooting.plant import _layout as L
from shooting.plant.model import StructureModel
from shooting.plant.shaker import ShakerModel
from systems import make_shaker, make_system


@pytest.mark.parametrize("name", ["duffing", "jenkins", "contact", "iwan", "duffing_quadratic"])
def test_structure_arrays_follow_the_layout(name):
    m = StructureModel.from_system(make_system(name))
    fp, ip = m.params(1.7, [1, 3], [0.2, 0.3], [0.4, 0.5], harmonics=5, sensitivities=True)
    n, ne = m.n_dof, m.n_el
    assert fp[L.FP_OMEGA] == 1.7
    assert np.array_equal(fp[L.FP_MINV:L.fp_damping(n)].reshape(n, n), np.linalg.inv(m.M))
    assert np.array_equal(fp[L.fp_damping(n):L.fp_stiffness(n)].reshape(n, n), m.C)
    assert np.array_equal(fp[L.fp_stiffness(n):L.fp_elements(n)].reshape(n, n), m.K)
    assert np.array_equal(fp[L.fp_elements(n):L.fp_forces(n, m.n_epar)], m.epar)
    f = L.fp_forces(n, m.n_epar)
    assert fp[f:].tolist() == [0.2, 0.3, 0.4, 0.5]
    assert ip.size == L.ip_end(ne, 2) and ip[L.ip_harmonics(ne):].tolist() == [1, 3]
    assert (ip[L.IP_NDOF], ip[L.IP_NEL], ip[L.IP_NFORCE], ip[L.IP_NHARM]) == (n, ne, 2, 5)
    assert (ip[L.IP_NJEN], ip[L.IP_NMODE], ip[L.IP_NEPAR]) == (m.n_sliders, m.n_modes, m.n_epar)
    for e in range(ne):
        assert L.ip_element(ip, ne, e) == (m.etype[e], m.edof[e], m.eslot[e], m.edof2[e], m.emode[e],
                                           m.epoff[e], m.ecount[e], m.eunits[e])
        want = make_system(name).elements[e].parameters
        assert np.array_equal(fp[L.fp_elements(n) + m.epoff[e]:][:want.size], want)


def test_shaker_block_follows_the_layout():
    sh = make_shaker()
    model = ShakerModel.from_system(make_system("jenkins"), sh)
    fp, ip = model.params(2.0, (0.7, -0.1), None)
    st = model.structure
    so = L.fp_shaker(st.n_dof, st.n_epar)
    assert fp.size == so + L.SH_V_S + 1
    assert [fp[so + i] for i in range(L.SH_G_A + 1)] == [getattr(sh, k) for k in L.SHAKER_FIELDS]
    assert (fp[so + L.SH_K_S2], fp[so + L.SH_C_S2]) == (sh.k_s2, sh.c_s2)
    assert (fp[so + L.SH_V_C], fp[so + L.SH_V_S]) == (0.7, -0.1)
    assert ip[-1] == -1 and ip.size == L.ip_end(st.n_el, 0) + 1
