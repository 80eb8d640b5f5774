"""A chunked MCAP file writer for the stream's hot path: the bytes of every message go to
the file by reference, never through Python buffers.

mcap's own Writer copies each message into a BytesIO chunk buffer, copies the buffer out
to compress or checksum it, copies the chunk record into a second buffer and that into
the file's buffer: four passes over 12 MB per simulated second at the defaults, each with
the interpreter lock held, which the node's publishing thread needs too. Here a chunk is
a list of pieces (record headers and the messages' own bytes objects):

- uncompressed, its CRC-32 is chained over the pieces and ``os.writev`` hands them to the
  kernel in one call, both without the lock (zlib-ng and the system call release it);
- compressed (zstd at the chosen level, or lz4), the pieces are joined once for the
  compressor.

Compression goes where it pays (``min_saving``): simulated doubles compress unevenly (at
zstd -5 the tachometer's levels by 7x, the mesh forces by 1.5x, the DTE, accelerations
and spectrum by 1.07-1.08x), and compressing costs 0.6-1.2 ms of CPU per MB (by host)
whatever it saves; at the fast levels zstd's hash table is cut to stay in the CPU cache
(FAST_HASH_LOG). A trial compression of one message in TRIAL_EVERY of each channel tells
whether the channel saves at least ``min_saving`` of its bytes; the messages of those
that do not go into uncompressed chunks (a chunk holds one kind or the other, and the
recorder adds a batch's compressed kind first so that chunks stay in time order).

The file is the one mcap's Writer makes, but for where schemas and channels sit: here in
the data section, each before the first chunk that uses it (the specification allows
either). Everything else is written with mcap's own record classes: the header, metadata,
message indexes after each chunk, and a summary with schemas, channels, statistics,
chunk and metadata indexes and summary offsets, its CRC in the footer. After each chunk
the file is complete up to that chunk: a killed writer leaves every finished chunk
readable (records are written to the file descriptor, with no buffer in between). What
is written leaves the page cache about two windows behind (pagecache.StreamedOut).
"""

from __future__ import annotations

import os
import struct
from collections import defaultdict
from typing import IO

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from zlib_ng.zlib_ng import crc32  # zlib's CRC-32, 3-4x as fast here (5.4 against 1.9 GB/s)

from gear_vib_node.recording.pagecache import WINDOW_BYTES, StreamedOut

MAGIC = b"\x89MCAP0\r\n"
MCAP_COMPRESSION = {"zstd": "zstd", "lz4": "lz4", "none": ""}  # parameter -> MCAP's name
# a Message record's header: opcode, record length, channel id, sequence, log and
# publish time
_MESSAGE = struct.Struct("<BQHIQQ")
_MESSAGE_FIXED = _MESSAGE.size - 9  # the fields after opcode and length
# a Chunk record up to its records: opcode, length, start and end time, uncompressed size
# and CRC, then the compression name and the records' length around it
_CHUNK_HEAD = struct.Struct("<BQQQQI")
_IOV_MAX = 1024  # pieces per writev (Linux's limit)
# messages of a channel between two trial compressions of one of them: the trials cost
# 1/64 of compressing the channel, and a channel whose content changes (a fault, a
# speed change) is judged afresh within 64 messages (3.2 s of samples at the defaults)
TRIAL_EVERY = 64
# log2 of the entries of zstd's hash table at its fast (negative) levels: 2^10 (4 KiB)
# stay in the L1 cache beside the data being compressed, where zstd's own 2^13 (32 KiB)
# fill it
FAST_HASH_LOG = 10


def _write_all(fd: int, pieces: list) -> int:
    """Write every piece, in order, to ``fd`` (writev, without the interpreter lock);
    returns the bytes written. A short write goes on from where it stopped; a failing
    one (a full disk) raises OSError."""
    total = 0
    for i in range(0, len(pieces), _IOV_MAX):
        batch = pieces[i:i + _IOV_MAX]
        n = os.writev(fd, batch)
        total += n
        if n < sum(len(p) for p in batch):  # rare: the rest in one piece
            rest = memoryview(b"".join(batch))[n:]
            while rest:
                k = os.write(fd, rest)
                total += k
                rest = rest[k:]
    return total


class McapFileWriter:
    """Writes one chunked MCAP file to an open binary file (written through its
    descriptor). The subset of mcap.writer.Writer's interface the recorder uses."""

    def __init__(self, fh: IO[bytes], chunk_size: int, compression: str = "zstd",
                 zstd_level: int = -5, min_saving: float = 0.0,
                 cache_window: int = WINDOW_BYTES):
        if compression not in MCAP_COMPRESSION:
            raise ValueError(f"compression {compression!r}; allowed: "
                             f"{', '.join(MCAP_COMPRESSION)}")
        if not 0.0 <= min_saving <= 1.0:
            raise ValueError(f"min_saving {min_saving!r}; allowed: 0 to 1")
        fh.flush()
        self._fd = fh.fileno()
        self._offset = fh.tell()
        self._cache = StreamedOut(self._fd, self._offset, cache_window)
        self.chunk_size = chunk_size
        self._name = MCAP_COMPRESSION[compression].encode()  # as the chunk records spell it
        self._compress = _compressor(compression, zstd_level)
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: defaultdict[int, int] = defaultdict(int)  # messages per channel
        self.min_saving = min_saving
        self._trials: dict[int, tuple[int, bool]] = {}  # channel -> (judged, compressed)
        self._packing = self._compress is not None  # the kind of the chunk in progress
        self._reset_chunk()

    def packs(self, channel_id: int, data: bytes) -> bool:
        """Whether this message of the channel goes into a compressed chunk: with a
        compressor, when the channel's latest trial (this message, every TRIAL_EVERY-th
        of the channel) saved at least ``min_saving`` of its bytes. Call it once per
        message, in order."""
        if self._compress is None:
            return False
        if self.min_saving <= 0.0:
            return True
        seen, packed = self._trials.get(channel_id, (0, True))
        if seen % TRIAL_EVERY == 0:
            packed = len(self._compress(data)) <= (1.0 - self.min_saving) * len(data)
        self._trials[channel_id] = (seen + 1, packed)
        return packed

    # ---- the chunk in progress ---------------------------------------------------------
    def _reset_chunk(self) -> None:
        self._pieces: list = []
        self._size = 0  # bytes of records in the chunk
        self._indexes: dict[int, list[tuple[int, int]]] = {}
        self._chunk_start = 0
        self._chunk_end = 0

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int,
                    sequence: int = 0, packed: bool | None = None) -> None:
        """Add one message to the chunk in progress; write the chunk once it is full, or
        first when the message is of the other kind (``packed``: into a compressed
        chunk; None: as ``packs`` says)."""
        if packed is None:
            packed = self.packs(channel_id, data)
        packed = packed and self._compress is not None
        if packed != self._packing:
            self._write_chunk()
            self._packing = packed
        if not self._pieces:
            self._chunk_start = self._chunk_end = log_time
        else:
            self._chunk_start = min(self._chunk_start, log_time)
            self._chunk_end = max(self._chunk_end, log_time)
        self._indexes.setdefault(channel_id, []).append((log_time, self._size))
        self._pieces.append(_MESSAGE.pack(Opcode.MESSAGE, _MESSAGE_FIXED + len(data),
                                          channel_id, sequence, log_time, publish_time))
        self._pieces.append(data)
        self._size += _MESSAGE.size + len(data)
        self._counts[channel_id] += 1
        if self._size > self.chunk_size:
            self._write_chunk()

    def _write_chunk(self) -> None:
        """The chunk record and its message indexes, then a fresh chunk."""
        if not self._pieces:
            return
        name = self._name if self._packing else b""
        if not self._packing:
            crc = 0
            for p in self._pieces:
                crc = crc32(p, crc)
            body = self._pieces
            stored = self._size
        else:
            raw = b"".join(self._pieces)
            crc = crc32(raw)
            body = [self._compress(raw)]
            stored = len(body[0])
        length = 8 + 8 + 8 + 4 + 4 + len(name) + 8 + stored
        head = (_CHUNK_HEAD.pack(Opcode.CHUNK, length, self._chunk_start, self._chunk_end,
                                 self._size, crc)
                + struct.pack("<I", len(name)) + name + struct.pack("<Q", stored))
        start = self._offset
        self._write([head, *body])
        index = ChunkIndex(
            message_start_time=self._chunk_start, message_end_time=self._chunk_end,
            chunk_start_offset=start, chunk_length=self._offset - start,
            message_index_offsets={}, message_index_length=0,
            compression=name.decode(), compressed_size=stored,
            uncompressed_size=self._size)
        builder = RecordBuilder()
        index_start = self._offset
        for cid, records in self._indexes.items():
            index.message_index_offsets[cid] = index_start + builder.count
            MessageIndex(channel_id=cid, records=records).write(builder)
        index.message_index_length = builder.count
        self._write_records(builder)
        self._chunk_indexes.append(index)
        self._reset_chunk()

    def _write(self, pieces: list) -> None:
        """Append ``pieces`` to the file, keeping the page cache to its window."""
        self._offset += _write_all(self._fd, pieces)
        self._cache.advance(self._offset)

    def _write_records(self, builder: RecordBuilder) -> int:
        """Write what ``builder`` holds at the current offset; returns where it began."""
        start = self._offset
        data = builder.end()
        if data:
            self._write([data])
        return start

    # ---- records outside chunks -------------------------------------------------------
    def start(self, profile: str = "", library: str = "") -> None:
        """The magic and the header."""
        builder = RecordBuilder()
        Header(profile=profile, library=library).write(builder)
        self._write([MAGIC, builder.end()])

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """A schema record in the data section; returns its id (1, 2, ...)."""
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._top_level(schema)
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: dict[str, str] | None = None) -> int:
        """A channel record in the data section; returns its id (1, 2, ...)."""
        channel = Channel(id=len(self._channels) + 1, topic=topic,
                          message_encoding=message_encoding, schema_id=schema_id,
                          metadata=dict(metadata or {}))
        self._channels.append(channel)
        self._top_level(channel)
        return channel.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """A metadata record, indexed in the summary."""
        self._write_chunk()  # after the messages before it, as mcap's Writer orders them
        builder = RecordBuilder()
        Metadata(name=name, metadata=data).write(builder)
        length = builder.count
        start = self._write_records(builder)
        self._metadata_indexes.append(MetadataIndex(offset=start, length=length, name=name))

    def _top_level(self, record) -> None:
        """A record in the data section, between chunks: the chunk in progress is written
        first, so that no message precedes the record it needs in the file."""
        self._write_chunk()
        builder = RecordBuilder()
        record.write(builder)
        self._write_records(builder)

    # ---- the end -----------------------------------------------------------------------
    def finish(self) -> None:
        """The last chunk, the data end, the summary and the footer."""
        self._write_chunk()
        builder = RecordBuilder()
        DataEnd(data_section_crc=0).write(builder)
        self._write_records(builder)
        summary_start = self._offset
        summary = RecordBuilder()
        offsets = []
        chunks = self._chunk_indexes  # every message is in one: the file's time span
        stats = Statistics(
            message_count=sum(self._counts.values()), schema_count=len(self._schemas),
            channel_count=len(self._channels), attachment_count=0,
            metadata_count=len(self._metadata_indexes), chunk_count=len(chunks),
            message_start_time=min((c.message_start_time for c in chunks), default=0),
            message_end_time=max((c.message_end_time for c in chunks), default=0),
            channel_message_counts=dict(self._counts))
        for opcode, records in ((Opcode.SCHEMA, self._schemas),
                                (Opcode.CHANNEL, self._channels),
                                (Opcode.STATISTICS, [stats]),
                                (Opcode.CHUNK_INDEX, self._chunk_indexes),
                                (Opcode.METADATA_INDEX, self._metadata_indexes)):
            group_start = summary.count
            for r in records:
                r.write(summary)
            offsets.append(SummaryOffset(group_opcode=opcode,
                                         group_start=summary_start + group_start,
                                         group_length=summary.count - group_start))
        summary_offset_start = summary_start + summary.count
        for o in offsets:
            o.write(summary)
        data = summary.end()
        crc = crc32(data)
        crc = crc32(struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start,
                                     summary_offset_start), crc)
        footer = RecordBuilder()
        Footer(summary_start=summary_start, summary_offset_start=summary_offset_start,
               summary_crc=crc).write(footer)
        self._write([data, footer.end(), MAGIC])


def _compressor(compression: str, zstd_level: int):
    """bytes -> compressed bytes for a chunk, or None for uncompressed chunks.

    At zstd's fast (negative) levels the match finder's hash table has at most
    2^FAST_HASH_LOG entries; the frames are ordinary zstd, which every reader decodes.
    Level 0 is zstd's default level (3), and keeps its parameters as the others do."""
    if compression == "zstd":
        import zstandard

        cp = zstandard.ZstdCompressionParameters.from_level(zstd_level)
        if zstd_level < 0 and cp.hash_log > FAST_HASH_LOG:
            cp = zstandard.ZstdCompressionParameters.from_level(zstd_level,
                                                                hash_log=FAST_HASH_LOG)
        return zstandard.ZstdCompressor(compression_params=cp).compress
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.compress
    return None
