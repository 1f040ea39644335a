"""The per-cycle messages as CDR bytes, without building rclpy message objects.

Every cycle the driver publishes ``/clock``, two ``JointState`` s and a ``PointStamped`` and the
kinematics node two to three ``JointState`` s and a ``PointStamped``. Building those as rclpy
messages (each field set through its type-checking property, a ``Header`` and a ``Time`` object
each) costs about 150 us per ``JointState`` on this project's 2-core host, more than the
physics step; the middleware then serialises them again. Here the same messages are written
directly in CDR (XCDR1, little endian, the encapsulation rclpy publishes), from numpy arrays,
and published with ``Publisher.publish(bytes)``. :mod:`tests.msgs.test_wire` checks every
encoder byte for byte against ``rclpy.serialization`` and every decoder against it.

The decoders return light read-only views with the attributes the nodes read of the rclpy
message (``header.stamp.sec``, ``.name``, ``.position``...), so validation code takes either.
Both byte orders are read (a big-endian sender's encapsulation is ``00 00``).
"""
from __future__ import annotations

import struct
from functools import lru_cache
from math import isfinite
from typing import Any, NamedTuple, Sequence

import numpy as np

from .convert import NS_PER_S, _joint_names
from .errors import MessageError

LE_HEADER = b"\x00\x01\x00\x00"  # CDR, little endian, no options
_INT32 = 2**31


def _pad(offset: int, size: int) -> int:
    return (-offset) % size


def _string(text: str, offset: int) -> tuple[bytes, int]:
    """A CDR string at ``offset``: padding to 4, length (with the NUL), bytes, NUL."""
    raw = text.encode("utf-8") + b"\x00"
    pad = _pad(offset, 4)
    blob = b"\x00" * pad + struct.pack("<I", len(raw)) + raw
    return blob, offset + len(blob)


@lru_cache(maxsize=256)
def _joint_state_prefix(frame_id: str, names: tuple) -> tuple[bytes, int]:
    """Everything after the stamp up to the position sequence (frame id and names), and the
    offset where it ends (relative to the start of the CDR body, after the encapsulation)."""
    offset = 8
    parts = []
    blob, offset = _string(frame_id, offset)
    parts.append(blob)
    pad = _pad(offset, 4)
    parts.append(b"\x00" * pad + struct.pack("<I", len(names)))
    offset += pad + 4
    for name in names:
        blob, offset = _string(name, offset)
        parts.append(blob)
    return b"".join(parts), offset


def _stamp(ns: int) -> bytes:
    sec, nanosec = divmod(int(ns), NS_PER_S)
    if not -_INT32 <= sec < _INT32:
        raise MessageError(f"stamp {ns} ns does not fit builtin_interfaces/Time (int32 sec)")
    return struct.pack("<iI", sec, nanosec)


def _doubles(field: str, values: Any, length: int) -> bytes:
    """``length`` finite float64 values, packed; plain Python for these few values (numpy's
    per-call cost is larger than the work)."""
    try:
        items = values.tolist() if isinstance(values, np.ndarray) else list(values)
        if len(items) == length and all(map(isfinite, items)):
            return struct.pack(f"<{length}d", *items)
    except (TypeError, ValueError, struct.error):
        pass
    from .convert import finite_vector
    return np.asarray(finite_vector(field, values, length), dtype="<f8").tobytes()  # names what is wrong


def encode_joint_state(names: Sequence[str], position: Any = None, velocity: Any = None, effort: Any = None,
                       stamp_ns: int = 0, frame_id: str = "") -> bytes:
    """The CDR bytes of :func:`msgs_py.convert.joint_state` (same checks: one finite value per
    name in each given array, non-empty unique names)."""
    names = _joint_names(tuple(names))
    prefix, offset = _joint_state_prefix(frame_id, names)
    parts = [LE_HEADER, _stamp(stamp_ns), prefix]
    n = len(names)
    for field, values in (("position", position), ("velocity", velocity), ("effort", effort)):
        pad = _pad(offset, 4)
        offset += pad + 4
        if values is None:
            parts.append(b"\x00" * pad + b"\x00\x00\x00\x00")
            continue
        pad8 = _pad(offset, 8) if n else 0
        parts.append(b"\x00" * pad + struct.pack("<I", n) + b"\x00" * pad8 + _doubles(field, values, n))
        offset += pad8 + 8 * n
    return b"".join(parts)


@lru_cache(maxsize=64)
def _frame(frame_id: str) -> tuple[bytes, int]:
    return _string(frame_id, 8)


def encode_point_stamped(p: Any, frame_id: str = "world", stamp_ns: int = 0) -> bytes:
    """The CDR bytes of :func:`msgs_py.convert.point_stamped` (2-D points get z = 0)."""
    try:
        items = p.tolist() if isinstance(p, np.ndarray) else [float(x) for x in p]
        ok = len(items) in (2, 3) and all(map(isfinite, items))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        from geometry_msgs.msg import Point

        from .convert import _from_array
        _from_array("point", p, Point)  # raises, naming what is wrong
    xyz = (items[0], items[1], items[2] if len(items) == 3 else 0.0)
    blob, offset = _frame(frame_id)
    return LE_HEADER + _stamp(stamp_ns) + blob + b"\x00" * _pad(offset, 8) + struct.pack("<3d", *xyz)


def encode_clock(stamp_ns: int) -> bytes:
    """The CDR bytes of a ``rosgraph_msgs/Clock``."""
    return LE_HEADER + _stamp(stamp_ns)


# --- decoding ---------------------------------------------------------------------------------

class _Time(NamedTuple):
    sec: int
    nanosec: int


class _Header(NamedTuple):
    stamp: _Time
    frame_id: str


class JointStateView(NamedTuple):
    """A decoded ``sensor_msgs/JointState`` (the attributes the nodes read)."""

    header: _Header
    name: list
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class _Point(NamedTuple):
    x: float
    y: float
    z: float


class PointStampedView(NamedTuple):
    """A decoded ``geometry_msgs/PointStamped``."""

    header: _Header
    point: _Point


class _Reader:
    """CDR reader over ``data`` (encapsulation header first; either byte order)."""

    __slots__ = ("data", "pos", "end")

    def __init__(self, data: bytes):
        if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
            raise MessageError(f"not a plain CDR message (encapsulation {bytes(data[:4])!r})")
        self.data = data
        self.end = "<" if data[1] == 1 else ">"
        self.pos = 4

    def align(self, size: int) -> None:
        self.pos += (-(self.pos - 4)) % size

    def unpack(self, fmt: str, size: int, align: int) -> tuple:
        self.align(align)
        out = struct.unpack_from(self.end + fmt, self.data, self.pos)
        self.pos += size
        return out

    def string(self) -> str:
        (n,) = self.unpack("I", 4, 4)
        raw = bytes(self.data[self.pos:self.pos + n])
        self.pos += n
        return raw[:-1].decode("utf-8") if n else ""

    def header(self) -> _Header:
        sec, nanosec = self.unpack("iI", 8, 4)
        return _Header(_Time(sec, nanosec), self.string())

    def doubles(self) -> np.ndarray:
        (n,) = self.unpack("I", 4, 4)
        if n == 0:
            return np.empty(0)
        self.align(8)
        a = np.frombuffer(self.data, dtype=self.end + "f8", count=n, offset=self.pos).astype(float)
        self.pos += 8 * n
        return a


def decode_joint_state(data: bytes) -> JointStateView:
    r = _Reader(data)
    head = r.header()
    (count,) = r.unpack("I", 4, 4)
    names = [r.string() for _ in range(count)]
    return JointStateView(head, names, r.doubles(), r.doubles(), r.doubles())


class JointStateDecoder:
    """:func:`decode_joint_state` for a stream whose frame id, names and array lengths repeat
    (a publisher's every cycle): the layout of the last message is kept, and a message with the
    same length and the same bytes between stamp and arrays is read at the known offsets."""

    def __init__(self) -> None:
        self._layout: tuple[int, bytes, _Header | None, list, tuple] | None = None

    def __call__(self, data: bytes) -> JointStateView:
        lay = self._layout
        if lay is not None and len(data) == lay[0] and data[1] == 1 and data[12:12 + len(lay[1])] == lay[1]:
            if all(struct.unpack_from("<I", data, c)[0] == n for c, _, n in lay[4]):
                sec, nanosec = struct.unpack_from("<iI", data, 4)
                arrays = [np.frombuffer(data, "<f8", n, off) if n else np.empty(0) for _, off, n in lay[4]]
                return JointStateView(_Header(_Time(sec, nanosec), lay[2]), lay[3], *arrays)
        view = decode_joint_state(data)
        if data[1] == 1:
            r = _Reader(data)
            r.header()
            (count,) = r.unpack("I", 4, 4)
            for _ in range(count):
                r.string()
            fixed = bytes(data[12:r.pos])
            spans = []
            for _ in range(3):
                r.align(4)
                count_at = r.pos
                (n,) = r.unpack("I", 4, 4)
                if n:
                    r.align(8)
                spans.append((count_at, r.pos, n))
                r.pos += 8 * n
            self._layout = (len(data), fixed, view.header.frame_id, view.name, tuple(spans))
        return view


def decode_point_stamped(data: bytes) -> PointStampedView:
    r = _Reader(data)
    head = r.header()
    return PointStampedView(head, _Point(*r.unpack("3d", 24, 8)))


def stamp_ns_of(data: bytes) -> int:
    """The header stamp (ns) of any stamped message's CDR bytes (the header comes first)."""
    r = _Reader(data)
    sec, nanosec = r.unpack("iI", 8, 4)
    return sec * NS_PER_S + nanosec
