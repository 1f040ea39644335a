"""``bag export --csv``: one CSV per topic, one column per leaf field.

Columns: ``log_time_ns``, ``publish_time_ns``, then the message's leaves in field order,
nested names joined by ``.`` and array elements by their index (``header.stamp.sec``,
``name.0``, ``position.1``, ``markers.0.points.3.x``). Arrays whose length varies get the
columns of their longest occurrence; shorter messages leave those cells empty. Floats are
written by ``repr`` so they read back exactly. Types that are not installed are decoded from the
definition embedded in the bag (same columns as the installed class would give).

A topic whose messages cannot be decoded is skipped (named in :attr:`ExportResult.skipped`)
and the others are exported; damaged chunks are skipped and reported in
:attr:`ExportResult.report`.
"""
from __future__ import annotations

import array
import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from cableloop_sim.errors import BagError

from .reader import BagLike, Decoders, ReadReport, iter_decoded_records, open_bag, scan

TIME_COLUMNS = ("log_time_ns", "publish_time_ns")


def _is_message(value: Any) -> bool:
    """An rclpy message, or a dynamic (mcap_ros2) message: a namespace with field slots."""
    return hasattr(value, "get_fields_and_field_types") or hasattr(value, "_full_text")


def _fields(message: Any) -> Iterator[tuple[str, str]]:
    """(name, rosidl type or "") of a message's fields, in order."""
    if hasattr(message, "get_fields_and_field_types"):
        yield from message.get_fields_and_field_types().items()
    else:  # mcap_ros2 gives `byte` as int and byte[] as bytes: no octet special case needed
        for name in type(message).__slots__:
            yield name, ""


def _cell(value: Any) -> str:
    if isinstance(value, bytes):  # a `byte`/`octet` value
        return str(value[0]) if len(value) == 1 else value.hex()
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, np.integer):
        return str(int(value))
    return str(value)


def _leaves(key: str, value: Any, field_type: str) -> Iterator[tuple[str, str]]:
    if _is_message(value):
        yield from flatten(value, f"{key}.")
    elif isinstance(value, (list, tuple, array.array, np.ndarray)) or (
            isinstance(value, bytes) and field_type != "octet"):
        for i, item in enumerate(value):
            # elements of a bytes sequence come out as int already
            yield from _leaves(f"{key}.{i}", item, "octet")
    else:
        yield key, _cell(value)


def flatten(message: Any, prefix: str = "") -> Iterator[tuple[str, str]]:
    """(column, text) of every leaf of a message, in field order."""
    for name, field_type in _fields(message):
        yield from _leaves(f"{prefix}{name}", getattr(message, name), field_type)


def csv_name(topic: str) -> str:
    """``/cableloop/joint_states`` -> ``cableloop.joint_states.csv``."""
    return topic.strip("/").replace("/", ".") + ".csv"


@dataclass
class ExportResult:
    """What ``export_csv`` wrote: topic -> CSV, the topics it skipped and why, and the read
    report (damage, a file cut short)."""

    files: dict[str, Path] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    report: ReadReport = field(default_factory=ReadReport)

    @property
    def complete(self) -> bool:
        return not self.skipped and not self.report.problems()


def export_csv(path: BagLike, out_dir: str | Path) -> ExportResult:
    """Write one CSV per topic into ``out_dir``: every readable message of every topic that
    decodes; the others are listed in the result's ``skipped``."""
    bag = open_bag(path)
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise BagError(f"cannot create {out_dir}: {err}") from None
    decoders = Decoders()
    result = ExportResult()

    def decoded() -> Iterator[tuple[str, Any, int, int]]:
        report = ReadReport()
        for message, schema in iter_decoded_records(bag, strict=False, report=report):
            if message.topic in result.skipped:
                continue
            try:
                item = decoders.decode(message, schema)
            except BagError as err:
                result.skipped[message.topic] = str(err)
                continue
            yield message.topic, item.message, item.log_time_ns, item.publish_time_ns
        result.report = report

    # First pass: the union of columns per topic, in order of first appearance (every topic
    # gets a file, one without messages too).
    columns: dict[str, dict[str, None]] = {name: {} for name in scan(bag, verify=False).topics}
    for topic, message, _, _ in decoded():
        known = columns.setdefault(topic, {})
        for key, _ in flatten(message):
            known.setdefault(key, None)
    topics = [t for t in columns if t not in result.skipped]
    files, writers = {}, {}
    try:
        for topic in topics:
            files[topic] = open(out_dir / csv_name(topic), "w", newline="", encoding="utf-8")
            writers[topic] = csv.writer(files[topic])
            writers[topic].writerow([*TIME_COLUMNS, *columns[topic]])
        for topic, message, log_ns, publish_ns in decoded():
            if topic in writers:
                cells = dict(flatten(message))
                writers[topic].writerow([log_ns, publish_ns,
                                         *(cells.get(c, "") for c in columns[topic])])
    except OSError as err:
        raise BagError(f"cannot write CSV into {out_dir}: {err}") from None
    finally:
        for f in files.values():
            f.close()
    result.files = {topic: out_dir / csv_name(topic) for topic in topics}
    return result
