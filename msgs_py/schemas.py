"""MCAP schema texts (``ros2msg``) and RIHS01 type hashes, read from the installed share dirs.

The full text is built as rosbag2_storage_mcap's ``MessageDefinitionCache::get_full_text``
does: the type's .msg file verbatim, then for each dependency not seen before, depth first in
sorted order, ``"\\n" + "=" * 80 + "\\nMSG: pkg/Type\\n"`` and that dependency's text (with its
own dependencies after it). The ``MSG:`` line names a dependency as the .msg files spell it,
``pkg/Type``.
"""
from __future__ import annotations

import json
import os
import re
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from .errors import TypeDefinitionError

SCHEMA_ENCODING = "ros2msg"
SEPARATOR = "=" * 80

#: Builtin field types of the .msg format (rosidl), plus ROS 1's time/duration aliases.
BUILTIN_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring", "time", "duration",
})
_TYPE_RE = re.compile(r"^([A-Za-z][A-Za-z0-9_]*/)?(msg/)?([A-Za-z][A-Za-z0-9_]*)$")


def _split(type_name: str) -> tuple[str, str]:
    """(package, Type) of ``pkg/msg/Type`` or ``pkg/Type``."""
    match = _TYPE_RE.match(type_name)
    if not match or not match.group(1):
        raise TypeDefinitionError(f"message type {type_name!r} is not of the form pkg/msg/Type")
    return match.group(1)[:-1], match.group(3)


def _prefixes() -> list[Path]:
    """Install prefixes to search: AMENT_PREFIX_PATH, then this interpreter's prefix (the
    PyPI wheels install share/<pkg>/msg there)."""
    paths = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return paths + [Path(sys.prefix)]


def interface_file(type_name: str, suffix: str) -> Path:
    """The installed ``share/<pkg>/msg/<Type><suffix>`` file of a type."""
    package, name = _split(type_name)
    for prefix in _prefixes():
        path = prefix / "share" / package / "msg" / f"{name}{suffix}"
        if path.is_file():
            return path
    raise TypeDefinitionError(
        f"no {name}{suffix} for {type_name!r} under share/{package}/msg in "
        f"{[str(p) for p in _prefixes()]}")


@lru_cache(maxsize=None)
def msg_text(type_name: str) -> str:
    """The .msg file of a type, verbatim."""
    return interface_file(type_name, ".msg").read_text(encoding="utf-8")


def _field_type(line: str) -> str | None:
    """The base type of a field or constant line, without array or bound suffixes."""
    line = line.split("#", 1)[0].strip()
    if not line:
        return None
    token = line.split()[0]
    token = token.split("[", 1)[0]  # T[], T[N], T[<=N]
    return token.split("<=", 1)[0]  # string<=N


def dependencies(type_name: str) -> list[str]:
    """Direct non-builtin field types of a type as ``pkg/Type``, sorted, each once."""
    package, _ = _split(type_name)
    deps = set()
    for line in msg_text(type_name).splitlines():
        base = _field_type(line)
        if base is None or base in BUILTIN_TYPES:
            continue
        if "/" in base:
            dep_package, dep_name = _split(base)
        elif base == "Header":
            dep_package, dep_name = "std_msgs", "Header"  # the one implicit package of .msg
        else:
            dep_package, dep_name = package, base
        deps.add(f"{dep_package}/{dep_name}")
    return sorted(deps)


@lru_cache(maxsize=None)
def schema_text(type_name: str) -> str:
    """The ``ros2msg`` schema data of a type: its .msg text then each dependency once."""
    package, name = _split(type_name)
    seen: set[str] = set()

    def append(current: str, depth: int) -> str:
        if depth <= 0:
            raise TypeDefinitionError(f"dependencies of {type_name!r} nest too deep")
        text = msg_text(current)
        for dep in dependencies(current):
            if dep not in seen:
                seen.add(dep)
                text += f"\n{SEPARATOR}\nMSG: {dep}\n" + append(dep, depth - 1)
        return text

    return append(f"{package}/{name}", 50)


@lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """The RIHS01 type description hash from the installed ``<Type>.json``."""
    package, name = _split(type_name)
    full = f"{package}/msg/{name}"
    path = interface_file(type_name, ".json")
    try:
        hashes = json.loads(path.read_text(encoding="utf-8"))["type_hashes"]
        return next(h["hash_string"] for h in hashes if h["type_name"] == full)
    except (ValueError, KeyError, StopIteration, TypeError):
        raise TypeDefinitionError(f"{path} holds no type hash for {full}") from None


@dataclass(frozen=True)
class Schema:
    """What an MCAP Schema record and the channel metadata need for one type."""

    name: str  # pkg/msg/Type
    encoding: str
    data: bytes
    type_hash: str


def schema(type_name: str) -> Schema:
    """The MCAP schema of a message type."""
    package, name = _split(type_name)
    full = f"{package}/msg/{name}"
    return Schema(full, SCHEMA_ENCODING, schema_text(full).encode("utf-8"), type_hash(full))
