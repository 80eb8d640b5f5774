"""MCAP recordings: writing (rosbag2 conventions), loading into numpy, recovery, replay.

``load(path)`` and ``iter_chunks(path)`` are the entry points for analysis code:

    from gear_vib_node.recording import load
    rec = load("recordings/healthy.mcap")
    rec.topics["/acceleration"]["acc_y2"], rec.topics["/acceleration"]["t"], rec.params
"""

from gear_vib_node.recording.reader import Recording, RecordingError, iter_chunks, load

__all__ = ["Recording", "RecordingError", "iter_chunks", "load"]
