"""``bag info``: what a bag holds, and whether its recording was cut short."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .metadata import RECORDING, RECOVERED, STATUS_KEY
from .reader import BagLike, Contents, metadata_records, open_bag, scan, summary_contents
from .writer import CABLELOOP_RECORD


@dataclass(frozen=True)
class TopicInfo:
    """One recorded topic."""

    name: str
    type: str
    message_count: int
    offered_qos_profiles: str
    type_hash: str


@dataclass(frozen=True)
class BagInfo:
    """A bag's contents. ``cut_short`` is true when the recording did not end with a clean
    close (``problems`` says how that shows); such a bag stays marked after repair
    (``status == "recovered"``)."""

    path: Path
    mcap_path: Path
    topics: tuple[TopicInfo, ...]
    message_count: int
    start_ns: int
    duration_ns: int
    mechanism: str | None
    run_metadata: dict[str, str]  # the `cableloop` MCAP metadata record
    status: str | None  # recording / closed / recovered; None for bags of other writers
    cut_short: bool
    problems: tuple[str, ...]
    library: str

    @property
    def end_ns(self) -> int:
        return self.start_ns + self.duration_ns

    def topic(self, name: str) -> TopicInfo | None:
        return next((t for t in self.topics if t.name == name), None)


def _topics(contents: Contents) -> tuple[TopicInfo, ...]:
    out = []
    for channel in sorted(contents.channels.values(), key=lambda c: c.id):
        out.append(TopicInfo(channel.topic, contents.schemas[channel.schema_id].name,
                             contents.counts.get(channel.id, 0),
                             channel.metadata.get("offered_qos_profiles", ""),
                             channel.metadata.get("topic_type_hash", "")))
    return tuple(out)


def _disagreements(metadata: dict[str, Any], topics: tuple[TopicInfo, ...], total: int
                   ) -> list[str]:
    problems = []
    if metadata.get("message_count") != total:
        problems.append(f"metadata.yaml counts {metadata.get('message_count')} messages, "
                        f"the MCAP file holds {total}")
    listed = {t["topic_metadata"]["name"]: t.get("message_count")
              for t in metadata.get("topics_with_message_count") or []
              if isinstance(t, dict) and isinstance(t.get("topic_metadata"), dict)}
    for topic in topics:
        if listed.get(topic.name) != topic.message_count:
            problems.append(f"metadata.yaml counts {listed.get(topic.name)} messages on "
                            f"{topic.name}, the MCAP file holds {topic.message_count}")
    return problems


def bag_info(path: BagLike) -> BagInfo:
    """Topics, types, counts, start, duration, mechanism and completeness of a bag."""
    bag = open_bag(path)
    summary = summary_contents(bag)
    contents = summary or scan(bag)
    topics = _topics(contents)
    total = sum(t.message_count for t in topics)
    custom = (bag.metadata or {}).get("custom_data") or {}
    status = custom.get(STATUS_KEY)
    problems = []
    if not contents.state.complete:
        problems.append(f"MCAP file {contents.state.problem or 'has no footer'}")
    elif summary is None:  # the provisional end a recording leaves after each flush
        problems.append("MCAP file has no summary: its recording never finished")
    if status == RECORDING:
        problems.append("metadata.yaml is the provisional one written while recording (it never finished)")
    elif status == RECOVERED:
        problems.append("recovered with rebuild-metadata after an interrupted recording")
    if status != RECORDING:  # the provisional one lags the file, by design
        problems += _disagreements(bag.metadata or {}, topics, total)
    run = metadata_records(contents, CABLELOOP_RECORD)
    start = contents.start_ns or 0
    return BagInfo(bag.path, bag.mcap_path, topics, total, start, contents.end_ns - start,
                   run.get("mechanism"), run, status, bool(problems), tuple(problems),
                   contents.header.library if contents.header else "")


def format_info(info: BagInfo) -> str:
    """A ``ros2 bag info``-like text."""
    lines = [
        f"Bag:               {info.path}",
        f"File:              {info.mcap_path.name} ({info.mcap_path.stat().st_size} bytes)",
        f"Mechanism:         {info.mechanism or 'unknown'}",
        f"Start:             {info.start_ns / 1e9:.9f} s",
        f"Duration:          {info.duration_ns / 1e9:.3f} s",
        f"Messages:          {info.message_count}",
        f"Status:            {info.status or 'unknown'}"
        + (" (cut short)" if info.cut_short else ""),
    ]
    lines += [f"  problem:         {p}" for p in info.problems]
    width = max((len(t.name) for t in info.topics), default=0)
    lines.append("Topics:")
    lines += [f"  {t.name:<{width}}  {t.type:<36} {t.message_count:>9}" for t in info.topics]
    return "\n".join(lines)
