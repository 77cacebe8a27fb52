"""Index layout of the parameter arrays ``fp`` / ``ip`` shared by ``shooting.plant.model`` and
``shooting.plant.shaker`` (which write them) and the kernels (which read them): every offset
into them is named here, nowhere else.

``ip = [n_dof, n_el, n_j, drive_dof, n_F, N, n_p, state_modes, etype (n_el), edof (n_el),
eslot (n_el), edof2 (n_el), h (n_F)]`` (``edof2``: the element's second DOF, -1 when
grounded); ``fp = [omega, M^-1 (n*n), C (n*n), K (n*n), epar (n_el*2), f_cos (n_F),
f_sin (n_F)]``. ``n_p = 0`` disables the variational equations;
``state_modes = 1`` re-derives the modes from the state at every evaluation instead of locating
events. ``N`` records the harmonics of the caller's Fourier quadrature (-1: none); the kernels
do not read it (the quadrature is the integrator's, ``shooting.engine._rk.integrate_fourier``).
With the shaker (``shooting.plant._shaker_kernels``) the structure's arrays carry no forces
(``n_F = 0``) and ``fp`` continues with the ``SH_*`` block.

The offset functions are ``register_jitable``: plain Python from Python (nothing compiles on
import or on a call from ``model``), inlined into the kernels that call them.
"""
from numba.extending import register_jitable

CUBIC, CONTACT, JENKINS = 0, 1, 2

IP_NDOF, IP_NEL, IP_NJEN, IP_DRIVE, IP_NFORCE, IP_NHARM, IP_NPAR, IP_STATE_MODES = range(8)
IP_HDR = 8
# per-element blocks of ip (etype, edof, eslot, edof2), each n_el long
IP_EL_BLOCKS = 4
FP_OMEGA = 0
FP_MINV = 1              # start of M^-1 (n*n, row-major), after omega
EL_PARAMS = 2            # fp entries per element (epar)

# the shaker's block of fp (``shooting.plant.shaker.ShakerModel.params``): the
# ``systems.ShakerParams`` fields of SHAKER_FIELDS, then the voltage's cosine and sine amplitudes
SHAKER_FIELDS = ("m_a", "k_s1", "c_s1", "R", "L", "G", "k_s2", "c_s2", "G_A")
SH_M_A, SH_K_S1, SH_C_S1, SH_R, SH_L, SH_G, SH_K_S2, SH_C_S2, SH_G_A, SH_V_C, SH_V_S = range(11)


@register_jitable
def fp_damping(n):
    """Start of ``C`` (n*n, row-major) in ``fp``."""
    return FP_MINV + n * n


@register_jitable
def fp_stiffness(n):
    """Start of ``K`` (n*n, row-major) in ``fp``."""
    return FP_MINV + 2 * n * n


@register_jitable
def fp_elements(n):
    """Start of the element parameters (``EL_PARAMS`` per element) in ``fp``."""
    return FP_MINV + 3 * n * n


@register_jitable
def fp_forces(n, n_el):
    """Start of ``f_cos`` (n_F; ``f_sin`` follows) in ``fp``: the end of the structure's block."""
    return fp_elements(n) + EL_PARAMS * n_el


@register_jitable
def fp_shaker(n, n_el):
    """Start of the ``SH_*`` block in the shaker's ``fp`` (the structure's carries no forces)."""
    return fp_forces(n, n_el)


@register_jitable
def ip_element(ip, n_el, e):
    """``(etype, edof, eslot, edof2)`` of element ``e``."""
    return (ip[IP_HDR + e], ip[IP_HDR + n_el + e], ip[IP_HDR + 2 * n_el + e],
            ip[IP_HDR + 3 * n_el + e])


@register_jitable
def ip_harmonics(n_el):
    """Start of the forced harmonics ``h`` (n_F) in ``ip``."""
    return IP_HDR + IP_EL_BLOCKS * n_el


@register_jitable
def ip_end(n_el, n_forces):
    """Length of the structure's ``ip``: where a caller's own layout may follow."""
    return IP_HDR + IP_EL_BLOCKS * n_el + n_forces
