"""The node's heap stays steady: chunk-sized blocks get their own mappings, returned to the
system when freed, however large a block was freed before (glibc's dynamic threshold would
have moved them into the heap, which then fragments over a long run)."""

import subprocess
import sys

import pytest

PROBE = r"""
import ctypes, sys
import numpy as np
from gear_vib_node.heap import keep_heap_steady

class Info(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in
                "arena ordblks smblks hblks hblkhd usmblks fsmblks uordblks fordblks "
                "keepcost".split()]

libc = ctypes.CDLL("libc.so.6")
libc.mallinfo2.restype = Info
fixed = keep_heap_steady() if sys.argv[1] == "fix" else False
big = np.ones(1_000_000)  # 8 MB, mapped; freeing it raises a dynamic threshold to 8 MB
del big
before = libc.mallinfo2().hblkhd
chunk = np.ones(40_000)  # 320 kB: one chunk's table of a few channels
print(fixed, libc.mallinfo2().hblkhd - before)
"""


def _mapped_bytes(arm: str) -> tuple[str, int]:
    out = subprocess.run([sys.executable, "-c", PROBE, arm], capture_output=True, text=True,
                         check=True).stdout.split()
    return out[0], int(out[1])


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc malloc only")
def test_chunk_sized_blocks_are_mapped_after_a_larger_block_was_freed():
    fixed, mapped = _mapped_bytes("fix")
    assert fixed == "True" and mapped >= 320_000
    fixed, mapped = _mapped_bytes("none")  # the default: the block lands in the heap
    assert fixed == "False" and mapped < 320_000
