"""The audio channel's contract: the sensor column recorded as foxglove_msgs/RawAudio
(pcm-s16, mono, at the sensor rate) on the topic audio, and the MCAP metadata record that
says how its counts scale back to m/s^2."""

from __future__ import annotations

import numpy as np

PCM_FULL_SCALE = 32767
AUDIO_META = "gear_vib_audio"  # the MCAP metadata record of the audio channel


def pcm_s16(x: np.ndarray, full_scale: float) -> tuple[np.ndarray, int]:
    """(int16 samples, how many clipped): round(32767 x / full_scale), within +-32767."""
    scaled = np.rint(np.asarray(x, float) * (PCM_FULL_SCALE / full_scale))
    clipped = int(np.count_nonzero(np.abs(scaled) > PCM_FULL_SCALE))
    return np.clip(scaled, -PCM_FULL_SCALE, PCM_FULL_SCALE).astype("<i2"), clipped


def audio_record(params) -> dict[str, str]:
    """The MCAP metadata record (AUDIO_META) of the audio channel: the column, format,
    rate and scale; empty without one."""
    column = params["view.audio"]
    if not column:
        return {}
    full = float(params["view.audio_full_scale_ms2"])
    rate = params["output.sample_rate_hz"] / params["sensor.decimation"]
    return {"topic": "audio", "column": column, "format": "pcm-s16", "channels": "1",
            "sample_rate_hz": repr(float(rate)), "full_scale_m_s2": repr(full),
            "m_s2_per_count": repr(full / PCM_FULL_SCALE)}
