"""Index layout of the parameter arrays ``fp`` / ``ip`` shared by ``shooting.plant.model`` (which
writes them) and the kernels of ``shooting.plant._structure`` (which read them); no numba here.

``ip = [n_dof, n_el, n_j, drive_dof, n_F, N, n_p, state_modes, etype (n_el), edof (n_el),
eslot (n_el), edof2 (n_el), h (n_F)]`` (``edof2``: the element's second DOF, -1 when
grounded); ``fp = [omega, M^-1 (n*n), C (n*n), K (n*n), epar (n_el*2), f_cos (n_F),
f_sin (n_F)]``. ``n_p = 0`` disables the variational equations;
``state_modes = 1`` re-derives the modes from the state at every evaluation instead of locating
events. ``N`` records the harmonics of the caller's Fourier quadrature (-1: none); the kernels
do not read it (the quadrature is the integrator's, ``shooting.engine._rk.integrate_fourier``).
"""
CUBIC, CONTACT, JENKINS = 0, 1, 2

IP_NDOF, IP_NEL, IP_NJEN, IP_DRIVE, IP_NFORCE, IP_NHARM, IP_NPAR, IP_STATE_MODES = range(8)
IP_HDR = 8
# per-element blocks of ip (etype, edof, eslot, edof2): the forced harmonics start at
# IP_HDR + IP_EL_BLOCKS * n_el
IP_EL_BLOCKS = 4
FP_OMEGA = 0
FP_HDR = 1
