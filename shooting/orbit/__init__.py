"""The shooting solver of periodic orbits: period map (``period``), Newton on the phase-resonance
equations (``solve``), EC (``ec``) and EPMC (``epmc``) variants, amplitude and arc-length
continuation (``marching``), Floquet multipliers, the periodicity check and the public API
(``api``). Imports ``shooting.engine`` and ``shooting.plant``; never ``shooting.pll``."""
