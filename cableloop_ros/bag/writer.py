"""BagWriter: a rosbag2 MCAP bag written by a background thread.

Callers (the recorder's subscription callbacks) only append to a bounded queue, so writing
never blocks a publisher; when the queue is full the message is dropped and counted. The
writer thread closes the current chunk at a size limit and at least every ``flush_period``
seconds, so after a crash the file is readable up to its last complete chunk.
"""
from __future__ import annotations

import collections
import os
import re
import struct
import threading
import time
from dataclasses import dataclass, field
from datetime import datetime
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any, Mapping, Sequence

from mcap.writer import CompressionType, Writer
from rclpy.qos import QoSProfile

from cableloop_sim.errors import BagError, InputError
from msgs_py.cdr import serialize
from msgs_py.errors import MessageError
from msgs_py.qos import offered_qos_yaml
from msgs_py.schemas import Schema, schema
from msgs_py.topics import find_topic

from .metadata import (CLOSED, RECORDING, ROS_DISTRO, SERIALIZATION, STATUS_KEY, TopicEntry,
                       bag_information, custom_data_entries, dump_yaml, metadata_value,
                       write_metadata_file)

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
    """The MCAP header's library field."""
    try:
        mcap_version = version("mcap")
    except PackageNotFoundError:
        mcap_version = "unknown"
    return f"cableloop/{software_version()} (mcap-python/{mcap_version})"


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


@dataclass
class _Totals:
    counts: dict[str, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int = 0


#: An MCAP Footer record (no summary: summary_start = 0) followed by the closing magic.
_PROVISIONAL_END = b"\x02" + struct.pack("<QQQI", 20, 0, 0, 0) + b"\x89MCAP0\r\n"


class _TrailedFile:
    """The MCAP file as the writer's stream: each flush writes the new records *and* a provisional
    footer (no summary) in one ``pwrite`` at the end of the data, the next flush writing over it.
    So at any moment, a recorder killed with SIGKILL included, the file on disk is a valid MCAP
    file without a summary, which every reader (mcap, rosbags) can scan up to the last flush."""

    def __init__(self, path: Path):
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._end = 0  # bytes of real data on disk (the provisional end follows them)
        self._pending = bytearray()

    def write(self, data: bytes) -> int:
        self._pending += data
        return len(data)

    def tell(self) -> int:
        return self._end + len(self._pending)

    def flush(self, final: bool = False) -> None:
        if self._pending:
            os.pwrite(self._fd, bytes(self._pending) + (b"" if final else _PROVISIONAL_END), self._end)
            self._end += len(self._pending)
            self._pending.clear()

    def close(self) -> None:
        """Write the rest (the real summary and footer) and cut the provisional end off."""
        self.flush(final=True)
        os.ftruncate(self._fd, self._end)
        os.close(self._fd)


class BagWriter:
    """Writes ``<directory>/<run_id>/`` with ``<run_id>_0.mcap`` and ``metadata.yaml``.

    :param queue_size: messages held before new ones are dropped (see :attr:`dropped`).
    :param chunk_size: uncompressed bytes after which a chunk is closed.
    :param flush_period: seconds after which a chunk holding messages is closed anyway.
    """

    def __init__(self, directory: str | Path, run_id: str | None = None, *,
                 queue_size: int = 200_000, chunk_size: int = 1 << 20,
                 flush_period: float = 0.5, compression: str = "zstd") -> None:
        run_id = run_id or default_run_id()
        if not _RUN_ID.match(run_id):
            raise InputError(f"run id {run_id!r} must be letters, digits, '_', '-', '.'")
        if compression not in ("zstd", "none"):
            raise InputError(f"compression {compression!r} must be 'zstd' or 'none'")
        self.run_id = run_id
        self.path = Path(directory) / run_id
        self.mcap_path = self.path / f"{run_id}_0.mcap"
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            raise BagError(f"bag directory {self.path} already exists and is not empty")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self._file = _TrailedFile(self.mcap_path)
        except OSError as err:
            raise BagError(f"cannot create bag {self.mcap_path}: {err}") from None
        self._mcap = Writer(self._file, chunk_size=chunk_size,
                            compression=CompressionType.ZSTD if compression == "zstd"
                            else CompressionType.NONE)
        self._mcap.start(profile=PROFILE, library=library_string())

        self._specs: dict[str, TopicSpec] = {}
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._sequence: dict[str, int] = {}
        self._custom: dict[str, str] = {}
        self._totals = _Totals()
        self._queue: collections.deque = collections.deque()
        self._queue_size = queue_size
        self._flush_period = flush_period
        self._dropped = 0
        self._drop_lock = threading.Lock()
        self._closing = threading.Event()
        self._error: BaseException | None = None
        self._stats: WriteStats | None = None

        # Written at open, like rosbag2: a bag cut short still says what it is.
        placeholder = self._information(RECORDING)
        self._mcap.add_metadata(ROSBAG2_RECORD, rosbag2_record(placeholder))
        self._mcap.flush()
        write_metadata_file(self.path, placeholder)
        self._thread = threading.Thread(target=self._run, name=f"bag-writer-{run_id}",
                                        daemon=True)
        self._thread.start()

    # --- caller side --------------------------------------------------------------------------

    @property
    def dropped(self) -> int:
        """Messages refused because the queue was full."""
        return self._dropped

    @property
    def counts(self) -> dict[str, int]:
        """Messages handed to the MCAP file so far, per topic."""
        return dict(self._totals.counts)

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
        previous = self._specs.setdefault(name, spec)
        if previous is not spec and previous.schema.name != spec.schema.name:
            raise MessageError(f"topic {name!r} is already registered as {previous.schema.name}")

    def add_metadata(self, name: str, data: Mapping[str, Any]) -> None:
        """Store a metadata record (values as strings, non-strings as YAML) in the MCAP and
        under ``<name>.<key>`` in metadata.yaml's custom_data."""
        if name == ROSBAG2_RECORD:
            raise InputError(f"metadata record name {name!r} is reserved for rosbag2")
        self._check_open()
        record = {str(k): metadata_value(v) for k, v in data.items()}
        self._custom.update(custom_data_entries(name, record))
        self._queue.append(("meta", name, record))  # never dropped

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> bool:
        """Queue one serialized (CDR) message; False if it was dropped (queue full)."""
        spec = self._specs.get(topic)
        if spec is None:
            self.register_topic(topic)
            spec = self._specs[topic]
        self._check_open()
        if len(self._queue) >= self._queue_size:
            with self._drop_lock:
                self._dropped += 1
            return False
        self._queue.append((spec, data, log_time_ns,
                            log_time_ns if publish_time_ns is None else publish_time_ns))
        return True

    def write_message(self, topic: str, message: Any, log_time_ns: int,
                      publish_time_ns: int | None = None) -> bool:
        """Serialize an rclpy message (exactly, see :func:`msgs_py.cdr.serialize`) and queue it."""
        return self.write(topic, serialize(message), log_time_ns, publish_time_ns)

    def close(self) -> WriteStats:
        """Write what is queued, the summary and the final metadata.yaml. Idempotent."""
        if self._stats is not None:
            return self._stats
        self._closing.set()
        self._thread.join()
        # a write() racing close() may have queued after the thread left: count it as dropped
        self._dropped += sum(1 for item in self._queue if item[0] != "meta")
        self._queue.clear()
        try:
            if self._error is not None:
                raise BagError(f"writing {self.mcap_path} failed: {self._error}")
            information = self._information(CLOSED)
            self._mcap.add_metadata(ROSBAG2_RECORD, rosbag2_record(information))
            self._mcap.finish()
            self._file.close()
            write_metadata_file(self.path, information)
        except OSError as err:
            raise BagError(f"closing {self.mcap_path} failed: {err}") from None
        totals = self._totals
        self._stats = WriteStats(self.path, sum(totals.counts.values()), self._dropped,
                                 self.mcap_path.stat().st_size, dict(totals.counts),
                                 totals.start_ns or 0, totals.end_ns)
        return self._stats

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _check_open(self) -> None:
        if self._closing.is_set():
            raise BagError(f"bag {self.path} is closed")
        if self._error is not None:
            raise BagError(f"writing {self.mcap_path} failed: {self._error}")

    def _information(self, status: str) -> dict[str, Any]:
        totals = self._totals
        topics = [TopicEntry(name, spec.schema.name, spec.offered_qos_profiles,
                             spec.schema.type_hash, totals.counts.get(name, 0))
                  for name, spec in list(self._specs.items()) if name in self._channels]
        start = totals.start_ns or 0
        duration = totals.end_ns - start if totals.start_ns is not None else 0
        return bag_information(self.mcap_path.name, topics, start, duration,
                               {**self._custom, STATUS_KEY: status})

    # --- writer thread ------------------------------------------------------------------------

    def _run(self) -> None:
        last_flush = time.monotonic()
        unflushed = False
        try:
            while True:
                try:
                    item = self._queue.popleft()
                except IndexError:
                    if self._closing.is_set():
                        return
                    self._closing.wait(0.002)
                    item = None
                if item is not None:
                    if item[0] == "meta":
                        self._mcap.add_metadata(item[1], item[2])
                    else:
                        self._add_message(*item)
                        unflushed = True
                if unflushed and time.monotonic() - last_flush >= self._flush_period:
                    self._mcap.flush()  # closes the chunk and pushes it to the OS
                    # a provisional metadata.yaml with the topics and counts so far, so that a
                    # bag cut short opens in rosbag2-style readers as it is
                    write_metadata_file(self.path, self._information(RECORDING))
                    last_flush, unflushed = time.monotonic(), False
        except BaseException as err:  # reported by write() and close()
            self._error = err

    def _add_message(self, spec: TopicSpec, data: bytes, log_ns: int, publish_ns: int) -> None:
        channel = self._channels.get(spec.name)
        if channel is None:
            channel = self._open_channel(spec)
        sequence = self._sequence[spec.name] = (self._sequence[spec.name] + 1) & 0xFFFFFFFF
        self._mcap.add_message(channel, log_time=log_ns, data=data, publish_time=publish_ns,
                               sequence=sequence)
        totals = self._totals
        totals.counts[spec.name] = totals.counts.get(spec.name, 0) + 1
        if totals.start_ns is None or log_ns < totals.start_ns:
            totals.start_ns = log_ns
        if log_ns > totals.end_ns:
            totals.end_ns = log_ns

    def _open_channel(self, spec: TopicSpec) -> int:
        schema_id = self._schemas.get(spec.schema.name)
        if schema_id is None:
            schema_id = self._mcap.register_schema(spec.schema.name, spec.schema.encoding,
                                                   spec.schema.data)
            self._schemas[spec.schema.name] = schema_id
        channel = self._mcap.register_channel(
            spec.name, SERIALIZATION, schema_id,
            {"offered_qos_profiles": spec.offered_qos_profiles,
             "topic_type_hash": spec.schema.type_hash})
        self._channels[spec.name] = channel
        self._sequence[spec.name] = 0
        return channel
