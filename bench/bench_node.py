"""Node benchmark: publishing cost at factor 0, and pacing quality at factor 1.

Run inside a loopback-only network namespace (``make bench`` does). Prints, in one run:
- the bare solver's real-time factor (same chunking as the node, in this process);
- what a second busy thread leaves of it (two solvers at once, in two threads);
- the compute thread's CPU per chunk alone, beside a thread making the messages (as the
  node's two threads do, without ROS) and beside one reading private arrays instead
  (the medians of 5 rounds of beside_messages);
- the node's throughput at factor 0 (simulated s per wall s, from the time column a real
  subscriber in this process receives) and its ratio to the bare solver's: with a
  subscriber to dte alone (the node serialises only what is taken) and to every topic,
  each in ``--rounds`` windows of ``--window-s`` alternating with the bare solver's
  (node_share: the rates over all windows, and the windows' ratios' median and
  quartiles), with the CPU that the node's busiest threads take per simulated second
  (by OS name: gvn-compute, gvn-publish, ...) beside the bare solver's;
- at factor 1 over ``--paced-s`` seconds: publication jitter p50/p99 (the node's own
  lateness against its deadlines, from /diagnostics), the lateness of message arrival at
  the subscriber, the node's CPU use (from /proc), and overruns.

Usage: python bench/bench_node.py [--paced-s 60] [--rounds 12] [--window-s 3]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import socket
import statistics
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

FS = 51200.0  # Hz: output.sample_rate_hz at the defaults
CHUNK_S = 0.05  # s: output.chunk_s at the defaults, the bare solver's chunks too


def require_loopback_only(name: str) -> None:
    """Exit unless this process sees loopback only (DDS must not multicast elsewhere)."""
    if {n for _, n in socket.if_nameindex()} - {"lo"}:
        sys.exit(f"{name}: run inside a loopback-only network namespace (make bench)")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


def bare_solver_rtf(seconds: float, repeats: int = 3) -> float:
    """Median real-time factor of Simulation.run_for in 0.05 s chunks, no ROS."""
    from gear_vib_node.config.params import Params
    from gear_vib_node.numerics.simulation import Simulation

    factors = []
    for _ in range(repeats):
        sim = Simulation(Params.resolve())
        sim.run_for(CHUNK_S)
        t0 = time.perf_counter()
        for _ in range(int(round(seconds / CHUNK_S))):
            sim.run_for(CHUNK_S)
        factors.append(seconds / (time.perf_counter() - t0))
    return statistics.median(factors)


def parallel_share(seconds: float = 4.0) -> float:
    """What a second busy thread leaves of the first: the real-time factor of each of two
    solvers run at once in two threads (the compiled solver releases the GIL), as a
    fraction of one run alone (median of 3 alternations). The node computes in one
    thread and publishes in another, so this bounds its rate at factor 0 against the
    bare solver's: on a machine of two full cores it is near 1."""
    import threading

    from gear_vib_node.config.params import Params
    from gear_vib_node.numerics.simulation import Simulation

    sims = [Simulation(Params.resolve()) for _ in range(2)]
    for sim in sims:
        sim.run_for(CHUNK_S)
    chunks = int(round(seconds / CHUNK_S))

    def run(sim: Simulation, out: list[float]) -> None:
        t0 = time.perf_counter()
        for _ in range(chunks):
            sim.run_for(CHUNK_S)
        out.append(seconds / (time.perf_counter() - t0))

    shares = []
    for _ in range(3):
        alone: list[float] = []
        run(sims[0], alone)
        both: list[float] = []
        threads = [threading.Thread(target=run, args=(sim, both)) for sim in sims]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        shares.append(statistics.mean(both) / alone[0])
    return statistics.median(shares)


def beside_messages(chunks: int = 400) -> dict[str, float]:
    """The node's two threads without ROS, in this process: the compute thread's CPU per
    0.05 s chunk (s) ``alone``; ``beside`` a second thread making each chunk's messages
    as the node's publish thread does with a subscriber to dte alone (that thread's CPU
    per chunk: ``publish``); and beside a thread that reads, as often, ``private``
    arrays of a chunk's size instead of the chunk's own. What the compute thread loses
    here is lost to the two threads running at once, not to DDS or the subscriber; what
    it loses beside the messages and not beside the private reads is lost to the two
    threads sharing the chunks' memory (which of the writes and reads across the cores
    costs it, this host's lack of hardware counters did not let us tell)."""
    import queue
    import threading

    from gear_vib_node.config.params import Params
    from gear_vib_node.numerics.simulation import Simulation
    from gear_vib_node.runtime.pipeline import StreamMessages

    p = Params.resolve()
    n = p.samples_per_chunk
    out: dict[str, float] = {}

    def compute(sim: Simulation, q: queue.Queue | None, key: str) -> None:
        t0 = time.thread_time()
        for _ in range(chunks):
            chunk = sim.run_samples(n)
            if q is not None:
                q.put(chunk)
        out[key] = (time.thread_time() - t0) / chunks
        if q is not None:
            q.put(None)

    def publish(q: queue.Queue) -> None:
        messages = StreamMessages(p, 0)
        t0 = time.thread_time()
        while (chunk := q.get()) is not None:
            messages.chunk(chunk, lambda topic: topic == "dte")
        out["publish"] = (time.thread_time() - t0) / chunks

    def read_private(q: queue.Queue, arrays: tuple[np.ndarray, ...]) -> None:
        while q.get() is not None:
            for a in arrays:  # each read in full, as the messages read most of a chunk
                a.sum()

    sims = [Simulation(p) for _ in range(3)]
    for sim in sims:
        sim.run_samples(4 * n)  # past the first chunks' start-up
    # the messages' compiled kernels loaded (compiled, on a fresh checkout) before any
    # timing: compiling beside the compute thread once cost it 0.4 ms a chunk here
    StreamMessages(p, 0).chunk(sims[1].run_samples(n))
    compute(sims[0], None, "alone")
    first = sims[2].run_samples(n)
    private = (first.values.copy(), first.states.copy())
    for sim, key, other, args in ((sims[1], "beside", publish, ()),
                                  (sims[2], "private", read_private, (private,))):
        q: queue.Queue = queue.Queue(2)  # the node's queue_chunks
        both = [threading.Thread(target=compute, args=(sim, q, key)),
                threading.Thread(target=other, args=(q, *args))]
        for t in both:
            t.start()
        for t in both:
            t.join()
    return out


def stat_cpu_seconds(stat: str) -> float:
    """utime + stime (s) from the text of a /proc .../stat file (process or thread)."""
    fields = stat.rsplit(")", 1)[1].split()  # after the name, which may hold spaces
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    """utime + stime of a process (s)."""
    return stat_cpu_seconds(Path(f"/proc/{pid}/stat").read_text())


def _per_thread(pid: int, seconds_of) -> dict[str, float]:
    """``seconds_of(task folder)`` of each of a process's threads by its OS name (the
    node's own threads name themselves: osthreads.py); threads of one name are summed."""
    out: dict[str, float] = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            name = (task / "comm").read_text().strip()
            seconds = seconds_of(task)
        except OSError:  # the thread ended meanwhile
            continue
        out[name] = out.get(name, 0.0) + seconds
    return out


def thread_cpu_seconds(pid: int) -> dict[str, float]:
    """utime + stime (s) of each of a process's threads by its OS name."""
    return _per_thread(pid, lambda task: stat_cpu_seconds((task / "stat").read_text()))


def thread_wait_seconds(pid: int) -> dict[str, float]:
    """Time (s) each of a process's threads, by its OS name, spent runnable but waiting
    for a CPU (the run queue: /proc schedstat's second field); empty where the kernel
    keeps no such count. A thread that waits here is not blocked on anything of ours:
    the machine's cores are taken by other threads or processes."""
    if not Path(f"/proc/{pid}/schedstat").exists():
        return {}
    return _per_thread(pid, lambda task: int((task / "schedstat").read_text().split()[1])
                       / 1e9)


def start_node(ns: str, *sets: str, tree: Path | None = None) -> subprocess.Popen:
    """The node with these --set options, in namespace ``ns``; ``tree``: the checkout
    whose package it runs (``-m`` imports from the working folder), else this one's."""
    cmd = [sys.executable, "-m", "gear_vib_node", "--set", "node.status_period_s=0"]
    for s in sets:
        cmd += ["--set", s]
    return subprocess.Popen([*cmd, "--ros-args", "-r", f"__ns:={ns}"], cwd=tree,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


class Probe:
    """A subscriber to dte and /diagnostics; ``every_topic``: to every other topic the
    node publishes at the defaults too, as serialised bytes (no decoding: the cost of a
    recorder or a C++ subscriber, not of rclpy's messages)."""

    def __init__(self, ns: str, every_topic: bool = False):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Float64MultiArray

        self.rclpy = rclpy
        self.node = rclpy.create_node("bench_probe")
        self.arrivals: list[tuple[float, float]] = []  # (wall, t_end of chunk)
        self.diag: dict[str, str] = {}
        hw = f"{ns}/gear_vib_node"

        def on_dte(msg):
            self.arrivals.append((time.monotonic(), msg.data[-4] + 1.0 / FS))

        def on_diag(msg):
            for s in msg.status:
                if s.hardware_id == hw:
                    self.diag = {kv.key: kv.value for kv in s.values}

        be = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.node.create_subscription(Float64MultiArray, f"{ns}/dte", on_dte, be)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", on_diag,
                                      QoSProfile(depth=10))
        self.raw_messages = 0
        if every_topic:
            self._subscribe_the_rest(ns, Float64MultiArray)

    def _subscribe_the_rest(self, ns: str, array_type) -> None:
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        from gear_vib_node.config.params import Params
        from gear_vib_node.contract.topics import RECORDED_ONLY, published_topics

        def on_raw(data):
            self.raw_messages += 1

        for name, spec in published_topics(Params.resolve(), True).items():
            if spec.kind in ("clock", "diagnostics", *RECORDED_ONLY) or name == "dte":
                continue
            qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
            self.node.create_subscription(array_type, f"{ns}/{name}", on_raw, qos, raw=True)

    def set_factor(self, ns: str, factor: float, timeout: float = 10.0) -> None:
        """Set the node's live ``realtime.factor`` (its parameter service)."""
        from gear_vib_node.ros.tools import set_parameter

        set_parameter(self.node, f"{ns}/gear_vib_node", "realtime.factor", float(factor),
                      timeout)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.rclpy.spin_once(self.node, timeout_sec=0.02)

    def wait_first(self, timeout: float = 60.0) -> None:
        end = time.monotonic() + timeout
        while not self.arrivals and time.monotonic() < end:
            self.rclpy.spin_once(self.node, timeout_sec=0.05)
        if not self.arrivals:
            raise RuntimeError("no dte message from the node")


@contextlib.contextmanager
def probed_node(ns: str, *sets: str, tree: Path | None = None, every_topic: bool = False
                ) -> Iterator[tuple[subprocess.Popen, Probe]]:
    """The node (start_node) and a Probe of it; on leaving, however it is left (a probe
    that fails to start included), the node is stopped (killed after 60 s: a recording
    node finishes its file first) so that no node outlives the measurement."""
    proc = start_node(ns, *sets, tree=tree)
    probe = None
    try:
        probe = Probe(ns, every_topic)
        yield proc, probe
    finally:
        proc.terminate()
        try:
            proc.wait(60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        if probe is not None:
            probe.node.destroy_node()


def node_rtf_factor0(seconds: float, *sets: str, ns: str = "/bench_fast",
                     threads: dict[str, float] | None = None, every_topic: bool = False,
                     waits: dict[str, float] | None = None, tree: Path | None = None
                     ) -> float:
    """The node's throughput at factor 0 (simulated s per wall s), from the time column a
    subscriber receives over ``seconds`` of wall time, after 2 s of start-up. ``threads``,
    if given, receives the CPU (s) each of the node's threads took per simulated second
    over the same window, by OS name, and ``waits`` the time each waited for a CPU
    (thread_wait_seconds); ``every_topic``: every topic is subscribed (Probe), so the node
    serialises and publishes them all; ``tree``: the checkout to run (start_node)."""
    with probed_node(ns, "realtime.factor=0", *sets, tree=tree,
                     every_topic=every_topic) as (proc, probe):
        probe.wait_first()
        probe.spin_for(2.0)  # past start-up
        simulated, wall, (cpu, waited) = node_window(proc, probe, seconds,
                                                     thread_cpu_seconds, thread_wait_seconds)
        for out, took in ((threads, cpu), (waits, waited)):
            if out is not None:
                out.update({name: c / simulated for name, c in took.items()})
        return simulated / wall


def node_window(proc: subprocess.Popen, probe: Probe, seconds: float, *per_thread
                ) -> tuple[float, float, list[dict[str, float]]]:
    """The node's stream over ``seconds`` of wall time as its probe receives it:
    (simulated s, wall s) between the first and last chunk received, and what each of
    ``per_thread`` (thread_cpu_seconds, thread_wait_seconds: s by thread of the node's
    process) grew by over the window."""
    n0 = len(probe.arrivals)
    before = [read(proc.pid) for read in per_thread]
    probe.spin_for(seconds)
    after = [read(proc.pid) for read in per_thread]
    seg = probe.arrivals[n0:]
    grown = [{name: c - b.get(name, 0.0) for name, c in a.items()}
             for b, a in zip(before, after, strict=True)]
    return seg[-1][1] - seg[0][1], seg[-1][0] - seg[0][0], grown


PAUSE_FACTOR = 0.2  # a chunk every 0.25 s: the node idles, and resumes within 0.75 s


def node_share(rounds: int, window_s: float, *sets: str, ns: str = "/bench_share",
               tree: Path | None = None, every_topic: bool = False) -> dict[str, object]:
    """The node's throughput at factor 0 (a subscriber to dte, or with ``every_topic`` to
    every topic (Probe); these --set options; the checkout ``tree``, else this one)
    against the bare solver's (this checkout's), in windows of ``window_s`` wall s
    alternating: the bare solver in this process while the node idles
    (``realtime.factor`` set to PAUSE_FACTOR), then the node at factor 0, ``rounds``
    times, and the bare solver once more. This host's speed wanders by a third and more
    over seconds, so one node run against one bare run says little.

    Returns ``share``: the node's rate over all its windows (``node_rate``: simulated s
    over wall s) against the bare solver's over all its own (``bare_rate``), the figure
    to quote: both sides are averaged over the same wandering, window for window.
    ``ratios``: each node window against the mean of the bare windows either side, for
    the spread (their median leans high, by 2-5 % in a test of bare windows against
    bare windows: a window beside one of the host's slow dips gains). ``node`` and
    ``bare``: the windows' real-time factors; ``threads``: the node's CPU per simulated
    s over its windows, by thread; ``bare_cpu``: the bare solver's, over its windows."""
    from gear_vib_node.config.params import Params
    from gear_vib_node.numerics.simulation import Simulation

    sim = Simulation(Params.resolve())
    sim.run_for(CHUNK_S)

    def bare() -> tuple[float, float, float]:
        """(simulated s, wall s, CPU s) of the bare solver over ``window_s`` of wall."""
        chunks = 0
        t0, c0 = time.perf_counter(), time.thread_time()
        while (elapsed := time.perf_counter() - t0) < window_s:
            sim.run_for(CHUNK_S)
            chunks += 1
        return CHUNK_S * chunks, elapsed, time.thread_time() - c0

    nodes: list[tuple[float, float]] = []  # (simulated s, wall s)
    bares: list[tuple[float, float, float]] = []
    cpu: dict[str, float] = {}
    with probed_node(ns, "realtime.factor=0", *sets, tree=tree,
                     every_topic=every_topic) as (proc, probe):
        probe.wait_first()
        probe.spin_for(2.0)  # past start-up
        for _ in range(rounds):
            probe.set_factor(ns, PAUSE_FACTOR)
            probe.spin_for(1.0)  # the chunks in hand are out
            bares.append(bare())
            probe.set_factor(ns, 0.0)
            probe.spin_for(1.0)  # the paced chunks queued are out
            simulated, wall, (grown,) = node_window(proc, probe, window_s,
                                                    thread_cpu_seconds)
            nodes.append((simulated, wall))
            for name, c in grown.items():
                cpu[name] = cpu.get(name, 0.0) + c
        probe.set_factor(ns, PAUSE_FACTOR)
        probe.spin_for(1.0)
        bares.append(bare())
    node_rates = [sim_s / wall for sim_s, wall in nodes]
    bare_rates = [sim_s / wall for sim_s, wall, _ in bares]
    node_simulated = sum(sim_s for sim_s, _ in nodes)
    bare_simulated = sum(b[0] for b in bares)
    node_rate = node_simulated / sum(wall for _, wall in nodes)
    bare_rate = bare_simulated / sum(b[1] for b in bares)
    return {"share": node_rate / bare_rate, "node_rate": node_rate, "bare_rate": bare_rate,
            "ratios": [r / (0.5 * (bare_rates[i] + bare_rates[i + 1]))
                       for i, r in enumerate(node_rates)],
            "node": node_rates, "bare": bare_rates,
            "threads": {name: c / node_simulated for name, c in cpu.items()},
            "bare_cpu": sum(b[2] for b in bares) / bare_simulated}


def node_paced(seconds: float) -> dict[str, float]:
    ns = "/bench_paced"
    with probed_node(ns, "realtime.factor=1") as (proc, probe):
        probe.wait_first()
        cpu0, wall0 = cpu_seconds(proc.pid), time.monotonic()
        n0 = len(probe.arrivals)
        probe.spin_for(seconds)
        cpu = (cpu_seconds(proc.pid) - cpu0) / (time.monotonic() - wall0)
        seg = np.array(probe.arrivals[n0:])
        # arrival lateness against the drift-free schedule fitted through the first chunk
        late = (seg[:, 0] - seg[0, 0]) - (seg[:, 1] - seg[0, 1])
        late -= late.min()
        probe.spin_for(1.5)  # one more diagnostics period
        d = probe.diag
        return {
            "jitter_p50_ms": float(d.get("publish_jitter_ms_p50", "nan")),
            "jitter_p99_ms": float(d.get("publish_jitter_ms_p99", "nan")),
            "overruns": int(d.get("overruns", "-1")),
            "achieved": float(d.get("realtime_factor_achieved", "nan")),
            "arrival_p50_ms": float(np.percentile(late, 50) * 1e3),
            "arrival_p99_ms": float(np.percentile(late, 99) * 1e3),
            "drift_ms": float((late[-20:].mean() - late[:20].mean()) * 1e3),
            "cpu_percent": 100.0 * cpu,
            "chunks": int(seg.shape[0]),
        }


def print_threads(threads: dict[str, float], rate: float, bare_cpu: float) -> None:
    """The node's three busiest threads: CPU per simulated s (``threads``, s) and share
    of a core at the node's ``rate`` (x), beside the bare solver's CPU per simulated s
    (``bare_cpu``, s)."""
    busiest = sorted(threads.items(), key=lambda kv: -kv[1])[:3]
    print("  CPU per simulated s by thread: " + ", ".join(
        f"{name} {1e3 * c:.1f} ms ({100 * c * rate:.0f} % of a core)"
        for name, c in busiest) + f"; the bare solver {1e3 * bare_cpu:.1f} ms")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--paced-s", type=float, default=60.0, help="wall s at factor 1")
    ap.add_argument("--rounds", type=int, default=12,
                    help="node windows at factor 0 alternating with the bare solver's")
    ap.add_argument("--window-s", type=float, default=3.0, help="wall s per window")
    args = ap.parse_args()
    if args.rounds < 2:
        ap.error(f"--rounds {args.rounds}: at least 2 (the ratios' quartiles)")
    if args.window_s < 0.5:
        ap.error(f"--window-s {args.window_s:g}: at least 0.5 (s of wall time)")
    require_loopback_only("bench_node")
    from gear_vib_node.config.params import Params

    defaults = Params.resolve()
    if (defaults["output.chunk_s"], defaults["output.sample_rate_hz"]) != (CHUNK_S, FS):
        sys.exit("bench_node: CHUNK_S and FS no longer match the defaults' output.chunk_s "
                 "and output.sample_rate_hz; update them")
    import rclpy

    rclpy.init()
    try:
        print("gear_vib_node node benchmark (defaults: present model, friction + fractal, "
              "1000 rpm, 51.2 kHz, 0.05 s chunks)")
        bare = bare_solver_rtf(10.0)
        share = parallel_share()
        print(f"bare solver real-time factor (median of 3 x 10 s): {bare:.1f}x")
        print(f"two solvers at once, in two threads: each at {100 * share:.0f} % of one "
              f"alone (the ceiling of computing beside publishing on this machine)")
        # five rounds, the medians: one round's three parts take a second or two, and
        # this host's speed wanders over seconds
        rounds = [beside_messages() for _ in range(5)]
        b = {key: statistics.median(r[key] for r in rounds) for key in rounds[0]}
        print(f"without ROS, the compute thread's CPU per chunk (medians of 5 rounds): "
              f"{1e3 * b['alone']:.3f} ms "
              f"alone, {1e3 * b['beside']:.3f} ms beside a thread making the chunks' "
              f"messages (that thread {1e3 * b['publish']:.3f} ms a chunk), "
              f"{1e3 * b['private']:.3f} ms beside one reading private arrays instead")
        for every, who in ((False, "a subscriber to dte"),
                           (True, "a subscriber to every topic (dte decoded, the rest "
                                  "as bytes)")):
            share = node_share(args.rounds, args.window_s, every_topic=every)
            q1, med, q3 = statistics.quantiles(share["ratios"], n=4)
            print(f"node at factor 0, throughput seen by {who}, in {args.rounds} windows "
                  f"of {args.window_s:g} s alternating with the bare solver's: "
                  f"{100 * share['share']:.0f} % of the bare solver over all windows "
                  f"({share['node_rate']:.1f}x against {share['bare_rate']:.1f}x); "
                  f"per window, against the bare windows either side, median {100 * med:.0f}"
                  f" % [{100 * q1:.0f}-{100 * q3:.0f} %] ("
                  + ", ".join(f"{100 * r:.0f}" for r in share["ratios"])
                  + f"); the bare windows {min(share['bare']):.1f}-"
                  f"{max(share['bare']):.1f}x, the node's {min(share['node']):.1f}-"
                  f"{max(share['node']):.1f}x")
            print_threads(share["threads"], share["node_rate"], share["bare_cpu"])
        paced = node_paced(args.paced_s)
        print(f"node at factor 1 for {args.paced_s:g} s ({paced['chunks']} chunks): "
              f"publish jitter p50 {paced['jitter_p50_ms']:.2f} ms, p99 "
              f"{paced['jitter_p99_ms']:.2f} ms; arrival at subscriber p50 "
              f"{paced['arrival_p50_ms']:.2f} ms, p99 {paced['arrival_p99_ms']:.2f} ms; "
              f"drift over the run {paced['drift_ms']:+.2f} ms")
        print(f"  CPU {paced['cpu_percent']:.0f} % of one core; overruns "
              f"{paced['overruns']}; achieved factor {paced['achieved']:.3f}")
    finally:
        rclpy.shutdown()


if __name__ == "__main__":
    main()
