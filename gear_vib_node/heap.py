"""A heap that does not creep over a long run.

The node allocates each chunk's table and messages (tens to hundreds of kB each), hands
them to the publisher and the recorder threads, and frees them a moment later. glibc's
malloc raises its mmap threshold to the size of the largest block freed so far, so after
the first chunk these blocks come from the heap instead of fresh mappings; interleaved with
small long-lived allocations they fragment it, and the heap grows by about 50 kB per
minute of a node at factor 1 (2.6 MB in a 32-minute soak) while the memory in use stays
flat. A fixed threshold sends every block above it to its own mapping, returned to the
system when freed, and the resident size stays flat (bench/soak_node.py measures it).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

MMAP_THRESHOLD_BYTES = 128 * 1024  # glibc's own starting value, held fixed
_M_MMAP_THRESHOLD = -3  # mallopt parameter number (malloc.h)


def keep_heap_steady(threshold_bytes: int = MMAP_THRESHOLD_BYTES) -> bool:
    """Fix glibc malloc's mmap threshold at ``threshold_bytes`` (bytes), which also stops
    its dynamic adjustment. Returns whether it was set: False off Linux or off glibc
    (musl, macOS), where there is nothing to fix this way."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    return mallopt(_M_MMAP_THRESHOLD, int(threshold_bytes)) == 1
