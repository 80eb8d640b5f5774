"""Elementwise maths of float64 arrays through the C library: the same bits on every
x86-64 processor with AVX2, with or without AVX-512.

numpy sends sin, cos, tan, arccos, arctan2 and power of float64 arrays to Intel's SVML
where the processor has AVX-512 (its X86_V4 dispatch), and to the C library's scalar
functions elsewhere. The two differ in the last bit now and then. The tooth's profile is
built from these functions, so a cracked or worn pair's stiffness moved in the 16th digit
between an AVX-512 machine and an AVX2 one, and with it every sample of the run: a
dataset made on two machines was not the same dataset.

The loops (`model/libm_kernels.py`) take the C library's scalar functions point by point
on any processor (numba calls libm's ``sin`` and the others even when it compiles for
AVX-512, and links no vector maths library): on a processor without AVX-512 the very
values numpy gives (tests/test_libm.py). (Friction's vector logarithm,
`model/vector_math.py`, needs AVX2: without it the kernels take the scalar one, which
rounds differently.) The tabulating code of the model (the tooth, its faults, the fractal
table, the bearing's ball angles) calls these instead of numpy's ufuncs; the kernels call
``math`` themselves, which is the same library.
"""

from __future__ import annotations

from functools import cache

import numpy as np


@cache
def _kernels():
    """The compiled loops, imported at the first call (numba loads with them)."""
    from gear_vib_node.model import libm_kernels

    return libm_kernels


def _flat(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).ravel()


def _unary(fn, x):
    """``fn`` over ``x`` (array or scalar): an array of x's shape, or a numpy float64
    for a scalar, as numpy's ufuncs return."""
    a = np.asarray(x, dtype=np.float64)
    flat = _flat(a)
    out = np.empty_like(flat)
    fn(flat, out)
    return out.reshape(a.shape) if a.ndim else out[0]


def _binary(fn, x, y):
    """``fn`` over ``x`` and ``y`` broadcast together."""
    a, b = np.broadcast_arrays(np.asarray(x, dtype=np.float64),
                               np.asarray(y, dtype=np.float64))
    fa, fb = _flat(a), _flat(b)
    out = np.empty_like(fa)
    fn(fa, fb, out)
    return out.reshape(a.shape) if a.ndim else out[0]


def sin(x):
    """sin(x), x in rad."""
    return _unary(_kernels().sin, x)


def cos(x):
    """cos(x), x in rad."""
    return _unary(_kernels().cos, x)


def tan(x):
    """tan(x), x in rad."""
    return _unary(_kernels().tan, x)


def arccos(x):
    """arccos(x) (rad), x in [-1, 1]."""
    return _unary(_kernels().arccos, x)


def arctan2(y, x):
    """The angle (rad) of the point (x, y) from the +x axis, in (-pi, pi]."""
    return _binary(_kernels().arctan2, y, x)


def hypot(x, y):
    """sqrt(x^2 + y^2) without overflow, in the unit of x and y."""
    return _binary(_kernels().hypot, x, y)


def power(x, p):
    """x ** p for float64 x and p."""
    return _binary(_kernels().power, x, p)
