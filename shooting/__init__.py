"""Time-domain shooting for phase-resonant orbits (numba Runge-Kutta) and simulated PLL tests."""
