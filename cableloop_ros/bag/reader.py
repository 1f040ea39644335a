"""Reading our rosbag2 MCAP bags: locate, stream messages, summarise.

Messages are read with the mcap library's non-seeking :class:`~mcap.stream_reader.StreamReader`
over a file wrapper that refuses short reads, so a file cut short (SIGKILL, full disk) yields
every message of its complete chunks and then stops at the first incomplete record. Every
failure is a :class:`~cableloop_sim.errors.BagError` that names the file and the problem.
"""
from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator, NamedTuple

from mcap.exceptions import EndOfFile, InvalidMagic, McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Header, Message, Metadata, Schema
from mcap.stream_reader import CRCValidationError, StreamReader
from rclpy.serialization import deserialize_message
from zstandard import ZstdError

from cableloop_sim.errors import BagError
from msgs_py.errors import MessageError
from msgs_py.schemas import SCHEMA_ENCODING
from msgs_py.topics import message_class

from .metadata import METADATA_FILE, SERIALIZATION, read_metadata_file
from .writer import PROFILE

_MAGIC = b"\x89MCAP0\r\n"
_FOOTER_SIZE = 1 + 8 + 8 + 8 + 4  # opcode, length, summary start, summary offset start, crc


class BagMessage(NamedTuple):
    """One recorded message, still serialized."""

    topic: str
    type: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


class DecodedMessage(NamedTuple):
    """One recorded message as an rclpy message object."""

    topic: str
    type: str
    log_time_ns: int
    publish_time_ns: int
    message: Any


@dataclass(frozen=True)
class Bag:
    """A located bag: its directory, MCAP file and metadata.yaml content (None if missing)."""

    path: Path
    mcap_path: Path
    metadata: dict[str, Any] | None


BagLike = str | Path | Bag


# --- locating ---------------------------------------------------------------------------------

def open_bag(path: BagLike, require_metadata: bool = True) -> Bag:
    """Locate a bag from its directory or its .mcap file and check that the file is MCAP with
    the ros2 profile. Without ``require_metadata`` a missing metadata.yaml is accepted."""
    if isinstance(path, Bag):
        return path
    path = Path(path)
    if not path.exists():
        raise BagError(f"no bag at {path}")
    bag_dir = path if path.is_dir() else path.parent
    has_metadata = (bag_dir / METADATA_FILE).is_file()
    if require_metadata and not has_metadata:
        raise BagError(f"{bag_dir / METADATA_FILE} is missing; regenerate it with "
                       f"`cableloop bag rebuild-metadata {bag_dir}`")
    metadata = read_metadata_file(bag_dir) if has_metadata else None
    if path.is_file():
        mcap_path = path
    elif metadata is not None:
        files = metadata["relative_file_paths"]
        if len(files) != 1:
            raise BagError(f"{bag_dir}: bags of {len(files)} files are not supported (need 1)")
        mcap_path = bag_dir / Path(files[0]).name
        if not mcap_path.is_file():
            raise BagError(f"{bag_dir / METADATA_FILE} names {files[0]}, which is missing")
    else:
        found = sorted(bag_dir.glob("*.mcap"))
        if not found:
            raise BagError(f"{bag_dir} holds no .mcap file"
                           + (" (empty directory)" if not any(bag_dir.iterdir()) else ""))
        if len(found) > 1:
            raise BagError(f"{bag_dir} holds {len(found)} .mcap files; name one")
        mcap_path = found[0]
    _check_header(mcap_path)
    return Bag(bag_dir, mcap_path, metadata)


def _check_header(mcap_path: Path) -> Header:
    state = ScanState()
    with open(mcap_path, "rb") as f:
        header = next(read_records(f, mcap_path, state), None)
    if header is None and state.problem:
        raise BagError(f"{mcap_path} is cut short inside its header record")
    if not isinstance(header, Header):
        raise BagError(f"{mcap_path} is not an MCAP file: it does not start with a header")
    if header.profile != PROFILE:
        raise BagError(f"{mcap_path}: MCAP profile {header.profile!r} is not {PROFILE!r}")
    return header


# --- streaming --------------------------------------------------------------------------------

class _Exact:
    """File wrapper whose read(n) raises EndOfFile unless it can return all n bytes: the mcap
    readers would otherwise parse a record cut short as if it were whole."""

    def __init__(self, f: Any) -> None:
        self._f = f
        self.offset = 0

    def read(self, n: int = -1) -> bytes:
        data = self._f.read(n)
        if n is not None and n >= 0 and len(data) < n:
            raise EndOfFile()
        self.offset += len(data)
        return data


@dataclass
class ScanState:
    """How a pass over an MCAP file ended."""

    complete: bool = False  # the footer and closing magic were read
    problem: str | None = None  # why reading stopped early
    offset: int = 0  # bytes read up to the last complete record


def read_records(f: Any, mcap_path: Path, state: ScanState) -> Iterator[Any]:
    """Records in file order (chunk contents expanded), stopping cleanly where the file ends
    early or stops making sense; ``state`` tells which."""
    stream = _Exact(f)
    reader = StreamReader(stream, validate_crcs=True)
    try:
        for record in reader.records:
            state.offset = stream.offset
            yield record
        state.complete = True  # the footer and the closing magic were read
    except InvalidMagic:
        if stream.offset <= len(_MAGIC):
            raise BagError(f"{mcap_path} is not an MCAP file (bad magic bytes)") from None
        state.problem = f"bad closing magic at byte {stream.offset}"
    except EndOfFile:
        if stream.offset < len(_MAGIC):
            raise BagError(f"{mcap_path} is not an MCAP file (too short)") from None
        state.problem = f"truncated after byte {state.offset} (no footer)"
    except (McapError, CRCValidationError, ZstdError, RuntimeError, zlib.error, struct.error,
            ValueError, UnicodeDecodeError, MemoryError, KeyError) as err:
        # RuntimeError: lz4; the others: a record whose bytes are there but make no sense
        state.problem = f"unreadable record after byte {state.offset}: {err}"


@dataclass
class Contents:
    """What a pass over the file found."""

    header: Header | None = None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: list[Metadata] = field(default_factory=list)
    counts: dict[int, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int = 0
    state: ScanState = field(default_factory=ScanState)


def _stream(bag: Bag, contents: Contents) -> Iterator[Message]:
    """Messages in file order, filling ``contents`` with everything else on the way."""
    with open(bag.mcap_path, "rb") as f:
        for record in read_records(f, bag.mcap_path, contents.state):
            if isinstance(record, Message):
                if record.channel_id not in contents.channels:
                    raise BagError(f"{bag.mcap_path}: message on unknown channel "
                                   f"{record.channel_id}")
                yield record
            elif isinstance(record, Channel):
                check_channel(bag.mcap_path, record, contents.schemas)
                contents.channels[record.id] = record
            elif isinstance(record, Schema):
                contents.schemas[record.id] = record
            elif isinstance(record, Metadata):
                contents.metadata.append(record)
            elif isinstance(record, Header):
                contents.header = record


def check_channel(mcap_path: Path, channel: Channel, schemas: dict[int, Schema]) -> None:
    """A channel must carry CDR messages of a known ros2msg schema."""
    schema = schemas.get(channel.schema_id)
    if schema is None:
        raise BagError(f"{mcap_path}: channel {channel.topic} has no schema "
                       f"(id {channel.schema_id})")
    if schema.encoding != SCHEMA_ENCODING:
        raise BagError(f"{mcap_path}: topic {channel.topic} has schema {schema.name!r} "
                       f"encoded {schema.encoding!r}, not {SCHEMA_ENCODING!r}")
    if channel.message_encoding != SERIALIZATION:
        raise BagError(f"{mcap_path}: topic {channel.topic} has message encoding "
                       f"{channel.message_encoding!r}, not {SERIALIZATION!r}")


def scan(path: BagLike, require_metadata: bool = True) -> Contents:
    """Read the whole file once and count what is there (works on files cut short)."""
    bag = open_bag(path, require_metadata)
    contents = Contents()
    for message in _stream(bag, contents):
        contents.counts[message.channel_id] = contents.counts.get(message.channel_id, 0) + 1
        if contents.start_ns is None or message.log_time < contents.start_ns:
            contents.start_ns = message.log_time
        contents.end_ns = max(contents.end_ns, message.log_time)
    return contents


def summary_contents(bag: Bag) -> Contents | None:
    """The same as :func:`scan` from the summary section, or None if the file has no valid
    footer and summary (then the file must be scanned)."""
    with open(bag.mcap_path, "rb") as f:
        f.seek(0, 2)
        if f.tell() < 2 * len(_MAGIC) + _FOOTER_SIZE:
            return None
        f.seek(-len(_MAGIC), 2)
        if f.read(len(_MAGIC)) != _MAGIC:
            return None
        f.seek(0)
        try:
            reader = SeekingReader(f, validate_crcs=True)
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                return None
            contents = Contents(header=reader.get_header(), schemas=dict(summary.schemas),
                                 metadata=list(reader.iter_metadata()))
            for channel in summary.channels.values():
                check_channel(bag.mcap_path, channel, contents.schemas)
                contents.channels[channel.id] = channel
        except (McapError, struct.error, ValueError, UnicodeDecodeError, KeyError, EndOfFile):
            return None
    stats = summary.statistics
    contents.counts = {cid: n for cid, n in stats.channel_message_counts.items() if n}
    if stats.message_count:
        contents.start_ns, contents.end_ns = stats.message_start_time, stats.message_end_time
    contents.state.complete = True
    return contents


# --- public reading ---------------------------------------------------------------------------

def iter_messages(path: BagLike, topics: Iterable[str] | None = None,
                  strict: bool = True) -> Iterator[BagMessage]:
    """Serialized messages in file order (which is receive order), optionally of some topics.

    On a file cut short every complete message is yielded, then BagError is raised (or, with
    ``strict=False``, iteration just ends)."""
    bag = open_bag(path)
    wanted = None if topics is None else set(topics)
    contents = Contents()
    for message in _stream(bag, contents):
        channel = contents.channels[message.channel_id]
        if wanted is None or channel.topic in wanted:
            yield BagMessage(channel.topic, contents.schemas[channel.schema_id].name,
                             message.log_time, message.publish_time, message.data)
    if strict and contents.state.problem:
        raise BagError(f"{bag.mcap_path} is {contents.state.problem}: the recording was cut "
                       f"short; repair it with `cableloop bag rebuild-metadata {bag.path}`")


def decode(message: BagMessage) -> DecodedMessage:
    """The rclpy message object of a serialized message."""
    try:
        cls = message_class(message.type)
    except MessageError:
        raise BagError(f"topic {message.topic}: message type {message.type!r} is not installed "
                       f"(unknown schema)") from None
    try:
        decoded = deserialize_message(message.data, cls)
    except Exception as err:  # noqa: BLE001 - rclpy raises plain exceptions on bad CDR
        raise BagError(f"topic {message.topic} at {message.log_time_ns} ns: cannot decode "
                       f"{message.type}: {err}") from None
    return DecodedMessage(message.topic, message.type, message.log_time_ns,
                          message.publish_time_ns, decoded)


def iter_decoded(path: BagLike, topics: Iterable[str] | None = None,
                 strict: bool = True) -> Iterator[DecodedMessage]:
    """As :func:`iter_messages`, deserialized into the msgs_py (rclpy) message classes."""
    for message in iter_messages(path, topics, strict):
        yield decode(message)


def metadata_records(contents: Contents, name: str) -> dict[str, str]:
    """The merged key/values of all metadata records called ``name`` (later ones win)."""
    merged: dict[str, str] = {}
    for record in contents.metadata:
        if record.name == name:
            merged.update(record.metadata)
    return merged
