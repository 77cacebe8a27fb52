"""System files (systems.sysfile) and the linear-part generators (systems.generators)."""
import json
import math

import numpy as np
import pytest

import hb
import shooting
from compare.cli import main
from systems import InputError, System, make_system
from systems.generators import accurate_modes, beam, chain, modal_damping
from systems.sysfile import load_system

SMALLEST = """\
name = "my_duffing"
[linear]
M = [[1.0]]
C = [[0.05]]
K = [[1.0]]
[[elements]]
type = "cubic"      # element kit names: cubic, contact, jenkins, iwan, quadratic_damper, ...
dof = 0             # or dofs = [i, j] for an element between two DOFs
k_nl = 0.5          # the same parameter names as the presets (`nfa systems`)
[excitation]
drive_dof = 0
response_dof = 0
"""

# Files that restate each preset (Table 2 values; duffing2dof's C = (c/k) K = 0.02 K).
PRESET_FILES = {
    "duffing": SMALLEST,
    "contact": """
[linear]
M = [[1.0]]
C = [[0.05]]
K = [[1.0]]
[[elements]]
type = "contact"
k_p = 5.0
x_g = 0.5
""",
    "jenkins": """
[linear]
M = [[1.0]]
C = [[0.01]]
K = [[1.0]]
[[elements]]
type = "jenkins"
k_T = 50.0
mu = 0.2
k_N = 100.0
k_2 = 1.0
preload = -1.0
""",
    "duffing2dof": """
[linear]
M = [[1.0, 0.0], [0.0, 1.0]]
C = [[0.04, -0.02], [-0.02, 0.04]]
K = [[2.0, -1.0], [-1.0, 2.0]]
[[elements]]
type = "cubic"
k_nl = 0.5
""",
    "chain3_joint": """
[linear]
generator = "chain"
n = 3
m = 1.0
k = 1.0
alpha = 0.0
beta = 0.02
[[elements]]
type = "jenkins"
dofs = [1, 2]
k_T = 2.0
mu = 0.1
k_N = 1.0
k_2 = 1.0
preload = -0.5
[excitation]
drive_dof = 0
amplitude_range = [0.01, 0.5]
""",
    "beam_cubic": """
[linear]
generator = "beam"
length = 0.7
width = 0.014
height = 0.014
E = 2.05e11
rho = 7800.0
elements = 20
zeta = 0.01
[[elements]]
type = "cubic"
dof = 38
k_nl = -6e9
[excitation]
amplitude_range = [1e-4, 3e-3]
""",
}
# Euler-Bernoulli cantilever, beta_j L (closed form)
CANTILEVER_BETA_L = (1.8751040687, 4.6940911330, 7.8547574382)


def _write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("preset", list(PRESET_FILES))
def test_a_file_that_restates_a_preset_gives_bit_identical_hb_orbits(tmp_path, preset):
    from_file = load_system(_write(tmp_path, PRESET_FILES[preset]))
    system = make_system(preset)
    assert np.array_equal(from_file.M, system.M) and np.array_equal(from_file.K, system.K)
    assert np.array_equal(from_file.C, system.C)
    assert from_file.elements == system.elements
    assert from_file.amplitude_range == system.amplitude_range
    assert (from_file.drive_dof, from_file.response_dof) == (system.drive_dof, system.response_dof)
    X = {"duffing": 0.8, "contact": 1.5, "jenkins": 0.01, "duffing2dof": 0.3, "chain3_joint": 0.3,
         "beam_cubic": 0.001}[preset]
    a = hb.solve_point(from_file, amplitude=X)
    b = hb.solve_point(system, amplitude=X)
    assert a.omega == b.omega and a.force_amplitude == b.force_amplitude
    assert np.array_equal(a.x_cos, b.x_cos) and np.array_equal(a.x_sin, b.x_sin)


def test_the_smallest_file_through_the_cli_equals_the_preset_for_both_solvers(tmp_path, capsys):
    path = _write(tmp_path, SMALLEST)
    for solver in ("hb", "shooting"):
        assert main(["solve", str(path), "--solver", solver, "--amplitude", "0.8", "--json"]) == 0
        mine = json.loads(capsys.readouterr().out)
        assert main(["solve", "duffing", "--solver", solver, "--amplitude", "0.8", "--json"]) == 0
        ref = json.loads(capsys.readouterr().out)
        assert mine["system"] == "my_duffing"
        for key in ("omega", "force_amplitude", "zeta", "displacement", "status", "residual"):
            assert mine[key] == ref[key], key


def test_set_overrides_a_dotted_key_and_names_a_wrong_one(tmp_path, capsys):
    path = _write(tmp_path, SMALLEST)
    assert load_system(path, **{"elements.0.k_nl": 0.3}).elements[0].k_nl == 0.3
    assert main(["solve", str(path), "--solver", "hb", "--amplitude", "0.8", "--set", "elements.0.k_nl=0.3",
                 "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["parameters"]["elements.0.k_nl"] == 0.3
    assert rec["omega"] == hb.solve_point(make_system("duffing", k_nl=0.3), amplitude=0.8).omega
    assert main(["solve", str(path), "--amplitude", "0.8", "--set", "elements.2.k_nl=1"]) == 2
    assert "not an index of elements" in capsys.readouterr().err


def test_matrices_from_npz_npy_mtx_and_csv_equal_the_inline_ones(tmp_path):
    from scipy.io import mmwrite

    K = np.array([[2.0, -1.0], [-1.0, 2.0]])
    np.savez(tmp_path / "mk.npz", M=np.eye(2), K=K)
    np.save(tmp_path / "k.npy", K)
    mmwrite(str(tmp_path / "k.mtx"), K)
    np.savetxt(tmp_path / "k.csv", K, delimiter=",")
    ref = load_system(_write(tmp_path, PRESET_FILES["duffing2dof"], "ref.toml"))
    for k_ref in ('"mk.npz:K"', '"k.npy"', '"k.mtx"', '"k.csv"'):
        text = PRESET_FILES["duffing2dof"].replace("K = [[2.0, -1.0], [-1.0, 2.0]]", f"K = {k_ref}")
        text = text.replace("M = [[1.0, 0.0], [0.0, 1.0]]", 'M = "mk.npz:M"')
        got = load_system(_write(tmp_path, text))
        assert np.array_equal(got.K, ref.K) and np.array_equal(got.M, ref.M), k_ref


def test_chain_frequencies_match_the_closed_form():
    n, m, k = 5, 2.0, 3.0
    M, K = chain(n=n, m=m, k=k)
    omega, phi = accurate_modes(M, K)
    j = np.arange(1, n + 1)
    assert omega == pytest.approx(2 * np.sqrt(k / m) * np.sin(j * np.pi / (2 * (n + 1))), rel=1e-14)
    assert phi.T @ M @ phi == pytest.approx(np.eye(n), abs=1e-14)


def test_beam_low_modes_match_the_cantilever_closed_form():
    """Cubic Hermite elements converge as h^4 on the frequencies: measured errors of modes 1-3
    at 20 elements 5.4e-8, 2.1e-6, 1.6e-5 relative, each falling 15.8-16.0x per halving of h
    from 10 to 40 elements. At 80 elements (omega_max/omega_1 = 1.1e5) the Cholesky-of-K modes
    keep mode 1 at 1.3e-9 where eigh(K, M) gives 4.0e-8."""
    def errors(n):
        b = beam(length=0.7, width=0.014, height=0.014, E=2.05e11, rho=7800.0, elements=n)
        omega, _ = accurate_modes(b.M, b.K)
        exact = np.array(CANTILEVER_BETA_L) ** 2 * math.sqrt(b.EI / (b.rho_A * b.length**4))
        return b, np.abs(omega[:3] / exact - 1.0)

    (b, e10), (_, e20), (_, e40) = errors(10), errors(20), errors(40)
    assert np.all(e20 < [1e-7, 3e-6, 2e-5])
    for coarse, fine in ((e10, e20), (e20, e40)):
        assert np.all((coarse / fine > 15.0) & (coarse / fine < 17.0))
    assert errors(80)[1][0] < 3e-9
    assert b.tip == 18 and b.M.shape == (20, 20)


def test_modal_damping_gives_each_mode_its_ratio():
    b = beam(length=0.7, width=0.014, height=0.014, E=2.05e11, rho=7800.0, elements=6)
    zeta = np.linspace(0.01, 0.05, 12)
    C = modal_damping(b.M, b.K, zeta)
    omega, phi = accurate_modes(b.M, b.K)
    modal = phi.T @ C @ phi
    assert np.diag(modal) / (2 * omega) == pytest.approx(zeta, rel=1e-9)
    off = modal - np.diag(np.diag(modal))
    assert np.abs(off).max() < 1e-9 * np.abs(np.diag(modal)).max()


def test_generators_and_damping_models_in_a_file(tmp_path):
    text = """
[linear]
generator = "chain"
n = 3
m = 1.0
k = 1.0
zeta = 0.02
[[elements]]
type = "cubic"
dof = 2
k_nl = 0.1
"""
    s = load_system(_write(tmp_path, text))
    assert s.n_dof == 3 and s.drive_dof == 2 and s.elements[0].dof == 2
    assert s.linear_modes().zeta == pytest.approx([0.02] * 3, rel=1e-12)
    r = load_system(_write(tmp_path, text.replace("zeta = 0.02", "alpha = 0.1\nbeta = 0.01")))
    assert np.allclose(r.C, 0.1 * r.M + 0.01 * r.K, rtol=0, atol=1e-15)
    orbit = hb.solve_point(s, amplitude=0.1)
    ref = shooting.solve_point(s, amplitude=0.1)
    assert orbit.converged and ref.converged
    assert orbit.omega == pytest.approx(ref.omega, rel=1e-9)


BAD = [
    ("[linear]\nK = [[1.0]]\n", "linear.M is required"),
    ("[linear]\nM = [[1.0, 0.0]]\nK = [[1.0]]\n", "must be square"),
    ("[linear]\nM = [[1.0, 0.1], [0.0, 1.0]]\nK = [[1.0, 0.0], [0.0, 1.0]]\n", "M must be symmetric"),
    ("[linear]\nM = [[-1.0]]\nK = [[1.0]]\n", "M must be positive definite"),
    ("[linear]\nM = [[1.0]]\nK = [[1.0]]\n[[elements]]\ntype = \"cubic\"\ndof = 3\nk_nl = 1.0\n",
     "elements[0].dof must be in [0, 0]"),
    ("[linear]\nM = [[1.0]]\nK = [[1.0]]\nmass = 2\n", "linear: unknown key 'mass'"),
    ("colour = 1\n[linear]\nM = [[1.0]]\nK = [[1.0]]\n", "unknown key 'colour'"),
    ("[linear]\nM = [[1.0]]\nK = [[1.0]]\n[[elements]]\ntype = \"cubic\"\n", "elements[0].k_nl is required"),
    ("[linear]\nM = [[1.0]]\nK = [[1.0]]\n[[elements]]\ntype = \"spring\"\n", "elements[0].type must be one of"),
    ("[linear]\nM = [[1.0]]\nK = [[1.0]]\n[[elements]]\ntype = \"contact\"\nk_p = -1.0\nx_g = 0.1\n",
     "elements[0].k_p must be positive"),
    ("[linear]\nM = [[1.0]]\nK = [[1.0]]\n[[elements]]\ntype = \"cubic\"\ndofs = [0, 1]\nk_nl = 1.0\n",
     "elements[0].dofs[1] must be in [0, 0]"),
    ("[linear]\nM = [[1.0, 0.0], [0.0, 1.0]]\nK = [[1.0, 0.0], [0.0, 1.0]]\n[[elements]]\ntype = \"cubic\"\n"
     "dofs = [1, 1]\nk_nl = 1.0\n", "elements[0].dof2 must differ from dof"),
    ("[linear]\nM = [[1.0, 0.0], [0.0, 1.0]]\nK = [[1.0, 0.0], [0.0, 1.0]]\n[[elements]]\ntype = \"cubic\"\n"
     "dof = 0\ndofs = [0, 1]\nk_nl = 1.0\n", "not both"),
    ("[linear]\nM = \"missing.npz:M\"\nK = [[1.0]]\n", "linear.M: file"),
    ("[linear]\nM = [[1.0]]\nK = [[1.0]]\nC = [[0.1]]\nzeta = 0.1\n", "one damping model"),
    ("[linear]\nM = [[1.0]]\nK = [[1.0]]\n[excitation]\ndrive_dof = 1\n", "excitation.drive_dof must be in [0, 0]"),
    ("[linear]\nM = [[1.0]]\nK = [[1.0]]\n[excitation]\namplitude_range = [1.0, 0.5]\n", "0 < low < high"),
    ("[linear\n", "not valid TOML"),
]


@pytest.mark.parametrize("text, match", BAD)
def test_bad_files_name_the_key(tmp_path, text, match):
    with pytest.raises(InputError, match=match.replace("[", r"\[").replace("(", r"\(")):
        load_system(_write(tmp_path, text))


@pytest.mark.parametrize("text, match", BAD[:4])
def test_bad_files_give_one_line_and_exit_2(tmp_path, capsys, text, match):
    path = _write(tmp_path, text)
    assert main(["solve", str(path), "--amplitude", "0.1"]) == 2
    err = capsys.readouterr().err
    assert match in err and len(err.strip().splitlines()) == 1


def test_a_joint_in_a_file_is_the_element_between_two_dofs(tmp_path):
    """chain3_joint-like: three masses, a Jenkins joint between masses 2 and 3 (DOFs 1, 2)."""
    text = """
[linear]
generator = "chain"
n = 3
m = 1.0
k = 1.0
zeta = 0.01
[[elements]]
type = "jenkins"
dofs = [1, 2]
k_T = 2.0
mu = 0.05
k_N = 1.0
y0 = -0.5
[excitation]
drive_dof = 0
"""
    s = load_system(_write(tmp_path, text))
    e = s.elements[0]
    assert (e.dof, e.dof2, e.slip_force) == (1, 2, 0.025)
    assert s.small_amplitude_stiffness()[1:, 1:] == pytest.approx(s.K[1:, 1:] + 2.0 * np.array([[1, -1], [-1, 1]]))
    orbit = hb.continuation(s, harmonics=31, stop_amplitude=0.3).solutions[-1]
    ref = shooting.solve_point(s, amplitude=0.3)
    assert orbit.converged and ref.converged and ref.settings["events"] >= 4   # the joint slips
    # measured 5.6e-8: hb's truncation at N_h 31 on a slipping joint
    assert orbit.omega == pytest.approx(ref.omega, rel=1e-6)


def test_amplitude_range_of_a_file_is_the_commands_default(tmp_path):
    s = load_system(_write(tmp_path, SMALLEST + "amplitude_range = [0.02, 0.4]\n"))
    from systems.scenarios import amplitude_range

    assert amplitude_range(s) == (0.02, 0.4)
    br = hb.continuation(s)
    assert br.amplitude[0] == pytest.approx(0.02) and br.amplitude[-1] == pytest.approx(0.4)


def _modal_text(omega, zeta, phi, extra=""):
    rows = ", ".join("[" + ", ".join(repr(float(v)) for v in row) + "]" for row in phi)
    return f"""
[linear]
omega = {[float(w) for w in omega]}
zeta = {[float(z) for z in zeta]}
shapes = [{rows}]
{extra}[[elements]]
type = "cubic"
dof = 0
k_nl = 0.3
"""


def _chain_modes():
    M, K = chain(n=3, m=1.5, k=2.0)
    omega, phi = accurate_modes(M, K)
    return M, K, omega, np.array([0.01, 0.02, 0.03]), phi


def test_a_modal_model_is_the_structure_it_was_measured_on(tmp_path):
    """Mass-normalized shapes, frequencies and damping ratios of a known chain give back its M, K
    and the modal damping's C, and the same orbit (measured: omega equal to 3e-16)."""
    M, K, omega, zeta, phi = _chain_modes()
    s = load_system(_write(tmp_path, _modal_text(omega, zeta, phi)))
    np.testing.assert_allclose(s.M, M, atol=1e-13)
    np.testing.assert_allclose(s.K, K, atol=1e-12)
    np.testing.assert_allclose(s.C, modal_damping(M, K, zeta), atol=1e-13)
    ref = System(name="chain", M=M, C=modal_damping(M, K, zeta), K=K, elements=(s.elements[0],))
    a, b = hb.solve_point(s, amplitude=0.2), hb.solve_point(ref, amplitude=0.2)
    assert a.converged and a.omega == pytest.approx(b.omega, rel=1e-12)


def test_uff_55_round_trip(tmp_path):
    """Write the chain's modes as UFF dataset 55 with pyuff (frequency in Hz, shapes in z scaled
    to a modal mass of 2), read the system back: the same matrices as the inline modal model."""
    import pyuff   # the uff extra: the README's test command installs it

    M, K, omega, zeta, phi = _chain_modes()
    uff = pyuff.UFF(str(tmp_path / "modes.uff"))
    for j in range(3):
        uff.write_sets(pyuff.prepare_55(
            model_type=1, id1="chain", id2="NONE", id3="NONE", id4="NONE", id5="NONE", analysis_type=2,
            data_ch=2, spec_data_type=8, data_type=2, n_data_per_node=3, node_nums=[1, 2, 3],
            r1=np.zeros(3), r2=np.zeros(3), r3=phi[:, j] * np.sqrt(2.0), load_case=1, mode_n=j + 1,
            modal_m=2.0, modal_damp_vis=float(zeta[j]), freq=float(omega[j] / (2 * np.pi))), mode="add")
    text = '[linear]\nuff = "modes.uff"\n[[elements]]\ntype = "cubic"\ndof = 0\nk_nl = 0.3\n'
    got = load_system(_write(tmp_path, text))
    ref = load_system(_write(tmp_path, _modal_text(omega, zeta, phi), "ref.toml"))
    # dataset 55 stores 6 significant digits (pyuff writes E13.5): measured 1.5e-6 of M's largest
    for a, b in ((got.M, ref.M), (got.C, ref.C), (got.K, ref.K)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-5 * np.abs(b).max())


def test_modal_model_errors(tmp_path):
    M, K, omega, zeta, phi = _chain_modes()
    bad_square = _modal_text(omega[:2], zeta[:2], phi[:, :2])
    with pytest.raises(InputError, match="as many modes as DOFs"):
        load_system(_write(tmp_path, bad_square))
    with pytest.raises(InputError, match="omega .rad/s. or frequency"):
        load_system(_write(tmp_path, _modal_text(omega, zeta, phi).replace("omega = ", "frequency = ", 1)
                           .replace("zeta =", "omega = [1.0, 2.0, 3.0]\nzeta =", 1)))
    with pytest.raises(InputError, match="linear.zeta must have 3 entries"):
        load_system(_write(tmp_path, _modal_text(omega, zeta[:2], phi)))
