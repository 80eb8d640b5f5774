"""Drift-free pacing of simulated time against the wall clock, and the figures that judge it.

A chunk covering simulated time up to t_end is due at wall time
``wall0 + (t_end - sim0) / factor``: every deadline is computed from one anchor, never
from the previous publication, so lateness never accumulates. A factor change re-anchors
at the chunk in hand, so the stream does not jump. Factor 0 means "as fast as possible":
no deadlines.

A chunk whose computation alone outlasted its paced duration is *saturated*. One such
chunk is a stall (the machine paused the process): the schedule is kept, and the chunks
computed ahead catch up with it, so the stream does not shift for good. Only
``SUSTAINED_SATURATION`` saturated chunks in a row mean the factor is beyond the machine:
then the schedule re-anchors at every further saturated chunk, as fast as possible.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

import numpy as np

FINE_WAIT_S = 1e-3  # the last stretch before a deadline is slept in 0.2 ms steps
# saturated chunks in a row that mean "beyond the machine", not a stall: 3 chunks are
# 150 ms at the default 0.05 s, longer than the machine-wide pauses seen (~100 ms)
SUSTAINED_SATURATION = 3


class Pacer:
    """Deadlines for chunk publication."""

    def __init__(self, factor: float, clock=time.monotonic):
        self.clock = clock
        self.factor = factor
        self.wall0 = 0.0
        self.sim0 = 0.0
        self.saturated_run = 0  # saturated chunks in a row, up to the latest

    def anchor(self, sim_time: float, now: float | None = None) -> None:
        """Tie simulated time ``sim_time`` (s) to wall time ``now`` (s, monotonic)."""
        self.wall0 = self.clock() if now is None else now
        self.sim0 = sim_time

    def set_factor(self, factor: float, sim_time: float, now: float | None = None) -> None:
        """Change the pace from simulated time ``sim_time`` on, without a jump."""
        self.factor = factor
        self.anchor(sim_time, now)

    def saturated(self, is_saturated: bool, sim_time: float, now: float | None = None
                  ) -> bool:
        """Note whether the chunk ending at ``sim_time`` (s) was saturated; re-anchor
        there when it makes ``SUSTAINED_SATURATION`` in a row. True if it re-anchored."""
        self.saturated_run = self.saturated_run + 1 if is_saturated else 0
        if self.saturated_run < SUSTAINED_SATURATION:
            return False
        self.anchor(sim_time, now)
        return True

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


@dataclass(frozen=True)
class Window:
    """Figures over a range of chunks (ms): mean and largest compute time, largest
    lateness of publication against the deadline."""

    chunks: int
    compute_ms_mean: float
    compute_ms_max: float
    lateness_ms_max: float


class PacingStats:
    """Publication lateness and compute time per chunk, overruns and saturated chunks;
    thread-safe.

    The per-chunk figures live in preallocated ring buffers of the newest ``history``
    chunks (~2.8 h at 20 Hz), so a node streaming for days keeps constant memory. Nothing
    is reset by reading: a reader keeps the chunk count it last saw and asks for the
    ``window`` since then.

    An *overrun* is a chunk not ready by its deadline although its computation fitted in
    its paced duration (a hiccup the schedule should have absorbed). A *saturated* chunk
    took longer to compute than its paced duration: the target factor is beyond what the
    machine computes, and the stream runs as fast as possible.
    """

    def __init__(self, history: int = 200_000):
        self.history = history
        self._late = np.full(history, np.nan)
        self._compute = np.zeros(history)
        self._lock = threading.Lock()
        self.chunks = 0
        self.overruns = 0
        self.saturated = 0

    def record(self, lateness_s: float | None, compute_s: float, ready_late: bool,
               saturated: bool = False) -> None:
        """One published chunk: its lateness against the deadline (None = unpaced), its
        compute time, whether it was not ready by its deadline, and whether its compute
        time exceeded its paced duration (then it counts as saturated, not as an overrun)."""
        with self._lock:
            i = self.chunks % self.history
            self._late[i] = np.nan if lateness_s is None else lateness_s
            self._compute[i] = compute_s
            self.chunks += 1
            if saturated:
                self.saturated += 1
            elif ready_late:
                self.overruns += 1

    def window(self, since_chunks: int) -> Window:
        """Figures of the chunks published since the count ``since_chunks`` (at most the
        newest ``history``)."""
        with self._lock:
            n = min(self.chunks - since_chunks, self.history)
            if n <= 0:
                return Window(0, 0.0, 0.0, 0.0)
            idx = (np.arange(self.chunks - n, self.chunks)) % self.history
            comp = self._compute[idx]
            late = self._late[idx]
        late = late[np.isfinite(late)]
        return Window(n, 1e3 * float(comp.mean()), 1e3 * float(comp.max()),
                      1e3 * float(late.max()) if late.size else 0.0)

    def jitter_ms(self) -> tuple[float, float]:
        """(p50, p99) of publication lateness over the kept history, in ms."""
        with self._lock:
            late = self._late[: min(self.chunks, self.history)].copy()
        late = late[np.isfinite(late)]
        if late.size == 0:
            return 0.0, 0.0
        return float(np.percentile(late, 50) * 1e3), float(np.percentile(late, 99) * 1e3)
