"""The generic numba ODE engine: explicit embedded Runge-Kutta with event location and Fourier
quadrature on the dense output (``_rk``), its validated front end (``integrator``), the Butcher
tableaux (``tableaux``). Knows no plant: the model comes in as three kernels and two arrays."""
