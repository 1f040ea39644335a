"""diagnostic_msgs builders: statuses with levels by name, and the /diagnostics array."""
from __future__ import annotations

from typing import Iterable, Mapping

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from .convert import Stamp, header
from .errors import MessageError

#: Level names of the contract and their diagnostic_msgs byte values.
LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN,
          "ERROR": DiagnosticStatus.ERROR, "STALE": DiagnosticStatus.STALE}
OK, WARN, ERROR, STALE = (LEVELS[k] for k in ("OK", "WARN", "ERROR", "STALE"))


def level_byte(level: str | int | bytes) -> bytes:
    """The one-byte level of a name (``"WARN"``), an int (1) or a byte (``b"\\x01"``)."""
    if isinstance(level, str):
        try:
            return LEVELS[level.upper()]
        except KeyError:
            raise MessageError(f"level: unknown name {level!r}; known: {list(LEVELS)}") from None
    if isinstance(level, bytes):
        if level in LEVELS.values():
            return level
    elif isinstance(level, int) and not isinstance(level, bool) and 0 <= level <= 3:
        return bytes([level])
    raise MessageError(f"level: {level!r} is not one of {list(LEVELS)} (0..3)")


def level_name(level: bytes | int) -> str:
    """``"OK"``, ``"WARN"``, ``"ERROR"`` or ``"STALE"`` of a level byte."""
    byte = level_byte(level)
    return next(k for k, v in LEVELS.items() if v == byte)


def _text(value: object) -> str:
    # repr of a float is the shortest text that reads back to the same number
    return repr(value) if isinstance(value, float) else str(value)


def diagnostic_status(name: str, level: str | int | bytes, message: str,
                      values: Mapping[str, object] | None = None,
                      hardware_id: str = "") -> DiagnosticStatus:
    """One DiagnosticStatus; ``values`` become KeyValue pairs in their order."""
    if not isinstance(name, str) or not name:
        raise MessageError(f"name: a status needs a non-empty name, got {name!r}")
    pairs = [KeyValue(key=str(k), value=_text(v)) for k, v in (values or {}).items()]
    return DiagnosticStatus(level=level_byte(level), name=name, message=str(message),
                            hardware_id=hardware_id, values=pairs)


def diagnostic_array(statuses: Iterable[DiagnosticStatus], stamp: Stamp = 0) -> DiagnosticArray:
    """The DiagnosticArray published on /diagnostics."""
    return DiagnosticArray(header=header(stamp), status=list(statuses))


def status_values(status: DiagnosticStatus) -> dict[str, str]:
    """The KeyValue pairs of a status as a dict."""
    return {kv.key: kv.value for kv in status.values}
