"""The simulated phase-locked-loop experiment: the closed loop (``loop``, with the shaker
``ec_loop``), gain design and scheduling (``design``, ``schedule``), the stepped test
(``experiment``), the closed loop's Floquet multipliers about a locked state (``stability``)
and their numba kernels. Imports ``shooting.engine`` and ``shooting.plant``; never
``shooting.orbit`` (the experiment is checked against the orbit solver, not built on it)."""
