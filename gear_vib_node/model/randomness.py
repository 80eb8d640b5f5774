"""Every random draw of the project comes from here: counter-based generators (Philox)
keyed by a seed, the source and an index (a tooth, a block of samples), never a stream
advanced as a run goes on, so that a run is the same however it is cut into chunks and
two sources with the same seed never draw the same numbers. A compiled kernel, which
cannot call Philox, hashes the same keys (model/hashed_normal.py)."""

from __future__ import annotations

import numpy as np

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

