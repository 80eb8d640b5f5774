"""The node's recording: a background MCAP writer, the topics it keeps, and its state.

The state is what /diagnostics reports: ``off`` (not asked to record), ``recording``
(with the target) or ``failed`` (asked to record and not recording, with the reason:
an unwritable path, a full disk, a write error). A failure never stops the stream; what
was written before it is finished cleanly.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from pathlib import Path

from gear_vib_node.config.runmeta import RunMeta
from gear_vib_node.contract.wire import Serialized
from gear_vib_node.errors import RecorderError
from gear_vib_node.recording.writer import BackgroundRecorder, McapRecorder, RecordOptions

OFF, RECORDING, FAILED = "off", "recording", "failed"


CONDITION_TOPIC = "condition"


def wanted(topic: str, selection: Sequence[str]) -> bool:
    """Whether ``topic`` (absolute) is among ``selection``: names as in msgs_doc (``dte``,
    ``/diagnostics``; ``waveform`` for every waveform topic, ``waveform/sensor/x`` for
    one) or absolute (``/ns/dte``); an empty selection keeps every topic. The condition
    topic is always kept: a recording must say what was wrong and when."""
    from gear_vib_node.contract.topics import WAVEFORM, template_of

    leaf = topic.rsplit("/", 1)[-1]
    if not selection or leaf == CONDITION_TOPIC:
        return True
    waveform = template_of(topic) == WAVEFORM
    for s in selection:
        rel = s.lstrip("/")
        if s == topic or (not waveform and rel == leaf):
            return True
        if waveform and (rel == "waveform" or topic.endswith(f"/{rel}") and
                         rel.startswith("waveform/")):
            return True
    return False


class RecordingSession:
    """Records batches of messages in the background; see the module docstring."""

    def __init__(self, target: Path, options: RecordOptions, meta: RunMeta,
                 qos: dict[str, tuple[str, int]], topics: Sequence[str] = ()):
        self.target = target
        self.topics = tuple(topics)
        self._lock = threading.Lock()
        self._recorder: BackgroundRecorder | None = None
        self.state = RECORDING
        self.detail = str(target)
        try:
            self._recorder = BackgroundRecorder(McapRecorder(target, options, meta, qos))
        except (RecorderError, OSError) as exc:
            self._fail(str(exc))

    def _fail(self, reason: str) -> None:
        self.state = FAILED
        self.detail = reason

    @property
    def failed(self) -> bool:
        return self.state == FAILED

    def takes(self, topic: str) -> bool:
        """Whether the recording, still running, keeps ``topic`` (absolute)."""
        return self._recorder is not None and wanted(topic, self.topics)

    def write(self, batch: list[Serialized], inline: bool = False) -> str | None:
        """Queue the wanted messages of a batch (``inline``: write them in this thread,
        for a caller with no deadline; BackgroundRecorder); returns the reason if
        recording just failed (once), else None."""
        keep = [m for m in batch if wanted(m.topic, self.topics)]
        with self._lock:
            if self._recorder is None or not keep:
                return None
            try:
                self._recorder.write_batch(keep, inline)
            except RecorderError as exc:
                self._close_locked()
                if not self.failed:
                    self._fail(f"recording stopped: {exc}")
                return self.detail
        return None

    def close(self) -> str | None:
        """Finish the files; returns the reason if that failed."""
        with self._lock:
            return self._close_locked()

    def _close_locked(self) -> str | None:
        rec, self._recorder = self._recorder, None
        if rec is None:
            return None
        try:
            rec.close()
        except OSError as exc:
            self._fail(f"recording stopped: {exc}")
            return self.detail
        if self.state == RECORDING:
            self.state, self.detail = OFF, f"finished {self.target}"
        return None
