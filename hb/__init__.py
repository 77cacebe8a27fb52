"""Multi-harmonic balance for phase-resonant orbits (paper Section 2)."""
