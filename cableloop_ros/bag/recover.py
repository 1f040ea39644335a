"""``bag rebuild-metadata``: regenerate metadata.yaml from the MCAP file, repairing a file cut
short first.

A file without footer (the recorder was killed) is rewritten up to its last complete record
and closed with a summary, as ``mcap recover`` does, so that every MCAP reader opens it; the
rewrite goes to a temporary file that replaces the original only once complete.
"""
from __future__ import annotations

import os
from typing import Any, Callable

import yaml
from mcap.records import Channel, Header, Message, Metadata, Schema
from mcap.writer import CompressionType, Writer

from cableloop_sim.errors import BagError

from .info import BagInfo, bag_info
from .metadata import (CLOSED, RECOVERED, STATUS_KEY, TopicEntry, bag_information,
                       custom_data_entries, write_metadata_file)
from .reader import (Bag, BagLike, Contents, ScanState, check_channel, read_records, open_bag,
                     summary_contents)
from .writer import ROSBAG2_RECORD, rosbag2_record


def _last_status(contents: Contents) -> str | None:
    """The status in the last ``rosbag2`` record of the file (rosbag2 reads the last one)."""
    for record in reversed(contents.metadata):
        if record.name == ROSBAG2_RECORD:
            try:
                information = yaml.safe_load(record.metadata.get("serialized_metadata", ""))
                return (information.get("custom_data") or {}).get(STATUS_KEY)
            except (yaml.YAMLError, AttributeError):
                return None
    return None


def _information(bag: Bag, contents: Contents, status: str) -> dict[str, Any]:
    custom: dict[str, str] = {}
    for record in contents.metadata:
        if record.name != ROSBAG2_RECORD:
            custom.update(custom_data_entries(record.name, record.metadata))
    custom[STATUS_KEY] = status
    topics = [TopicEntry(c.topic, contents.schemas[c.schema_id].name,
                         c.metadata.get("offered_qos_profiles", ""),
                         c.metadata.get("topic_type_hash", ""), contents.counts.get(c.id, 0))
              for c in sorted(contents.channels.values(), key=lambda c: c.id)]
    start = contents.start_ns or 0
    return bag_information(bag.mcap_path.name, topics, start, contents.end_ns - start, custom)


def _rewrite(bag: Bag, information: Callable[[Contents], dict[str, Any]]) -> Contents:
    """Copy every complete record into a new, properly closed file and swap it in."""
    tmp = bag.mcap_path.with_name(f".{bag.mcap_path.name}.recovering")
    contents = Contents(state=ScanState())
    old_schemas: dict[int, Schema] = {}
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    try:
        with open(bag.mcap_path, "rb") as f, open(tmp, "wb") as out:
            writer = Writer(out, compression=CompressionType.ZSTD)
            for record in read_records(f, bag.mcap_path, contents.state):
                if isinstance(record, Header):
                    contents.header = record
                    writer.start(record.profile, f"{record.library}; recovered by cableloop")
                elif isinstance(record, (Schema, Channel)) and record.id in (
                        schema_ids if isinstance(record, Schema) else channel_ids):
                    continue  # repeated in the summary section
                elif isinstance(record, Schema):
                    new = writer.register_schema(record.name, record.encoding, record.data)
                    old_schemas[record.id], schema_ids[record.id] = record, new
                    contents.schemas[new] = Schema(id=new, name=record.name,
                                                   encoding=record.encoding, data=record.data)
                elif isinstance(record, Channel):
                    check_channel(bag.mcap_path, record, old_schemas)
                    new = writer.register_channel(record.topic, record.message_encoding,
                                                  schema_ids[record.schema_id], record.metadata)
                    channel_ids[record.id] = new
                    contents.channels[new] = Channel(
                        id=new, topic=record.topic, message_encoding=record.message_encoding,
                        schema_id=schema_ids[record.schema_id], metadata=record.metadata)
                elif isinstance(record, Message):
                    cid = channel_ids.get(record.channel_id)
                    if cid is None:
                        raise BagError(f"{bag.mcap_path}: message on unknown channel "
                                       f"{record.channel_id}")
                    writer.add_message(cid, record.log_time, record.data, record.publish_time,
                                       record.sequence)
                    contents.counts[cid] = contents.counts.get(cid, 0) + 1
                    if contents.start_ns is None or record.log_time < contents.start_ns:
                        contents.start_ns = record.log_time
                    contents.end_ns = max(contents.end_ns, record.log_time)
                elif isinstance(record, Metadata) and record.name != ROSBAG2_RECORD:
                    writer.add_metadata(record.name, record.metadata)
                    contents.metadata.append(record)
            writer.add_metadata(ROSBAG2_RECORD, rosbag2_record(information(contents)))
            writer.finish()
        os.replace(tmp, bag.mcap_path)
    except OSError as err:
        raise BagError(f"cannot rewrite {bag.mcap_path}: {err}") from None
    finally:
        tmp.unlink(missing_ok=True)
    return contents


def rebuild_metadata(path: BagLike) -> BagInfo:
    """Regenerate ``metadata.yaml`` by reading the MCAP file (repairing it if it was cut
    short) and return the bag's new :class:`BagInfo`."""
    bag = open_bag(path, require_metadata=False)
    contents = summary_contents(bag)
    if contents is None:
        contents = _rewrite(bag, lambda c: _information(bag, c, RECOVERED))
        status = RECOVERED
    else:  # complete: closed, unless an earlier repair said otherwise
        status = RECOVERED if _last_status(contents) == RECOVERED else CLOSED
    write_metadata_file(bag.path, _information(bag, contents, status))
    return bag_info(bag.path)
