"""``bag export --csv``: one CSV per topic, one column per leaf field.

Columns: ``log_time_ns``, ``publish_time_ns``, then the message's leaves in field order,
nested names joined by ``.`` and array elements by their index (``header.stamp.sec``,
``name.0``, ``position.1``, ``markers.0.points.3.x``). Arrays whose length varies get the
columns of their longest occurrence; shorter messages leave those cells empty. Floats are
written by ``repr`` so they read back exactly.
"""
from __future__ import annotations

import array
import csv
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from cableloop_sim.errors import BagError

from .info import bag_info
from .reader import BagLike, iter_decoded, open_bag

TIME_COLUMNS = ("log_time_ns", "publish_time_ns")


def _is_message(value: Any) -> bool:
    return hasattr(value, "get_fields_and_field_types")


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
    """(column, text) of every leaf of an rclpy message, in field order."""
    for name, field_type in message.get_fields_and_field_types().items():
        yield from _leaves(f"{prefix}{name}", getattr(message, name), field_type)


def csv_name(topic: str) -> str:
    """``/cableloop/joint_states`` -> ``cableloop.joint_states.csv``."""
    return topic.strip("/").replace("/", ".") + ".csv"


def export_csv(path: BagLike, out_dir: str | Path) -> dict[str, Path]:
    """Write one CSV per topic into ``out_dir``; returns topic -> CSV path."""
    bag = open_bag(path)
    topics = [t.name for t in bag_info(bag).topics]
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise BagError(f"cannot create {out_dir}: {err}") from None
    # First pass: the union of columns per topic, in order of first appearance.
    columns: dict[str, dict[str, None]] = {t: {} for t in topics}
    for item in iter_decoded(bag):
        known = columns[item.topic]
        for key, _ in flatten(item.message):
            known.setdefault(key, None)
    files, writers = {}, {}
    try:
        for topic in topics:
            files[topic] = open(out_dir / csv_name(topic), "w", newline="", encoding="utf-8")
            writers[topic] = csv.writer(files[topic])
            writers[topic].writerow([*TIME_COLUMNS, *columns[topic]])
        for item in iter_decoded(bag):
            cells = dict(flatten(item.message))
            writers[item.topic].writerow([item.log_time_ns, item.publish_time_ns,
                                          *(cells.get(c, "") for c in columns[item.topic])])
    except OSError as err:
        raise BagError(f"cannot write CSV into {out_dir}: {err}") from None
    finally:
        for f in files.values():
            f.close()
    return {topic: out_dir / csv_name(topic) for topic in topics}
