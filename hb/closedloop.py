"""hb's EC orbit as one flow of structure, stinger, armature and coil: the model whose Floquet
multipliers are the EC record's stability (issue 13, item 4; the shaker model of
``../shared/reference/shaker.md``, the equations of :mod:`hb.ec`).

Stability is a property of the closed loop, not of the structure alone: the voltage-driven coil
damps the drive point through the stinger (its back-EMF, ``G^2 / R`` ~ 700 N s/m for the
``sandia_50lbf`` preset), and the shaker's own states are perturbed too. The coordinates are the
structure's ``x`` (n), the stinger deflection ``u = x_a - x_d`` and the coil charge ``q``
(``i = q'``); ``u`` rather than the armature position ``x_a`` because ``u`` is ~1e-8 of ``x_a``
(hb's EC residual carries it for the same reason), so each coordinate has a scale of its own for
the monodromy's differences. From the kinetic energy ``x'^T M x' / 2 + m_a (x_d' + u')^2 / 2``,
the potential ``x^T K x / 2 + k_s1 (x_d + u)^2 / 2 + k_s2 u^2 / 2``, the dissipation
``x'^T C x' / 2 + c_s1 (x_d' + u')^2 / 2 + c_s2 u'^2 / 2`` and the coil's ``G i`` on ``x_a``::

    M_cl = [[M + m_a e e^T, m_a e, 0], [m_a e^T, m_a, 0], [0, 0, L]]
    K_cl = [[K + k_s1 e e^T, k_s1 e, 0], [k_s1 e^T, k_s1 + k_s2, 0], [0, 0, 0]]
    C_cl = [[C + c_s1 e e^T, c_s1 e, -G e], [c_s1 e^T, c_s1 + c_s2, -G], [G e^T, G, R]]

(``e`` the drive DOF's unit vector), driven by ``G_A v(t)`` on ``q``. Its ``u`` row is the
armature's equation, the drive DOF's row minus it is the structure's, the ``q`` row the coil's.
``C_cl`` is not symmetric (the coil's gyroscopic ``+-G``), so the loop is no
:class:`systems.System`; like :class:`hb.epmc.Autonomous` it is a :class:`hb.timeflow.Flow`.

The charge is neutral: nothing depends on ``q`` itself (no stiffness), so its column of the
monodromy matrix is its unit column, an exact multiplier 1 that shooting's state (``x, v, u, u',
i``) does not have: :func:`hb.monodromy.monodromy_ec` leaves ``q`` out of the coordinates. A coil
without inductance (``L = 0``, the ``bk4809`` preset) has no charge coordinate: ``i = (G_A v -
G x_a') / R`` adds ``G^2 / R`` to the armature's damping ``c_s1``, and the voltage drives ``x_a``
with ``G G_A v / R``, the generalized force ``e + e_u`` in these coordinates.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems.oscillators import System
from systems.shaker import ShakerParams

from .timeflow import Flow


@dataclass(frozen=True)
class ClosedLoop(Flow):
    """The closed loop of the module docstring: ``M, C, K`` (n + 2 or, with ``L = 0``, n + 1),
    the structure's ``elements``, ``drive`` the voltage's generalized force per volt (n_dof,),
    ``charge`` the index of ``q`` (None when ``L = 0``), ``shaker`` what it was made of."""

    drive: np.ndarray
    charge: int | None
    shaker: ShakerParams

    @classmethod
    def of(cls, structure: System, shaker: ShakerParams) -> "ClosedLoop":
        n, d, s = structure.n_dof, structure.drive_dof, shaker
        coil = s.L > 0.0
        m = n + 2 if coil else n + 1
        a = n                                   # the stinger deflection u
        M, C, K = (np.zeros((m, m)) for _ in range(3))
        M[:n, :n], C[:n, :n], K[:n, :n] = structure.M, structure.C, structure.K
        c1 = s.c_s1 if coil else s.c_s1 + s.G ** 2 / s.R
        for A, on_a, extra in ((M, s.m_a, 0.0), (C, c1, s.c_s2), (K, s.k_s1, s.k_s2)):
            # x_a = x_d + u carries on_a; u alone carries the stinger's extra
            A[d, d] += on_a
            A[d, a] = A[a, d] = on_a
            A[a, a] = on_a + extra
        drive = np.zeros(m)
        if coil:
            q = n + 1
            M[q, q], C[q, q] = s.L, s.R
            C[d, q] = C[a, q] = -s.G
            C[q, d] = C[q, a] = s.G
            drive[q] = s.G_A
        else:
            q = None
            drive[d] = drive[a] = s.G * s.G_A / s.R
        return cls(structure.name, M, C, K, structure.elements, d, drive, q, shaker)
