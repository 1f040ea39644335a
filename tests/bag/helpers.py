"""Helpers of the bag tests: sample messages of every contract topic, independent readers and
a field-by-field comparison (imported by the tests; fixtures are in conftest.py)."""
import array
from pathlib import Path

import numpy as np
from rcl_interfaces.msg import Log
from rclpy.serialization import deserialize_message

from msgs_py import convert as C
from msgs_py import diagnostics as D
from msgs_py import markers as M
from msgs_py import topics as T
from msgs_py.cdr import serialize


def sample(topic: str, i: int):
    """A message for ``topic``, different for each ``i``."""
    stamp = 1_000_000_000 + i
    if topic in (T.GOAL.name, T.TARGET.name, T.EE_POSITION.name, T.APPLIED_GOAL.name):
        return C.point_stamped([0.01 * i, -0.02 * i], "world", stamp)
    if topic in (T.GOAL_TWIST.name, T.APPLIED_TWIST.name, T.APPLIED_CMD_VEL.name):
        return C.twist_stamped([0.1 + i, 0.2], "world", stamp)
    if topic == T.CMD_VEL.name:  # a bare Twist, as teleop_twist_keyboard sends it
        twist = C.twist_stamped([0.5 * i, -0.5, 0.0]).twist
        twist.angular.z = 1.0
        return twist
    if topic in (T.PATH.name, T.APPLIED_PATH.name):  # 1 + i % 3 poses, stamped or not
        points = [[0.01 * k, 0.02 * i, 0.0] for k in range(1 + i % 3)]
        return C.path_msg(points, None if i % 2 else [stamp + k for k in range(len(points))], "world", stamp)
    if topic in (T.PAYLOAD_WRENCH.name, T.DISTURBANCE_WRENCH.name, T.APPLIED_PAYLOAD.name, T.APPLIED_DISTURBANCE.name):
        return C.wrench_stamped([1.5 * i, 0.0, -9.81], "world", stamp)
    if topic in (T.SLIDER_SETPOINTS.name, T.JOINT_STATES.name):
        return C.joint_state(["q1", "q2"], [0.1 * i, 0.2], [0.0, -0.5 * i], [1.0, 2.0 + i],
                             stamp=stamp)
    if topic in (T.TENSION_ESTIMATES.name, T.CABLE_TENSIONS.name):
        return C.joint_state(["a1", "b1", "a2", "b2"], position=[0.5, 0.6, 0.7, 0.8 + i],
                             effort=[10.0, 20.0 + i, 30.0, 40.0], stamp=stamp)
    if topic == T.EE_ESTIMATE.name:
        return C.pose_with_covariance_stamped([0.01 * i, 0.02], [[1e-12 * (1 + i), 1e-13], [1e-13, 2e-12]], "world", stamp)
    if topic == T.SPRING_ESTIMATES.name:
        return C.joint_state(["s1", "s2"][: 1 + i % 2], position=[0.001 * i][: 1] * (1 + i % 2),
                             effort=[5.0 * i] * (1 + i % 2), stamp=stamp)
    if topic == T.MARKERS.name:
        return M.marker_array(M.pulley_markers([[0.1, -0.1], [-0.1, 0.1]], stamp=stamp)
                              + [M.cable_marker([[[0.1, -0.1], [0.0, 0.01 * i]]] * (1 + i % 3),
                                                [float(i)] * (1 + i % 3), 0.5, 5.0,
                                                stamp=stamp)])
    if topic == T.DIAGNOSTICS.name:
        return D.diagnostic_array([D.diagnostic_status(
            T.monitor_status_name("tracking"), i % 4, f"error {i}", {"error": 0.001 * i})],
            stamp=stamp)
    if topic == T.CLOCK.name:
        return T.CLOCK.msg_class(clock=C.time_msg(stamp))
    if topic == T.ROSOUT.name:
        return Log(stamp=C.time_msg(stamp), level=Log.INFO, name="test", msg=f"line {i}",
                   file="f.py", function="f", line=i)
    raise KeyError(topic)


def published(message):
    """What a reader must find: the message after a CDR round trip (float32 fields round)."""
    return deserialize_message(serialize(message), type(message))


def assert_fields_equal(expected, actual, path: str = "msg") -> None:
    """Compare an rclpy message with a message decoded by another library, leaf by leaf."""
    if hasattr(expected, "get_fields_and_field_types"):
        for name in expected.get_fields_and_field_types():
            assert_fields_equal(getattr(expected, name), getattr(actual, name), f"{path}.{name}")
    elif isinstance(expected, (list, tuple, array.array, np.ndarray)) or (
            isinstance(expected, bytes) and len(expected) != 1):
        expected, actual = list(expected), list(actual)
        assert len(expected) == len(actual), path
        for i, (e, a) in enumerate(zip(expected, actual)):
            assert_fields_equal(e, a, f"{path}.{i}")
    elif isinstance(expected, bytes):  # an octet: other readers give an int
        assert actual in (expected, expected[0]), path
    else:
        assert expected == actual, f"{path}: {expected!r} != {actual!r}"


def read_with_rosbags(bag_dir: Path, jazzy_types: bool = False) -> dict:
    """topic -> [(log time, decoded message)] through rosbags' AnyReader on the directory.

    ``jazzy_types``: give rosbags the ROS 2 Jazzy type store, for a bag whose recording never
    finished (no MCAP summary, so rosbags does not see the embedded definitions)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    out: dict = {}
    kwargs = {"default_typestore": get_typestore(Stores.ROS2_JAZZY)} if jazzy_types else {}
    with AnyReader([Path(bag_dir)], **kwargs) as reader:
        for connection, timestamp, data in reader.messages():
            out.setdefault(connection.topic, []).append(
                (timestamp, reader.deserialize(data, connection.msgtype)))
    return out


def read_with_mcap_ros2(mcap_path: Path) -> dict:
    """topic -> [(schema, channel, message, decoded)] through mcap + mcap_ros2's decoder."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    out: dict = {}
    with open(mcap_path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(
                log_time_order=False):
            out.setdefault(channel.topic, []).append((schema, channel, message, decoded))
    return out
