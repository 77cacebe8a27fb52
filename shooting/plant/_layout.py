"""Index layout of the parameter arrays ``fp`` / ``ip`` shared by ``shooting.plant.model`` and
``shooting.plant.shaker`` (which write them) and the kernels of ``shooting.plant._structure``
and ``shooting.plant._elements`` (which read them): every offset into them is named here,
nowhere else.

``ip = [n_dof, n_el, n_j, drive_dof, n_F, N, n_p, state_modes, n_m, n_epar, etype (n_el),
edof (n_el), eslot (n_el), edof2 (n_el), emode (n_el), epar (n_el), ecount (n_el),
eunits (n_el), h (n_F)]``; ``fp = [omega, M^-1 (n*n), C (n*n), K (n*n), parameters (n_epar),
f_cos (n_F), f_sin (n_F)]``.

Per element: ``etype`` its code (``shooting.plant._elements.CODES``), ``edof`` / ``edof2`` its DOFs (``edof2 = -1``:
grounded), ``eslot`` its first slider state (``-1``: none), ``emode`` its first switching unit
(``-1``: none), ``epar`` the offset of its parameter vector (``systems.elements``, the element's
``parameters``) in the parameters block, ``ecount`` its count (sliders of a slider bank,
coefficients of a polynomial, else its number of parameters), ``eunits`` its switching units
(the contact 1, a slider bank one per slider, smooth elements 0). ``n_j`` sliders and ``n_m``
units in all; the modes array is ``[mode of each unit (n_m), event count of each unit (n_m)]``.

``n_p = 0`` disables the variational equations; ``state_modes = 1`` re-derives the modes from
the state at every evaluation instead of locating events. ``N`` records the harmonics of the
caller's Fourier quadrature (-1: none); the kernels do not read it (the quadrature is the
integrator's, ``shooting.engine._rk.integrate_fourier``). With the shaker
(``shooting.plant._shaker_kernels``) the structure's arrays carry no forces (``n_F = 0``) and
``fp`` continues with the ``SH_*`` block.

The offset functions are ``register_jitable``: plain Python from Python (nothing compiles on
import or on a call from ``model``), inlined into the kernels that call them.
"""
from numba.extending import register_jitable

(IP_NDOF, IP_NEL, IP_NJEN, IP_DRIVE, IP_NFORCE, IP_NHARM, IP_NPAR, IP_STATE_MODES, IP_NMODE,
 IP_NEPAR) = range(10)
IP_HDR = 10
# per-element blocks of ip, each n_el long: block b of element e is ip[IP_HDR + b n_el + e]
B_TYPE, B_DOF, B_SLOT, B_DOF2, B_MODE, B_PAR, B_COUNT, B_UNITS = range(8)
IP_EL_BLOCKS = 8
FP_OMEGA = 0
FP_MINV = 1              # start of M^-1 (n*n, row-major), after omega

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
    """Start of the element parameters (``n_epar`` in all, element ``e``'s from its ``epar``)
    in ``fp``."""
    return FP_MINV + 3 * n * n


@register_jitable
def fp_forces(n, n_epar):
    """Start of ``f_cos`` (n_F; ``f_sin`` follows) in ``fp``: the end of the structure's block."""
    return fp_elements(n) + n_epar


@register_jitable
def fp_shaker(n, n_epar):
    """Start of the ``SH_*`` block in the shaker's ``fp`` (the structure's carries no forces)."""
    return fp_forces(n, n_epar)


@register_jitable
def ip_element(ip, n_el, e):
    """``(etype, edof, eslot, edof2, emode, epar, ecount, eunits)`` of element ``e``."""
    b = IP_HDR + e
    return (ip[b + B_TYPE * n_el], ip[b + B_DOF * n_el], ip[b + B_SLOT * n_el],
            ip[b + B_DOF2 * n_el], ip[b + B_MODE * n_el], ip[b + B_PAR * n_el],
            ip[b + B_COUNT * n_el], ip[b + B_UNITS * n_el])


@register_jitable
def ip_harmonics(n_el):
    """Start of the forced harmonics ``h`` (n_F) in ``ip``."""
    return IP_HDR + IP_EL_BLOCKS * n_el


@register_jitable
def ip_end(n_el, n_forces):
    """Length of the structure's ``ip``: where a caller's own layout may follow."""
    return IP_HDR + IP_EL_BLOCKS * n_el + n_forces
