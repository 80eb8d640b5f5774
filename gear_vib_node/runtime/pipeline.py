"""The streaming pipeline, free of ROS: live parameters, chunks computed ahead, paced
publication, and the serialised messages of every topic.

Threads:
- the *compute* thread steps the model chunk by chunk, up to ``node.queue_chunks`` ahead
  (the compiled solver releases the GIL, so computing and publishing overlap), applying
  the latest accepted live parameters between chunks;
- the *publish* thread takes each chunk at its deadline (pacing.Pacer: drift-free),
  serialises every topic of msgs_doc/topics.yaml once (``StreamMessages``) and hands the
  batch to ``emit`` (the node publishes it and records the same bytes).

A chunk not ready by its deadline is an overrun: counted and published at once; later
deadlines stay on the original schedule. A chunk whose computation alone takes longer
than its paced duration is *saturated*; several in a row mean the target factor is beyond
the machine: the pacer re-anchors, and the stream runs as fast as possible (pacing.Pacer,
pacing.PacingStats). A single one is a stall, and the schedule is kept.
"""

from __future__ import annotations

import math
import queue
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from gear_vib_node.config.params import Params
from gear_vib_node.contract.topics import TopicSpec, column_indices, layout_dims, load_topics
from gear_vib_node.contract.wire import (
    CLOCK_TYPE,
    MULTIARRAY_TYPE,
    Serialized,
    encode_clock,
    encode_multiarray,
    multiarray_buffer,
    time_ns,
)
from gear_vib_node.dsp.spectra import SpectrumBuffer
from gear_vib_node.errors import ParamError
from gear_vib_node.host.threads import COMPUTE_THREAD, PUBLISH_THREAD, name_this_thread
from gear_vib_node.measurement.chain import SensorChain
from gear_vib_node.measurement.tacho import Tacho
from gear_vib_node.model.outputs import OUTPUTS
from gear_vib_node.numerics.dopri5 import SolverError
from gear_vib_node.numerics.simulation import Chunk, Simulation
from gear_vib_node.runtime.pacing import Pacer, PacingStats
from gear_vib_node.runtime.views import ViewMessages

Emit = Callable[[list[Serialized]], None]
# whether anyone takes a topic (msgs_doc's relative name) this chunk; None: every topic
Wanted = Callable[[str], bool] | None


class StreamMessages:
    """Turns chunks into the serialised messages of every topic in msgs_doc.

    Messages carry the time of the chunk's first sample (the spectrum: of the last sample
    in its window; /clock: the chunk's end) on the recording epoch: ``start_ns`` (ns since
    the Unix epoch) at t = 0. /clock is made when ``node.publish_clock`` is set.
    """

    def __init__(self, params: Params, start_ns: int = 0):
        self.topics = load_topics()
        self.start_ns = start_ns
        self.fs = float(params["output.sample_rate_hz"])
        self.clock = bool(params["node.publish_clock"])
        self._columns = {name: column_indices(spec) for name, spec in self.topics.items()
                         if spec.kind == "samples"}
        spec = self.topics["spectrum"]
        # the spectrum's channels (after its frequency) as columns of a chunk's values
        self._spectrum_cols = np.array([OUTPUTS.index(c) for c in spec.channels[1:]])
        self._spectrum = SpectrumBuffer(params["spectrum.length"], len(spec.channels) - 1,
                                        self.fs)
        self._every = int(params["spectrum.every_chunks"])
        self._chunks = 0
        self.tacho = Tacho.of(params)
        self.sensors = SensorChain.of(params)
        self._sensor_spec = (self.topics["sensor"].with_channels(self.sensors.names)
                             if self.sensors is not None else None)
        columns = self.sensors.names[1:] if self.sensors is not None else []
        rate = self.sensors.rate_hz if self.sensors is not None else self.fs
        self.view = ViewMessages(params, columns, start_ns, rate)
        self.sensor_rows = 0  # the sensor's rows made so far

    def chunk(self, chunk: Chunk, wanted: Wanted = None) -> list[Serialized]:
        """Every sample stream of one chunk, its tachometer, the sensor samples it
        completes, its ground truth, and the spectrum when one is due.

        ``wanted(topic)`` (msgs_doc's relative names; None: every topic) leaves out the
        messages nobody takes, and the work of making them: what carries state from chunk
        to chunk (the tachometer's edges, the sensor chain, the spectrum's window) still
        runs, so a topic taken later carries what it would have carried all along. The
        condition always goes: a recording must say what was wrong and when."""
        want = wanted or _every
        t0 = time_ns(float(chunk.t[0]), self.start_ns)
        out = [Serialized(name, MULTIARRAY_TYPE, sample_bytes(self.topics[name], chunk, cols),
                          t0)
               for name, cols in self._columns.items() if want(name)]
        channels = chunk.channels()
        if want("tacho"):
            levels = np.column_stack([chunk.t, *self.tacho.levels(channels).values()])
            out.append(Serialized("tacho", MULTIARRAY_TYPE,
                                  array_bytes(self.topics["tacho"], levels), t0))
        pulses = self.tacho.pulses(channels)
        # no empty tables: readers disagree on an empty array's padding
        if pulses.size and want("tacho_pulses"):
            out.append(Serialized("tacho_pulses", MULTIARRAY_TYPE,
                                  array_bytes(self.topics["tacho_pulses"], pulses), t0))
        rows = None
        if self.sensors is not None:
            rows = self.sensors.process(chunk.first_index, chunk.states, chunk.values).table
            self.sensor_rows += rows.shape[0]
            # the first chunks of a run may not complete a sensor sample
            if rows.size and want("sensor"):
                out.append(Serialized("sensor", MULTIARRAY_TYPE,
                                      array_bytes(self._sensor_spec, rows),
                                      time_ns(float(rows[0, 0]), self.start_ns)))
        if chunk.params is not None:
            out.append(Serialized("condition", MULTIARRAY_TYPE,
                                  array_bytes(self.topics["condition"],
                                              chunk.condition_rows()), t0))
        self._spectrum.push(chunk.values[:, self._spectrum_cols])
        self._chunks += 1
        spectrum = None
        due = self._spectrum.ready and self._chunks % self._every == 0
        published = due and want("spectrum")
        if published or due and self.view.takes_spectrum(want):
            spectrum = (self._spectrum.spectrum(), time_ns(float(chunk.t[-1]), self.start_ns))
            if published:
                out.append(Serialized("spectrum", MULTIARRAY_TYPE,
                                      array_bytes(self.topics["spectrum"], spectrum[0]),
                                      spectrum[1]))
        out += self.view.messages(chunk, t0, rows, spectrum, want)
        if self.clock and want("/clock"):
            end = time_ns((chunk.first_index + len(chunk)) / self.fs, self.start_ns)
            out.append(Serialized("/clock", CLOCK_TYPE, encode_clock(end), end))
        return out

    def lookahead(self, first_index: int, states: np.ndarray, values: np.ndarray,
                  wanted: Wanted = None) -> list[Serialized]:
        """The sensor's messages (and its waveforms and sound) of the samples completed by
        the model rows after a run's last chunk (``first_index`` the first of them, with
        its ``states`` and ``values``): the end of the sensor stream, nothing else."""
        want = wanted or _every
        if self.sensors is None:
            return []
        rows = self.sensors.process(first_index, states, values).table
        self.sensor_rows += rows.shape[0]
        if not rows.size:
            return []
        out = []
        if want("sensor"):
            out.append(Serialized("sensor", MULTIARRAY_TYPE,
                                  array_bytes(self._sensor_spec, rows),
                                  time_ns(float(rows[0, 0]), self.start_ns)))
        return out + self.view.sensor_messages(rows, want)


def _every(topic: str) -> bool:  # noqa: ARG001 - the Wanted of a caller that takes all
    return True


def array_bytes(spec: TopicSpec, rows: np.ndarray) -> bytes:
    """The CDR of one Float64MultiArray of ``spec``'s documented layout."""
    return encode_multiarray(layout_dims(spec, rows.shape[0]), rows)


def sample_bytes(spec: TopicSpec, chunk: Chunk, columns: np.ndarray) -> memoryview:
    """``array_bytes(spec, chunk.table()[:, columns])``, the samples written straight
    into the message (Chunk.gather): the table, the column copy and the join's copy
    took 0.3 ms of the publish thread per chunk at the defaults."""
    n = len(chunk)
    data, values = multiarray_buffer(layout_dims(spec, n), n * columns.size)
    chunk.gather(columns, values.reshape(n, columns.size))
    return data


class LiveParams:
    """The latest accepted parameter set, under one lock, with a version number.

    Updates build on the latest accepted set (never on what the compute thread applied
    last), so concurrent updates compose and none undoes another; the compute thread
    takes the latest set whenever its version is newer than the one it applied.
    """

    def __init__(self, params: Params):
        self._lock = threading.Lock()
        self._params = params
        self._version = 0

    @property
    def latest(self) -> Params:
        """The latest accepted parameter set."""
        with self._lock:
            return self._params

    def propose(self, changes: Mapping[str, Any], check: Callable[[Params], None] | None
                = None) -> Params:
        """Apply ``changes`` to the latest accepted set (validated by the schema, then by
        ``check``); raises ParamError and changes nothing when they are refused."""
        with self._lock:
            new = self._params.updated(changes)
            if check is not None:
                check(new)
            self._params = new
            self._version += 1
            return new

    def newer_than(self, version: int) -> tuple[int, Params] | None:
        """(version, set) if the latest accepted set is newer than ``version``."""
        with self._lock:
            if self._version == version:
                return None
            return self._version, self._params


@dataclass
class Computed:
    """A chunk, what it cost (s of wall time), the factor in force for it and when it was
    ready (monotonic s)."""

    chunk: Chunk
    compute_s: float
    factor: float
    ready_s: float


class Pipeline:
    """Computes chunks ahead and publishes them on schedule through ``emit``."""

    def __init__(self, sim: Simulation, live: LiveParams, emit: Emit,
                 on_error: Callable[[str], None], start_ns: int = 0, wanted: Wanted = None):
        self.sim = sim
        self.live = live
        self.emit = emit
        self.wanted = wanted
        self.on_error = on_error
        params = live.latest
        self.messages = StreamMessages(params, start_ns)
        self.per_chunk = params.samples_per_chunk
        self.stats = PacingStats()
        self.scenario_ended = False  # the scenario (end: stop) ended the stream
        self.pacer = Pacer(params["realtime.factor"])
        self.sim_time = sim.t_next  # end of the last published chunk (s)
        self.solver = sim.solver_stats()
        self._stop = threading.Event()
        self._queue: queue.Queue[Computed] = queue.Queue(maxsize=params["node.queue_chunks"])
        self._threads = [threading.Thread(target=self._compute_loop, name="compute",
                                          daemon=True),
                         threading.Thread(target=self._publish_loop, name="publish",
                                          daemon=True)]

    # ---- control ----------------------------------------------------------------------
    def start(self) -> None:
        """Anchor the schedule now and start both threads."""
        self.pacer.anchor(self.sim.t_next)
        for t in self._threads:
            t.start()

    def request_stop(self) -> None:
        """Ask both threads to finish the chunk in hand and stop."""
        self._stop.set()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    @property
    def paced(self) -> bool:
        """Whether chunks are published on a schedule (a factor above 0 in force)."""
        return self.pacer.factor > 0.0

    @property
    def stopped(self) -> bool:
        """True once stop was requested and both threads have finished."""
        return self._stop.is_set() and not any(t.is_alive() for t in self._threads)

    def join(self, timeout: float = 10.0) -> bool:
        """Wait for both threads; True if both finished."""
        for t in self._threads:
            if t.ident is not None:
                t.join(timeout)
        return not any(t.is_alive() for t in self._threads)

    # ---- threads -----------------------------------------------------------------
    def _compute_loop(self) -> None:
        name_this_thread(COMPUTE_THREAD)
        applied = 0
        factor = self.live.latest["realtime.factor"]
        while not self._stop.is_set():
            newer = self.live.newer_than(applied)
            if newer is not None:
                applied, params = newer
                self.sim.update(params)
                factor = params["realtime.factor"]
            n = self._samples_left()
            if n == 0:  # the scenario ended the run: publish what is queued, then stop
                self.scenario_ended = True
                self._queue.put(None)
                return
            t0 = time.perf_counter()
            try:
                chunk = self.sim.run_samples(n)
            except SolverError as exc:
                self.on_error(f"solver: {exc}; restarting from equilibrium")
                try:
                    self.sim.restart()
                except ParamError as why:
                    self.on_error(f"restart failed: {why}")
                    self._stop.set()
                continue
            item = Computed(chunk, time.perf_counter() - t0, factor, time.monotonic())
            while not self._stop.is_set():
                try:
                    self._queue.put(item, timeout=0.1)
                    break
                except queue.Full:
                    continue

    def _samples_left(self) -> int:
        """Samples in the next chunk: a whole one, or what is left before the scenario's
        end (``end: stop``)."""
        stop = self.sim.stop_at
        if stop is None:
            return self.per_chunk
        return max(0, min(self.per_chunk, int(math.ceil(stop * self.sim.fs))
                          - self.sim.next_index))

    def _publish_loop(self) -> None:
        name_this_thread(PUBLISH_THREAD)
        while True:
            try:
                item = self._queue.get(timeout=0.1)
            except queue.Empty:
                if self._stop.is_set():
                    return
                continue
            if item is None:  # the end of the scenario
                self._stop.set()
                return
            self._publish_paced(item)
            if self._stop.is_set():
                return  # the chunk in hand is out; stop

    def _publish_paced(self, item: Computed) -> None:
        chunk = item.chunk
        fs = self.sim.fs
        t_start = chunk.first_index / fs
        t_end = (chunk.first_index + len(chunk)) / fs
        if item.factor != self.pacer.factor:
            self.pacer.set_factor(item.factor, t_start)
        deadline = self.pacer.deadline(t_end)
        # ready late: computed after its deadline. A chunk that waited in the queue was on
        # time, even when the publisher itself was paused past the deadline (the machine
        # stalled every thread): that shows in the lateness, not as an overrun
        ready_late = deadline is not None and item.ready_s > deadline + 0.002
        saturated = ready_late and item.compute_s > (t_end - t_start) / item.factor
        if self.pacer.saturated(saturated, t_end):  # beyond the machine: as fast as
            deadline = self.pacer.deadline(t_end)  # possible, from this chunk on
        if not self._stop.is_set():
            self.pacer.wait_until(deadline, self._stop)
        # lateness is taken as publication starts: the jitter a subscriber sees
        lateness = None if deadline is None else time.monotonic() - deadline
        self.publish(chunk)
        self.stats.record(lateness, item.compute_s, ready_late, saturated)

    def publish(self, chunk: Chunk) -> None:
        """Serialise one chunk's messages once and hand them to ``emit``."""
        self.emit(self.messages.chunk(chunk, self.wanted))
        self.sim_time = (chunk.first_index + len(chunk)) / self.sim.fs
        self.solver = self.sim.solver_stats()
