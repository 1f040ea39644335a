"""The topic table against contract section 3, transcribed here as the independent truth."""
import os

import pytest
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

from cableloop_sim.errors import InputError
from msgs_py import ALL_TOPICS, MessageError, find_topic, message_class, topic, type_name_of
from msgs_py import topics as T

CONTRACT_TABLE = [
    ("/cableloop/goal", "geometry_msgs/msg/PointStamped"),
    ("/cableloop/goal_twist", "geometry_msgs/msg/TwistStamped"),
    ("/cableloop/payload_wrench", "geometry_msgs/msg/WrenchStamped"),
    ("/cableloop/target", "geometry_msgs/msg/PointStamped"),
    ("/cableloop/slider_setpoints", "sensor_msgs/msg/JointState"),
    ("/cableloop/tension_estimates", "sensor_msgs/msg/JointState"),
    ("/cableloop/spring_estimates", "sensor_msgs/msg/JointState"),
    ("/cableloop/joint_states", "sensor_msgs/msg/JointState"),
    ("/cableloop/cable_tensions", "sensor_msgs/msg/JointState"),
    ("/cableloop/ee_position", "geometry_msgs/msg/PointStamped"),
    ("/cableloop/disturbance_wrench", "geometry_msgs/msg/WrenchStamped"),
    ("/cableloop/markers", "visualization_msgs/msg/MarkerArray"),
    ("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray"),
    ("/clock", "rosgraph_msgs/msg/Clock"),
]
#: Contract section 6, "a record of every applied input": the topics the project names for it.
RECORD = [
    ("/cableloop/applied/goal", "geometry_msgs/msg/PointStamped"),
    ("/cableloop/applied/goal_twist", "geometry_msgs/msg/TwistStamped"),
    ("/cableloop/applied/payload_wrench", "geometry_msgs/msg/WrenchStamped"),
    ("/cableloop/applied/disturbance_wrench", "geometry_msgs/msg/WrenchStamped"),
]
#: Issue 14, section 2: the standard inputs (teleop_twist_keyboard's Twist, nav_msgs/Path) and
#: their record.
STANDARD_INPUTS = [
    ("/cableloop/cmd_vel", "geometry_msgs/msg/Twist"),
    ("/cableloop/path", "nav_msgs/msg/Path"),
    ("/cableloop/applied/cmd_vel", "geometry_msgs/msg/TwistStamped"),
    ("/cableloop/applied/path", "nav_msgs/msg/Path"),
]
#: Contract section 6, other topics.
ADDITIONS = [("/cableloop/ee_estimate", "geometry_msgs/msg/PoseWithCovarianceStamped")]
COMMANDS = {"/cableloop/goal", "/cableloop/goal_twist", "/cableloop/payload_wrench",
            "/cableloop/slider_setpoints", "/cableloop/disturbance_wrench"}


def test_all_topics_is_the_contract_table_in_order_then_the_record_then_rosout():
    assert [(t.name, t.type) for t in ALL_TOPICS] == CONTRACT_TABLE + RECORD + STANDARD_INPUTS + ADDITIONS + [
        ("/rosout", "rcl_interfaces/msg/Log")]
    assert {i: r.name for i, r in T.APPLIED.items()} == {
        "/cableloop/goal": "/cableloop/applied/goal", "/cableloop/goal_twist": "/cableloop/applied/goal_twist",
        "/cableloop/payload_wrench": "/cableloop/applied/payload_wrench",
        "/cableloop/disturbance_wrench": "/cableloop/applied/disturbance_wrench",
        "/cableloop/cmd_vel": "/cableloop/applied/cmd_vel", "/cableloop/path": "/cableloop/applied/path"}


@pytest.mark.parametrize("name,type_name", CONTRACT_TABLE + ADDITIONS)
def test_each_topic_loads_the_rclpy_class_of_its_type(name, type_name):
    cls = topic(name).msg_class
    assert type_name_of(cls) == type_name
    assert type_name_of(cls()) == type_name
    package, _, short = type_name.split("/")
    assert cls.__module__.startswith(f"{package}.msg") and cls.__name__ == short


def test_lookup_by_name_and_unknown_names():
    assert topic("/clock") is T.CLOCK and find_topic("/cableloop/markers") is T.MARKERS
    assert find_topic("/not/a/topic") is None
    with pytest.raises(MessageError, match="/cableloop/gaol") as err:
        topic("/cableloop/gaol")
    assert isinstance(err.value, InputError)


def test_message_class_rejects_malformed_and_uninstalled_types():
    assert message_class("std_msgs/String") is message_class("std_msgs/msg/String")
    with pytest.raises(MessageError, match="pkg/msg/Type"):
        message_class("String")
    with pytest.raises(MessageError, match="not installed"):
        message_class("no_such_msgs/msg/Thing")


def test_topics_are_frozen():
    with pytest.raises(AttributeError):
        T.GOAL.name = "/x"


def test_command_topics_are_reliable_keep_last_volatile():
    for entry in ALL_TOPICS:
        if entry.name in COMMANDS:
            assert entry.qos.reliability == ReliabilityPolicy.RELIABLE
            assert entry.qos.history == HistoryPolicy.KEEP_LAST and entry.qos.depth >= 1
            assert entry.qos.durability == DurabilityPolicy.VOLATILE


def test_only_rosout_is_transient_local():
    assert [t.name for t in ALL_TOPICS
            if t.qos.durability == DurabilityPolicy.TRANSIENT_LOCAL] == ["/rosout"]


def test_clock_qos_is_what_rclpy_time_source_subscribes_with(ros_context):
    """A node with use_sim_time (rclpy's own /clock subscription) follows our publisher."""
    import time

    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from msgs_py.convert import time_msg

    context = ros_context()
    listener = Node("sim_time_listener", context=context,
                    parameter_overrides=[Parameter("use_sim_time", value=True)])
    talker = Node("clock_talker", context=context)
    publisher = talker.create_publisher(T.CLOCK.msg_class, T.CLOCK.name, T.CLOCK.qos)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(listener)
    executor.add_node(talker)
    deadline = time.monotonic() + 10
    while listener.get_clock().now().nanoseconds != 42_000_000_123 \
            and time.monotonic() < deadline:
        publisher.publish(T.CLOCK.msg_class(clock=time_msg(42_000_000_123)))
        executor.spin_once(timeout_sec=0.05)
    assert listener.get_clock().now().nanoseconds == 42_000_000_123


def test_monitor_status_names():
    assert T.MONITOR_STATUSES == ("cable slack", "workspace", "tracking", "driver", "cable tension", "mechanism")
    assert T.monitor_status_name("cable slack") == "cableloop_monitor: cable slack"
    with pytest.raises(MessageError, match="slack"):
        T.monitor_status_name("slack")


def test_importing_topics_does_not_initialise_rclpy():
    import subprocess
    import sys
    code = ("import msgs_py.topics, msgs_py.schemas, msgs_py.convert, rclpy;"
            "from rclpy.utilities import get_default_context;"
            "assert not get_default_context().ok()")
    subprocess.run([sys.executable, "-c", code], check=True, env=dict(os.environ))
