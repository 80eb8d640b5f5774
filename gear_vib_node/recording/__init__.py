"""MCAP recordings: writing (rosbag2 conventions), loading into numpy, recovery, replay.

``load(path)`` and ``iter_chunks(path)`` are the entry points for analysis code:

    from gear_vib_node.recording import load
    rec = load("recordings/healthy.mcap")
    rec.topics["/acceleration"]["acc_y2"], rec.topics["/acceleration"]["t"], rec.params

They load on first use, so that the modules of this package that need no mcap (sessions,
the condition table) import without it.
"""

from __future__ import annotations

from typing import Any

__all__ = ["Recording", "RecordingError", "iter_chunks", "load"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from gear_vib_node.recording import reader

        return getattr(reader, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
