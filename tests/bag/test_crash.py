"""A recording killed with SIGKILL: readable up to the kill by every reader (the writer keeps a
provisional MCAP footer at the end of the file after each flush), flagged, repairable."""
import signal
import subprocess
import sys
import textwrap

from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from cableloop_ros.bag import bag_info, iter_messages, rebuild_metadata
from msgs_py import topics as T

from bag.helpers import read_with_mcap_ros2, read_with_rosbags

CHILD = textwrap.dedent("""
    import os, sys, time
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from cableloop_ros.bag.recorder import Recorder
    from msgs_py import topics as T
    from msgs_py.convert import joint_state

    context = Context()
    rclpy.init(context=context, domain_id=int(sys.argv[2]))
    recorder = Recorder(sys.argv[1], "killed", {"mechanism": "planar_symmetric"},
                        context=context, topics=[T.JOINT_STATES])
    talker = Node("killed_talker", context=context)
    publisher = talker.create_publisher(T.JOINT_STATES.msg_class, T.JOINT_STATES.name,
                                        T.JOINT_STATES.qos)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(recorder)
    executor.add_node(talker)
    while publisher.get_subscription_count() < 1:
        executor.spin_once(timeout_sec=0.01)
    i = 0
    while True:  # until killed
        publisher.publish(joint_state(["q"], [float(i)]))
        print(i, time.time_ns(), flush=True)
        i += 1
        step_end = time.monotonic() + 0.004
        while time.monotonic() < step_end:
            executor.spin_once(timeout_sec=0.001)
""")


def test_sigkill_leaves_a_readable_flagged_repairable_bag(tmp_path, domain_id):
    with subprocess.Popen([sys.executable, "-c", CHILD, str(tmp_path), str(domain_id)],
                          stdout=subprocess.PIPE, text=True) as child:
        try:
            for line in child.stdout:
                if int(line.split()[0]) >= 500:  # a few seconds of recording
                    break
            child.send_signal(signal.SIGKILL)
            rest = child.stdout.read()
        finally:
            child.kill()
    assert child.returncode == -signal.SIGKILL
    lines = [line] + rest.splitlines()
    last_index, last_sent_ns = map(int, lines[-1].split())
    bag = tmp_path / "killed"

    info = bag_info(bag)
    assert info.cut_short
    assert any("no summary" in p for p in info.problems)
    assert any("provisional" in p for p in info.problems)
    assert info.mechanism == "planar_symmetric"  # written at the start, survives the kill

    recorded = list(iter_messages(bag, strict=False))
    positions = [deserialize_message(m.data, JointState).position[0] for m in recorded]
    assert positions == [float(i) for i in range(len(positions))]  # no gap up to the kill
    assert len(positions) <= last_index + 1
    lost_ns = last_sent_ns - recorded[-1].publish_time_ns
    assert lost_ns <= 1_000_000_000  # at most one second lost
    # the independent readers open the killed bag as it is, up to the kill
    theirs = read_with_rosbags(bag, jazzy_types=True)
    assert [m.position[0] for _, m in theirs[T.JOINT_STATES.name]] == positions
    decoded = read_with_mcap_ros2(bag / "killed_0.mcap")
    assert [d.position[0] for *_, d in decoded[T.JOINT_STATES.name]] == positions

    repaired = rebuild_metadata(bag)
    assert repaired.status == "recovered" and repaired.message_count == len(recorded)
    assert repaired.problems == ("recovered with rebuild-metadata after an interrupted recording",)
    theirs = read_with_rosbags(bag)
    assert [m.position[0] for _, m in theirs[T.JOINT_STATES.name]] == positions
    decoded = read_with_mcap_ros2(repaired.mcap_path)
    assert [d.position[0] for *_, d in decoded[T.JOINT_STATES.name]] == positions
