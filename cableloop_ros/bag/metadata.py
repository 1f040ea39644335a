"""rosbag2's ``metadata.yaml``: version 9 (Jazzy) written, versions 4 to 9 read.

Layout as ``YAML::convert<rosbag2_storage::BagMetadata>::encode`` (rosbag2_storage/yaml.hpp)
produces it; in version 9 a topic's ``offered_qos_profiles`` is a YAML sequence in
metadata.yaml (the MCAP channel keeps the dumped string). What changed between the versions
rosbag2 wrote, as far as a reader is concerned: ``files`` (per-file start, duration, count)
from version 5, ``custom_data`` from 6, ``ros_distro`` from 7 (``type_description_hash`` per
topic from 8), ``offered_qos_profiles`` as a sequence (policy names) from 9, integers before;
version 4 may name files with the bag directory in front (``bag/bag_0.mcap``). ``custom_data`` is a string map; we
keep there what is needed to reproduce the run, under keys ``<record>.<key>``, plus
``cableloop.status``: ``recording`` (the placeholder written at open), ``closed`` (written by
a clean close) or ``recovered`` (rebuilt after an interrupted recording).
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

from cableloop_sim.errors import BagError

METADATA_FILE = "metadata.yaml"
ROSBAG2_VERSION = 9
ROS_DISTRO = "jazzy"
STORAGE_ID = "mcap"
SERIALIZATION = "cdr"
STATUS_KEY = "cableloop.status"
RECORDING, CLOSED, RECOVERED = "recording", "closed", "recovered"


@dataclass(frozen=True)
class FileEntry:
    """One entry of ``files``: an MCAP file of the bag."""

    path: str  # relative to the bag directory
    start_ns: int
    duration_ns: int
    message_count: int


@dataclass(frozen=True)
class TopicEntry:
    """One entry of ``topics_with_message_count``."""

    name: str
    type: str
    offered_qos_profiles: str  # the YAML string of the MCAP channel
    type_description_hash: str
    message_count: int


class _Dumper(yaml.SafeDumper):
    """Indents sequences inside mappings and writes multi-line strings as blocks, as yaml-cpp
    emits rosbag2's files (the content is the same YAML either way)."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> Any:
        return super().increase_indent(flow, False)


def _str(dumper: yaml.SafeDumper, value: str) -> yaml.Node:
    style = "|" if "\n" in value else None
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=style)


_Dumper.add_representer(str, _str)


def dump_yaml(data: Any) -> str:
    """YAML text in rosbag2's layout."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True)


def bag_information(files: Iterable[FileEntry], topics: Iterable[TopicEntry],
                    custom_data: Mapping[str, str]) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping of a bag of one or more files."""
    topics, files = list(topics), list(files)
    count = sum(t.message_count for t in topics)
    used = [f for f in files if f.message_count]
    start_ns = min((f.start_ns for f in used), default=0)
    end_ns = max((f.start_ns + f.duration_ns for f in used), default=start_ns)
    duration_ns = end_ns - start_ns
    return {
        "version": ROSBAG2_VERSION,
        "storage_identifier": STORAGE_ID,
        "duration": {"nanoseconds": int(duration_ns)},
        "starting_time": {"nanoseconds_since_epoch": int(start_ns)},
        "message_count": count,
        "topics_with_message_count": [
            {"topic_metadata": {
                "name": t.name,
                "type": t.type,
                "serialization_format": SERIALIZATION,
                "offered_qos_profiles": yaml.safe_load(t.offered_qos_profiles) or [],
                "type_description_hash": t.type_description_hash,
            }, "message_count": t.message_count}
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.path for f in files],
        "files": [{"path": f.path,
                   "starting_time": {"nanoseconds_since_epoch": int(f.start_ns)},
                   "duration": {"nanoseconds": int(f.duration_ns)},
                   "message_count": int(f.message_count)} for f in files],
        "custom_data": dict(custom_data) or None,
        "ros_distro": ROS_DISTRO,
    }


def write_metadata_file(bag_dir: Path, information: Mapping[str, Any]) -> Path:
    """Write ``metadata.yaml`` atomically (a reader never sees half a file)."""
    path = Path(bag_dir) / METADATA_FILE
    tmp = path.with_name(f".{METADATA_FILE}.tmp")
    tmp.write_text(dump_yaml({"rosbag2_bagfile_information": dict(information)}),
                   encoding="utf-8")
    os.replace(tmp, path)
    return path


def read_metadata_file(bag_dir: Path) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping of a bag directory."""
    path = Path(bag_dir) / METADATA_FILE
    if not path.is_file():
        raise BagError(f"{path} is missing; regenerate it with `cableloop bag rebuild-metadata "
                       f"{bag_dir}`")
    try:
        document = yaml.safe_load(path.read_text(encoding="utf-8"))
        information = document["rosbag2_bagfile_information"]
        for key in ("version", "storage_identifier", "message_count",
                    "topics_with_message_count", "relative_file_paths"):
            information[key]  # noqa: B018 - presence check
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        raise BagError(f"{path} is not valid YAML: {err}") from None
    except (KeyError, TypeError) as err:
        raise BagError(f"{path} is not a rosbag2 metadata file (missing {err})") from None
    if information["storage_identifier"] != STORAGE_ID:
        raise BagError(f"{path}: storage {information['storage_identifier']!r} is not supported "
                       f"(only {STORAGE_ID!r})")
    mode = str(information.get("compression_mode") or "").upper()
    if mode not in ("", "NONE"):
        raise BagError(f"{path}: compression_mode {information['compression_mode']} "
                       f"({information.get('compression_format')}) is not supported: the files "
                       "are compressed as a whole (rosbag2 --compression-mode); decompress them "
                       "and fix metadata.yaml, or record with MCAP chunk compression")
    if not isinstance(information["relative_file_paths"], list) or not all(
            isinstance(p, str) for p in information["relative_file_paths"]):
        raise BagError(f"{path}: relative_file_paths must be a list of file names")
    return information


def listed_files(bag_dir: Path, information: Mapping[str, Any]) -> list[Path]:
    """The MCAP files metadata.yaml lists, in order, as paths (a name that is not found
    relative to the bag directory is looked up by its base name, as version 4 wrote
    ``bag/bag_0.mcap``)."""
    out = []
    for name in information["relative_file_paths"]:
        path = bag_dir / name
        if not path.is_file():
            path = bag_dir / Path(name).name
        if not path.is_file():
            raise BagError(f"{bag_dir / METADATA_FILE} names {name}, which is missing")
        out.append(path)
    return out


def custom_data_entries(record: str, data: Mapping[str, Any]) -> dict[str, str]:
    """String values of one metadata record (non-strings as YAML), keyed for ``custom_data``."""
    return {f"{record}.{key}": metadata_value(value) for key, value in data.items()}


def metadata_value(value: Any) -> str:
    """A metadata value as the string MCAP and rosbag2 custom_data require: strings as they
    are, mappings and sequences as YAML, other scalars by ``str``."""
    if isinstance(value, str):
        return value
    if isinstance(value, (Mapping, list, tuple)):
        return dump_yaml(dict(value) if isinstance(value, Mapping) else list(value)).rstrip("\n")
    return str(value)
