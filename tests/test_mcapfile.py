"""The chunked MCAP writer (recording/mcapfile.py), checked against mcap's own readers:
records, chunk CRCs, summary, statistics and message indexes, in every compression."""

from __future__ import annotations

import io
import os
import struct
import time

import numpy as np
import pytest
from mcap.exceptions import EndOfFile
from mcap.reader import NonSeekingReader, make_reader
from mcap.records import MessageIndex
from mcap.stream_reader import CRCValidationError, StreamReader, get_chunk_data_stream

from gear_vib_node.recording import mcapfile
from gear_vib_node.recording.mcapfile import McapFileWriter

TOPICS = ("/a", "/b", "/c")


def payload(i: int, topic: str) -> bytes:
    """A message of 1-40 kB whose bytes say which it is."""
    head = f"{topic}:{i};".encode()
    return head + bytes((i * 7 + k) % 251 for k in range(1000 + (i * 3917) % 39000))


def write_file(path, compression: str, n: int = 60, chunk_size: int = 64 * 1024):
    """n messages over three channels, time going up but for one step back."""
    sent = []
    with open(path, "wb", buffering=0) as fh:
        w = McapFileWriter(fh, chunk_size, compression)
        w.start(profile="ros2", library="test")
        w.add_metadata("first", {"k": "v"})
        sid = w.register_schema("pkg/msg/T", "ros2msg", b"float64 x")
        cids = {t: w.register_channel(t, "cdr", sid, {"q": t}) for t in TOPICS[:2]}
        for i in range(n):
            if i == n // 2:  # a channel that appears mid-way
                cids[TOPICS[2]] = w.register_channel(TOPICS[2], "cdr", sid, {"q": "c"})
            topic = TOPICS[i % len(cids)]
            t = 1_000_000 * i - (500_000 if i == 7 else 0)
            data = payload(i, topic)
            w.add_message(cids[topic], t, data, t + 1, sequence=i)
            sent.append((topic, t, t + 1, i, data))
        w.add_metadata("last", {"n": str(n)})
        w.finish()
    return sent


@pytest.mark.parametrize("compression", ["none", "zstd", "lz4"])
def test_every_message_reads_back_through_the_summary_with_crcs(tmp_path, compression):
    path = tmp_path / "x.mcap"
    sent = write_file(path, compression)
    with open(path, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        got = [(ch.topic, m.log_time, m.publish_time, m.sequence, bytes(m.data))
               for _, ch, m in reader.iter_messages(log_time_order=False)]
        summary = reader.get_summary()
        assert sorted(got, key=lambda r: r[3]) == sent
        assert [m.log_time for _, _, m in reader.iter_messages(log_time_order=True)] == \
            sorted(r[1] for r in sent)
        stats = summary.statistics
        assert stats.message_count == len(sent)
        assert stats.channel_count == 3 and stats.schema_count == 1
        assert stats.metadata_count == 2
        assert stats.chunk_count == len(summary.chunk_indexes) >= 5
        assert stats.message_start_time == min(r[1] for r in sent)
        assert stats.message_end_time == max(r[1] for r in sent)
        per_topic = [sum(r[0] == t for r in sent) for t in TOPICS]
        assert stats.channel_message_counts == dict(zip((1, 2, 3), per_topic, strict=True))
        assert {c.topic: c.metadata for c in summary.channels.values()} == {
            "/a": {"q": "/a"}, "/b": {"q": "/b"}, "/c": {"q": "c"}}
        assert {ci.compression for ci in summary.chunk_indexes} == {
            mcapfile.MCAP_COMPRESSION[compression]}
        names = [m.name for m in reader.iter_metadata()]
        assert names == ["first", "last"]


def chunk_messages(raw: bytes, ci) -> dict[int, tuple[int, int]]:
    """{offset in the chunk's records: (channel id, log time)} of every message in the
    chunk that ``ci`` indexes, read from the records themselves."""
    chunk = next(StreamReader(io.BytesIO(raw[ci.chunk_start_offset:
                                             ci.chunk_start_offset + ci.chunk_length]),
                              skip_magic=True, emit_chunks=True).records)
    stream, size = get_chunk_data_stream(chunk, validate_crc=True)
    records = stream.read(size)
    out = {}
    pos = 0
    while pos < size:
        opcode, length = struct.unpack_from("<BQ", records, pos)
        if opcode == 0x05:
            cid, _, log_time = struct.unpack_from("<HIQ", records, pos + 9)
            out[pos] = (cid, log_time)
        pos += 9 + length
    return out


def test_message_indexes_point_at_their_messages(tmp_path):
    """Each chunk's message index gives, per channel, the log time and the offset of
    every message of that channel inside the chunk's records."""
    path = tmp_path / "x.mcap"
    write_file(path, "zstd")
    raw = path.read_bytes()
    with open(path, "rb") as fh:
        summary = make_reader(fh).get_summary()
    checked = 0
    for ci in summary.chunk_indexes:
        at = chunk_messages(raw, ci)
        indexed = {}
        for cid, offset in ci.message_index_offsets.items():
            index = next(StreamReader(io.BytesIO(raw[offset:]), skip_magic=True).records)
            assert isinstance(index, MessageIndex) and index.channel_id == cid
            indexed.update({o: (cid, t) for t, o in index.records})
        assert indexed == at  # every message indexed, and nothing else
        checked += len(at)
    assert checked == 60


def test_a_damaged_chunk_fails_its_crc(tmp_path):
    path = tmp_path / "x.mcap"
    sent = write_file(path, "none")
    raw = bytearray(path.read_bytes())
    at = raw.find(sent[3][4][:20])  # inside the fourth message's bytes
    raw[at + 100] ^= 0xFF
    with pytest.raises(CRCValidationError):
        list(NonSeekingReader(io.BytesIO(bytes(raw)), validate_crcs=True).iter_messages())


def test_a_file_cut_short_keeps_its_complete_chunks(tmp_path):
    """What a killed writer leaves: every chunk written before the cut reads back."""
    path = tmp_path / "x.mcap"
    sent = write_file(path, "none")
    raw = path.read_bytes()
    with open(path, "rb") as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes
    whole = sum(len(chunk_messages(raw, ci)) for ci in chunks[:3])
    cut = chunks[3].chunk_start_offset + chunks[3].chunk_length // 2
    got = []
    with pytest.raises(EndOfFile):  # the torn chunk
        for _, ch, m in NonSeekingReader(io.BytesIO(raw[:cut]),
                                         validate_crcs=True).iter_messages(
                log_time_order=False):
            got.append((ch.topic, m.sequence))
    assert got == [(r[0], r[3]) for r in sent[:whole]]


def test_short_writes_go_on_where_they_stopped(tmp_path, monkeypatch):
    """writev may write less than asked (a signal, a nearly full disk): the rest follows,
    and the file is the same as one written whole."""
    whole = tmp_path / "whole.mcap"
    write_file(whole, "none", n=12)
    real = os.writev

    def short(fd, pieces):
        total = sum(len(p) for p in pieces)
        if total < 3:
            return real(fd, pieces)
        return os.write(fd, b"".join(bytes(p) for p in pieces)[:total // 3])

    monkeypatch.setattr(mcapfile.os, "writev", short)
    cut = tmp_path / "short.mcap"
    write_file(cut, "none", n=12)
    assert cut.read_bytes() == whole.read_bytes()


def test_an_unknown_compression_is_refused(tmp_path):
    with open(tmp_path / "x.mcap", "wb", buffering=0) as fh, \
            pytest.raises(ValueError, match="compression 'gzip'; allowed: zstd, lz4, none"):
        McapFileWriter(fh, 1024, "gzip")


def test_compression_goes_where_it_pays(tmp_path):
    """With min_saving, a channel of random bytes goes into uncompressed chunks and a
    compressible one into zstd chunks; a channel whose content turns compressible is
    judged afresh at its next trial; every message reads back, CRCs and order intact.
    With min_saving 0 every chunk is compressed."""
    path = tmp_path / "x.mcap"
    rng = np.random.default_rng(1)
    n = 3 * mcapfile.TRIAL_EVERY
    sent = []
    with open(path, "wb", buffering=0) as fh:
        w = McapFileWriter(fh, 16 * 1024, "zstd", min_saving=0.1)
        w.start()
        sid = w.register_schema("pkg/msg/T", "ros2msg", b"float64 x")
        noise, plain, turns = (w.register_channel(t, "cdr", sid) for t in ("/n", "/p", "/t"))
        for i in range(n):
            t = 1000 * i
            turned = i >= mcapfile.TRIAL_EVERY  # /t: random, then zeros
            for cid, data in ((noise, rng.bytes(4000)), (plain, bytes(4000)),
                              (turns, bytes(4000) if turned else rng.bytes(4000))):
                w.add_message(cid, t, data, t, sequence=i)
                sent.append((cid, t, data))
        w.finish()
    with open(path, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        got = [(ch.id, m.log_time, bytes(m.data))
               for _, ch, m in reader.iter_messages(log_time_order=False)]
        chunks = reader.get_summary().chunk_indexes
    assert sorted(got, key=lambda r: r[1]) == sorted(sent, key=lambda r: r[1])
    for cid in (noise, plain, turns):  # each channel's messages in order in the file
        times = [t for c, t, _ in got if c == cid]
        assert times == sorted(times) and len(times) == n
    kinds: dict[tuple[int, str], int] = {}
    for ci in chunks:
        for cid in ci.message_index_offsets:
            kinds[cid, ci.compression] = kinds.get((cid, ci.compression), 0) + 1
    assert (noise, "zstd") not in kinds and kinds[noise, ""] > 0
    assert (plain, "") not in kinds and kinds[plain, "zstd"] > 0
    assert kinds[turns, ""] > 0 and kinds[turns, "zstd"] > 0
    # /t is judged compressible at its second trial: exactly its first TRIAL_EVERY
    # messages are in uncompressed chunks
    whole = path.read_bytes()
    raw_times = [t for ci in chunks if ci.compression == ""
                 for c, t in chunk_messages(whole, ci).values() if c == turns]
    assert sorted(raw_times) == [1000 * i for i in range(mcapfile.TRIAL_EVERY)]

    path0 = tmp_path / "all.mcap"
    with open(path0, "wb", buffering=0) as fh:
        w = McapFileWriter(fh, 16 * 1024, "zstd", min_saving=0.0)
        w.start()
        sid = w.register_schema("pkg/msg/T", "ros2msg", b"float64 x")
        cid = w.register_channel("/n", "cdr", sid)
        for i in range(40):
            w.add_message(cid, i, rng.bytes(4000), i)
        w.finish()
    with open(path0, "rb") as fh:
        assert {ci.compression for ci in make_reader(fh).get_summary().chunk_indexes} == {
            "zstd"}


def test_the_fast_levels_use_a_small_hash_table_and_the_others_zstd_own():
    """At the fast (negative) levels the frames are zstd's for a 2^FAST_HASH_LOG table:
    ordinary frames, decoded by any reader; at level 0 (zstd's default) and above, byte
    for byte zstd's own."""
    import zstandard

    # doubles like the tachometer's: time beside a two-level signal
    t = np.arange(40000) / 51200.0
    data = np.column_stack([t, 5.0 * (np.sin(2 * np.pi * 600 * t) > 0)]).tobytes()
    for level in (-7, -5, -1):
        small = zstandard.ZstdCompressionParameters.from_level(
            level, hash_log=mcapfile.FAST_HASH_LOG)
        frame = mcapfile._compressor("zstd", level)(data)
        assert frame == zstandard.ZstdCompressor(compression_params=small).compress(data)
        assert frame != zstandard.ZstdCompressor(level=level).compress(data)
        assert zstandard.ZstdDecompressor().decompress(frame) == data
    for level in (0, 1, 3, 19):
        assert mcapfile._compressor("zstd", level)(data) == zstandard.ZstdCompressor(
            level=level).compress(data)


def test_a_saving_outside_0_to_1_is_refused(tmp_path):
    with open(tmp_path / "x.mcap", "wb") as fh, pytest.raises(ValueError, match="min_saving"):
        McapFileWriter(fh, 1024, "zstd", min_saving=1.5)


def resident_bytes(path) -> int:
    """Bytes of ``path`` in the page cache (mincore over a private mapping of it)."""
    import ctypes
    import mmap

    size = path.stat().st_size
    page = os.sysconf("SC_PAGE_SIZE")
    libc = ctypes.CDLL(None, use_errno=True)
    libc.mincore.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p]
    with open(path, "rb") as fh:
        mm = mmap.mmap(fh.fileno(), size, access=mmap.ACCESS_COPY)
    try:
        start = ctypes.c_char.from_buffer(mm)
        vec = (ctypes.c_ubyte * ((size + page - 1) // page))()
        if libc.mincore(ctypes.addressof(start), size, vec) != 0:
            pytest.skip(f"mincore: {os.strerror(ctypes.get_errno())}")
        del start  # the mapping may close once no ctypes object points into it
        return page * sum(v & 1 for v in vec)
    finally:
        mm.close()


def write_long(path, window: int, windows: int = 12, pause_s: float = 0.05) -> bytes:
    """``windows`` windows of 1 MB messages, uncompressed, pausing after each window so
    that its writeback (asked for by the hint) can finish: what a stream's pace allows.
    Returns the bytes of every message, in order."""
    from gear_vib_node.recording import pagecache

    rng = np.random.default_rng(5)
    sent = []
    with open(path, "wb", buffering=0) as fh:
        w = McapFileWriter(fh, 256 * 1024, "none", cache_window=window)
        w.start()
        cid = w.register_channel("/x", "cdr", 0)
        for i in range(windows * 4):
            data = rng.bytes(1 << 20)
            w.add_message(cid, i, data, i)
            sent.append(data)
            if i % 4 == 3:
                time.sleep(pause_s)
        w.finish()
    pagecache.drain()
    return b"".join(sent)


@pytest.mark.skipif(not hasattr(os, "posix_fadvise"), reason="no posix_fadvise here")
def test_a_long_file_keeps_about_two_windows_in_the_page_cache(tmp_path):
    """The writer asks the kernel to write out and drop what lies two windows behind
    (pagecache.py): of 48 MB written with a 4 MB window, little stays cached; without
    the window nearly all of it does. The file is whole either way."""
    window = 4 << 20
    kept = tmp_path / "kept.mcap"
    write_long(kept, 0)
    if resident_bytes(kept) < 40 << 20:
        pytest.skip("this file system or memory does not keep written pages cached")
    streamed = tmp_path / "streamed.mcap"
    sent = write_long(streamed, window)
    assert resident_bytes(streamed) <= 4 * window
    with open(streamed, "rb") as fh:
        got = b"".join(bytes(m.data) for _, _, m in
                       make_reader(fh, validate_crcs=True).iter_messages())
    assert got == sent


def test_each_hint_writes_out_the_newest_window_and_drops_the_one_before(tmp_path,
                                                                        monkeypatch):
    """A hint is given each time a window more is written; hint k covers the file from
    where hint k-1's newest window began to where the writing is: every byte is hinted
    once to start its writeback and once more, a window later, to be dropped."""
    from gear_vib_node.recording import pagecache

    hints = []
    monkeypatch.setattr(pagecache, "_hint", lambda fd, start, n: hints.append((start, n)))
    ends = list(range(100, 10_000, 350))
    with open(tmp_path / "x.bin", "wb", buffering=0) as fh:
        s = pagecache.StreamedOut(fh.fileno(), 100, window=1000)
        for end in ends:
            s.advance(end)
        pagecache.drain()
    hinted = [100] + [start + n for start, n in hints]  # E_0 (the start), E_1, ...
    # a hint once a window more is written, at the first end past it; the last one
    # less than a window before the end
    assert ends[-1] - hinted[-1] < 1000
    assert all(e in ends for e in hinted)
    assert all(1000 <= e2 - e1 < 1000 + 350 for e1, e2 in zip(hinted, hinted[1:],
                                                             strict=False))
    assert [start for start, _ in hints] == [100, *hinted[:-2]]


def test_a_pipe_takes_no_hints(tmp_path):
    from gear_vib_node.recording import pagecache

    r, w = os.pipe()
    try:
        s = pagecache.StreamedOut(w, 0, window=16)
        assert not s.enabled
        s.advance(1 << 20)  # nothing to hint, nothing raised
    finally:
        os.close(r)
        os.close(w)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork here")
def test_a_forked_child_gives_its_own_hints(tmp_path):
    """A child forked after the parent's hinting thread started (a worker pool) starts
    one of its own: its hints reach the kernel, and waiting for them ends."""
    from gear_vib_node.recording import pagecache

    write_long(tmp_path / "parent.mcap", 1 << 20, windows=2, pause_s=0.0)  # thread up
    pid = os.fork()
    if pid == 0:  # the child: exit status 0 once its own hints are drained
        code = 1
        try:
            write_long(tmp_path / "child.mcap", 1 << 20, windows=3, pause_s=0.0)
            pagecache.drain()
            code = 0
        finally:
            os._exit(code)
    deadline = time.monotonic() + 30.0
    while (done := os.waitpid(pid, os.WNOHANG))[0] == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    if done[0] == 0:
        os.kill(pid, 9)
        os.waitpid(pid, 0)
        pytest.fail("the forked child's hints never reached the kernel: it hung in drain")
    assert os.WIFEXITED(done[1]) and os.WEXITSTATUS(done[1]) == 0
    assert (tmp_path / "child.mcap").stat().st_size > 12 << 20
