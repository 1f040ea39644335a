"""The hand-written CDR of the per-cycle messages (msgs_py.wire) against rclpy's own
serialisation: the same length, rclpy reads ours back as the message, and our decoders read
rclpy's bytes (rclpy leaves alignment padding uninitialised, so the bytes themselves may
differ there)."""
from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from geometry_msgs.msg import PointStamped
from sensor_msgs.msg import JointState

from msgs_py.cdr import serialize
from msgs_py.convert import joint_state, point_stamped, time_msg
from msgs_py.errors import MessageError
from msgs_py.wire import (decode_joint_state, decode_point_stamped, encode_clock, encode_joint_state,
                          encode_point_stamped, stamp_ns_of)

rng = np.random.default_rng(2026)
NAME_SETS = [["a1"], ["slider1", "slider2"], ["a1", "b1", "a2", "b2"], ["x" * k for k in range(1, 15)],
             ["é1", "joint_ü"]]


@pytest.mark.parametrize("names", NAME_SETS)
@pytest.mark.parametrize("frame", ["", "w", "world", "a_long_frame_id"])
@pytest.mark.parametrize("fields", [(1, 1, 1), (1, 0, 1), (0, 0, 1), (0, 0, 0), (1, 1, 0)])
def test_joint_state_bytes_equal_rclpys(names, frame, fields):
    n = len(names)
    arrays = [rng.normal(size=n) if on else None for on in fields]
    stamp = int(rng.integers(0, 2**40))
    ours = encode_joint_state(names, *arrays, stamp_ns=stamp, frame_id=frame)
    msg = joint_state(names, *arrays, stamp=stamp, frame_id=frame)
    theirs = serialize(msg)
    assert len(ours) == len(theirs)
    back = deserialize_message(ours, JointState)
    assert back == msg
    view = decode_joint_state(theirs)
    assert list(view.name) == list(back.name) and view.header.frame_id == back.header.frame_id
    assert (view.header.stamp.sec, view.header.stamp.nanosec) == (back.header.stamp.sec, back.header.stamp.nanosec)
    for field in ("position", "velocity", "effort"):
        assert np.array_equal(getattr(view, field), np.asarray(getattr(back, field)))
    assert stamp_ns_of(ours) == stamp


@pytest.mark.parametrize("p", [[0.1, -0.2], [1e-300, 2.5, -3.0], [0.0, 0.0, 0.0]])
@pytest.mark.parametrize("frame", ["", "world", "odd"])
def test_point_and_clock_bytes_equal_rclpys(p, frame):
    stamp = 1_234_567_890_123
    ours = encode_point_stamped(p, frame, stamp)
    msg = point_stamped(p, frame, stamp)
    assert len(ours) == len(serialize(msg)) and deserialize_message(ours, PointStamped) == msg
    view, back = decode_point_stamped(serialize(msg)), msg
    assert view.point == (back.point.x, back.point.y, back.point.z) and view.header.frame_id == frame
    assert encode_clock(stamp) == serialize(Clock(clock=time_msg(stamp)))


def test_a_message_rclpy_wrote_big_endian_or_not_decodes():
    msg = joint_state(["a", "b"], [1.0, 2.0], None, [3.0, 4.0], stamp=5 * 10**9 + 7)
    data = serialize(msg)
    view = decode_joint_state(data)
    assert view.name == ["a", "b"] and list(view.effort) == [3.0, 4.0] and view.velocity.size == 0
    # the same message in big-endian CDR (as another platform's writer could send it)
    import struct
    be = b"\x00\x00\x00\x00" + struct.pack(">iI", 5, 7) + struct.pack(">I", 1) + b"\x00" + b"\x00" * 3 \
        + struct.pack(">I", 2) + struct.pack(">I", 2) + b"a\x00" + b"\x00\x00" + struct.pack(">I", 2) + b"b\x00" \
        + b"\x00\x00" + struct.pack(">I", 2) + struct.pack(">2d", 1.0, 2.0) + struct.pack(">I", 0) \
        + struct.pack(">I", 2) + struct.pack(">2d", 3.0, 4.0)
    view = decode_joint_state(be)
    assert view.name == ["a", "b"] and list(view.position) == [1.0, 2.0] and list(view.effort) == [3.0, 4.0]


def test_the_encoders_refuse_what_the_message_builders_refuse():
    with pytest.raises(MessageError, match=r"position\[1\]"):
        encode_joint_state(["a", "b"], [0.0, float("nan")])
    with pytest.raises(MessageError, match="duplicate"):
        encode_joint_state(["a", "a"], [0.0, 1.0])
    with pytest.raises(MessageError, match="expected 2 values"):
        encode_joint_state(["a", "b"], [0.0])
    with pytest.raises(MessageError):
        encode_point_stamped([0.0, float("inf")])
    with pytest.raises(MessageError, match="not a plain CDR"):
        decode_joint_state(b"\x01\x02")


def test_the_stream_decoder_reads_every_layout_change():
    """The repeat-layout fast path: same names, other values; then other lengths, names, frame."""
    from msgs_py.wire import JointStateDecoder
    decode = JointStateDecoder()
    cases = [(["a", "b"], [1.0, 2.0], None, [3.0, 4.0], "w"), (["a", "b"], [5.0, 6.0], None, [7.0, 8.0], "w"),
             (["a", "b"], None, [5.0, 6.0], [7.0, 8.0], "w"), (["a", "c"], [1.0, 2.0], None, [3.0, 4.0], "w"),
             (["a", "b"], [1.0, 2.0], None, [3.0, 4.0], "x"), (["a"], [9.0], [9.5], [10.0], "")]
    for k, (names, pos, vel, eff, frame) in enumerate(cases * 2):
        data = serialize(joint_state(names, pos, vel, eff, stamp=k * 10**9 + k, frame_id=frame))
        view, back = decode(data), deserialize_message(data, JointState)
        assert view.name == list(back.name) and view.header.frame_id == back.header.frame_id
        assert (view.header.stamp.sec, view.header.stamp.nanosec) == (k, k)
        for field in ("position", "velocity", "effort"):
            assert np.array_equal(getattr(view, field), np.asarray(getattr(back, field)))
