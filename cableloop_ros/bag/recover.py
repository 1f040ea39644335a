"""``bag rebuild-metadata``: regenerate metadata.yaml from the MCAP files, repairing them first.

Every file is read through (chunk CRCs checked). A file that is complete and undamaged is kept as
it is; a file cut short (the recorder was killed), without summary, or with damaged chunks is
rewritten with every record that is readable and closed with a summary, as ``mcap recover``
does, so that every MCAP reader opens it. The rewrite goes to a temporary file that replaces the
original only once complete; a damaged original is kept beside it as ``<file>.damaged``.
The repair is noted in metadata.yaml's custom_data (``cableloop.repair``).
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.records import Channel, Metadata, Schema

from cableloop_sim.errors import BagError

from .info import BagInfo, bag_info
from .mcap_read import FileReport, McapFileReader
from .mcap_write import ChunkBuilder, McapFile
from .metadata import (CLOSED, RECOVERED, STATUS_KEY, FileEntry, TopicEntry, bag_information,
                       custom_data_entries, write_metadata_file)
from .reader import Bag, BagLike, ReadReport, check_channel, open_bag
from .writer import ROSBAG2_RECORD, rosbag2_record

REPAIR_KEY = "cableloop.repair"
_CHUNK_BYTES = 1 << 20


@dataclass
class _FileContents:
    path: Path
    header_profile: str = "ros2"
    header_library: str = ""
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: list[Metadata] = field(default_factory=list)
    counts: dict[int, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int = 0
    report: FileReport | None = None

    def entry(self) -> FileEntry:
        start = self.start_ns or 0
        count = sum(self.counts.values())
        return FileEntry(self.path.name, start, self.end_ns - start if count else 0, count)


def _last_status(metadata: list[Metadata]) -> str | None:
    """The status in the last ``rosbag2`` record of a file (rosbag2 reads the last one)."""
    for record in reversed(metadata):
        if record.name == ROSBAG2_RECORD:
            try:
                information = yaml.safe_load(record.metadata.get("serialized_metadata", ""))
                return (information.get("custom_data") or {}).get(STATUS_KEY)
            except (yaml.YAMLError, AttributeError):
                return None
    return None


def _copy_channel(out: McapFile, channel: Channel, schemas: dict, written_schemas: set[int]) -> None:
    """Write ``channel`` into ``out``, preceded by its schema the first time that is needed."""
    if channel.schema_id not in written_schemas:
        schema = schemas[channel.schema_id]
        out.schema(schema.id, schema.name, schema.encoding, schema.data)
        written_schemas.add(schema.id)
    out.channel(channel.id, channel.topic, channel.message_encoding, channel.schema_id,
                channel.metadata)


def _read(path: Path, rewrite_to: Path | None) -> tuple[_FileContents, McapFile | None]:
    """One pass over a file: what it holds; with ``rewrite_to``, its readable records copied
    into a new file (still open: the caller adds the metadata records and finishes it)."""
    reader = McapFileReader(path)
    contents = _FileContents(path)
    out: McapFile | None = None
    written_schemas: set[int] = set()
    written_channels: set[int] = set()
    chunk = ChunkBuilder()
    try:
        if rewrite_to is not None:
            out = McapFile(rewrite_to, "zstd")
        for channel_id, sequence, log, publish, data in reader.messages(payload=out is not None):
            if out is not None:
                if contents.header_library == "" and reader.header is not None:
                    contents.header_library = reader.header.library
                    out.header(reader.header.profile,
                               f"{reader.header.library}; recovered by cableloop")
                if channel_id not in written_channels:
                    channel = reader.channels[channel_id]
                    check_channel(path, channel, reader.schemas)
                    _copy_channel(out, channel, reader.schemas, written_schemas)
                    written_channels.add(channel_id)
                chunk.add(channel_id, sequence, log, publish, data)
                if len(chunk.buffer) >= _CHUNK_BYTES:
                    out.chunk(chunk)
                    chunk = ChunkBuilder()
            contents.counts[channel_id] = contents.counts.get(channel_id, 0) + 1
            if contents.start_ns is None or log < contents.start_ns:
                contents.start_ns = log
            contents.end_ns = max(contents.end_ns, log)
        if reader.header is not None:
            contents.header_profile = reader.header.profile
            contents.header_library = reader.header.library
        for channel in reader.channels.values():
            check_channel(path, channel, reader.schemas)
        contents.schemas, contents.channels = dict(reader.schemas), dict(reader.channels)
        contents.metadata = list(reader.metadata)
        contents.report = reader.report
        if out is not None:
            if reader.header is not None and not written_channels:
                out.header(reader.header.profile,
                           f"{reader.header.library}; recovered by cableloop")
            for channel in reader.channels.values():  # channels without a readable message
                if channel.id not in written_channels:
                    _copy_channel(out, channel, reader.schemas, written_schemas)
            out.chunk(chunk)
    except BaseException:
        if out is not None:
            out.abandon()
        raise
    return contents, out


def _needs_rewrite(report: FileReport) -> bool:
    return bool(report.damage or report.truncated or report.unknown_channel
                or not report.summary)


def _topics(files: list[_FileContents]) -> list[TopicEntry]:
    merged: dict[str, TopicEntry] = {}
    for contents in files:
        for channel in sorted(contents.channels.values(), key=lambda c: c.id):
            schema = contents.schemas[channel.schema_id]
            count = contents.counts.get(channel.id, 0)
            previous = merged.get(channel.topic)
            merged[channel.topic] = TopicEntry(
                channel.topic, schema.name, channel.metadata.get("offered_qos_profiles", ""),
                channel.metadata.get("topic_type_hash", ""),
                count + (previous.message_count if previous else 0))
    return list(merged.values())


def _information(files: list[_FileContents], status: str, repair: str | None) -> dict[str, Any]:
    custom: dict[str, str] = {}
    for contents in files:
        for record in contents.metadata:
            if record.name != ROSBAG2_RECORD:
                custom.update(custom_data_entries(record.name, record.metadata))
    custom[STATUS_KEY] = status
    if repair:
        custom[REPAIR_KEY] = repair
    return bag_information([c.entry() for c in files], _topics(files), custom)


def rebuild_metadata(path: BagLike) -> BagInfo:
    """Regenerate ``metadata.yaml`` by reading the MCAP files (repairing those cut short or
    damaged, keeping every readable message) and return the bag's new :class:`BagInfo`."""
    bag = open_bag(path)
    if bag.metadata is None and (bag.path / "metadata.yaml").is_file() and len(bag.files) == 1:
        bag = Bag(bag.path, bag.files, None)  # one file of a split bag named: that file alone
    report = ReadReport()
    first = [_read(p, None)[0] for p in bag.files]
    report.files = [c.report for c in first if c.report is not None]
    damage_text = report.describe_damage()
    previous = {c.path: _last_status(c.metadata) for c in first}
    final: list[_FileContents] = []
    rewritten: dict[Path, McapFile] = {}  # original path -> its copy, to finish
    repaired = False
    for contents in first:
        assert contents.report is not None
        if not _needs_rewrite(contents.report):
            final.append(contents)
            continue
        repaired = True
        tmp = contents.path.with_name(f".{contents.path.name}.recovering")
        tmp.unlink(missing_ok=True)
        try:
            copy, out = _read(contents.path, tmp)
            assert out is not None
            for record in copy.metadata:
                if record.name != ROSBAG2_RECORD:
                    out.metadata(record.name, record.metadata)
            final.append(copy)
            rewritten[copy.path] = out  # the rosbag2 record once every file is known (below)
        except OSError as err:
            tmp.unlink(missing_ok=True)
            raise BagError(f"cannot rewrite {contents.path}: {err}") from None
    was_recovered = any(s == RECOVERED for s in previous.values()) or (
        ((bag.metadata or {}).get("custom_data") or {}).get(STATUS_KEY) == RECOVERED)
    status = RECOVERED if repaired or was_recovered else CLOSED
    old_repair = ((bag.metadata or {}).get("custom_data") or {}).get(REPAIR_KEY)
    repair = f"dropped what was unreadable: {damage_text}" if damage_text else old_repair
    information = _information(final, status, repair)
    for contents in final:
        out = rewritten.get(contents.path)
        if out is None:
            continue
        tmp = out.path
        try:
            out.metadata(ROSBAG2_RECORD, rosbag2_record(information))
            out.finish()
            if contents.report is not None and (contents.report.damage
                                                or contents.report.unknown_channel):
                os.replace(contents.path, contents.path.with_name(contents.path.name
                                                                  + ".damaged"))
            os.replace(tmp, contents.path)
        except OSError as err:
            raise BagError(f"cannot rewrite {contents.path}: {err}") from None
        finally:
            tmp.unlink(missing_ok=True)
    try:
        write_metadata_file(bag.path, information)
    except OSError as err:
        raise BagError(f"cannot write {bag.path / 'metadata.yaml'}: {err}") from None
    return bag_info(bag.path)
