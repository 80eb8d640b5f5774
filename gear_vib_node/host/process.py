"""Keeping a long-running process's resident memory flat: glibc's heaps, held and trimmed.

The stream allocates and frees blocks of 0.1-1 MB every chunk (states and channels in
the compute thread, messages in the publishing thread, MCAP chunks and their compressed
bytes in the recorder's), and glibc serves each thread from its own heap. Two things
made the node's resident memory creep (39 kB/min over an hour's recording soak):

- glibc raises its mmap threshold to the size of each large block freed (up to 32 MB),
  and from then on serves blocks that size from the heaps, where they interleave with
  long-lived small objects: the heaps' tops crept up with the fragmentation. Holding the
  threshold (``hold_mmap_threshold``, at factors above 0) keeps every block from 128 kB on
  mapped and unmapped whole;
- the heaps keep what is freed inside them and return only what lies at their top:
  ``malloc_trim(0)`` (``trim_heaps``, every TRIM_PERIOD_S in the node) hands back every
  free page inside them as well. Without the trim, the held threshold left about 200 MB
  more resident (528 MB against 330 MB); with it the node sits near 258 MB.

Figures: docs/PERFORMANCE.md (``bench/soak_node.py``). A trim takes 0.2-0.4 ms.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from functools import cache

TRIM_PERIOD_S = 10.0  # s between trims: a few chunks' churn at most builds up in between
M_MMAP_THRESHOLD = -3  # glibc's mallopt parameter number
STREAM_MMAP_THRESHOLD = 128 * 1024  # bytes: glibc's own initial value, held


@cache
def _libc() -> ctypes.CDLL | None:
    """The C library, if it is glibc (the one with malloc_trim); None elsewhere."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.malloc_trim.argtypes = [ctypes.c_size_t]
        libc.mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
        return libc
    except (OSError, AttributeError):
        return None


def trim_heaps() -> bool:
    """Return the free pages of every heap to the system; True if any was returned,
    False also where the C library is not glibc (nothing to do there)."""
    libc = _libc()
    return bool(libc.malloc_trim(0)) if libc is not None else False


def hold_mmap_threshold(size: int = STREAM_MMAP_THRESHOLD) -> bool:
    """Serve every block from ``size`` bytes on by its own mapping, at a threshold glibc
    no longer raises; True if set. Called once the node has started, so that compiling
    and loading are served as glibc would, and only for a paced stream: each mapping is
    faulted in afresh, which cost the node at factor 0 about a fifth of its rate (14.4x
    and 16.7x without against 13.0x and 10.6x with, alternating), while at factor 1 it
    costs nothing that shows (15-17 % of one core either way)."""
    libc = _libc()
    return bool(libc.mallopt(M_MMAP_THRESHOLD, size)) if libc is not None else False
