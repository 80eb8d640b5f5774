"""An offline run: the simulation, as fast as possible, into outlets, with progress."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from gear_vib_node.config.params import Params
from gear_vib_node.config.runmeta import RunMeta
from gear_vib_node.contract.channels import CHANNELS
from gear_vib_node.host.threads import COMPUTE_THREAD, name_this_thread
from gear_vib_node.jit import kernel
from gear_vib_node.numerics.simulation import Chunk, Simulation, SteadyReport
from gear_vib_node.runtime.outlets import Outlet


@dataclass
class ChannelStats:
    """Running min, max, mean and RMS of every channel (streaming, O(1) memory)."""

    n: int = 0
    lo: np.ndarray = field(default_factory=lambda: np.full(len(CHANNELS), np.inf))
    hi: np.ndarray = field(default_factory=lambda: np.full(len(CHANNELS), -np.inf))
    total: np.ndarray = field(default_factory=lambda: np.zeros(len(CHANNELS)))
    squares: np.ndarray = field(default_factory=lambda: np.zeros(len(CHANNELS)))

    def add(self, chunk: Chunk) -> None:
        """Fold one chunk in."""
        self.n += len(chunk)
        _fold(chunk.t, chunk.values, self.lo, self.hi, self.total, self.squares)

    def table(self) -> str:
        """A fixed-width table, one channel a line, with units."""
        rows = [f"{'channel':18s} {'unit':8s} {'min':>12s} {'max':>12s} {'mean':>12s} "
                f"{'rms':>12s}"]
        for i, ch in enumerate(CHANNELS.values()):
            mean = self.total[i] / max(self.n, 1)
            rms = math.sqrt(self.squares[i] / max(self.n, 1))
            rows.append(f"{ch.name:18s} {ch.unit:8s} {self.lo[i]:12.5g} {self.hi[i]:12.5g} "
                        f"{mean:12.5g} {rms:12.5g}")
        return "\n".join(rows)


@kernel
def _fold(t, values, lo, hi, total, squares):
    """Fold samples into the running min, max, sum and sum of squares of ``t`` (slot 0)
    and the columns of ``values`` (slots 1 ...), in place.

    One compiled pass per column, the figures in registers: through numpy (a table
    copied, four passes over it and a temporary) the statistics took a tenth of an MCAP
    run's work outside the solver (0.46 ms a chunk, now 0.13 ms). Each chunk's column is
    summed in order and then added, as numpy's reductions did: the same figures to the bit.
    """
    _fold_column(t, 0, lo, hi, total, squares)
    for j in range(values.shape[1]):
        _fold_column(values[:, j], j + 1, lo, hi, total, squares)


@kernel(inline=True)
def _fold_column(x, j, lo, hi, total, squares):
    """The samples ``x`` into slot j of the running figures."""
    a, b, s, q = lo[j], hi[j], 0.0, 0.0
    for v in x:
        a = min(a, v)
        b = max(b, v)
        s += v
        q += v * v
    lo[j], hi[j] = a, b
    total[j] += s
    squares[j] += q


@dataclass
class RunSummary:
    """What an offline run did: samples, timings, solver work, channel statistics."""

    samples: int
    simulated_s: float
    setup_wall_s: float
    wall_s: float
    solver: dict[str, int]
    stats: ChannelStats
    steady: SteadyReport | None = None

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds of output per wall second (set-up and compile excluded)."""
        return self.simulated_s / self.wall_s if self.wall_s > 0 else math.inf


Progress = Callable[[str, float, float], None]  # (phase, fraction done, wall s so far)

TRANSIENT_PIECE_S = 0.5  # a long transient is run in pieces of this, with progress


def run_offline(params: Params, duration: float, outlets: Sequence[Outlet],
                transient: float = 0.0, progress: Progress | None = None,
                start_ns: int = 0, opened_hook: Callable[[Outlet], None] | None = None
                ) -> RunSummary:
    """Simulate ``duration`` seconds of output after ``transient`` seconds discarded.

    ``start_ns`` is the recording epoch (Unix ns of t = 0). Outlets are opened after the
    set-up and the transient (``opened_hook`` is called with each), closed when the run
    completes and aborted when it fails or is interrupted.
    """
    t_setup = time.perf_counter()
    sim = Simulation(params)
    steady = None
    if params["solver.steady_state"]:
        steady = sim.settle(params["solver.steady_tol_m"], params["solver.steady_max_s"])
    _skip(sim, transient, progress)
    setup = time.perf_counter() - t_setup
    opened: list[Outlet] = []
    stats = ChannelStats()
    n_total = int(round(duration * sim.fs))
    if sim.stop_at is not None:  # the scenario ends the run
        n_total = max(0, min(n_total, int(math.ceil(sim.stop_at * sim.fs)) - sim.next_index))
    t0 = time.perf_counter()
    ok = False
    try:
        for outlet in outlets:
            outlet.open(RunMeta.of(params, start_ns,
                                   sim.scenario.text if sim.scenario is not None else ""))
            opened.append(outlet)
            if opened_hook is not None:
                opened_hook(outlet)
        done = _stream(sim, n_total, params.samples_per_chunk, outlets, stats, progress)
        solver = sim.solver_stats()  # of the output, not of the look-ahead
        if done:
            _look_ahead(sim, outlets)
        ok = True
    finally:
        for outlet in opened:
            if ok:
                outlet.close()
            else:
                outlet.abort()
    wall = time.perf_counter() - t0
    return RunSummary(done, done / sim.fs, setup, wall, solver, stats, steady)


def _look_ahead(sim: Simulation, outlets: Sequence[Outlet]) -> None:
    """The model rows past the run's end that the outlets' sensor streams need (their
    ``lookahead_samples``: 1.1 ms at the defaults), simulated and handed to them, so that
    the last model sample has its sensor sample (sensor rows = duration x sensor rate)
    instead of a stream that stops 1.1 ms short. The rows are those a longer run would
    have (the model is the same however a run is cut), and no outlet writes them. A
    solver failure in them leaves the stream short, as it was, not the run failed."""
    from gear_vib_node.numerics.dopri5 import SolverError

    n = max((getattr(o, "lookahead_samples", 0) for o in outlets), default=0)
    if not n:
        return
    try:
        rows = sim.run_samples(n)
    except SolverError:
        return
    for outlet in outlets:
        if getattr(outlet, "lookahead_samples", 0):
            outlet.write_lookahead(rows)


def _stream(sim: Simulation, n_total: int, per_chunk: int, outlets: Sequence[Outlet],
            stats: ChannelStats, progress: Progress | None) -> int:
    """``n_total`` samples in chunks of ``per_chunk`` into the outlets and ``stats``;
    returns the samples written.

    One chunk is computed while the last one is written: the solver releases the GIL, and
    an MCAP outlet's serialising and compressing take about as long as the solver, so on
    two cores the run takes the longer of the two instead of their sum. The chunks are the
    same, computed one after the other in the same order, so the files are too.
    """
    t0 = time.perf_counter()
    done = 0
    pool = ThreadPoolExecutor(max_workers=1, initializer=name_this_thread,
                              initargs=(COMPUTE_THREAD,))
    try:
        pending = pool.submit(sim.run_samples, min(per_chunk, n_total)) if n_total else None
        while pending is not None:
            chunk = pending.result()
            done += len(chunk)
            pending = (pool.submit(sim.run_samples, min(per_chunk, n_total - done))
                       if done < n_total else None)
            for outlet in outlets:
                outlet.write(chunk)
            stats.add(chunk)
            if progress is not None:
                progress("output", done / n_total, time.perf_counter() - t0)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)  # a chunk in hand: its compute at most
    return done


def _skip(sim: Simulation, transient: float, progress: Progress | None) -> None:
    """The transient, in pieces (to absolute times: the same run as one skip), with
    progress."""
    wall0 = time.perf_counter()
    t_start = sim.t_next
    k = 0
    while k * TRANSIENT_PIECE_S < transient:
        k += 1
        done = min(k * TRANSIENT_PIECE_S, transient)
        sim.sample(np.array([t_start + done]))
        if progress is not None:
            progress("transient", done / transient, time.perf_counter() - wall0)
