"""Keeping a long-running process's resident memory flat: glibc's heaps, trimmed.

The stream allocates and frees blocks of 0.1-1 MB every chunk (states and channels in
the compute thread, messages in the publishing thread, MCAP chunks and their compressed
bytes in the recorder's), and glibc serves each thread from its own heap. Those heaps
keep what is freed inside them, fragmented, and return to the system only what lies at
their top. ``malloc_trim(0)`` hands back every free page inside them as well: called
every TRIM_PERIOD_S by the node, it took the node's resident memory from about 330 MB to
260 MB, and the growth of an hour's recording soak from 2.66 MB to the figure in the
README (bench/soak_node.py). A trim takes 0.2-0.4 ms.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from functools import cache

TRIM_PERIOD_S = 10.0  # s between trims: a few chunks' churn at most builds up in between


@cache
def _libc() -> ctypes.CDLL | None:
    """The C library, if it is glibc (the one with malloc_trim); None elsewhere."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.malloc_trim.argtypes = [ctypes.c_size_t]
        return libc
    except (OSError, AttributeError):
        return None


def trim_heaps() -> bool:
    """Return the free pages of every heap to the system; True if any was returned,
    False also where the C library is not glibc (nothing to do there)."""
    libc = _libc()
    return bool(libc.malloc_trim(0)) if libc is not None else False
