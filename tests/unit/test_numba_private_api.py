"""numba internals the engine relies on (``pyproject.toml`` bounds numba below the next minor
release for them). Each test names the internal it checks and fails, never skips, when a numba
release moves or changes it: then re-check ``shooting.engine._intrinsics``,
``_rk.function_addresses``, ``integrator._entry_point`` and the ``_nrt=False`` kernels before
raising the bound."""
import math

import numpy as np
from numba import njit

from shooting.engine import _rk
from shooting.engine._intrinsics import function_at
from shooting.engine.integrator import IntegratorOptions, _entry_point, integrate


@njit(_rk.RHS_SIG, _nrt=False)
def _decay(t, u, fp, ip, modes, out):
    """``u' = -fp[0] u`` (compiled without reference counting, as the kernels are)."""
    for i in range(u.shape[0]):
        out[i] = -fp[0] * u[i]


@njit(_rk.RHS_SIG)
def _no_events(t, u, fp, ip, modes, g):
    pass


@njit(_rk.APPLY_SIG)
def _no_apply(t, u, fp, ip, modes, k):
    pass


def _args():
    return (0.0, np.array([2.0]), np.array([3.0]), np.zeros(0, dtype=np.int64),
            np.zeros(0, dtype=np.int64), np.zeros(1))


def test_function_type_address_lookups_exist_and_return_addresses():
    """``numba.experimental.function_type._get_wrapper_address`` / ``_get_jit_address``."""
    from numba.experimental.function_type import _get_jit_address, _get_wrapper_address

    for get in (_get_wrapper_address, _get_jit_address):
        addr = get(_decay, _rk.RHS_SIG)
        assert isinstance(addr, int) and addr != 0, get.__name__


def test_function_value_from_addresses_calls_the_kernel():
    """``function_at``: a ``FunctionType`` struct built from (c_addr, py_addr, jit_addr)."""
    rhs_at = function_at(_rk.RHS_TYPE)
    c_addr, jit_addr = _rk.function_addresses(_decay, _no_events, _no_apply)[:2]

    @njit
    def call(c, j, t, u, fp, ip, modes, out):
        rhs_at(c, j)(t, u, fp, ip, modes, out)

    args = _args()
    call(c_addr, jit_addr, *args)
    assert args[-1][0] == -6.0


def test_compiled_entry_point_of_an_explicit_signature():
    """``dispatcher.overloads`` holds one compile result whose ``entry_point`` runs it."""
    (compiled,) = _decay.overloads.values()
    assert callable(compiled.entry_point)
    args = _args()
    _entry_point(_decay)(*args)
    assert args[-1][0] == -6.0


def test_the_integrator_through_function_pointers():
    """All of it at once: ``u' = -3 u`` from 2 over [0, 1] against ``2 exp(-3)``."""
    u, _, stats = integrate(_decay, _no_events, _no_apply, 0, 1, 0.0, 1.0, np.array([2.0]),
                            np.array([3.0]), np.zeros(0, dtype=np.int64),
                            np.zeros(0, dtype=np.int64), options=IntegratorOptions())
    assert stats.ok
    assert abs(u[0] - 2.0 * math.exp(-3.0)) < 1e-12
