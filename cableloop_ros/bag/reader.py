"""Reading rosbag2 MCAP bags, ours and anyone's: locate, stream messages, decode, report damage.

A bag is a directory with ``metadata.yaml`` (rosbag2 versions 4 to 9) listing one or more MCAP
files in order (a split bag), a directory of ``.mcap`` files without it, or a bare ``.mcap`` file.
Each file is read by :class:`~.mcap_read.McapFileReader`, which yields every readable message and
reports what it could not read (damaged chunks, a file cut short) in a :class:`ReadReport`
instead of stopping there. Messages are decoded with the installed rclpy message class when there
is one, else from the ``ros2msg`` schema embedded in the file (mcap_ros2's dynamic decoder), so a
bag of types not installed here still opens. Every failure is a
:class:`~cableloop_sim.errors.BagError` that names the file and the problem.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, NamedTuple

from mcap.records import Channel, Header, Metadata, Schema
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import deserialize_message

from cableloop_sim.errors import BagError
from msgs_py.errors import MessageError
from msgs_py.schemas import SCHEMA_ENCODING
from msgs_py.topics import message_class

from .mcap_read import Damage, FileReport, McapFileReader
from .metadata import METADATA_FILE, SERIALIZATION, listed_files, read_metadata_file
from .writer import PROFILE


class BagMessage(NamedTuple):
    """One recorded message, still serialized."""

    topic: str
    type: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


class DecodedMessage(NamedTuple):
    """One recorded message decoded: an rclpy message object when its type is installed, else
    the mcap_ros2 dynamic message (attributes named as the fields) built from the schema."""

    topic: str
    type: str
    log_time_ns: int
    publish_time_ns: int
    message: Any


@dataclass(frozen=True)
class Bag:
    """A located bag: its directory, its MCAP files in order and metadata.yaml (None if
    there is none, or if the bag was opened as one file of a split bag)."""

    path: Path
    files: tuple[Path, ...]
    metadata: dict[str, Any] | None

    @property
    def mcap_path(self) -> Path:
        """The first (for most bags the only) MCAP file."""
        return self.files[0]


BagLike = str | Path | Bag


# --- locating ---------------------------------------------------------------------------------

def _split_order(path: Path) -> tuple[str, int, str]:
    """``name_10.mcap`` after ``name_9.mcap``: rosbag2 numbers split files from 0."""
    match = re.match(r"^(.*)_(\d+)\.mcap$", path.name)
    return (match.group(1), int(match.group(2)), "") if match else (path.stem, -1, path.name)


def open_bag(path: BagLike, require_metadata: bool = False) -> Bag:
    """Locate a bag from its directory or one .mcap file and check that its files are MCAP
    with the ros2 profile. ``require_metadata`` refuses a directory without metadata.yaml."""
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
        files: list[Path] = [path]
        if metadata is not None and [Path(p).name for p in metadata["relative_file_paths"]] \
                != [path.name]:
            metadata = None  # one file of a split bag: the bag's metadata does not describe it
    elif metadata is not None:
        files = listed_files(bag_dir, metadata)
        if not files:
            raise BagError(f"{bag_dir / METADATA_FILE} lists no file")
    else:
        files = sorted(bag_dir.glob("*.mcap"), key=_split_order)
        if not files:
            raise BagError(f"{bag_dir} holds no .mcap file"
                           + (" (empty directory)" if not any(bag_dir.iterdir()) else ""))
    for file in files:
        header = McapFileReader(file).read_header()
        if header.profile != PROFILE:
            raise BagError(f"{file}: MCAP profile {header.profile!r} is not {PROFILE!r}")
    return Bag(bag_dir, tuple(files), metadata)


def check_channel(mcap_path: Path, channel: Channel, schemas: dict[int, Schema]) -> None:
    """A channel must carry CDR messages of a ros2msg schema."""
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


# --- reports ----------------------------------------------------------------------------------

def _seconds(ns: int) -> str:
    return f"{ns / 1e9:.3f} s"


@dataclass
class ReadReport:
    """What a pass over a bag found, file by file (filled while reading)."""

    files: list[FileReport] = field(default_factory=list)
    expected_messages: int | None = None  # what metadata.yaml says a complete bag holds
    start_ns: int | None = None  # first log time read (for times relative to the bag)

    @property
    def damage(self) -> list[Damage]:
        return [d for f in self.files for d in f.damage]

    @property
    def damaged(self) -> bool:
        return any(f.damage or f.unknown_channel for f in self.files)

    @property
    def truncated(self) -> list[str]:
        return [f"{f.path.name} is {f.truncated}" for f in self.files if f.truncated]

    @property
    def chunks(self) -> int:
        return sum(f.chunks for f in self.files)

    @property
    def chunks_damaged(self) -> int:
        return sum(f.chunks_damaged for f in self.files)

    @property
    def chunks_unverified(self) -> int:
        return sum(f.chunks_unverified for f in self.files)

    @property
    def messages(self) -> int:
        return sum(f.messages for f in self.files)

    @property
    def lost(self) -> int | None:
        """Messages that were recorded but could not be read, when something says how many."""
        if not self.damaged:
            return 0
        expected = [f.expected_messages for f in self.files]
        if all(e is not None for e in expected):
            return sum(expected) - self.messages  # type: ignore[arg-type]
        counted = [d.messages for d in self.damage]
        if all(c is not None for c in counted):
            return sum(counted) + sum(f.unknown_channel for f in self.files)  # type: ignore
        if self.expected_messages is not None and not self.truncated:
            return max(0, self.expected_messages - self.messages)
        return None

    def describe_damage(self) -> str | None:
        """``damaged: N of M chunks unreadable, messages from t1 to t2 lost (K messages)``, or
        None when nothing is damaged."""
        if not self.damaged:
            return None
        damage = self.damage
        starts = [d.start_ns for d in damage if d.start_ns is not None]
        ends = [d.end_ns for d in damage if d.end_ns is not None]
        lost = self.lost
        base = self.start_ns
        if starts or ends:
            t1 = min(starts) if starts else None
            t2 = max(ends) if ends else None

            def when(ns: int | None, edge: str) -> str:
                if ns is None:
                    return edge
                rel = f" (+{(ns - base) / 1e9:.3f} s)" if base is not None and ns >= base else ""
                return _seconds(ns) + rel
            span = f"messages from {when(t1, 'the start')} to {when(t2, 'the end')} lost"
        else:
            span = "messages lost"
        count = "an unknown number of messages" if lost is None else f"{lost} messages"
        text = (f"damaged: {self.chunks_damaged} of {self.chunks} chunks unreadable, "
                f"{span} ({count})")
        other = [d for d in damage if not d.chunks]
        if other:
            text += f"; {len(other)} other unreadable region(s)"
        unknown = sum(f.unknown_channel for f in self.files)
        if unknown:
            text += f"; {unknown} messages on channels whose record was lost"
        return text

    def problems(self) -> list[str]:
        out = self.truncated
        text = self.describe_damage()
        if text:
            out.append(text)
        return out


# --- streaming --------------------------------------------------------------------------------

@dataclass
class _FileView:
    """What the reader needs of one file while streaming it."""

    reader: McapFileReader
    routes: dict[int, tuple[str, Schema] | None] = field(default_factory=dict)


def _records(bag: Bag, report: ReadReport, topics: set[str] | None, payload: bool,
             on_file: Callable[[McapFileReader], None] | None = None
             ) -> Iterator[tuple[BagMessage, Schema]]:
    """(message, schema) in file order, file after file; fills ``report``."""
    if bag.metadata is not None and report.expected_messages is None:
        count = bag.metadata.get("message_count")
        report.expected_messages = count if isinstance(count, int) else None
    for path in bag.files:
        view = _FileView(McapFileReader(path))
        report.files.append(view.reader.report)
        routes = view.routes
        for channel_id, sequence, log, publish, data in view.reader.messages(payload):
            route = routes.get(channel_id, False)
            if route is False:
                channel = view.reader.channels[channel_id]
                check_channel(path, channel, view.reader.schemas)
                route = routes[channel_id] = None if topics is not None and \
                    channel.topic not in topics else (channel.topic,
                                                      view.reader.schemas[channel.schema_id])
            if report.start_ns is None or log < report.start_ns:
                report.start_ns = log
            if route is not None:
                yield BagMessage(route[0], route[1].name, log, publish, data), route[1]
        if on_file is not None:
            on_file(view.reader)


def _raise_for(bag: Bag, report: ReadReport) -> None:
    if report.truncated:
        raise BagError(f"{bag.path}: {'; '.join(report.truncated)}: the recording was cut "
                       f"short; repair it with `cableloop bag rebuild-metadata {bag.path}`")
    text = report.describe_damage()
    if text:
        raise BagError(f"{bag.path} is {text}; every readable message was read "
                       f"(`cableloop bag rebuild-metadata {bag.path}` keeps them)")


def iter_messages(path: BagLike, topics: Iterable[str] | None = None, strict: bool = True,
                  report: ReadReport | None = None) -> Iterator[BagMessage]:
    """Serialized messages in file order (which is receive order), file after file, optionally
    of some topics.

    Every readable message is yielded; damaged chunks are skipped and a file cut short ends at
    its last complete record. Then, if anything was damaged or cut short, BagError is raised
    (with ``strict=False`` iteration just ends). ``report`` is filled on the way."""
    bag = open_bag(path)
    report = ReadReport() if report is None else report
    wanted = None if topics is None else set(topics)
    for message, _ in _records(bag, report, wanted, True):
        yield message
    if strict:
        _raise_for(bag, report)


# --- decoding ---------------------------------------------------------------------------------

class Decoders:
    """Decoding functions per (type, schema text): the installed rclpy class if there is one,
    else mcap_ros2's dynamic decoder for the embedded ``ros2msg`` definition."""

    def __init__(self) -> None:
        self._cache: dict[tuple[str, bytes], tuple[Callable[[bytes], Any], bool]] = {}

    def installed(self, type_name: str) -> bool:
        try:
            message_class(type_name)
            return True
        except MessageError:
            return False

    def get(self, type_name: str, schema: Schema | None) -> tuple[Callable[[bytes], Any], bool]:
        """(decode, installed) for a type; BagError if neither way works."""
        key = (type_name, b"" if schema is None else schema.data)
        found = self._cache.get(key)
        if found is not None:
            return found
        try:
            cls = message_class(type_name)
            found = (lambda data, cls=cls: deserialize_message(data, cls)), True
        except MessageError:
            if schema is None or not schema.data:
                raise BagError(f"message type {type_name!r} is not installed and the bag "
                               "holds no definition of it (unknown schema)") from None
            try:
                decoder = DecoderFactory().decoder_for(SERIALIZATION, schema)
            except Exception as err:  # noqa: BLE001 - a schema text mcap_ros2 cannot parse
                raise BagError(f"message type {type_name!r} is not installed and its "
                               f"embedded definition does not parse: {err}") from None
            if decoder is None:
                raise BagError(f"message type {type_name!r} is not installed (schema "
                               f"encoding {schema.encoding!r})")
            found = decoder, False
        self._cache[key] = found
        return found

    def decode(self, message: BagMessage, schema: Schema | None) -> DecodedMessage:
        decode, _ = self.get(message.type, schema)
        try:
            decoded = decode(message.data)
        except Exception as err:  # noqa: BLE001 - rclpy and mcap_ros2 raise plain exceptions
            raise BagError(f"topic {message.topic} at {message.log_time_ns} ns: cannot decode "
                           f"{message.type}: {err}") from None
        return DecodedMessage(message.topic, message.type, message.log_time_ns,
                              message.publish_time_ns, decoded)


_DECODERS = Decoders()


def decode(message: BagMessage, schema: Schema | None = None) -> DecodedMessage:
    """The decoded message (rclpy object if installed, else from ``schema``)."""
    try:
        return _DECODERS.decode(message, schema)
    except BagError as err:
        raise BagError(f"topic {message.topic}: {err}") from None


def iter_decoded_records(path: BagLike, topics: Iterable[str] | None = None,
                         strict: bool = True, report: ReadReport | None = None
                         ) -> Iterator[tuple[BagMessage, Schema]]:
    """(serialized message, its schema) pairs: what :func:`iter_decoded` decodes."""
    bag = open_bag(path)
    report = ReadReport() if report is None else report
    wanted = None if topics is None else set(topics)
    yield from _records(bag, report, wanted, True)
    if strict:
        _raise_for(bag, report)


def iter_decoded(path: BagLike, topics: Iterable[str] | None = None, strict: bool = True,
                 report: ReadReport | None = None) -> Iterator[DecodedMessage]:
    """As :func:`iter_messages`, decoded: rclpy message objects for installed types, dynamic
    messages from the embedded schema for the others."""
    for message, schema in iter_decoded_records(path, topics, strict, report):
        yield decode(message, schema)


# --- summaries --------------------------------------------------------------------------------

@dataclass
class TopicContents:
    """One topic across the files of a bag."""

    name: str
    type: str
    count: int = 0
    offered_qos_profiles: str = ""
    type_hash: str = ""
    schema: Schema | None = None


@dataclass
class Contents:
    """What a pass over a bag found."""

    header: Header | None = None
    topics: dict[str, TopicContents] = field(default_factory=dict)
    metadata: list[Metadata] = field(default_factory=list)
    start_ns: int | None = None
    end_ns: int = 0
    report: ReadReport = field(default_factory=ReadReport)
    verified: bool = True  # every chunk was read (False: counts from the summaries only)


def _add_channels(contents: Contents, reader: McapFileReader) -> None:
    for channel in sorted(reader.channels.values(), key=lambda c: c.id):
        check_channel(reader.path, channel, reader.schemas)
        schema = reader.schemas[channel.schema_id]
        entry = contents.topics.get(channel.topic)
        if entry is None:
            contents.topics[channel.topic] = TopicContents(
                channel.topic, schema.name, 0, channel.metadata.get("offered_qos_profiles", ""),
                channel.metadata.get("topic_type_hash", ""), schema)
        elif entry.type != schema.name:
            raise BagError(f"{reader.path}: topic {channel.topic} is {schema.name} here, "
                           f"{entry.type} in an earlier file")


def scan(path: BagLike, verify: bool = True) -> Contents:
    """Topics, counts and times of a bag. With ``verify`` every chunk is decompressed and its
    CRC checked (damage is found); without, files with a valid summary are summarised from it
    (fast) and only the others are read."""
    bag = open_bag(path)
    contents = Contents(verified=verify)
    counts: dict[str, int] = {}

    def on_file(reader: McapFileReader) -> None:
        if contents.header is None:
            contents.header = reader.header
        _add_channels(contents, reader)
        contents.metadata += reader.metadata

    if not verify:
        remaining = []
        for file in bag.files:
            reader = McapFileReader(file)
            summary = reader.summary_only()
            if summary is None:
                remaining.append(file)
                continue
            contents.report.files.append(reader.report)
            on_file(reader)
            for channel_id, n in summary.channel_message_counts.items():
                topic = reader.channels[channel_id].topic if channel_id in reader.channels else None
                if topic is not None and n:
                    counts[topic] = counts.get(topic, 0) + n
            if summary.message_count:
                contents.start_ns = summary.message_start_time if contents.start_ns is None \
                    else min(contents.start_ns, summary.message_start_time)
                contents.end_ns = max(contents.end_ns, summary.message_end_time)
        files = tuple(remaining)
    else:
        files = bag.files
    if files:
        sub = Bag(bag.path, files, bag.metadata)
        for message, _ in _records(sub, contents.report, None, False, on_file):
            counts[message.topic] = counts.get(message.topic, 0) + 1
            if contents.start_ns is None or message.log_time_ns < contents.start_ns:
                contents.start_ns = message.log_time_ns
            if message.log_time_ns > contents.end_ns:
                contents.end_ns = message.log_time_ns
    if bag.metadata is not None:
        count = bag.metadata.get("message_count")
        contents.report.expected_messages = count if isinstance(count, int) else None
    for name, entry in contents.topics.items():
        entry.count = counts.get(name, 0)
    return contents


def metadata_records(contents: Contents, name: str) -> dict[str, str]:
    """The merged key/values of all metadata records called ``name`` (later ones win)."""
    merged: dict[str, str] = {}
    for record in contents.metadata:
        if record.name == name:
            merged.update(record.metadata)
    return merged


__all__ = ["Bag", "BagLike", "BagMessage", "Contents", "Decoders", "DecodedMessage", "ReadReport",
           "TopicContents", "check_channel", "decode", "iter_decoded", "iter_decoded_records",
           "iter_messages", "metadata_records", "open_bag", "scan"]
