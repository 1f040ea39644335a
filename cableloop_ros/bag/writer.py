"""BagWriter: a rosbag2 MCAP bag, possibly split into several files, written in the background.

A caller (the recorder's subscription callbacks) appends each message to the chunk being filled
(:class:`~.mcap_write.ChunkBuilder`: a few microseconds, under a lock), so writing never blocks
a publisher; a background thread compresses and writes closed chunks. When more than
``queue_size`` messages are waiting for the disk, new ones are dropped and counted. A chunk is
closed at ``chunk_size`` bytes and at least every ``flush_period`` seconds, so after a crash the
file is readable up to its last flush.

Splitting follows ``ros2 bag record --max-bag-size/--max-bag-duration``: the bag directory holds
``<name>_0.mcap``, ``<name>_1.mcap``, ..., each a complete MCAP file with its own schemas,
channels, metadata records and summary; ``metadata.yaml`` lists them in order
(``relative_file_paths`` and ``files``).
"""
from __future__ import annotations

import collections
import re
import threading
import time
from dataclasses import dataclass, field
from datetime import datetime
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any, Mapping, Sequence

from rclpy.qos import QoSProfile

from cableloop_sim.errors import BagError, InputError
from msgs_py.cdr import serialize
from msgs_py.errors import MessageError
from msgs_py.qos import offered_qos_yaml
from msgs_py.schemas import Schema, schema
from msgs_py.topics import find_topic

from .mcap_write import COMPRESSIONS, ChunkBuilder, McapFile
from .metadata import (CLOSED, RECORDING, ROS_DISTRO, SERIALIZATION, STATUS_KEY, FileEntry,
                       TopicEntry, bag_information, custom_data_entries, dump_yaml,
                       metadata_value, write_metadata_file)

PROFILE = "ros2"
ROSBAG2_RECORD = "rosbag2"
CABLELOOP_RECORD = "cableloop"
_RUN_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")


def software_version() -> str:
    """The cableloop version: ``cableloop_sim.__version__``, the one source (pyproject reads it
    too), so a bag records the version of the code that wrote it, even in a stale editable install."""
    from cableloop_sim import __version__
    return __version__


def library_string() -> str:
    """The MCAP header's library field (the file is written by our own encoder, mcap_write)."""
    return f"cableloop/{software_version()}"


def default_run_id() -> str:
    """A run id from the local time, as rosbag2 names its bags."""
    return datetime.now().strftime("run_%Y_%m_%d-%H_%M_%S")


def rosbag2_record(information: Mapping[str, Any]) -> dict[str, str]:
    """The ``rosbag2`` MCAP metadata record: the serialized bag information and ROS_DISTRO
    (rosbag2_storage_mcap reads both; newer versions keep the distro in the YAML as well)."""
    return {"serialized_metadata": dump_yaml(dict(information)).rstrip("\n"),
            "ROS_DISTRO": ROS_DISTRO}


@dataclass(frozen=True)
class TopicSpec:
    """What the writer needs to open a channel."""

    name: str
    schema: Schema
    offered_qos_profiles: str


@dataclass(frozen=True)
class WriteStats:
    """What a closed writer did."""

    path: Path
    message_count: int
    dropped: int
    bytes_written: int
    topic_counts: dict[str, int]
    start_ns: int
    end_ns: int
    files: tuple[Path, ...] = ()


class _TopicState:
    """What the hot path needs per topic: its spec, its channel in the current file, its
    sequence counter and count (no dictionary lookups per message beyond the first)."""

    __slots__ = ("spec", "file", "channel", "sequence", "count")

    def __init__(self, spec: TopicSpec) -> None:
        self.spec = spec
        self.file: _FileTotals | None = None  # the file `channel` belongs to
        self.channel = 0
        self.sequence = 0
        self.count = 0


@dataclass(eq=False)
class _FileTotals:
    """Messages accepted into one file of the bag."""

    path: Path
    count: int = 0
    start_ns: int | None = None
    end_ns: int = 0
    channels: dict[str, int] = field(default_factory=dict)  # topic -> channel id in this file
    schemas: dict[str, int] = field(default_factory=dict)  # type -> schema id in this file
    bytes_estimate: float = 0.0  # of the chunks handed to the writer thread (compressed guess)
    closing_bytes: int = 4096  # what finishing adds: schemas and channels again, indexes, records

    def entry(self) -> FileEntry:
        start = self.start_ns or 0
        return FileEntry(self.path.name, start, self.end_ns - start if self.count else 0,
                         self.count)


class BagWriter:
    """Writes a rosbag2 bag directory: ``<directory>/<run_id>/`` (``--bag DIR --run-id ID``) or,
    with ``output``, that directory itself (``ros2 bag record -o NAME``). Its files are
    ``<name>_0.mcap``, ``<name>_1.mcap``, ... and ``metadata.yaml``.

    :param queue_size: messages waiting for the disk before new ones are dropped (see
        :attr:`dropped`).
    :param chunk_size: uncompressed bytes after which a chunk is closed.
    :param flush_period: seconds after which a chunk holding messages is closed anyway.
    :param compression: chunk compression, ``zstd`` (default), ``lz4`` or ``none``.
    :param max_bag_size: start a new file once the current one reaches this many bytes
        (0: never), as ``ros2 bag record --max-bag-size``.
    :param max_bag_duration: start a new file once the current one spans this many seconds of
        log time (0: never), as ``ros2 bag record --max-bag-duration``.
    """

    def __init__(self, directory: str | Path | None = None, run_id: str | None = None, *,
                 output: str | Path | None = None, queue_size: int = 200_000,
                 chunk_size: int = 1 << 20, flush_period: float = 0.5,
                 compression: str = "zstd", max_bag_size: int = 0,
                 max_bag_duration: float = 0.0) -> None:
        if compression not in COMPRESSIONS:
            raise InputError(f"compression {compression!r} must be one of "
                             f"{', '.join(COMPRESSIONS)}")
        if not max_bag_size >= 0 or not max_bag_duration >= 0:
            raise InputError("max_bag_size and max_bag_duration must be >= 0 (0: no split)")
        if output is not None:
            if directory is not None or run_id is not None:
                raise InputError("give either output (the bag directory) or directory and "
                                 "run_id, not both")
            self.path = Path(output)
            self.run_id = self.path.name
            if not self.run_id or self.run_id in (".", ".."):
                raise InputError(f"bag output {str(output)!r} names no directory")
        else:
            run_id = run_id or default_run_id()
            if not _RUN_ID.match(run_id):
                raise InputError(f"run id {run_id!r} must be letters, digits, '_', '-', '.'")
            self.run_id = run_id
            self.path = Path("bags" if directory is None else directory) / run_id
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            raise BagError(f"bag directory {self.path} already exists and is not empty")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise BagError(f"cannot create bag directory {self.path}: {err}") from None
        self.compression = compression
        self.max_bag_size = int(max_bag_size)
        self.max_bag_duration_ns = round(float(max_bag_duration) * 1e9)
        self._splits = bool(self.max_bag_size or self.max_bag_duration_ns)
        # small files need small chunks to be split near their limit
        self._chunk_size = chunk_size if not self.max_bag_size else \
            max(4096, min(chunk_size, self.max_bag_size // 8))
        self._queue_size = queue_size
        self._flush_period = flush_period

        self._lock = threading.Lock()
        self._specs: dict[str, TopicSpec] = {}
        self._topics: dict[str, _TopicState] = {}
        self._records: dict[str, dict[str, str]] = {}  # metadata records, repeated in each file
        self._custom: dict[str, str] = {}
        self._accepted = 0
        self._files: list[_FileTotals] = []
        self._chunk = ChunkBuilder()
        self._waiting = 0  # messages accepted, not yet on disk
        self._dropped = 0
        self._ratio = 1.0  # compressed / uncompressed bytes so far
        self._work: collections.deque = collections.deque()
        self._wake = threading.Event()
        self._closing = False
        self._error: BaseException | None = None
        self._stats: WriteStats | None = None
        self._open: dict[int, McapFile] = {}  # writer thread side
        self._disk_sizes: dict[int, int] = {}

        try:
            self._start_file()
            # Written at open, like rosbag2: a bag cut short still says what it is.
            placeholder = self._information(RECORDING)
            first = McapFile(self._files[0].path, compression)
            self._open[0] = first
            self._work.clear()
            first.header(PROFILE, library_string())
            first.metadata(ROSBAG2_RECORD, rosbag2_record(placeholder))
            first.flush()
            write_metadata_file(self.path, placeholder)
        except OSError as err:
            raise BagError(f"cannot create bag {self.mcap_path}: {err}") from None
        self._thread = threading.Thread(target=self._run, name=f"bag-writer-{self.run_id}",
                                        daemon=True)
        self._thread.start()

    # --- caller side --------------------------------------------------------------------------

    @property
    def mcap_path(self) -> Path:
        """The first MCAP file of the bag."""
        return self._files[0].path

    @property
    def mcap_paths(self) -> list[Path]:
        """Every MCAP file of the bag so far, in order."""
        return [f.path for f in self._files]

    @property
    def dropped(self) -> int:
        """Messages refused because too many were waiting for the disk."""
        return self._dropped

    @property
    def accepted(self) -> int:
        """Messages accepted so far, all topics (cheap: no copy)."""
        return self._accepted

    @property
    def counts(self) -> dict[str, int]:
        """Messages accepted so far, per topic."""
        with self._lock:
            return self._topic_counts()

    def register_topic(self, name: str, type_name: str | None = None,
                       offered_qos: Sequence[QoSProfile] | None = None) -> None:
        """Declare a topic before its first message: its type (required for topics outside
        msgs_py) and the QoS profiles its publishers offered (default: the msgs_py profile)."""
        known = find_topic(name)
        if type_name is None and known is None:
            raise MessageError(f"topic {name!r} is not in msgs_py; give its type")
        if offered_qos is None:
            offered_qos = [known.qos] if known is not None else []
        try:
            spec_schema = schema(type_name or known.type)
        except MessageError as err:
            raise MessageError(f"topic {name!r}: {err}") from None
        spec = TopicSpec(name, spec_schema, offered_qos_yaml(offered_qos))
        with self._lock:
            previous = self._specs.setdefault(name, spec)
            if previous is spec:
                self._topics[name] = _TopicState(spec)
        if previous is not spec and previous.schema.name != spec.schema.name:
            raise MessageError(f"topic {name!r} is already registered as {previous.schema.name}")

    def add_metadata(self, name: str, data: Mapping[str, Any]) -> None:
        """Store a metadata record (values as strings, non-strings as YAML) in the MCAP file
        (every file of a split bag) and under ``<name>.<key>`` in metadata.yaml's custom_data."""
        if name == ROSBAG2_RECORD:
            raise InputError(f"metadata record name {name!r} is reserved for rosbag2")
        record = {str(k): metadata_value(v) for k, v in data.items()}
        with self._lock:
            self._check_open()
            self._custom.update(custom_data_entries(name, record))
            self._records[name] = {**self._records.get(name, {}), **record}
            self._work.append(("meta", len(self._files) - 1, name, record))
        self._wake.set()

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> bool:
        """Add one serialized (CDR) message; False if it was dropped (too many waiting)."""
        state = self._topics.get(topic)
        if state is None:
            self.register_topic(topic)
            state = self._topics[topic]
        with self._lock:
            if self._closing or self._error is not None:
                self._check_open()
            return self._add(state, data, log_time_ns,
                             log_time_ns if publish_time_ns is None else publish_time_ns)

    def write_batch(self, topic: str, items: Sequence[tuple[bytes, int, int]]) -> int:
        """Add several serialized messages of one topic, ``(data, log_ns, publish_ns)`` each,
        under one lock (the recorder's bulk path); returns how many were accepted."""
        state = self._topics.get(topic)
        if state is None:
            self.register_topic(topic)
            state = self._topics[topic]
        with self._lock:
            self._check_open()
            add = self._add
            return sum(add(state, data, log_ns, publish_ns) for data, log_ns, publish_ns in items)

    def _add(self, state: _TopicState, data: bytes, log_time_ns: int,
             publish_time_ns: int) -> bool:
        """One message into the current chunk (the lock is held)."""
        if self._waiting >= self._queue_size:
            self._dropped += 1
            return False
        current = self._files[-1]
        if self._splits and current.count and self._must_split(current, log_time_ns):
            self._split()
            current = self._files[-1]
        if state.file is not current:
            state.channel = current.channels.get(state.spec.name) or \
                self._open_channel(current, state.spec)
            state.file = current
        state.sequence = sequence = (state.sequence + 1) & 0xFFFFFFFF
        state.count += 1
        chunk = self._chunk
        if not chunk.count:
            chunk.opened = time.monotonic()
        chunk.add(state.channel, sequence, log_time_ns, publish_time_ns, data)
        self._accepted += 1
        current.count += 1
        if current.start_ns is None or log_time_ns < current.start_ns:
            current.start_ns = log_time_ns
        if log_time_ns > current.end_ns:
            current.end_ns = log_time_ns
        self._waiting += 1
        if len(chunk.buffer) >= self._chunk_size:
            self._close_chunk()
        return True

    def write_message(self, topic: str, message: Any, log_time_ns: int,
                      publish_time_ns: int | None = None) -> bool:
        """Serialize an rclpy message (exactly, see :func:`msgs_py.cdr.serialize`) and add it."""
        return self.write(topic, serialize(message), log_time_ns, publish_time_ns)

    def close(self) -> WriteStats:
        """Write what is waiting, the summaries and the final metadata.yaml. Idempotent."""
        if self._stats is not None:
            return self._stats
        with self._lock:
            if not self._closing:
                self._close_chunk()
                self._work.append(("meta", len(self._files) - 1, ROSBAG2_RECORD,
                                   rosbag2_record(self._information(CLOSED))))
                self._work.append(("finish", len(self._files) - 1))
                self._closing = True
        self._wake.set()
        self._thread.join()
        try:
            if self._error is not None:
                raise BagError(f"writing {self._files[-1].path} failed: {self._error}")
            write_metadata_file(self.path, self._information(CLOSED))
        except OSError as err:
            raise BagError(f"closing {self.path} failed: {err}") from None
        files = [f for f in self._files]
        starts = [f.start_ns for f in files if f.start_ns is not None]
        counts = self._topic_counts()
        self._stats = WriteStats(self.path, sum(counts.values()), self._dropped,
                                 sum(f.path.stat().st_size for f in files), counts,
                                 min(starts) if starts else 0,
                                 max((f.end_ns for f in files), default=0),
                                 tuple(f.path for f in files))
        return self._stats

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- caller side, under the lock -----------------------------------------------------------

    def _check_open(self) -> None:
        if self._closing:
            raise BagError(f"bag {self.path} is closed")
        if self._error is not None:
            raise BagError(f"writing {self._files[-1].path} failed: {self._error}")

    def _start_file(self) -> None:
        index = len(self._files)
        self._files.append(_FileTotals(self.path / f"{self.run_id}_{index}.mcap"))

    def _must_split(self, current: _FileTotals, log_ns: int) -> bool:
        if self.max_bag_duration_ns and current.start_ns is not None \
                and log_ns - current.start_ns >= self.max_bag_duration_ns:
            return True
        if self.max_bag_size:
            chunk = self._chunk
            estimate = current.bytes_estimate + len(chunk.buffer) * self._ratio \
                + 16 * chunk.count + current.closing_bytes  # 16: a message index entry
            return estimate >= self.max_bag_size
        return False

    def _split(self) -> None:
        """Finish the current file and start the next (the writer thread does the I/O)."""
        self._close_chunk()
        old = len(self._files) - 1
        self._work.append(("meta", old, ROSBAG2_RECORD,
                           rosbag2_record(self._information(RECORDING))))
        self._work.append(("finish", old))
        self._start_file()
        new = len(self._files) - 1
        self._work.append(("open", new, self._files[new].path))
        for name, record in self._records.items():
            self._work.append(("meta", new, name, record))
        self._wake.set()

    def _open_channel(self, current: _FileTotals, spec: TopicSpec) -> int:
        index = len(self._files) - 1
        schema_id = current.schemas.get(spec.schema.name)
        if schema_id is None:
            schema_id = current.schemas[spec.schema.name] = len(current.schemas) + 1
            self._work.append(("schema", index, schema_id, spec.schema))
            current.closing_bytes += len(spec.schema.data) + len(spec.schema.name) + 40
        channel = current.channels[spec.name] = len(current.channels) + 1
        current.closing_bytes += len(spec.offered_qos_profiles) + len(spec.name) + 200
        self._work.append(("channel", index, channel, spec, schema_id))
        return channel

    def _close_chunk(self) -> None:
        chunk = self._chunk
        if chunk.count:
            current = self._files[-1]
            current.bytes_estimate += len(chunk.buffer) * self._ratio
            self._work.append(("chunk", len(self._files) - 1, chunk))
            self._chunk = ChunkBuilder()
            self._wake.set()

    def _topic_counts(self) -> dict[str, int]:
        """Messages accepted per topic, in the order topics got their first message."""
        return {name: state.count for name, state in list(self._topics.items()) if state.count}

    def _information(self, status: str) -> dict[str, Any]:
        counts = self._topic_counts()
        topics = [TopicEntry(name, spec.schema.name, spec.offered_qos_profiles,
                             spec.schema.type_hash, counts[name])
                  for name, spec in list(self._specs.items()) if name in counts]
        return bag_information([f.entry() for f in self._files], topics,
                               {**self._custom, STATUS_KEY: status})

    # --- writer thread ------------------------------------------------------------------------

    def _run(self) -> None:
        last_flush = time.monotonic()
        try:
            while True:
                self._wake.wait(max(0.001, self._flush_period / 4))
                self._wake.clear()
                self._drain()
                now = time.monotonic()
                with self._lock:
                    closing = self._closing and not self._work
                    if not closing and self._chunk.count \
                            and now - self._chunk.opened >= self._flush_period:
                        self._close_chunk()
                if closing:
                    return
                self._drain()
                if now - last_flush >= self._flush_period:
                    for mcap in self._open.values():
                        mcap.flush()  # pushes the chunks to the OS, with a provisional end
                    with self._lock:
                        information = self._information(RECORDING)
                    # a provisional metadata.yaml with the files, topics and counts so far, so
                    # that a bag cut short opens in rosbag2-style readers as it is
                    write_metadata_file(self.path, information)
                    last_flush = now
        except BaseException as err:  # reported by write() and close()
            self._error = err
            for mcap in self._open.values():
                mcap.abandon()

    def _drain(self) -> None:
        while True:
            with self._lock:
                if not self._work:
                    return
                item = self._work.popleft()
            kind, index = item[0], item[1]
            if kind == "open":
                mcap = self._open[index] = McapFile(item[2], self.compression)
                mcap.header(PROFILE, library_string())
                continue
            mcap = self._open[index]
            if kind == "chunk":
                chunk = item[2]
                before = mcap.size
                mcap.chunk(chunk)
                with self._lock:
                    self._waiting -= chunk.count
                    if chunk.buffer:  # learn the compression ratio for the size split
                        self._ratio = 0.8 * self._ratio + 0.2 * min(
                            1.0, (mcap.size - before) / len(chunk.buffer))
                        self._files[index].bytes_estimate = mcap.size
                mcap.flush()
            elif kind == "schema":
                spec_schema = item[3]
                mcap.schema(item[2], spec_schema.name, spec_schema.encoding, spec_schema.data)
            elif kind == "channel":
                spec = item[3]
                mcap.channel(item[2], spec.name, SERIALIZATION, item[4],
                             {"offered_qos_profiles": spec.offered_qos_profiles,
                              "topic_type_hash": spec.schema.type_hash})
            elif kind == "meta":
                mcap.metadata(item[2], item[3])
            elif kind == "finish":
                mcap.finish()
                del self._open[index]
