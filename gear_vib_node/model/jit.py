"""The one compilation policy for every numerical kernel.

error_model="numpy" lets a division by zero give inf/nan as in numpy instead of a Python
exception: that removes a zero test from every division in the hot loop, and the solver
checks for non-finite states itself. fastmath is limited to flags that keep NaN and inf
semantics (the solver's finiteness checks must survive) and keep every result
independent of where arrays sit in memory: no "reassoc", with which LLVM's vectorised
reductions peel by alignment and sum in a different order from one process to the next
(a sweep's Dask workers then differed from a sequential run in the 10th digit). nogil lets the
node publish one chunk while the next one is being computed.
"""

from __future__ import annotations

import numba as nb

FASTMATH = {"contract", "arcp", "nsz"}


def kernel(fn=None, *, inline: bool = False):
    """Decorator: compile ``fn`` with the project's policy (cached on disk)."""

    def wrap(f):
        return nb.njit(cache=True, nogil=True, error_model="numpy", fastmath=FASTMATH,
                       inline="always" if inline else "never")(f)

    return wrap(fn) if fn is not None else wrap
