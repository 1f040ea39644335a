"""Exact CDR serialization: the byte count the middleware sends, readable by rosbags."""
import time

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from rcl_interfaces.msg import Log
from std_msgs.msg import ByteMultiArray, String, UInt8

from msgs_py import convert as C
from msgs_py import diagnostics as D
from msgs_py import markers as M
from msgs_py.cdr import serialize, serialized_size
from msgs_py.topics import type_name_of

SAMPLES = [
    C.joint_state(["a1", "b1"], position=[1.0, 2.0], stamp=5),
    C.joint_state(["a1", "b1", "a2"], [1, 2, 3], [4, 5, 6], [7, 8, 9], frame_id="w"),
    C.point_stamped([1.0, 2.0], "world"),
    C.wrench_stamped([1.0, 2.0, 3.0], "wo"),
    C.twist_stamped([0.5, 0.25]),
    D.diagnostic_array([D.diagnostic_status("cableloop_monitor: tracking", "ERROR", "far",
                                            {"error": 0.125})]),
    M.marker_array(M.pulley_markers([[0, 0], [1, 1]])
                   + [M.cable_marker([[[0, 0], [1, 1]]], [2.0], 0.0, 3.0)]),
    Clock(), Log(msg="hello", name="n", line=7), String(data="abc"), UInt8(data=3),
    ByteMultiArray(data=[b"a", b"b", b"c"]),
]


@pytest.mark.parametrize("message", SAMPLES, ids=lambda m: type(m).__name__)
def test_serialize_decodes_back_with_rclpy_and_rosbags(message):
    data = serialize(message)
    assert len(data) == serialized_size(message)
    # equal to rclpy's own round trip (float32 fields round, so not to `message` itself)
    assert deserialize_message(data, type(message)) == deserialize_message(
        serialize_message(message), type(message))
    assert len(data) <= len(serialize_message(message))
    store = get_typestore(Stores.ROS2_JAZZY)
    store.deserialize_cdr(data, type_name_of(message))  # rosbags asserts no trailing bytes


def test_sizes_equal_what_the_middleware_sends(ros_context):
    context = ros_context()
    node = Node("cdr_sizes", context=context)
    received = {}
    publishers = []
    for i, message in enumerate(SAMPLES):
        topic = f"/cdr_sizes_{i}"
        node.create_subscription(type(message), topic,
                                 lambda data, i=i: received.setdefault(i, data), 10, raw=True)
        publishers.append(node.create_publisher(type(message), topic, 10))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    deadline = time.monotonic() + 15
    while len(received) < len(SAMPLES) and time.monotonic() < deadline:
        for i, publisher in enumerate(publishers):
            if i not in received:
                publisher.publish(SAMPLES[i])  # the message object, serialized by the rmw
        executor.spin_once(timeout_sec=0.05)
    assert sorted(received) == list(range(len(SAMPLES)))
    for i, message in enumerate(SAMPLES):
        assert len(received[i]) == len(serialize(message)), type(message).__name__
