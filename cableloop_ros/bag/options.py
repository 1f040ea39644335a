"""Recording options, as ``ros2 bag record`` names them, shared by ``cableloop run`` and
``teleop`` and carried to the recorder process.

- ``-o/--output NAME``: the bag directory itself (``ros2 bag record -o``); ``--bag DIR`` stays
  the parent folder of ``<run-id>/``.
- ``--max-bag-size BYTES``, ``--max-bag-duration S``: split into ``NAME_0.mcap``,
  ``NAME_1.mcap``, ... (each a complete MCAP file, all listed in metadata.yaml).
- ``--topics T ...`` / ``--exclude T ...``: which of the suite's topics (names or ``fnmatch``
  patterns such as ``'/cableloop/*'``) are recorded; default every topic of
  :mod:`msgs_py.topics`.
- ``--chunk-compression zstd|lz4|none``: MCAP chunk compression (rosbag2's MCAP storage
  ``compression`` setting; not rosbag2's file/message ``--compression-mode``).
"""
from __future__ import annotations

import argparse
import fnmatch
import math
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

from cableloop_sim.errors import InputError
from msgs_py import topics as topic_table
from msgs_py.topics import Topic

from ..argtypes import finite_non_negative, number_type
from .mcap_write import COMPRESSIONS


def suite_topics() -> list[Topic]:
    """Every topic :mod:`msgs_py.topics` defines: the table (``ALL_TOPICS``) in its order, then
    any other ``Topic`` the module defines, so a topic added there is recorded without an edit
    here."""
    out = list(topic_table.ALL_TOPICS)
    names = {t.name for t in out}
    for value in vars(topic_table).values():
        if isinstance(value, Topic) and value.name not in names:
            out.append(value)
            names.add(value.name)
    return out


@dataclass(frozen=True)
class RecordingOptions:
    """How the recorder writes its bag (see the module docstring)."""

    output: str | None = None
    max_bag_size: int = 0
    max_bag_duration: float = 0.0
    topics: tuple[str, ...] = ()
    exclude: tuple[str, ...] = ()
    compression: str = "zstd"

    def __post_init__(self) -> None:
        if self.compression not in COMPRESSIONS:
            raise InputError(f"chunk compression {self.compression!r} must be one of "
                             f"{', '.join(COMPRESSIONS)}")
        if not (isinstance(self.max_bag_size, int) and self.max_bag_size >= 0):
            raise InputError(f"max bag size must be a whole number of bytes >= 0, got "
                             f"{self.max_bag_size!r}")
        if not (math.isfinite(self.max_bag_duration) and self.max_bag_duration >= 0):
            raise InputError(f"max bag duration must be >= 0 s, got {self.max_bag_duration!r}")

    def writer_options(self) -> dict[str, Any]:
        """Keyword arguments of :class:`~.writer.BagWriter`."""
        return {"compression": self.compression, "max_bag_size": self.max_bag_size,
                "max_bag_duration": self.max_bag_duration}

    def select(self, topics: Iterable[Topic]) -> list[Topic]:
        """The topics to record: ``topics`` filtered by ``--topics`` then ``--exclude``. A
        pattern that matches no topic is an error naming it."""
        topics = list(topics)
        names = [t.name for t in topics]
        for pattern in (*self.topics, *self.exclude):
            if not fnmatch.filter(names, pattern):
                raise InputError(f"topic {pattern!r} matches no topic of the suite; known: "
                                 f"{', '.join(names)}")
        chosen = [t for t in topics
                  if (not self.topics or any(fnmatch.fnmatchcase(t.name, p) for p in self.topics))
                  and not any(fnmatch.fnmatchcase(t.name, p) for p in self.exclude)]
        if not chosen:
            raise InputError("--topics/--exclude leave no topic to record")
        return chosen


_byte_count = number_type(int, lambda v: v >= 0, "{text!r} is not a whole number of bytes",
                          "{text!r} must be >= 0 (0: no split)", "_byte_count")
_seconds = number_type(float, finite_non_negative, "{text!r} is not a number of seconds",
                       "{text!r} must be a finite number >= 0 (0: no split)", "_seconds")


def add_recording_options(parser: argparse.ArgumentParser) -> None:
    """Add ``-o``, ``--max-bag-size``, ``--max-bag-duration``, ``--topics``, ``--exclude`` and
    ``--chunk-compression`` to a parser that also has ``--bag``/``--run-id``."""
    group = parser.add_argument_group("recording (as ros2 bag record)")
    group.add_argument("-o", "--output", metavar="NAME",
                       help="the bag directory itself (instead of --bag DIR/<run-id>)")
    group.add_argument("--max-bag-size", type=_byte_count, default=0, metavar="BYTES",
                       help="split the bag into files of at most about BYTES (0: no split)")
    group.add_argument("--max-bag-duration", type=_seconds, default=0.0, metavar="S",
                       help="split the bag into files of S seconds each (0: no split)")
    group.add_argument("--topics", nargs="+", default=[], metavar="T",
                       help="record only these topics (names or patterns like '/cableloop/*')")
    group.add_argument("--exclude", nargs="+", default=[], metavar="T",
                       help="do not record these topics (names or patterns)")
    group.add_argument("--chunk-compression", choices=COMPRESSIONS, default="zstd",
                       help="MCAP chunk compression (default zstd)")


def recording_options(args: argparse.Namespace, default_bag: str = "bags"
                      ) -> RecordingOptions:
    """The options parsed by :func:`add_recording_options`, checked against ``--bag``,
    ``--run-id`` and ``--no-bag`` (InputError naming the clash)."""
    output = getattr(args, "output", None)
    if output is not None:
        if getattr(args, "no_bag", False):
            raise InputError("-o/--output names a bag but --no-bag says not to record")
        if getattr(args, "run_id", None):
            raise InputError("-o/--output names the bag directory itself; it takes no --run-id")
        if getattr(args, "bag", default_bag) not in (None, default_bag):
            raise InputError("give -o/--output NAME (the bag itself) or --bag DIR (its parent "
                             "folder), not both")
    options = RecordingOptions(
        output=output, max_bag_size=getattr(args, "max_bag_size", 0),
        max_bag_duration=getattr(args, "max_bag_duration", 0.0),
        topics=tuple(getattr(args, "topics", None) or ()),
        exclude=tuple(getattr(args, "exclude", None) or ()),
        compression=getattr(args, "chunk_compression", "zstd"))
    options.select(suite_topics())  # a pattern that matches nothing is an error now, not later
    return options


__all__: Sequence[str] = ["RecordingOptions", "add_recording_options", "recording_options",
                          "suite_topics"]
