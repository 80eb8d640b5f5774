"""Stopping long batch work cleanly: SIGINT and SIGTERM ask the work to stop after the
item in hand, so that what was made is consistent (a dataset's manifest lists exactly the
members whose files are complete). A second signal stops at once."""

from __future__ import annotations

import signal
import threading
from types import FrameType

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """A context in which SIGINT and SIGTERM set ``requested`` (the signal's name) rather
    than stop the process; the second one raises KeyboardInterrupt. Outside the main
    thread (where Python cannot take signals) it does nothing."""

    def __init__(self) -> None:
        self.requested: str | None = None
        self._old: dict[int, object] = {}

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.requested is not None:
            raise KeyboardInterrupt
        self.requested = signal.Signals(signum).name

    def __enter__(self) -> StopRequest:
        if threading.current_thread() is threading.main_thread():
            for sig in SIGNALS:
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old.clear()
