"""Index layout of the parameter arrays ``fp`` / ``ip`` shared by ``shooting.plant.model`` (which
writes them) and the kernels of ``shooting.plant._structure`` and ``shooting.plant._elements`` (which read
them); no numba here.

``ip = [n_dof, n_el, n_j, drive_dof, n_F, N, n_p, state_modes, n_m, n_epar, etype (n_el),
edof (n_el), eslot (n_el), edof2 (n_el), emode (n_el), epar (n_el), ecount (n_el),
eunits (n_el), h (n_F)]``; ``fp = [omega, M^-1 (n*n), C (n*n), K (n*n), parameters (n_epar),
f_cos (n_F), f_sin (n_F)]``.

Per element: ``etype`` its code (``CODES``), ``edof`` / ``edof2`` its DOFs (``edof2 = -1``:
grounded), ``eslot`` its first slider state (``-1``: none), ``emode`` its first switching unit
(``-1``: none), ``epar`` the offset of its parameter vector (``systems.elements``, the element's
``parameters``) in the parameters block, ``ecount`` its count (sliders of a slider bank,
coefficients of a polynomial, else its number of parameters), ``eunits`` its switching units
(the contact 1, a slider bank one per slider, smooth elements 0). ``n_j`` sliders and ``n_m``
units in all; the modes array is ``[mode of each unit (n_m), event count of each unit (n_m)]``.

``n_p = 0`` disables the variational equations; ``state_modes = 1`` re-derives the modes from
the state at every evaluation instead of locating events. ``N`` records the harmonics of the
caller's Fourier quadrature (-1: none); the kernels do not read it (the quadrature is the
integrator's, ``shooting.engine._rk.integrate_fourier``).
"""
CUBIC, CONTACT, JENKINS, QUADRATIC_DAMPER, POLYNOMIAL, TANH_COULOMB, IWAN = range(7)
# the element kinds of systems.elements that the kernels implement, by registry key
CODES = {"cubic": CUBIC, "contact": CONTACT, "jenkins": JENKINS,
         "quadratic_damper": QUADRATIC_DAMPER, "polynomial": POLYNOMIAL,
         "tanh_coulomb": TANH_COULOMB, "iwan": IWAN}
# Jenkins sliders in parallel on one displacement, parameters [k_1..k_N, F_1..F_N]: the Jenkins
# element is the bank of one slider
SLIDER_BANKS = (JENKINS, IWAN)

(IP_NDOF, IP_NEL, IP_NJEN, IP_DRIVE, IP_NFORCE, IP_NHARM, IP_NPAR, IP_STATE_MODES, IP_NMODE,
 IP_NEPAR) = range(10)
IP_HDR = 10
# per-element blocks of ip, each n_el long: block b of element e is ip[IP_HDR + b n_el + e];
# the forced harmonics start at IP_HDR + IP_EL_BLOCKS * n_el
B_TYPE, B_DOF, B_SLOT, B_DOF2, B_MODE, B_PAR, B_COUNT, B_UNITS = range(8)
IP_EL_BLOCKS = 8
FP_OMEGA = 0
FP_HDR = 1
