"""``bag info``: what a bag holds, whether its recording was cut short, whether it is damaged."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from .metadata import RECORDING, RECOVERED, STATUS_KEY
from .reader import BagLike, Contents, Decoders, metadata_records, open_bag, scan
from .writer import CABLELOOP_RECORD


@dataclass(frozen=True)
class TopicInfo:
    """One recorded topic. ``installed``: its message type is installed here (else it is
    decoded from the definition embedded in the bag, and cannot be replayed)."""

    name: str
    type: str
    message_count: int
    offered_qos_profiles: str
    type_hash: str
    installed: bool = True


@dataclass(frozen=True)
class BagInfo:
    """A bag's contents. ``cut_short`` is true when the recording did not end with a clean
    close (``problems`` says how that shows); such a bag stays marked after repair
    (``status == "recovered"``). ``damaged`` is true when bytes of it are unreadable
    (``damage`` says which chunks and times); ``verified`` whether every chunk was read and
    its CRC checked (``chunks_unverified`` of them carry no CRC, checked by decoding only)."""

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
    files: tuple[Path, ...] = ()
    metadata_version: int | None = None  # of metadata.yaml; None without one
    verified: bool = False
    chunks: int = 0
    chunks_damaged: int = 0
    chunks_unverified: int = 0
    damaged: bool = False
    damage: str | None = None  # "damaged: N of M chunks unreadable, messages from ..."
    lost_messages: int | None = 0  # None: some were lost, how many is not known

    @property
    def end_ns(self) -> int:
        return self.start_ns + self.duration_ns

    def topic(self, name: str) -> TopicInfo | None:
        return next((t for t in self.topics if t.name == name), None)

    @property
    def as_built(self) -> AsBuiltRecord | None:
        """The simulated robot's as-built record (None: the run simulated the nominal mechanism)."""
        return as_built_record(self.run_metadata)


@dataclass(frozen=True)
class AsBuiltRecord:
    """How a run's simulated robot differed from the nominal mechanism the controller ran:
    ``differences`` as ``(section.key[.pulley], nominal, as built)``."""

    source: str
    text: str
    differences: tuple[tuple[str, Any, Any], ...]

    def describe(self) -> list[str]:
        if not self.differences:
            return [f"{self.source}: same as the nominal mechanism"]
        lines = [f"{self.source}: differs from the nominal mechanism in {len(self.differences)} value(s)"]
        lines += [f"  {key}: {_short(a)} (nominal) -> {_short(b)} (as built)" for key, a, b in self.differences]
        return lines


def _short(value: Any) -> str:
    return "-" if value is None else (f"{value:g}" if isinstance(value, float) else str(value))


def as_built_record(run: dict[str, str]) -> AsBuiltRecord | None:
    """The as-built record of a bag's ``cableloop`` metadata (the nominal ``mechanism_config``
    and the simulated robot's ``as_built_config``, both as the recorder stored them)."""
    if "as_built_config" not in run:
        return None
    from cableloop_sim.as_built import config_differences
    nominal = yaml.safe_load(run.get("mechanism_config") or "") or {}
    built = yaml.safe_load(run["as_built_config"]) or {}
    diffs = config_differences(nominal, built) if isinstance(nominal, dict) and isinstance(built, dict) else []
    return AsBuiltRecord(run.get("as_built_source", "as-built"), run.get("as_built", ""), tuple(diffs))


def _topics(contents: Contents) -> tuple[TopicInfo, ...]:
    decoders = Decoders()
    return tuple(TopicInfo(t.name, t.type, t.count, t.offered_qos_profiles, t.type_hash,
                           decoders.installed(t.type))
                 for t in contents.topics.values())


def _disagreements(metadata: dict[str, Any], topics: tuple[TopicInfo, ...], total: int
                   ) -> list[str]:
    problems = []
    if metadata.get("message_count") != total:
        problems.append(f"metadata.yaml counts {metadata.get('message_count')} messages, "
                        f"the MCAP files hold {total}")
    listed = {t["topic_metadata"]["name"]: t.get("message_count")
              for t in metadata.get("topics_with_message_count") or []
              if isinstance(t, dict) and isinstance(t.get("topic_metadata"), dict)}
    for topic in topics:
        if listed.get(topic.name) != topic.message_count:
            problems.append(f"metadata.yaml counts {listed.get(topic.name)} messages on "
                            f"{topic.name}, the MCAP files hold {topic.message_count}")
    return problems


def bag_info(path: BagLike, verify: bool = True) -> BagInfo:
    """Topics, types, counts, start, duration, mechanism, completeness and integrity of a bag.

    With ``verify`` (default) every chunk is read and its CRC checked, so damage is found;
    without, files with a valid summary are described from it alone (fast, unverified)."""
    bag = open_bag(path)
    contents = scan(bag, verify=verify)
    report = contents.report
    topics = _topics(contents)
    total = sum(t.message_count for t in topics)
    custom = (bag.metadata or {}).get("custom_data") or {}
    status = custom.get(STATUS_KEY) if isinstance(custom, dict) else None
    run = metadata_records(contents, CABLELOOP_RECORD)
    problems = list(report.truncated)
    cut_short = bool(report.truncated)
    for file in report.files:
        if file.summary_problem:
            problems.append(f"{file.path.name}: {file.summary_problem} (read in file order)")
        elif file.complete and not file.truncated and file.footer and not file.summary:
            problems.append(f"{file.path.name} has no summary: its recording never finished")
            cut_short = True
    ours = bool(run) or (contents.header is not None
                         and contents.header.library.startswith("cableloop"))
    if bag.metadata is None and ours and not (bag.path / "metadata.yaml").is_file():
        problems.append("metadata.yaml is missing; regenerate it with "
                        f"`cableloop bag rebuild-metadata {bag.path}`")
    if status == RECORDING:
        problems.append("metadata.yaml is the provisional one written while recording "
                        "(it never finished)")
        cut_short = True
    elif status == RECOVERED:
        repair = custom.get("cableloop.repair")
        problems.append(f"recovered with rebuild-metadata: {repair}" if repair else
                        "recovered with rebuild-metadata after an interrupted recording")
        cut_short = True
    damage = report.describe_damage()
    if damage:
        problems.append(damage)
    elif bag.metadata is not None and status != RECORDING:
        # the provisional metadata lags the file by design; a damaged bag lacks what was lost
        disagree = _disagreements(bag.metadata, topics, total)
        problems += disagree
        cut_short = cut_short or bool(disagree and status is not None)
    start = contents.start_ns or 0
    version = (bag.metadata or {}).get("version")
    return BagInfo(bag.path, bag.mcap_path, topics, total, start, contents.end_ns - start,
                   run.get("mechanism"), run, status, cut_short, tuple(problems),
                   contents.header.library if contents.header else "", bag.files,
                   version if isinstance(version, int) else None, contents.verified,
                   report.chunks, report.chunks_damaged, report.chunks_unverified,
                   report.damaged, damage, report.lost)


def _integrity(info: BagInfo) -> str:
    if not info.verified:
        return "not verified (summary only; run without --no-verify to check chunk CRCs)"
    if info.damaged:
        return info.damage or "damaged"
    text = f"verified: {info.chunks} chunks read"
    if info.chunks_unverified:
        checked = info.chunks - info.chunks_unverified
        text += (f", {checked} with CRC, {info.chunks_unverified} without a CRC "
                 "(decoded, not checked)")
    else:
        text += ", CRCs match"
    return text


def format_info(info: BagInfo) -> str:
    """A ``ros2 bag info``-like text."""
    sizes = sum(f.stat().st_size for f in info.files) if info.files else \
        info.mcap_path.stat().st_size
    if len(info.files) > 1:
        files = f"{len(info.files)} files, {sizes} bytes"
    else:
        files = f"{info.mcap_path.name} ({sizes} bytes)"
    status = info.status or ("cut short" if info.cut_short else "complete")
    lines = [
        f"Bag:               {info.path}",
        f"Files:             {files}",
        *[f"  {f.name}" for f in info.files if len(info.files) > 1],
        "Metadata:          " + (f"metadata.yaml version {info.metadata_version}"
                                  if info.metadata_version is not None
                                  else "none (read from the MCAP file)"),
        f"Written by:        {info.library or 'unknown'}",
        f"Mechanism:         {info.mechanism or 'unknown'}"
        + ("" if info.as_built is None else " (nominal: the controller's model)"),
        *([] if info.as_built is None else
          ["As built:          " + info.as_built.describe()[0], *[f"  {t}" for t in info.as_built.describe()[1:]]]),
        f"Start:             {info.start_ns // 10**9}.{info.start_ns % 10**9:09d} s",
        f"Duration:          {info.duration_ns / 1e9:.3f} s",
        f"Messages:          {info.message_count}",
        f"Status:            {status}" + (" (cut short)" if info.cut_short and info.status
                                          else "") + (" (damaged)" if info.damaged else ""),
        f"Integrity:         {_integrity(info)}",
    ]
    lines += [f"  problem:         {p}" for p in info.problems if p != info.damage]
    width = max((len(t.name) for t in info.topics), default=0)
    lines.append("Topics:")
    lines += [f"  {t.name:<{width}}  {t.type:<36} {t.message_count:>9}"
              + ("" if t.installed else "  (type not installed: decoded from the bag's schema)")
              for t in info.topics]
    return "\n".join(lines)
