"""Electrodynamic shaker and stinger parameters (paper Section 6, "experimental conditions").

Model (``../shared/reference/shaker.md``; armature on a suspension, body grounded, voltage-mode
amplifier)::

    f_st = k_s2 (x_a - x) + c_s2 (x_a' - x')            stinger force into the structure
    m_a x_a'' + c_s1 x_a' + k_s1 x_a = G i - f_st       armature
    L i' + R i + G x_a' = G_A v(t)                       coil (G = Bl, N/A = V s/m)

The paper used an MB Dynamics Modal 50A shaker with a Labworks PA-138 amplifier (its ref. [30]);
those exact values are **not available** to us. The presets below are published, citable sets
(SDynPy ``sdynpy_shaker.py``; NLtest ``BT01_virtualRubBeR``). The default is the 50 lbf-class
Sandia example set, the closest public match to a Modal 50A. Every value can be overridden.
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace

from .errors import InputError, check_nonnegative, check_positive
from .limits import check_magnitude

_POSITIVE = ("m_a", "R", "G", "k_s2", "G_A")
_NONNEGATIVE = ("k_s1", "c_s1", "L", "c_s2")


@dataclass(frozen=True, kw_only=True)
class ShakerParams:
    """Shaker + stinger + amplifier.

    m_a : kg, armature mass (> 0).  k_s1 : N/m, c_s1 : N s/m, suspension (>= 0).
    R : ohm (> 0), L : H (>= 0), coil.  G : N/A, force constant Bl (> 0).
    k_s2 : N/m (> 0), c_s2 : N s/m (>= 0), stinger.  G_A : V/V, amplifier voltage gain (> 0).
    """

    name: str = "custom"
    m_a: float
    k_s1: float
    c_s1: float
    R: float
    L: float
    G: float
    k_s2: float
    c_s2: float
    G_A: float = 1.0

    def __post_init__(self):
        # Errors name the parameter as the command line spells it (``--set shaker.G=...``).
        for f in _POSITIVE:
            name = f"shaker.{f}"
            object.__setattr__(self, f, check_magnitude(name, check_positive(name, getattr(self, f)), zero=False))
        for f in _NONNEGATIVE:
            name = f"shaker.{f}"
            object.__setattr__(self, f, check_magnitude(name, check_nonnegative(name, getattr(self, f))))

    def with_overrides(self, **values: float) -> "ShakerParams":
        """A copy with some values replaced; unknown names raise ``InputError``."""
        known = {f.name for f in fields(self)} - {"name"}
        for key in values:
            if key not in known:
                raise InputError(f"unknown shaker parameter {key!r}; known: {', '.join(sorted(known))}")
        return replace(self, **values)


SHAKER_PRESETS: dict[str, ShakerParams] = {
    # SDynPy Shaker4DoF.modal_shop_100lbf (Modal Shop 2100E11, 100 lbf)
    "modal_shop_100lbf": ShakerParams(name="modal_shop_100lbf", m_a=0.44, k_s1=1.1e5, c_s1=9.6,
                                      R=4.0, L=6e-4, G=36.0, k_s2=9.63e6, c_s2=0.42),
    # Unnamed Sandia example set in the same SDynPy file (50 lbf class, closest to a Modal 50A)
    "sandia_50lbf": ShakerParams(name="sandia_50lbf", m_a=0.227, k_s1=2312.0, c_s1=20.0,
                                 R=1.3, L=1e-4, G=30.0, k_s2=4e6, c_s2=10.0),
    # B&K 4809 from the NLtest virtual test: L neglected, stinger rigid in the source; a stiff
    # stinger stands in for the rigid one here.
    "bk4809": ShakerParams(name="bk4809", m_a=0.057, k_s1=9932.0, c_s1=21.51,
                           R=2.0, L=0.0, G=6.78, k_s2=1e8, c_s2=0.0),
}

DEFAULT_SHAKER = "sandia_50lbf"


def make_shaker(name: str = DEFAULT_SHAKER, **overrides: float) -> ShakerParams:
    """A named preset with optional overrides (``InputError`` for an unknown name)."""
    if name not in SHAKER_PRESETS:
        raise InputError(f"unknown shaker {name!r}; known: {', '.join(SHAKER_PRESETS)}")
    return SHAKER_PRESETS[name].with_overrides(**overrides)
