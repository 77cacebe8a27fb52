"""``function_at(fn_type)(c_addr, jit_addr)``: a numba function value of type ``fn_type`` from
the addresses of a kernel compiled with that signature (its C wrapper and its native entry, as
``numba.experimental.function_type`` looks them up).

The integrator takes its right-hand side, switching functions and event handler as function
values, so one compiled integrator serves every model. A function value passed from Python is
unboxed by a Python call on every kernel call (~10 us, a signature unpickled each time), more
than a short period of integration costs; two integers per function are unboxed for free.
"""
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


def function_at(fn_type: types.FunctionType):
    """An intrinsic ``(c_addr: int64, jit_addr: int64) -> fn_type`` (module docstring). The
    caller guarantees that the addresses belong to a kernel compiled with ``fn_type``'s
    signature and that it stays alive."""

    @intrinsic
    def at(typingctx, c_addr, jit_addr):
        if not (isinstance(c_addr, types.Integer) and isinstance(jit_addr, types.Integer)):
            return None

        def codegen(context, builder, sig, args):
            fn = cgutils.create_struct_proxy(fn_type)(context, builder)
            voidptr = context.get_value_type(types.voidptr)
            fn.c_addr = builder.inttoptr(args[0], voidptr)
            fn.py_addr = context.get_constant_null(types.voidptr)
            fn.jit_addr = builder.inttoptr(args[1], voidptr)
            return fn._getvalue()

        return fn_type(c_addr, jit_addr), codegen

    return at
