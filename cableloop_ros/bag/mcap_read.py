"""One MCAP file read record by record, reporting what is damaged instead of stopping there.

Two ways through a file (MCAP specification: records, chunks, summary section):

- **indexed**, when the file ends with a footer whose summary section passes its CRC: schemas
  and channels from the summary, every chunk read at the offset its Chunk Index gives. A chunk
  that does not decode, or whose ``uncompressed_crc`` does not match, is *damaged*: its time
  range and (from its Message Index records, when they are intact) its message count are known.
- **linear**, otherwise (a recording cut short, a damaged summary): records in file order. After
  an unreadable record the reader *resynchronises* on the next offset where a record parses with
  self-consistent lengths (a chunk must also decode and pass its CRC), so one damaged chunk
  costs that chunk, not the rest of the file. A record running past the end of the file is a
  file cut short (``truncated``), not damage.

Chunks written without a CRC (``uncompressed_crc == 0``) can only be checked by decoding them;
they are counted as *unverified*.
"""
from __future__ import annotations

import io
import mmap
import re
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import lz4.frame
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.records import (Channel, ChunkIndex, Header, MessageIndex, Metadata, MetadataIndex,
                          Schema, Statistics)

from cableloop_sim.errors import BagError

MAGIC = b"\x89MCAP0\r\n"
_U64 = struct.Struct("<Q")
_U32 = struct.Struct("<I")
_RECORD = struct.Struct("<BQ")  # opcode, length
_MESSAGE = struct.Struct("<HIQQ")  # channel, sequence, log time, publish time
_CHUNK_HEAD = struct.Struct("<QQQI")  # start, end, uncompressed size, uncompressed crc
_FOOTER_SIZE = 9 + 8 + 8 + 4
_KNOWN_OPCODES = frozenset(range(0x01, 0x10))
_MAX_CHUNK = 1 << 32  # a larger uncompressed size is a damaged field, not a chunk
_RESYNC = re.compile(rb"[\x03\x04\x06\x0c\x0f]")

#: (channel id, sequence, log time, publish time, data) of one message.
RawMessage = tuple[int, int, int, int, bytes]


class _Unreadable(Exception):
    """A record whose bytes are there but do not make sense."""


@dataclass
class Damage:
    """An unreadable region of an MCAP file."""

    file: Path
    offset: int  # first byte of the region
    end: int  # the byte after it
    chunks: int  # chunks known to be in it (0: only other records)
    start_ns: int | None  # log-time bounds of what is lost (chunk index, chunk header or the
    end_ns: int | None  # readable neighbours), None where nothing bounds it
    messages: int | None  # messages lost, when a message index tells
    reason: str


@dataclass
class FileReport:
    """How reading one file went."""

    path: Path
    size: int
    indexed: bool = False  # read through a valid summary
    footer: bool = False  # the file ends with a footer and the closing magic
    summary: bool = False  # ... with a summary section that passed its CRC
    summary_problem: str | None = None
    truncated: str | None = None  # why the file ends early (cut short), if it does
    chunks: int = 0  # chunks found, readable or not
    chunks_unverified: int = 0  # readable chunks without a CRC
    messages: int = 0  # messages read
    unknown_channel: int = 0  # messages on a channel whose record was lost
    expected_messages: int | None = None  # from the summary's statistics
    damage: list[Damage] = field(default_factory=list)
    complete: bool = False  # read to the end (False while reading, or when stopped early)

    @property
    def chunks_damaged(self) -> int:
        return sum(d.chunks for d in self.damage)


def _string(buf: Any, offset: int) -> tuple[str, int]:
    (n,) = _U32.unpack_from(buf, offset)
    end = offset + 4 + n
    if end > len(buf):
        raise _Unreadable("string past the end of its record")
    return bytes(buf[offset + 4:end]).decode("utf-8"), end


def _parse(cls: Any, content: bytes) -> Any:
    """A record's content through the mcap package's parser, or _Unreadable."""
    try:
        return cls.read(ReadDataStream(io.BytesIO(content)))
    except Exception as err:  # noqa: BLE001 - any parse failure means unreadable bytes
        raise _Unreadable(f"{cls.__name__}: {err}") from None


@dataclass
class _Chunk:
    start_ns: int
    end_ns: int
    crc_checked: bool
    messages: list[RawMessage]
    schemas: list[Schema]
    channels: list[Channel]


def decode_chunk(content: Any) -> _Chunk:
    """Decompress a Chunk record's content, check its CRC, split its records."""
    try:
        start, end, size, crc = _CHUNK_HEAD.unpack_from(content, 0)
        compression, offset = _string(content, 28)
        (records_length,) = _U64.unpack_from(content, offset)
    except struct.error:
        raise _Unreadable("chunk header cut") from None
    offset += 8
    if offset + records_length != len(content):
        raise _Unreadable("chunk lengths disagree")
    if size > _MAX_CHUNK:
        raise _Unreadable(f"chunk claims {size} uncompressed bytes")
    payload = content[offset:]
    try:
        if compression == "zstd":
            data = zstandard.ZstdDecompressor().decompress(payload, max_output_size=size)
        elif compression == "lz4":
            data = lz4.frame.decompress(payload)
        elif compression == "":
            data = bytes(payload)
        else:
            raise _Unreadable(f"unknown chunk compression {compression!r}")
    except (zstandard.ZstdError, RuntimeError, ValueError, MemoryError) as err:
        raise _Unreadable(f"{compression} chunk does not decompress: {err}") from None
    if len(data) != size:
        raise _Unreadable(f"chunk holds {len(data)} bytes, its header says {size}")
    if crc and zlib.crc32(data) != crc:
        raise _Unreadable("chunk CRC mismatch")
    chunk = _Chunk(start, end, bool(crc), [], [], [])
    messages, n, pos = chunk.messages, len(data), 0
    unpack_record, unpack_message = _RECORD.unpack_from, _MESSAGE.unpack_from
    try:
        while pos < n:
            opcode, length = unpack_record(data, pos)
            body = pos + 9
            pos = body + length
            if pos > n:
                raise _Unreadable("record past the end of its chunk")
            if opcode == 0x05:
                channel, sequence, log, publish = unpack_message(data, body)
                messages.append((channel, sequence, log, publish, data[body + 22:pos]))
            elif opcode == 0x03:
                chunk.schemas.append(_parse(Schema, data[body:pos]))
            elif opcode == 0x04:
                chunk.channels.append(_parse(Channel, data[body:pos]))
    except struct.error:
        raise _Unreadable("message record cut") from None
    return chunk


def _plausible(mm: Any, pos: int, size: int) -> bool:
    """Whether a record of self-consistent lengths starts at ``pos`` (used to resynchronise
    after damage; a chunk must decode and pass its CRC as well)."""
    if pos + 9 > size:
        return False
    opcode, length = _RECORD.unpack_from(mm, pos)
    body, end = pos + 9, pos + 9 + length
    if end > size:
        return False
    try:
        if opcode == 0x0F:
            return length == 4
        if opcode == 0x06:
            if length < 40:
                return False
            _, offset = _string(mm[body:end], 28)
            (records,) = _U64.unpack_from(mm, body + offset)
            if offset + 8 + records != length:
                return False
            decode_chunk(memoryview(mm)[body:end])
            return True
        if opcode == 0x03:
            content = mm[body:end]
            _, o = _string(content, 2)
            encoding, o = _string(content, o)
            (n,) = _U32.unpack_from(content, o)
            return o + 4 + n == length and encoding in ("ros2msg", "ros2idl", "")
        if opcode == 0x04:
            content = mm[body:end]
            topic, o = _string(content, 4)
            _, o = _string(content, o)
            (n,) = _U32.unpack_from(content, o)
            return o + 4 + n == length and topic.startswith("/")
        if opcode == 0x0C:
            content = mm[body:end]
            _, o = _string(content, 0)
            (n,) = _U32.unpack_from(content, o)
            return o + 4 + n == length
    except (_Unreadable, struct.error, UnicodeDecodeError):
        return False
    return False


class McapFileReader:
    """Reads one MCAP file: :meth:`messages` yields what is readable and fills :attr:`report`,
    :attr:`schemas`, :attr:`channels`, :attr:`metadata` and :attr:`header` on the way.

    ``payload=False`` yields messages with empty data (counting only, e.g. ``bag info``)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.header: Header | None = None
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.metadata: list[Metadata] = []
        self.statistics: Statistics | None = None
        self.chunk_indexes: list[ChunkIndex] = []
        self.report = FileReport(self.path, 0)

    # --- opening -----------------------------------------------------------------------------

    def _map(self) -> Any:
        try:
            with open(self.path, "rb") as f:
                size = f.seek(0, 2)
                if size < len(MAGIC):
                    raise BagError(f"{self.path} is not an MCAP file (too short)")
                return mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        except OSError as err:
            raise BagError(f"cannot read {self.path}: {err}") from None

    def _read_header(self, mm: Any) -> int:
        if mm[:len(MAGIC)] != MAGIC:
            raise BagError(f"{self.path} is not an MCAP file (bad magic bytes)")
        pos = len(MAGIC)
        if pos + 9 > len(mm):
            raise BagError(f"{self.path} is cut short inside its header record")
        opcode, length = _RECORD.unpack_from(mm, pos)
        if opcode != 0x01:
            raise BagError(f"{self.path} is not an MCAP file: it does not start with a header")
        if pos + 9 + length > len(mm):
            raise BagError(f"{self.path} is cut short inside its header record")
        try:
            self.header = _parse(Header, bytes(mm[pos + 9:pos + 9 + length]))
        except _Unreadable:
            raise BagError(f"{self.path}: its header record is unreadable") from None
        return pos + 9 + length

    def read_header(self) -> Header:
        """The Header record alone (checks that the file is MCAP)."""
        mm = self._map()
        try:
            self._read_header(mm)
        finally:
            mm.close()
        assert self.header is not None
        return self.header

    def _read_summary(self, mm: Any) -> bool:
        """Schemas, channels, chunk/metadata indexes and statistics from a valid summary."""
        size, report = len(mm), self.report
        footer_at = size - len(MAGIC) - _FOOTER_SIZE
        if footer_at < len(MAGIC) or mm[size - len(MAGIC):] != MAGIC \
                or mm[footer_at] != 0x02 or _U64.unpack_from(mm, footer_at + 1)[0] != 20:
            return False
        report.footer = True
        summary_start, offset_start, crc = struct.unpack_from("<QQI", mm, footer_at + 9)
        if summary_start == 0:
            return False  # a footer without summary: the provisional end of a recording
        if not len(MAGIC) < summary_start <= footer_at or (
                offset_start and not summary_start <= offset_start <= footer_at):
            report.summary_problem = "the footer points outside the file"
            return False
        if crc and zlib.crc32(mm[summary_start:footer_at + 9 + 16]) != crc:
            report.summary_problem = "the summary section fails its CRC"
            return False
        end, pos = offset_start or footer_at, summary_start
        schemas, channels, chunk_indexes, metadata_indexes = {}, {}, [], []
        statistics = None
        try:
            while pos < end:
                opcode, length = _RECORD.unpack_from(mm, pos)
                content = bytes(mm[pos + 9:pos + 9 + length])
                if opcode == 0x03:
                    record = _parse(Schema, content)
                    schemas[record.id] = record
                elif opcode == 0x04:
                    record = _parse(Channel, content)
                    channels[record.id] = record
                elif opcode == 0x08:
                    chunk_indexes.append(_parse(ChunkIndex, content))
                elif opcode == 0x0B:
                    statistics = _parse(Statistics, content)
                elif opcode == 0x0D:
                    metadata_indexes.append(_parse(MetadataIndex, content))
                pos += 9 + length
        except (_Unreadable, struct.error) as err:
            report.summary_problem = f"the summary section is unreadable ({err})"
            return False
        if statistics is None or (statistics.message_count and not chunk_indexes):
            return False  # a summary without chunk indexes: read the data section in order
        self.schemas, self.channels, self.statistics = schemas, channels, statistics
        self.chunk_indexes = sorted(chunk_indexes, key=lambda c: c.chunk_start_offset)
        self._metadata_indexes: list[MetadataIndex] = metadata_indexes
        report.summary = True
        report.expected_messages = statistics.message_count
        return True

    def summary_only(self) -> Statistics | None:
        """Header, schemas, channels, metadata and statistics from a valid summary, without
        reading a chunk; None if the file has no valid summary."""
        mm = self._map()
        try:
            self.report.size = len(mm)
            self._read_header(mm)
            if not self._read_summary(mm):
                return None
            self.report.indexed = True
            for _ in self._indexed(mm, False, chunks=False):
                pass
            self.report.messages = self.statistics.message_count if self.statistics else 0
            self.report.chunks = len(self.chunk_indexes)
            self.report.complete = True
            return self.statistics
        finally:
            mm.close()

    # --- messages ----------------------------------------------------------------------------

    def messages(self, payload: bool = True) -> Iterator[RawMessage]:
        mm = self._map()
        try:
            self.report.size = len(mm)
            start = self._read_header(mm)
            if self._read_summary(mm):
                self.report.indexed = True
                yield from self._indexed(mm, payload)
            else:
                yield from self._linear(mm, start, payload)
            self.report.complete = True
        finally:
            try:
                mm.close()
            except BufferError:  # a memoryview into it is still alive: closed when collected
                pass

    def _emit(self, chunk: _Chunk, payload: bool) -> Iterator[RawMessage]:
        for schema in chunk.schemas:
            self.schemas.setdefault(schema.id, schema)
        for channel in chunk.channels:
            self.channels.setdefault(channel.id, channel)
        report, channels = self.report, self.channels
        report.chunks += 1
        if not chunk.crc_checked:
            report.chunks_unverified += 1
        for message in chunk.messages:
            if message[0] not in channels:
                report.unknown_channel += 1
                continue
            report.messages += 1
            yield message if payload else (message[0], message[1], message[2], message[3], b"")

    def _indexed_count(self, mm: Any, index: ChunkIndex) -> int | None:
        """Messages of a chunk according to its Message Index records, if they are readable."""
        total = 0
        for offset in index.message_index_offsets.values():
            try:
                opcode, length = _RECORD.unpack_from(mm, offset)
                if opcode != 0x07:
                    return None
                total += len(_parse(MessageIndex, bytes(mm[offset + 9:offset + 9 + length])).records)
            except (_Unreadable, struct.error):
                return None
        return total

    def _indexed(self, mm: Any, payload: bool, chunks: bool = True) -> Iterator[RawMessage]:
        size = len(mm)
        for index in self._metadata_indexes:
            try:
                opcode, length = _RECORD.unpack_from(mm, index.offset)
                if opcode != 0x0C:
                    raise _Unreadable("not a metadata record")
                self.metadata.append(_parse(Metadata, bytes(
                    mm[index.offset + 9:index.offset + 9 + length])))
            except (_Unreadable, struct.error) as err:
                self.report.damage.append(Damage(self.path, index.offset,
                                                 index.offset + index.length, 0, None, None, 0,
                                                 f"metadata record {index.name!r}: {err}"))
        for index in self.chunk_indexes if chunks else ():
            pos = index.chunk_start_offset
            try:
                if pos + 9 > size:
                    raise _Unreadable("chunk past the end of the file")
                opcode, length = _RECORD.unpack_from(mm, pos)
                if opcode != 0x06 or 9 + length != index.chunk_length or pos + 9 + length > size:
                    raise _Unreadable("no chunk record where the chunk index points")
                chunk = decode_chunk(memoryview(mm)[pos + 9:pos + 9 + length])
            except _Unreadable as err:
                self.report.chunks += 1
                self.report.damage.append(Damage(
                    self.path, pos, pos + index.chunk_length, 1, index.message_start_time,
                    index.message_end_time, self._indexed_count(mm, index), str(err)))
                continue
            yield from self._emit(chunk, payload)

    def _linear(self, mm: Any, pos: int, payload: bool) -> Iterator[RawMessage]:
        size, report = len(mm), self.report
        last_ns: int | None = None  # log time of the last message read
        open_damage: list[Damage] = []  # damage whose end time is the next message's
        in_summary = False
        while pos < size:
            if size - pos < 9:
                report.truncated = f"truncated after byte {pos} (no footer)"
                return
            opcode, length = _RECORD.unpack_from(mm, pos)
            end = pos + 9 + length
            problem = None
            if opcode not in _KNOWN_OPCODES:
                problem = f"unknown record opcode 0x{opcode:02x}"
            elif end > size:
                resume = self._resync(mm, pos + 1)
                if resume is None and not _footer_at_end(mm):
                    report.truncated = f"truncated after byte {pos} (no footer)"
                    return
                problem = "record length runs past the end of the file"
            if problem is None:
                try:
                    if opcode == 0x06:
                        chunk = decode_chunk(memoryview(mm)[pos + 9:end])
                        for message in self._emit(chunk, payload):
                            for damage in open_damage:
                                damage.end_ns = message[2]
                            open_damage.clear()
                            last_ns = message[2] if last_ns is None else max(last_ns, message[2])
                            yield message
                    elif in_summary:
                        pass  # the summary repeats what the data section held
                    elif opcode == 0x03:
                        schema = _parse(Schema, bytes(mm[pos + 9:end]))
                        self.schemas.setdefault(schema.id, schema)
                    elif opcode == 0x04:
                        channel = _parse(Channel, bytes(mm[pos + 9:end]))
                        self.channels.setdefault(channel.id, channel)
                    elif opcode == 0x0C:
                        self.metadata.append(_parse(Metadata, bytes(mm[pos + 9:end])))
                    elif opcode == 0x05:
                        channel, sequence, log, publish = _MESSAGE.unpack_from(mm, pos + 9)
                        if channel in self.channels:
                            report.messages += 1
                            yield (channel, sequence, log, publish,
                                   bytes(mm[pos + 31:end]) if payload else b"")
                        else:
                            report.unknown_channel += 1
                    elif opcode == 0x0F:
                        in_summary = True
                    elif opcode == 0x02:
                        if end + len(MAGIC) <= size and mm[end:end + len(MAGIC)] == MAGIC:
                            report.footer = True
                            return
                        problem = "footer without closing magic"
                except (_Unreadable, struct.error) as err:
                    problem = str(err)
            if problem is None:
                pos = end
                continue
            # unreadable: skip to the next record that makes sense (first where its own
            # length says it ends, which is right when only its content was damaged)
            if end + 9 <= size and (_plausible(mm, end, size) or mm[end] in (0x07, 0x0F)):
                resume = end
            else:
                resume = self._resync(mm, pos + 1)
            stop = size if resume is None else resume
            chunk_head = self._chunk_times(mm, pos) if opcode == 0x06 else None
            damage = Damage(self.path, pos, stop, 1 if opcode == 0x06 else 0,
                            chunk_head[0] if chunk_head else last_ns,
                            chunk_head[1] if chunk_head else None,
                            self._following_index_count(mm, end, size) if chunk_head else None,
                            problem)
            report.damage.append(damage)
            report.chunks += damage.chunks
            if damage.end_ns is None:
                open_damage.append(damage)
            if resume is None:
                return
            pos = resume
        # the loop ran out of bytes exactly at a record boundary without meeting the footer: a
        # crash after a flush can leave the file so (the provisional end is not yet rewritten)
        report.truncated = f"truncated after byte {pos} (no footer)"

    @staticmethod
    def _chunk_times(mm: Any, pos: int) -> tuple[int, int] | None:
        """The time range in a damaged chunk's header, if it looks sane."""
        try:
            start, end = struct.unpack_from("<QQ", mm, pos + 9)
        except struct.error:
            return None
        return (start, end) if start <= end else None

    @staticmethod
    def _following_index_count(mm: Any, pos: int, stop: int) -> int | None:
        """Messages listed by the Message Index records right after a damaged chunk."""
        total, found = 0, False
        while pos + 9 <= stop:
            opcode, length = _RECORD.unpack_from(mm, pos)
            if opcode != 0x07 or pos + 9 + length > stop:
                break
            try:
                total += len(_parse(MessageIndex, bytes(mm[pos + 9:pos + 9 + length])).records)
            except _Unreadable:
                return None
            found, pos = True, pos + 9 + length
        return total if found else None

    def _resync(self, mm: Any, start: int) -> int | None:
        size = len(mm)
        for match in _RESYNC.finditer(mm, start):
            pos = match.start()
            if _plausible(mm, pos, size):
                return pos
        return None


def _footer_at_end(mm: Any) -> bool:
    size = len(mm)
    at = size - len(MAGIC) - _FOOTER_SIZE
    return at > len(MAGIC) and mm[size - len(MAGIC):] == MAGIC and mm[at] == 0x02
