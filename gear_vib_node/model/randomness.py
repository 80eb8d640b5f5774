"""Every random draw of the project comes from here: counter-based generators (Philox)
keyed by a seed, the source and an index (a tooth, a block of samples), never a stream
advanced as a run goes on, so that a run is the same however it is cut into chunks and
two sources with the same seed never draw the same numbers."""

from __future__ import annotations

import numpy as np

from gear_vib_node.jit import kernel

# each source's tag, the top byte of the key's second word
PITS = 1  # model/faults.py: the pits of one tooth
RANDOM_LOAD = 2  # profiles.py: one block of the random load
SENSOR_NOISE = 3  # measurement/sensor.py: one block of one sensor's noise
CAGE_SLIP = 4  # model/bearing.py: one shaft revolution of one bearing's cage slip
INDEX_BITS = 56


def generator(seed: int, source: int, index: int) -> np.random.Generator:
    """The generator of ``source``'s draw number ``index`` (below 2**56) for ``seed``."""
    if not 0 <= index < 1 << INDEX_BITS:
        raise ValueError(f"random index {index} out of range [0, 2**{INDEX_BITS})")
    return np.random.Generator(np.random.Philox(key=[seed, (source << INDEX_BITS) | index]))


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
