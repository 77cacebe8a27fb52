"""Index layout of the parameter arrays ``fp`` / ``ip`` shared by ``shooting.model`` (which
writes them) and the kernels of ``shooting._structure`` (which read them); no numba here.

``ip = [n_dof, n_el, n_j, drive_dof, n_F, N, n_p, 0, etype (n_el), edof (n_el),
eslot (n_el), h (n_F)]``; ``fp = [omega, M^-1 (n*n), C (n*n), K (n*n), epar (n_el*2),
f_cos (n_F), f_sin (n_F)]``. ``N = -1`` disables the Fourier quadratures, ``n_p = 0`` the
variational equations.
"""
CUBIC, CONTACT, JENKINS = 0, 1, 2

IP_NDOF, IP_NEL, IP_NJEN, IP_DRIVE, IP_NFORCE, IP_NHARM, IP_NPAR = 0, 1, 2, 3, 4, 5, 6
IP_HDR = 8
FP_OMEGA = 0
FP_HDR = 1
