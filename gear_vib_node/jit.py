"""The one compilation policy for every numerical kernel.

error_model="numpy" lets a division by zero give inf/nan as in numpy instead of a Python
exception: that removes a zero test from every division in the hot loop, and the solver
checks for non-finite states itself. fastmath is limited to flags that keep NaN and inf
semantics (the solver's finiteness checks must survive) and that give the same bits
wherever and however a kernel was compiled: no "reassoc" (vectorised reductions would
sum in an alignment-dependent order) and no "contract" (a freshly JIT-compiled kernel
fused multiply-adds differently from the same kernel loaded from numba's cache, so a
sweep's first worker and the others differed in the 10th digit). nogil lets the
node publish one chunk while the next one is being computed.

Kernels run without numba's reference counting (``_nrt=False``) unless they allocate
arrays (``allocates=True``): they only read and write arrays their caller owns, and
numba's counting is imperfect around branches, where it keeps an atomic increment and
decrement of each array per call; in the right-hand side that cost as much as the
physics.
"""

from __future__ import annotations

import numba as nb

FASTMATH = {"arcp", "nsz"}


def kernel(fn=None, *, inline: bool = False, allocates: bool = False):
    """Decorator: compile ``fn`` with the project's policy (cached on disk).

    ``allocates``: the kernel creates arrays (np.empty ...), so it needs reference
    counting; the others run without it."""

    def wrap(f):
        return nb.njit(cache=True, nogil=True, error_model="numpy", fastmath=FASTMATH,
                       inline="always" if inline else "never", _nrt=allocates)(f)

    return wrap(fn) if fn is not None else wrap
