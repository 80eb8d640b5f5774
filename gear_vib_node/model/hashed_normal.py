"""The counter-based normal draw of compiled kernels (the right-hand side cannot call
Philox): splitmix64 hashes of (seed, source, index), the keys model/randomness.py gives
every source, through Box-Muller. Its own module, so that what imports the sources' tags
does not import numba."""

from __future__ import annotations

import numpy as np

from gear_vib_node.jit import kernel
from gear_vib_node.model.randomness import INDEX_BITS


@kernel(inline=True)
def _mix(z):
    """splitmix64's finaliser (Steele, Lea & Flood 2014): a bijection of the 64-bit words
    whose outputs pass BigCrush for consecutive inputs."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@kernel(inline=True)
def normal_at(seed, source, index):
    """A standard normal draw keyed by (seed, source, index), in a compiled kernel: the
    counter-based draw for kernels that cannot call Philox (the right-hand side), two
    hashed words through Box-Muller. ``seed`` and ``index`` are non-negative integers
    below 2**56 (given as floats or ints)."""
    key = (np.uint64(int(seed)) * np.uint64(0x9E3779B97F4A7C15)
           ^ (np.uint64(source) << np.uint64(INDEX_BITS)) ^ np.uint64(int(index)))
    a = _mix(key)
    b = _mix(a ^ np.uint64(0xD1B54A32D192ED03))
    u1 = ((a >> np.uint64(11)) + np.uint64(1)) * (1.0 / 9007199254740993.0)  # (0, 1]
    u2 = (b >> np.uint64(11)) * (1.0 / 9007199254740992.0)
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)
