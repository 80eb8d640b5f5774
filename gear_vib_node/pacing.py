"""Drift-free pacing of simulated time against the wall clock, and the figures that judge it.

A chunk covering simulated time up to t_end is due at wall time
``wall0 + (t_end - sim0) / factor``: every deadline is computed from one anchor, never
from the previous publication, so lateness never accumulates. A factor change re-anchors
at the chunk in hand, so the stream does not jump. Factor 0 means "as fast as possible":
no deadlines.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

FINE_WAIT_S = 1e-3  # the last stretch before a deadline is slept in 0.2 ms steps


class Pacer:
    """Deadlines for chunk publication."""

    def __init__(self, factor: float, clock=time.monotonic):
        self.clock = clock
        self.factor = factor
        self.wall0 = 0.0
        self.sim0 = 0.0

    def anchor(self, sim_time: float, now: float | None = None) -> None:
        """Tie simulated time ``sim_time`` (s) to wall time ``now`` (s, monotonic)."""
        self.wall0 = self.clock() if now is None else now
        self.sim0 = sim_time

    def set_factor(self, factor: float, sim_time: float, now: float | None = None) -> None:
        """Change the pace from simulated time ``sim_time`` on, without a jump."""
        self.factor = factor
        self.anchor(sim_time, now)

    def deadline(self, sim_time: float) -> float | None:
        """Wall time (monotonic s) at which simulated time ``sim_time`` is due; None = now."""
        if self.factor <= 0.0:
            return None
        return self.wall0 + (sim_time - self.sim0) / self.factor

    def wait_until(self, deadline: float | None, stop: threading.Event) -> bool:
        """Sleep until ``deadline`` or until ``stop`` is set; True if the deadline came."""
        if deadline is None:
            return not stop.is_set()
        while True:
            remaining = deadline - self.clock()
            if remaining <= 0.0:
                return True
            if remaining > FINE_WAIT_S:
                # coarse: wake a little early, the timer and the GIL hand-over are late
                if stop.wait(min(remaining - FINE_WAIT_S, 0.05)):
                    return False
            else:
                time.sleep(min(remaining, 2e-4))


@dataclass
class PacingStats:
    """Publication lateness and compute time per chunk, and overruns; thread-safe.

    The lateness history is bounded (the newest ``history`` chunks, ~2.8 h at 20 Hz), so
    a node streaming for days keeps constant memory.
    """

    history: int = 200_000
    overruns: int = 0
    chunks: int = 0
    lateness: deque = field(default_factory=deque)
    _lock: threading.Lock = field(default_factory=threading.Lock)
    _comp_sum: float = 0.0
    _comp_max: float = 0.0
    _comp_n: int = 0
    _late_max: float = 0.0

    def record(self, lateness_s: float | None, compute_s: float, ready_late: bool) -> None:
        """One published chunk: its lateness against the deadline (None = unpaced), its
        compute time, and whether it was not ready by its deadline (an overrun)."""
        with self._lock:
            self.chunks += 1
            if lateness_s is not None:
                self.lateness.append(lateness_s)
                if len(self.lateness) > self.history:
                    self.lateness.popleft()
                self._late_max = max(self._late_max, lateness_s)
            self._comp_sum += compute_s
            self._comp_max = max(self._comp_max, compute_s)
            self._comp_n += 1
            if ready_late:
                self.overruns += 1

    def period(self) -> dict[str, float]:
        """Figures since the last call (one diagnostics period), in ms."""
        with self._lock:
            n = self._comp_n
            out = {
                "compute_ms_mean": 1e3 * self._comp_sum / n if n else 0.0,
                "compute_ms_max": 1e3 * self._comp_max,
                "publish_lag_ms_max": 1e3 * self._late_max,
            }
            self._comp_sum = self._comp_max = self._late_max = 0.0
            self._comp_n = 0
        return out

    def jitter_ms(self) -> tuple[float, float]:
        """(p50, p99) of publication lateness over the kept history, in ms."""
        with self._lock:
            late = np.array(self.lateness)
        if late.size == 0:
            return 0.0, 0.0
        return float(np.percentile(late, 50) * 1e3), float(np.percentile(late, 99) * 1e3)
