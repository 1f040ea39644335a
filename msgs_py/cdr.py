"""CDR serialization of rclpy messages, exact to the byte count.

``rclpy.serialization.serialize_message`` returns the typesupport's *estimated* buffer size
(for a JointState with two positions, 8 bytes more than the message), leaving trailing bytes
that the middleware does not send and that strict readers (rosbags) reject. :func:`serialize`
trims the buffer to the encoded size, computed with the CDR (XCDR1) alignment rules from the
message's ``SLOT_TYPES``.
"""
from __future__ import annotations

from typing import Any

from rclpy.serialization import serialize_message
from rosidl_parser.definition import (AbstractSequence, AbstractString, AbstractWString, Array,
                                      BasicType, NamespacedType)

ENCAPSULATION_SIZE = 4
_BASIC_SIZES = {
    "boolean": 1, "octet": 1, "char": 1, "uint8": 1, "int8": 1, "int16": 2, "uint16": 2,
    "wchar": 2, "int32": 4, "uint32": 4, "float": 4, "int64": 8, "uint64": 8, "double": 8,
    "long double": 16,
}


def _align(offset: int, size: int) -> int:
    return offset + (-offset) % size


def _field_end(value: Any, slot: Any, offset: int) -> int:
    """Offset after ``value`` of rosidl type ``slot`` encoded at ``offset``."""
    if isinstance(slot, BasicType):
        size = _BASIC_SIZES[slot.typename]
        return _align(offset, size) + size
    if isinstance(slot, AbstractWString):
        raise NotImplementedError("wstring")  # no contract type uses it
    if isinstance(slot, AbstractString):
        return _align(offset, 4) + 4 + len(value.encode("utf-8")) + 1
    if isinstance(slot, NamespacedType):
        return _message_end(value, offset)
    if isinstance(slot, (Array, AbstractSequence)):
        if isinstance(slot, AbstractSequence):
            offset = _align(offset, 4) + 4
        item = slot.value_type
        if isinstance(item, BasicType) and len(value):
            size = _BASIC_SIZES[item.typename]
            return _align(offset, size) + size * len(value)
        for element in value:
            offset = _field_end(element, item, offset)
        return offset
    raise NotImplementedError(type(slot).__name__)


def _message_end(message: Any, offset: int) -> int:
    for name, slot in zip(message.__slots__, message.SLOT_TYPES):
        offset = _field_end(getattr(message, name), slot, offset)
    return offset


def serialized_size(message: Any) -> int:
    """Bytes of the CDR encoding of ``message``, encapsulation header included."""
    return ENCAPSULATION_SIZE + _message_end(message, 0)


def serialize(message: Any) -> bytes:
    """The CDR bytes of ``message`` as they go on the wire (no trailing estimate bytes)."""
    data = serialize_message(message)
    try:
        size = serialized_size(message)
    except NotImplementedError:
        return data
    return data[:size] if size < len(data) else data
