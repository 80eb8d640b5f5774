"""Recording benchmark: the cost of recording to the node, file size, loader speed.

Run inside a loopback-only network namespace (``make bench`` does). Prints, in one run:
- the node's throughput at factor 0 without recording, recording with zstd where it pays
  (the default), zstd on every chunk and uncompressed, as seen by a subscriber, and the
  loss in percent (the median of the rounds' ratios), with the CPU each of the node's
  threads takes per 0.05 s chunk: what the recording adds to the publish and recorder
  threads beside the compute thread's chunk is what the second core has to carry; and
  the time each thread waited for a CPU per chunk (runnable, no core free: the work of
  all of them, the subscriber's and the kernel's is more than the cores hold);
- the same loss from the node's windows at factor 0 alternating with the bare solver's,
  without recording and recording at the defaults (bench_node.node_share, ``--rounds``);
- with ``--baseline REV``: this tree against that commit's (a worktree), alternating:
  the publish thread's work per chunk outside the node (the messages, the recorder), and
  the recording node, with and without recording;
- the cost of the viewing topics (viewing.py) while recording: the summary (on by
  default) against view.summary=false, and the optional waveforms and audio on top;
- the summary's bytes per simulated minute in the file;
- the recorder's CPU per chunk, per compression, beside the chunk's compute (alternating);
- the kernel's CPU per chunk over a long file (some 2.5 GB), with the page-cache window
  (recording/pagecache.py) and without it;
- bytes per simulated minute per compression (offline recording of --seconds s, scaled);
- the loader's speed in MB/s of file (median of 3 loads), and per compression.

Usage: python bench/bench_recording.py [--fast-s 15] [--seconds 10] [--rounds 8]
                                       [--baseline REV]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_node import node_rtf_factor0, node_share, require_loopback_only  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
THREADS = ("gvn-compute", "gvn-publish", "gvn-recorder", "gvn-pagecache")
# the recordings compared with the node not recording: name -> (record.compression,
# record.compress_min_saving); the first is the default
RECORDINGS = {"zstd": ("zstd", 0.1), "zstd everywhere": ("zstd", 0.0), "none": ("none", 0.1)}
FILE_KINDS = {**RECORDINGS, "lz4": ("lz4", 0.1)}  # the recorder alone and file sizes


def node_rtf(seconds: float, *sets: str, threads: dict[str, float] | None = None,
             waits: dict[str, float] | None = None, tree: Path | None = None) -> float:
    """Throughput at factor 0 with these --set options (see bench_node); ``threads`` and
    ``waits``, if given, receive each node thread's CPU and its wait for a CPU per
    simulated second (s), by OS name; ``tree``: the checkout to run (this one)."""
    return node_rtf_factor0(seconds, *sets, ns=f"/bench_rec{len(sets)}", threads=threads,
                            waits=waits, tree=tree)


def fresh_run(seconds: float, folder: Path, *sets: str,
              threads: dict[str, float] | None = None,
              waits: dict[str, float] | None = None, tree: Path | None = None) -> float:
    """node_rtf on a disk as the first run found it: the last run's recording written back
    (its writeback of a few GB would take this run's CPU), and this run's recording in
    ``folder`` removed after it (GBs of recordings in the page cache make the kernel
    reclaim pages at every later write, and fill the disk)."""
    os.sync()
    try:
        return node_rtf(seconds, *sets, threads=threads, waits=waits, tree=tree)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


# the publish thread's work per chunk at factor 0 when recording, outside the node, in
# the checkout it runs in: every message made, then written (the defaults); prints the
# medians of both (s of this thread's CPU)
PUBLISH_WORK = r"""
import statistics, tempfile, time
from pathlib import Path
from gear_vib_node.runtime.outlets import absolute, topic_qos
from gear_vib_node.config.params import Params
from gear_vib_node.recording.writer import McapRecorder, RecordOptions
from gear_vib_node.config.runmeta import RunMeta
from gear_vib_node.numerics.simulation import Simulation
from gear_vib_node.runtime.pipeline import StreamMessages
p = Params.resolve()
sim = Simulation(p)
chunks = [sim.run_samples(p.samples_per_chunk) for _ in range(50)]
messages = StreamMessages(p, 0)
made, written = [], []
with tempfile.TemporaryDirectory() as tmp:
    rec = McapRecorder(Path(tmp) / "x.mcap", RecordOptions.of(p), RunMeta.of(p),
                       topic_qos(p, "/"))
    for c in chunks:
        t0 = time.thread_time()
        batch = [absolute(m, "/") for m in messages.chunk(c)]
        t1 = time.thread_time()
        rec.write_batch(batch)
        made.append(t1 - t0)
        written.append(time.thread_time() - t1)
    rec.close()
print(statistics.median(made[10:]), statistics.median(written[10:]))
"""


def publish_work(tree: Path, repeats: int = 8) -> dict[str, list[tuple[float, float]]]:
    """PUBLISH_WORK in this checkout ("now") and in ``tree`` ("base"), alternating:
    (messages, recorder) s of CPU per chunk, per run."""
    out: dict[str, list[tuple[float, float]]] = {"now": [], "base": []}
    for _ in range(repeats):
        for side, cwd in (("now", ROOT), ("base", tree)):
            # -c: the package of the working folder comes first on the path
            run = subprocess.run([sys.executable, "-c", PUBLISH_WORK], cwd=cwd, check=True,
                                 capture_output=True, text=True)
            made, written = map(float, run.stdout.split()[-2:])
            out[side].append((made, written))
    return out


def against_baseline(baseline: str, tmp: Path, args: argparse.Namespace) -> str:
    """This tree against the commit ``baseline`` (a worktree,
    bench_speed.baseline_worktree): the node at factor 0 with and without recording at
    the defaults, alternating ``args.pairs`` rounds (the throughputs' medians and the
    median of the rounds' ratios), then the publish thread's work outside the node
    (publish_work: quieter than the node's rate on a noisy host)."""
    from bench_speed import baseline_worktree

    rev, base = baseline_worktree(baseline)
    # its kernels compiled (or loaded) before the first run, as this tree's already are
    subprocess.run([sys.executable, "-m", "gear_vib_node", "simulate", "--duration",
                    "0.05", "--quiet", "--out", str(tmp / "warm.npz")], cwd=base, check=True)
    recording = ("record.enabled=true", f"record.path={tmp / 'against'}")
    rates: dict[tuple[str, bool], list[float]] = {}
    for _ in range(args.pairs):
        for side, tree in (("now", None), ("base", base)):
            for records in (False, True):
                rates.setdefault((side, records), []).append(
                    fresh_run(args.fast_s, tmp / "against", *(recording if records else ()),
                              tree=tree))
    med = {k: statistics.median(v) for k, v in rates.items()}
    ratio = statistics.median(a / b for a, b in zip(rates["now", True], rates["base", True],
                                                    strict=True))
    loss = {side: 100 * (1 - med[side, True] / med[side, False]) for side in ("now", "base")}
    work = publish_work(base)
    ms = {side: [1e3 * statistics.median(r[i] for r in work[side]) for i in (0, 1)]
          for side in work}
    paired = statistics.median(sum(a) / sum(b) for a, b in zip(work["now"], work["base"],
                                                               strict=True))
    return (f"against {rev}, the publish thread's work per chunk outside the node "
            f"({len(work['now'])} alternating runs): messages {ms['now'][0]:.2f} ms now, "
            f"{ms['base'][0]:.2f} ms then; recorder {ms['now'][1]:.2f} and "
            f"{ms['base'][1]:.2f} ms; both, now / then {paired:.3f} (median of the pairs)\n"
            f"against {rev} ({args.pairs} alternating rounds): recording (zstd) "
            f"{med['now', True]:.1f}x now, {med['base', True]:.1f}x then, ratio "
            f"{ratio:.3f}; without recording {med['now', False]:.1f}x and "
            f"{med['base', False]:.1f}x; loss {loss['now']:.1f} % now, {loss['base']:.1f} % "
            "then")


def thread_cpu_line(runs: list[dict[str, float]]) -> str:
    """The median over runs of each of the node's own threads' seconds per simulated
    second (its CPU, or its wait for one), as ms per chunk."""
    from gear_vib_node.config.params import Params

    chunk_s = Params.resolve()["output.chunk_s"]

    def ms(name: str) -> float:
        return 1e3 * chunk_s * statistics.median(r.get(name, 0.0) for r in runs)

    return ", ".join(f"{name.removeprefix('gvn-')} {ms(name):.2f}"
                     for name in THREADS if any(name in r for r in runs))


def offline_file(path: Path, seconds: float, *sets: str) -> None:
    cmd = [sys.executable, "-m", "gear_vib_node", "simulate", "--duration", str(seconds),
           "--out", str(path), "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True)


def loader_mb_s(path: Path) -> float:
    from gear_vib_node.recording.reader import load

    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        load(path)
        times.append(time.perf_counter() - t0)
    return path.stat().st_size / 1e6 / statistics.median(times)


def viewing_cost(tmp: Path, args) -> None:
    """The node recording at factor 0: no summary, the default summary, and the summary
    with waveforms and audio; alternating."""
    rec = ("record.enabled=true", f"record.path={tmp / 'view'}")
    extras = ("view.waveforms=sensor.pinion_bearing_y,dte.dte_loa,spectrum.acc_y1",
              "view.audio=pinion_bearing_y")
    off, on, full = [], [], []
    for _ in range(args.pairs):
        off.append(fresh_run(args.fast_s, tmp / "view", *rec, "view.summary=false"))
        on.append(fresh_run(args.fast_s, tmp / "view", *rec))
        full.append(fresh_run(args.fast_s, tmp / "view", *rec, *extras))
    a, b, c = (statistics.median(x) for x in (off, on, full))
    print(f"viewing topics, recording (median of {args.pairs} alternating runs): "
          f"{a:.1f}x without the summary, {b:.1f}x with it (cost {100 * (1 - b / a):.1f} %), "
          f"{c:.1f}x with waveforms and audio too (cost {100 * (1 - c / a):.1f} %)")


def default_chunks(chunks: int):
    """(parameters, ``chunks`` chunks of the default stream, the compute time of one chunk
    in s, timed over 20 more)."""
    from gear_vib_node.config.params import Params
    from gear_vib_node.numerics.simulation import Simulation

    p = Params.resolve()
    sim = Simulation(p)
    made = [sim.run_samples(p.samples_per_chunk) for _ in range(chunks)]
    t0 = time.perf_counter()
    sim.run_samples(20 * p.samples_per_chunk)
    return p, made, (time.perf_counter() - t0) / 20


def summary_cpu_share(chunks: int = 40, repeats: int = 5) -> str:
    """The summary's CPU time per chunk beside the chunk's compute and messages, in this
    process (no node, no recording: the share it adds to the work of a chunk)."""
    from gear_vib_node.runtime.pipeline import StreamMessages

    p, made, compute = default_chunks(chunks)
    times: dict[bool, list[float]] = {False: [], True: []}
    for _ in range(repeats):
        for on in (False, True):
            m = StreamMessages(p.updated({"view.summary": on}), 0)
            for c in made[:4]:
                m.chunk(c)  # warm: the summary kernel loaded
            t = time.perf_counter()
            for c in made:
                m.chunk(c)
            times[on].append((time.perf_counter() - t) / chunks)
    off, on = statistics.median(times[False]), statistics.median(times[True])
    return (f"summary CPU per chunk: {1e3 * (on - off):.2f} ms beside {1e3 * compute:.2f} ms "
            f"of compute and {1e3 * off:.2f} ms of messages: "
            f"{100 * (on - off) / (compute + off):.1f} % of a chunk's work")


def writer_cpu(tmp: Path, chunks: int = 40, repeats: int = 5) -> str:
    """The recorder's CPU (user + system) per 0.05 s chunk of the default stream, per
    compression, beside the chunk's compute: McapRecorder alone, in this process."""
    from gear_vib_node.config.runmeta import RunMeta
    from gear_vib_node.recording.writer import McapRecorder, RecordOptions
    from gear_vib_node.runtime.pipeline import StreamMessages

    p, made, compute = default_chunks(chunks)
    messages = StreamMessages(p, 0)
    batches = [messages.chunk(c) for c in made]
    costs: dict[str, list[float]] = {k: [] for k in FILE_KINDS}
    for i in range(repeats):  # alternating
        for key, (comp, saving) in FILE_KINDS.items():
            path = tmp / f"cpu_{i}.mcap"
            rec = McapRecorder(path, RecordOptions(compression=comp, min_saving=saving),
                               RunMeta.of(p), {})
            t0 = time.process_time()
            for b in batches:
                rec.write_batch(b)
            rec.close()
            costs[key].append((time.process_time() - t0) / chunks)
            path.unlink()
    out = [f"{key} {1e3 * statistics.median(c):.2f} ms" for key, c in costs.items()]
    return (f"recorder CPU per chunk (median of {repeats}): {', '.join(out)}; the chunk's "
            f"compute {1e3 * compute:.2f} ms")


def long_write_kernel(tmp: Path, chunks: int = 3500, repeats: int = 2) -> str:
    """The kernel's CPU per 0.05 s chunk (system time) over a long uncompressed file
    (``chunks`` chunks of the default stream, some 2.5 GB), with the page-cache window
    (pagecache.py) and without it, alternating, each on a synced disk: the writing
    thread's over the whole file and over its last ``tail`` chunks (1000, or all: where a
    page cache grown by GBs makes every write dearer), the process's (the hinting
    thread's too), and the machine's until the file is on the disk (sync) and its pages
    are freed (the file removed): the kernel's own threads too, whose writeback the
    hinting thread starts with the window, and the freeing of the pages that a file
    without it leaves cached (else reclaimed later, under memory pressure)."""
    import resource

    from gear_vib_node.recording import pagecache
    from gear_vib_node.recording.mcapfile import McapFileWriter
    from gear_vib_node.runtime.pipeline import StreamMessages

    p, made, _ = default_chunks(40)
    messages = StreamMessages(p, 0)
    batches = [[bytes(m.data) for m in messages.chunk(c)] for c in made]
    mb = sum(len(d) for d in batches[0]) / 1e6
    tail = min(1000, chunks)
    kinds = {"window": pagecache.WINDOW_BYTES, "no window": 0}
    costs: dict[str, list[tuple[float, ...]]] = {k: [] for k in kinds}
    tick = os.sysconf("SC_CLK_TCK")

    def system_s() -> tuple[float, float]:
        return (resource.getrusage(resource.RUSAGE_THREAD).ru_stime,
                resource.getrusage(resource.RUSAGE_SELF).ru_stime)

    def machine_s() -> float:  # every CPU's system, irq and softirq time (/proc/stat)
        fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()
        return sum(int(fields[k]) for k in (3, 6, 7)) / tick

    for _ in range(repeats):
        for key, window in kinds.items():
            path = tmp / "long.mcap"
            os.sync()
            with open(path, "wb", buffering=0) as fh:
                w = McapFileWriter(fh, 256 * 1024, "none", cache_window=window)
                w.start()
                ids = [w.register_channel(f"/{i}", "cdr", 0) for i in range(len(batches[0]))]
                s0, m0 = system_s(), machine_s()
                for i in range(chunks):
                    if i == chunks - tail:
                        s1 = system_s()
                    for cid, data in zip(ids, batches[i % len(batches)], strict=False):
                        w.add_message(cid, i * 50_000_000, data, i * 50_000_000)
                w.finish()
                pagecache.drain()
                s2 = system_s()
            os.sync()
            path.unlink()
            costs[key].append(((s2[0] - s0[0]) / chunks, (s2[0] - s1[0]) / tail,
                               (s2[1] - s0[1]) / chunks, (machine_s() - m0) / chunks))

    def ms(v: list[tuple[float, ...]], i: int) -> float:
        return 1e3 * statistics.median(c[i] for c in v)

    out = [f"{key}: the writer {ms(v, 0):.2f} ms over the file, {ms(v, 1):.2f} ms over its "
           f"last {tail} chunks; the process {ms(v, 2):.2f} ms; the machine {ms(v, 3):.2f} ms"
           for key, v in costs.items()]
    return (f"kernel CPU per chunk writing {chunks * mb / 1e3:.1f} GB uncompressed "
            f"({mb:.2f} MB a chunk, median of {repeats} alternating): {'; '.join(out)}")


def summary_bytes_per_minute(tmp: Path, seconds: float) -> float:
    """Bytes of the summary topic's messages per simulated minute, in a zstd file."""
    from mcap.reader import make_reader

    f = tmp / "summary.mcap"
    offline_file(f, seconds)
    with open(f, "rb") as fh:
        stats = make_reader(fh).get_summary()
    ids = [cid for cid, ch in stats.channels.items() if ch.topic == "/summary"]
    n = sum(stats.statistics.channel_message_counts.get(cid, 0) for cid in ids)
    # every summary message has the same size: read one
    with open(f, "rb") as fh:
        one = next(m for _, _, m in make_reader(fh).iter_messages(topics=["/summary"]))
    return n * len(one.data) / seconds * 60


def shares_line(tmp: Path, rounds: int) -> str:
    """The node's throughput at factor 0 against the bare solver's, without recording
    and recording at the defaults, each in ``rounds`` windows of 3 s alternating with
    the bare solver's (bench_node.node_share: the host's drifts cancel within a round,
    where the runs above take them between rounds), and the loss they give."""
    shares = {}
    for key, sets in (("without recording", ()),
                      ("recording (zstd, the defaults)",
                       ("record.enabled=true", f"record.path={tmp / 'share'}"))):
        os.sync()
        try:
            shares[key] = node_share(rounds, 3.0, *sets)
        finally:
            shutil.rmtree(tmp / "share", ignore_errors=True)
    plain, recording = (s["share"] for s in shares.values())
    return (f"node at factor 0 against the bare solver, over {rounds} windows of 3 s "
            "alternating with its own: " + ", ".join(
                f"{100 * s['share']:.0f} % ({s['node_rate']:.1f}x against "
                f"{s['bare_rate']:.1f}x) {key}" for key, s in shares.items())
            + f": loss {100 * (1 - recording / plain):.1f} %")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fast-s", type=float, default=8.0, help="wall s per factor-0 run")
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated s for files")
    ap.add_argument("--pairs", type=int, default=3, help="with/without runs to alternate")
    ap.add_argument("--baseline", help="a commit to compare the recording node with")
    ap.add_argument("--rounds", type=int, default=8,
                    help="node windows alternating with the bare solver's (node_share)")
    args = ap.parse_args()
    if args.rounds < 2:
        ap.error(f"--rounds {args.rounds}: at least 2 (windows to alternate)")
    if args.baseline:
        from bench_speed import baseline_worktree

        try:  # a bad commit is told now, not after the other measurements
            baseline_worktree(args.baseline)
        except ValueError as exc:
            ap.error(str(exc))
    require_loopback_only("bench_recording")
    import rclpy

    rclpy.init()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        try:
            print("gear_vib_node recording benchmark (defaults: zstd level -5, 256 KiB chunks)")
            sets = {"plain": ()} | {key: ("record.enabled=true", f"record.path={tmp / key}",
                                          f"record.compression={comp}",
                                          f"record.compress_min_saving={saving}")
                                    for key, (comp, saving) in RECORDINGS.items()}
            runs: dict[str, list[float]] = {k: [] for k in sets}
            cpu: dict[str, list[dict[str, float]]] = {k: [] for k in sets}
            waited: dict[str, list[dict[str, float]]] = {k: [] for k in sets}
            for _ in range(args.pairs):  # alternate, so drifts in machine load cancel
                for key, options in sets.items():
                    threads: dict[str, float] = {}
                    waits: dict[str, float] = {}
                    runs[key].append(fresh_run(args.fast_s, tmp / key, *options,
                                               threads=threads, waits=waits))
                    cpu[key].append(threads)
                    waited[key].append(waits)
            p = statistics.median(runs["plain"])
            for key in RECORDINGS:
                # each run against the plain one of its round: the machine's drifts cancel
                ratio = statistics.median(r / q for r, q in zip(runs[key], runs["plain"],
                                                                 strict=True))
                print(f"node at factor 0 (median of {args.pairs} alternating rounds): "
                      f"{p:.1f}x without recording, {statistics.median(runs[key]):.1f}x "
                      f"recording ({key}): loss {100 * (1 - ratio):.1f} %")
            print("  CPU per chunk by thread, ms (median of the rounds): " + "; ".join(
                f"{key}: {thread_cpu_line(cpu[key])}" for key in sets))
            # runnable, yet no core free: the chunk's work of every thread (and the
            # subscriber's, and the kernel's writeback) is more than two cores hold
            print("  waiting for a CPU per chunk by thread, ms (run queue): " + "; ".join(
                f"{key}: {thread_cpu_line(waited[key])}" for key in sets if waited[key][0]))
            print(shares_line(tmp, args.rounds), flush=True)
            viewing_cost(tmp, args)
            if args.baseline:
                print(against_baseline(args.baseline, tmp, args), flush=True)
        finally:
            rclpy.shutdown()
        print(f"summary topic: {summary_bytes_per_minute(tmp, args.seconds) / 1e6:.2f} MB "
              "per simulated minute of payload (before compression)")
        print(summary_cpu_share())
        print(writer_cpu(tmp))
        print(long_write_kernel(tmp), flush=True)
        for key, (comp, saving) in FILE_KINDS.items():
            f = tmp / "size.mcap"
            offline_file(f, args.seconds, f"record.compression={comp}",
                         f"record.compress_min_saving={saving}")
            per_min = f.stat().st_size / args.seconds * 60
            print(f"{key:15s}: {per_min / 1e6:7.1f} MB per simulated minute; loader "
                  f"{loader_mb_s(f):6.0f} MB/s of file")
            f.unlink()


if __name__ == "__main__":
    main()
