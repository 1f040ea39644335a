"""One MCAP file written the way a recorder needs it: cheap to append to, readable after a crash.

Split in two halves so that the caller's thread does the least:

- :class:`ChunkBuilder` (caller's thread): a message is one ``struct.pack`` and a ``bytearray``
  append, plus its entry in the per-channel message index (MCAP spec: Message record, opcode
  0x05). No per-message objects, which is what makes the ``mcap`` package's ``Writer`` cost
  several times more per message.
- :class:`McapFile` (writer thread): compresses closed chunks (zstd, lz4 or none, as rosbag2's
  MCAP storage offers), writes them with their message indexes, and at the end the summary
  section (schemas, channels, statistics, chunk and metadata indexes, summary offsets) and a
  footer whose ``summary_crc`` covers it. The rarely written records use the ``mcap`` package's
  record classes.

Schemas and channels are top-level records (not inside chunks): a reader that meets a damaged
chunk still knows every channel of the chunks after it.

After every :meth:`McapFile.flush` the file on disk ends with a provisional Footer (no summary)
and the closing magic, written in the same ``pwrite`` as the new data and overwritten by the next
one, so a recording killed at any moment is a valid MCAP file without summary up to its last
flush.
"""
from __future__ import annotations

import os
import struct
import zlib
from pathlib import Path
from typing import Mapping

import lz4.frame
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.records import (Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, MessageIndex,
                          Metadata, MetadataIndex, Schema, Statistics, SummaryOffset)

MAGIC = b"\x89MCAP0\r\n"
COMPRESSIONS = ("zstd", "lz4", "none")
_MESSAGE = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, log, publish
_MESSAGE_FIXED = 2 + 4 + 8 + 8
_FOOTER = struct.Struct("<BQQQ")  # opcode, length, summary_start, summary_offset_start
#: A Footer without summary (summary_start = 0) followed by the closing magic.
PROVISIONAL_END = _FOOTER.pack(0x02, 20, 0, 0) + struct.pack("<I", 0) + MAGIC
_ZSTD_LEVEL = 1  # rosbag2's MCAP "zstd_fast"-like: the recorder must keep up first


class ChunkBuilder:
    """The uncompressed records of the chunk being filled, with its message index."""

    __slots__ = ("buffer", "index", "start_ns", "end_ns", "count", "opened")

    def __init__(self) -> None:
        self.buffer = bytearray()
        self.index: dict[int, list[tuple[int, int]]] = {}
        self.start_ns = 0
        self.end_ns = 0
        self.count = 0
        self.opened = 0.0  # monotonic time of the first message (set by the caller)

    def add(self, channel_id: int, sequence: int, log_ns: int, publish_ns: int,
            data: bytes) -> None:
        buffer = self.buffer
        entries = self.index.get(channel_id)
        if entries is None:
            entries = self.index[channel_id] = []
        entries.append((log_ns, len(buffer)))
        buffer += _MESSAGE.pack(0x05, _MESSAGE_FIXED + len(data), channel_id, sequence, log_ns,
                                publish_ns)
        buffer += data
        if self.count == 0:
            self.start_ns = self.end_ns = log_ns
        elif log_ns < self.start_ns:
            self.start_ns = log_ns
        elif log_ns > self.end_ns:
            self.end_ns = log_ns
        self.count += 1


def _compress(data: bytes, compression: str) -> bytes:
    if compression == "zstd":
        return zstandard.ZstdCompressor(level=_ZSTD_LEVEL).compress(data)
    if compression == "lz4":
        return lz4.frame.compress(data)
    return data


class McapFile:
    """An MCAP file being written; every method but the constructor runs on one thread."""

    def __init__(self, path: Path, compression: str = "zstd") -> None:
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression {compression!r} must be one of {COMPRESSIONS}")
        self.path = Path(path)
        self.compression = "" if compression == "none" else compression
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._end = 0  # bytes of real data on disk; the provisional end follows them
        self._pending = bytearray()
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = {}
        self.message_count = 0
        self.start_ns: int | None = None
        self.end_ns = 0
        self._pending += MAGIC
        self.closed = False

    # --- records -----------------------------------------------------------------------------

    def _record(self, record: object) -> int:
        """Append one record; returns its offset in the file."""
        offset = self._end + len(self._pending)
        builder = RecordBuilder()
        record.write(builder)  # type: ignore[attr-defined]
        self._pending += builder.end()
        return offset

    def header(self, profile: str, library: str) -> None:
        self._record(Header(profile=profile, library=library))

    def schema(self, schema_id: int, name: str, encoding: str, data: bytes) -> None:
        schema = Schema(id=schema_id, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._record(schema)

    def channel(self, channel_id: int, topic: str, message_encoding: str, schema_id: int,
                metadata: Mapping[str, str]) -> None:
        channel = Channel(id=channel_id, topic=topic, message_encoding=message_encoding,
                          schema_id=schema_id, metadata=dict(metadata))
        self._channels.append(channel)
        self._record(channel)

    def metadata(self, name: str, data: Mapping[str, str]) -> None:
        start = self._end + len(self._pending)
        self._record(Metadata(name=name, metadata=dict(data)))
        self._metadata_indexes.append(MetadataIndex(
            offset=start, length=self._end + len(self._pending) - start, name=name))

    def chunk(self, chunk: ChunkBuilder) -> None:
        """Compress and append a closed chunk and its message indexes."""
        if not chunk.count:
            return
        raw = bytes(chunk.buffer)
        data = _compress(raw, self.compression)
        start = self._end + len(self._pending)
        self._record(Chunk(message_start_time=chunk.start_ns, message_end_time=chunk.end_ns,
                           uncompressed_size=len(raw), uncompressed_crc=zlib.crc32(raw),
                           compression=self.compression, data=data))
        chunk_length = self._end + len(self._pending) - start
        index_start = self._end + len(self._pending)
        offsets = {}
        for channel_id, entries in sorted(chunk.index.items()):
            offsets[channel_id] = self._end + len(self._pending)
            self._record(MessageIndex(channel_id=channel_id, records=entries))
            self._counts[channel_id] = self._counts.get(channel_id, 0) + len(entries)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=chunk.start_ns, message_end_time=chunk.end_ns,
            chunk_start_offset=start, chunk_length=chunk_length, message_index_offsets=offsets,
            message_index_length=self._end + len(self._pending) - index_start,
            compression=self.compression, compressed_size=len(data),
            uncompressed_size=len(raw)))
        self.message_count += chunk.count
        if self.start_ns is None or chunk.start_ns < self.start_ns:
            self.start_ns = chunk.start_ns
        self.end_ns = max(self.end_ns, chunk.end_ns)

    # --- disk --------------------------------------------------------------------------------

    @property
    def size(self) -> int:
        """Bytes of the file once what is pending is written."""
        return self._end + len(self._pending)

    def flush(self, final: bool = False) -> None:
        """Write what is pending followed by the provisional end (one ``pwrite``)."""
        if self._pending:
            os.pwrite(self._fd, bytes(self._pending) + (b"" if final else PROVISIONAL_END),
                      self._end)
            self._end += len(self._pending)
            self._pending.clear()

    def finish(self) -> None:
        """Data end, summary section, footer and magic; cut the provisional end off; close."""
        if self.closed:
            return
        self.flush()  # the summary must be pending as a whole for its CRC
        self._record(DataEnd(data_section_crc=0))
        summary_start = self.size
        groups = []  # (opcode, start, length)

        def group(opcode: int, records: list) -> None:
            if records:
                begin = self.size
                for record in records:
                    self._record(record)
                groups.append((opcode, begin, self.size - begin))

        group(0x03, self._schemas)
        group(0x04, self._channels)
        group(0x0B, [Statistics(
            message_count=self.message_count, schema_count=len(self._schemas),
            channel_count=len(self._channels), attachment_count=0,
            metadata_count=len(self._metadata_indexes), chunk_count=len(self._chunk_indexes),
            message_start_time=self.start_ns or 0, message_end_time=self.end_ns,
            channel_message_counts=dict(self._counts))])
        group(0x08, self._chunk_indexes)
        group(0x0D, self._metadata_indexes)
        offset_start = self.size
        for opcode, begin, length in groups:
            self._record(SummaryOffset(group_opcode=opcode, group_start=begin,
                                       group_length=length))
        # summary_crc: every byte from the summary start through summary_offset_start (the
        # summary is still pending: the last flush was before the data end)
        footer = _FOOTER.pack(0x02, 20, summary_start, offset_start)
        crc = zlib.crc32(footer, zlib.crc32(self._pending[summary_start - self._end:]))
        self._pending += footer + struct.pack("<I", crc) + MAGIC
        self.flush(final=True)
        os.ftruncate(self._fd, self._end)
        os.close(self._fd)
        self.closed = True

    def abandon(self) -> None:
        """Close the descriptor without finishing (the file stays as last flushed)."""
        if not self.closed:
            os.close(self._fd)
            self.closed = True


# Footer parsing is shared with the reader.
FOOTER_SIZE = _FOOTER.size + 4
__all__ = ["COMPRESSIONS", "ChunkBuilder", "FOOTER_SIZE", "MAGIC", "McapFile", "PROVISIONAL_END",
           "Footer"]
