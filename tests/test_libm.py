"""model/libm.py: the C library's values, bit for bit, whatever the processor."""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from gear_vib_node.model import libm

RNG = np.random.default_rng(20261225)
# the ranges the tooth's geometry feeds them (angles of a few rad, ratios near 1,
# lengths of millimetres), and wider
X = np.concatenate([RNG.uniform(-4.0, 4.0, 4000), RNG.uniform(0.0, 0.05, 2000),
                    RNG.uniform(-1e3, 1e3, 1000)])
Y = RNG.uniform(-0.06, 0.06, X.size)

# the C library itself, called through ctypes: Python's math.hypot is Python's own
C = ctypes.CDLL(ctypes.util.find_library("m"))
for _name in ("sin", "cos", "tan", "acos", "atan2", "hypot", "pow"):
    getattr(C, _name).restype = ctypes.c_double
    getattr(C, _name).argtypes = [ctypes.c_double] * (2 if _name in ("atan2", "hypot", "pow")
                                                      else 1)

UNARY = [(libm.sin, C.sin, np.sin), (libm.cos, C.cos, np.cos), (libm.tan, C.tan, np.tan)]


def _cpu_dispatches_svml() -> bool:
    """numpy takes SVML's float64 loops where it dispatches AVX-512 (X86_V4 or
    AVX512_SKX, by numpy's version)."""
    from numpy._core._multiarray_umath import __cpu_features__ as features

    return bool(features.get("X86_V4") or features.get("AVX512_SKX"))


@pytest.mark.parametrize("ours, scalar, _", UNARY)
def test_unary_is_the_c_library_bit_for_bit(ours, scalar, _):
    want = np.array([scalar(v) for v in X])
    assert np.array_equal(ours(X), want)


def test_arccos_arctan2_hypot_power_are_the_c_library():
    c = np.clip(X / 4.0, -1.0, 1.0)
    assert np.array_equal(libm.arccos(c), [C.acos(v) for v in c])
    assert np.array_equal(libm.arctan2(Y, X), [C.atan2(a, b) for a, b in zip(Y, X, strict=True)])
    assert np.array_equal(libm.hypot(X, Y), [C.hypot(a, b) for a, b in zip(X, Y, strict=True)])
    pos = np.abs(X)
    assert np.array_equal(libm.power(pos, 1.5), [C.pow(v, 1.5) for v in pos])
    assert np.array_equal(libm.power(pos, 3.0), [C.pow(v, 3.0) for v in pos])
    # pow is one rounding, x*x*x two: the cube is not the product, which is why the
    # tooth's second moment of area takes power
    assert not np.array_equal(libm.power(pos, 3.0), pos * pos * pos)


@pytest.mark.skipif(_cpu_dispatches_svml(), reason="numpy takes SVML here (AVX-512)")
def test_same_as_numpy_where_numpy_takes_the_c_library():
    """On a processor without AVX-512 the functions give numpy's values: moving the
    model onto them changed no output there."""
    for ours, _, ref in UNARY:
        assert np.array_equal(ours(X), ref(X))
    assert np.array_equal(libm.arctan2(Y, X), np.arctan2(Y, X))
    assert np.array_equal(libm.hypot(X, Y), np.hypot(X, Y))
    assert np.array_equal(libm.power(np.abs(X), 3.0), np.abs(X) ** 3)


def test_shapes_scalars_and_broadcasting_as_numpy():
    grid = X[:12].reshape(3, 4)
    assert libm.sin(grid).shape == (3, 4)
    assert np.array_equal(libm.sin(grid).ravel(), libm.sin(grid.ravel()))
    s = libm.tan(0.3)
    assert isinstance(s, np.float64) and s == C.tan(0.3)
    assert libm.arctan2(grid, 1.0).shape == (3, 4)
    assert libm.power(np.array([2.0, 3.0]), 2.0).tolist() == [4.0, 9.0]
    assert libm.cos(np.empty(0)).shape == (0,)
    # a non-contiguous view is read as its values
    assert np.array_equal(libm.cos(grid[:, ::2]), np.array(
        [[C.cos(v) for v in row] for row in grid[:, ::2]]))


def test_kernels_call_the_scalar_c_library_when_compiled_for_avx512(tmp_path):
    """Compiled for an AVX-512 processor (code that is only read here, not run), the
    kernels still call libm's scalar functions and no vector maths library: the bits
    cannot depend on the processor."""
    code = textwrap.dedent("""
        import re
        import numba as nb
        from gear_vib_node.model import libm_kernels as k
        f1 = nb.float64[::1]
        calls = set()
        for fn, sig in [(k.sin, (f1, f1)), (k.cos, (f1, f1)), (k.tan, (f1, f1)),
                       (k.arccos, (f1, f1)), (k.arctan2, (f1, f1, f1)),
                       (k.hypot, (f1, f1, f1)), (k.power, (f1, f1, f1))]:
            fn.compile(sig)
            asm = fn.inspect_asm(sig)
            calls |= set(re.findall(r"movabsq\\s+\\$([A-Za-z_][\\w.]*)", asm))
            assert "svml" not in asm.lower(), fn
        print(" ".join(sorted(calls)))
    """)
    env = dict(os.environ, NUMBA_CPU_NAME="skylake-avx512", NUMBA_CACHE_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    calls = set(out.stdout.split())
    assert {"sin", "cos", "tan", "acos", "atan2", "hypot", "pow"} <= calls, calls
