"""Natural logarithms four at a time, from glibc's vector maths library (libmvec).

Friction takes a logarithm at each of its 4 to 8 quadrature points in every evaluation
of the right-hand side. glibc's AVX2 variant ``_ZGVdN4v_log`` takes four in one call:
2.8 ns a logarithm in a long loop on this project's machine, against 4.6 ns for
``np.log``, within 1.4 ulp of the exact value (the scalar one within 0.5; the tests hold
both to 2). Where the processor has no AVX2 or the library is absent, the kernels take
``np.log`` point by point instead: the same function to rounding.

The library is loaded when this module is imported, before any kernel that calls it is
compiled or loaded from numba's cache, so that the compiled code finds the symbol.
"""

from __future__ import annotations

import llvmlite.binding as llvm
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from gear_vib_node.jit import kernel

LIBMVEC = "libmvec.so.1"
AVX2_LOG = "_ZGVdN4v_log"  # the vector ABI's name: AVX2 ('d'), unmasked, 4 lanes


def _vector_log_available() -> bool:
    """True when libmvec loads and the processor has AVX2, whose ABI passes the four
    doubles in one ymm register (without AVX2 the compiler would pass them otherwise)."""
    if "avx2" not in llvm.get_host_cpu_features().flatten():
        return False
    try:
        llvm.load_library_permanently(LIBMVEC)
    except RuntimeError:
        return False
    return llvm.address_of_symbol(AVX2_LOG) is not None


VECTOR_LOG = _vector_log_available()


@intrinsic
def log4(typingctx, a, b, c, d):
    """(ln a, ln b, ln c, ln d) in one call of libmvec's AVX2 logarithm."""
    f8 = types.float64
    sig = types.UniTuple(f8, 4)(f8, f8, f8, f8)

    def codegen(context, builder, signature, args):
        vec = ir.VectorType(ir.DoubleType(), 4)
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vec, [vec]),
                                            AVX2_LOG)
        lanes = [ir.Constant(ir.IntType(32), i) for i in range(4)]
        v = ir.Constant(vec, ir.Undefined)
        for lane, x in zip(lanes, args, strict=True):
            v = builder.insert_element(v, x, lane)
        r = builder.call(fn, [v])
        return context.make_tuple(builder, signature.return_type,
                                  [builder.extract_element(r, lane) for lane in lanes])

    return sig, codegen


@kernel(inline=True)
def _logs_by_four(row, k):
    """row[:k] = ln row[:k], four at a time; the lanes past k are set to 1 first (their
    logarithm, 0, is not read): a stale or zero lane would send libmvec down its slow
    path for special values. ``row`` must hold k rounded up to a multiple of 4, as
    friction's rows do: they hold MAX_POINTS_PER_LINE (4) points per line."""
    for i in range(k, min(row.size, (k + 3) & ~3)):
        row[i] = 1.0
    for i in range(0, k, 4):
        row[i], row[i + 1], row[i + 2], row[i + 3] = log4(row[i], row[i + 1], row[i + 2],
                                                         row[i + 3])


@kernel(inline=True)
def _logs_one_by_one(row, k):
    """row[:k] = ln row[:k], one np.log at a time."""
    for i in range(k):
        row[i] = np.log(row[i])


# the kernels call log_in_place(row, k); which one is fixed when they are compiled
log_in_place = _logs_by_four if VECTOR_LOG else _logs_one_by_one
