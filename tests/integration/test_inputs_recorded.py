"""Issue 9, section 2: every input arrives, and every applied input is in the bag.

The truth: the client's own list of what it sent, the bag read back by the project's reader,
and a lock-step re-drive of the recorded inputs whose set-points must equal the recorded ones."""
from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import stamp_ns

from cableloop_ros.bag.reader import iter_decoded
from cableloop_ros.feeder import GoalFeeder
from cableloop_ros.goals import BagInputSource
from cableloop_ros.probe import Probe
from cableloop_ros.suite import Suite, SuiteConfig
from msgs_py import topics

CLI = [sys.executable, "-m", "cableloop_ros.cli"]

#: A fresh client process: publishes 20 goals as soon as the kinematics node is matched (what
#: the README's snippet and ``cableloop_ros.client.matched_with`` do, written out), each stamped
#: with the sender's wall clock, as clients often do.
BURST_CLIENT = """
import sys, rclpy
from geometry_msgs.msg import PointStamped
rclpy.init()
node = rclpy.create_node("burst_client")
pub = node.create_publisher(PointStamped, "/cableloop/goal", 10)

def kinematics_matched():
    subs = node.get_subscriptions_info_by_topic("/cableloop/goal")
    return any(s.node_name == "cableloop_kinematics" for s in subs) and pub.get_subscription_count() >= len(subs)
while not kinematics_matched():
    rclpy.spin_once(node, timeout_sec=0.01)
for i in range(20):
    goal = PointStamped()
    goal.header.frame_id = "world"
    goal.header.stamp = node.get_clock().now().to_msg()  # wall clock, not simulation time
    goal.point.x, goal.point.y = 0.006 * (i + 1), -0.004 * (i + 1)
    pub.publish(goal)
pub.wait_for_all_acked()
node.destroy_node()
rclpy.shutdown()
"""


def goals_sent() -> list[tuple[float, float]]:
    return [(0.006 * (i + 1), -0.004 * (i + 1)) for i in range(20)]


def last_per_stamp(msgs) -> dict[int, np.ndarray]:
    """The set-point in force at each stamp (an answered goal may add a cycle at a stamp)."""
    return {stamp_ns(m): np.array(m.position) for m in msgs}


def redrive(bag: Path, seconds: float) -> dict[int, np.ndarray]:
    source = BagInputSource(bag)
    assert source.from_record
    suite = Suite(SuiteConfig(mechanism="planar_symmetric", mode="lockstep"))
    suite.start()
    try:
        probe = suite.add_node(Probe(context=suite.context, watch=(topics.SLIDER_SETPOINTS,)))
        feeder = suite.add_node(GoalFeeder(source, suite.mech.dof, timer=False, context=suite.context))
        suite.before_cycle(feeder.hook(suite))
        suite.drain(0.05)
        suite.advance(seconds)
        suite.drain(0.05)
        return last_per_stamp(probe.messages(topics.SLIDER_SETPOINTS.name))
    finally:
        suite.stop()


def test_a_burst_from_a_fresh_client_is_all_applied_recorded_and_reproducible(tmp_path):
    suite = Suite(SuiteConfig(nodes=("kinematics", "driver", "monitor", "recorder"), mechanism="planar_symmetric",
                              mode="realtime", bag_dir=str(tmp_path), run_id="burst"))
    suite.start()
    try:
        suite.spin_background()
        env = {**os.environ, "ROS_DOMAIN_ID": str(suite.domain_id), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
        client = subprocess.run([sys.executable, "-c", BURST_CLIENT], env=env, capture_output=True, text=True, timeout=120)
        assert client.returncode == 0, client.stderr
        kin = suite["kinematics"]
        suite.wait_until(lambda: kin.inputs_received >= 20, 20.0, "the 20 goals")
        t_end = suite.sim_time_ns + 1_500_000_000  # let the last move finish
        suite.wait_until(lambda: suite.sim_time_ns >= t_end, 30.0, "the last move")
    finally:
        suite.stop()
    bag = tmp_path / "burst"
    record = [m.message for m in iter_decoded(bag, topics=[topics.APPLIED_GOAL.name])]
    assert [(m.point.x, m.point.y) for m in record] == goals_sent()
    stamps = [stamp_ns(m) for m in record]
    assert stamps == sorted(stamps) and stamps[-1] < 60e9  # cycle stamps: simulation time, not the wall clock
    original = last_per_stamp(m.message for m in iter_decoded(bag, topics=[topics.SLIDER_SETPOINTS.name]))
    replayed = redrive(bag, max(original) * 1e-9)
    common = sorted(t for t in set(original) & set(replayed) if t >= stamps[0])
    assert len(common) >= 0.95 * len([t for t in original if t >= stamps[0]])
    diff = max(np.abs(original[t] - replayed[t]).max() for t in common)
    assert diff <= 1e-9, diff
    assert np.ptp(np.array([original[t] for t in common]), axis=0).max() > 0.05  # the goals moved it


def test_the_goal_command_waits_for_the_kinematics_node_and_every_goal_is_answered(tmp_path):
    """On main 5 of 12 ``cableloop goal`` calls (here 8) printed "did not answer within 3 s": the CLI
    published as soon as the recorder (any subscriber) matched. Each call is the command's own
    ``main`` with its own context (a new participant, as a new process would be), run in this
    process only to spare the interpreter start-up."""
    from cableloop_ros.cli import main
    suite = Suite(SuiteConfig(nodes=("kinematics", "driver", "monitor", "recorder"), mechanism="planar_symmetric",
                              mode="realtime", bag_dir=str(tmp_path), run_id="goals"))
    suite.start()
    xs = [round(0.015 * (k + 1) * (-1) ** k, 6) for k in range(8)]
    try:
        suite.spin_background()
        for x in xs:
            out, err = io.StringIO(), io.StringIO()
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                code = main(["goal", f"{x}", "0", "--domain-id", str(suite.domain_id)])
            assert code == 0, out.getvalue() + err.getvalue()
            assert f"OK: following goal ({x:.4g}, 0)" in out.getvalue()
    finally:
        suite.stop()
    record = [m.message.point.x for m in iter_decoded(tmp_path / "goals", topics=[topics.APPLIED_GOAL.name])]
    assert record == xs


def test_an_old_bag_with_wall_clock_stamps_replays_at_the_times_it_was_received(tmp_path):
    """A bag without the record of applied inputs (older bags) whose goals carry the sender's
    wall clock: on main ``--goals BAG`` announced "1797399006.7 s of simulation"."""
    from cableloop_ros.bag.writer import BagWriter
    from msgs_py.convert import point_stamped, time_msg
    writer = BagWriter(tmp_path, "old")
    wall = int(1.7974e18)  # 2026-12-16, in ns
    log0 = 5_000_000_000_000
    for k in range(0, 751):  # 3 s of /clock at 250 Hz
        writer.write_message(topics.CLOCK.name, topics.CLOCK.msg_class(clock=time_msg(k * 4_000_000)), log0 + k * 4_000_000)
    for t_sim, x in ((0.5, 0.05), (1.5, -0.04)):
        log = log0 + int(t_sim * 1e9) + 1_000_000
        writer.write_message(topics.GOAL.name, point_stamped([x, 0.0], "world", wall + log), log)
    writer.close()
    source = BagInputSource(writer.path)
    assert [(round(t, 3), m.point.x) for t, _, m in source.items] == [(0.5, 0.05), (1.5, -0.04)]
    assert source.end == pytest.approx(1.5) and not source.from_record


def test_run_goals_bag_re_drives_a_push_and_fail_on_gates_the_exit_code(tmp_path, domain_id):
    """``cableloop run --goals BAG --fast`` with a bag holding the issue's 60 N push exited 1
    (WorkspaceError) on main. Now it runs; the summary gives each status's worst level and when;
    ``--fail-on error`` makes the exit code 3."""
    suite = Suite(SuiteConfig(nodes=("kinematics", "driver", "monitor", "recorder"), mechanism="planar_symmetric",
                              mode="lockstep", bag_dir=str(tmp_path), run_id="push"))
    suite.start()
    try:
        probe = suite.add_node(Probe(context=suite.context))
        suite.drain(0.05)
        suite.advance(0.3)
        probe.publish_disturbance([60.0, 0.0], suite.sim_time_ns)
        suite.count_driver_input()
        suite.advance(1.0)
        probe.publish_disturbance([0.0, 0.0], suite.sim_time_ns)
        suite.count_driver_input()
        suite.advance(0.2)
    finally:
        suite.stop()
    bag = tmp_path / "push"
    applied = [m.message.wrench.force.x for m in iter_decoded(bag, topics=[topics.APPLIED_DISTURBANCE.name])]
    assert applied == [60.0, 0.0]
    out = subprocess.run([*CLI, "run", "--goals", str(bag), "--fast", "--duration", "5", "--no-bag", "--figure",
                          str(tmp_path / "f.png"), "--domain-id", str(domain_id), "--fail-on", "error"],
                         capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert out.returncode == 3, out.stdout + out.stderr
    assert "Traceback" not in out.stderr and "--fail-on error" in out.stderr
    lines = {line.split(": ", 1)[0].split()[-1] + ": " + line.split(": ", 2)[1]: line
             for line in out.stdout.splitlines() if line.startswith("status ")}
    slack = lines["cableloop_monitor: cable slack"]
    assert "worst ERROR at t=0.3" in slack and slack.endswith("final OK"), slack
    assert "worst ERROR" in lines["cableloop_monitor: tracking"]
    events = out.stdout.split("slack events", 1)[1].splitlines()[0]
    assert int(events.split()[0].rstrip(":")) >= 1


def test_goals_bag_re_drives_a_split_bag_read_by_rosbags_too(tmp_path):
    """A run recorded in several files (``--max-bag-duration``): the record of applied inputs
    spans them, ``BagInputSource`` takes it whole and in order (checked against rosbags, an
    independent reader), and a lock-step re-drive reproduces the recorded set-points."""
    from rosbags.highlevel import AnyReader

    from cableloop_ros.bag.options import RecordingOptions
    suite = Suite(SuiteConfig(nodes=("kinematics", "driver", "monitor", "recorder"), mechanism="planar_symmetric",
                              mode="lockstep", bag_dir=str(tmp_path), run_id="split",
                              recording=RecordingOptions(max_bag_duration=0.5)))
    suite.start()
    goals = [(0.04, 0.02), (-0.05, 0.03), (0.02, -0.06), (0.0, 0.0)]
    try:
        probe = suite.add_node(Probe(context=suite.context))
        suite.drain(0.05)
        for k, p in enumerate(goals):
            suite.advance(0.3)
            probe.publish_goal(p)
            if k == 1:
                probe.publish_disturbance([8.0, -4.0], suite.sim_time_ns)
                suite.count_driver_input()
            suite.count_input()
        suite.advance(0.8)
    finally:
        suite.stop()
    bag = tmp_path / "split"
    files = sorted(bag.glob("*.mcap"))
    assert len(files) >= 3, files
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic in (topics.APPLIED_GOAL.name, topics.APPLIED_DISTURBANCE.name)]
        theirs = [(c.topic, reader.deserialize(raw, c.msgtype)) for c, _, raw in reader.messages(connections=conns)]
    assert [(m.point.x, m.point.y) for t, m in theirs if t == topics.APPLIED_GOAL.name] == goals
    source = BagInputSource(bag)
    assert source.from_record
    ours = [(topic, m) for _, topic, m in source.items]
    assert [(m.point.x, m.point.y) for t, m in ours if t == topics.GOAL.name] == goals
    assert [(m.wrench.force.x, m.wrench.force.y) for t, m in ours if t == topics.DISTURBANCE_WRENCH.name] == [(8.0, -4.0)]
    assert len(ours) == len(theirs) == len(goals) + 1
    original = last_per_stamp(m.message for m in iter_decoded(bag, topics=[topics.SLIDER_SETPOINTS.name]))
    replayed = redrive(bag, max(original) * 1e-9)
    common = sorted(set(original) & set(replayed))
    assert len(common) >= 0.95 * len(original)
    diff = max(np.abs(original[t] - replayed[t]).max() for t in common)
    assert diff <= 1e-9, diff


def test_cmd_vel_and_a_path_are_recorded_as_applied_inputs_and_re_driven(tmp_path):
    """Issue 14, section 2: teleop on ``/cableloop/cmd_vel`` (bare Twist, as teleop_twist_keyboard
    sends it) and a nav_msgs/Path are in the bag as applied inputs (read back by rosbags, an
    independent reader), and ``--goals BAG`` (BagInputSource) re-drives them to the same set-points."""
    from geometry_msgs.msg import Twist
    from rosbags.highlevel import AnyReader

    from msgs_py.convert import path_msg
    suite = Suite(SuiteConfig(nodes=("kinematics", "driver", "monitor", "recorder"), mechanism="planar_symmetric",
                              mode="lockstep", bag_dir=str(tmp_path), run_id="std"))
    suite.start()
    home = suite.mech.home
    waypoints = home + np.array([[0.03, 0.02], [-0.02, 0.04], [0.0, 0.0]])
    try:
        probe = suite.add_node(Probe(context=suite.context))
        suite.drain(0.05)
        suite.advance(0.1)
        for k in range(8):  # teleop_twist_keyboard's 'I' held (x = speed 0.5), then 'k' (zero)
            twist = Twist()
            twist.linear.x = 0.5 if k < 7 else 0.0
            probe.publish_raw(topics.CMD_VEL.name, twist)
            suite.count_input()
            suite.advance(0.04)
        suite.advance(0.5)
        probe.publish_raw(topics.PATH.name, path_msg(waypoints, None, "world", suite.sim_time_ns))
        suite.count_input()
        suite.advance(2.5)
    finally:
        suite.stop()
    bag = tmp_path / "std"
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic in (topics.APPLIED_CMD_VEL.name, topics.APPLIED_PATH.name)]
        theirs = [(c.topic, reader.deserialize(raw, c.msgtype)) for c, _, raw in reader.messages(connections=conns)]
    cmd = [m.twist.linear.x for t, m in theirs if t == topics.APPLIED_CMD_VEL.name]
    assert cmd == [0.5] * 7 + [0.0]
    paths = [m for t, m in theirs if t == topics.APPLIED_PATH.name]
    assert len(paths) == 1 and [(p.pose.position.x, p.pose.position.y) for p in paths[0].poses] == \
        [tuple(w) for w in waypoints.tolist()]
    source = BagInputSource(bag)
    assert source.from_record
    assert [t for _, t, _ in source.items] == [topics.CMD_VEL.name] * 8 + [topics.PATH.name]
    original = last_per_stamp(m.message for m in iter_decoded(bag, topics=[topics.SLIDER_SETPOINTS.name]))
    replayed = redrive(bag, max(original) * 1e-9)
    common = sorted(set(original) & set(replayed))
    assert len(common) >= 0.95 * len(original)
    assert max(np.abs(original[t] - replayed[t]).max() for t in common) <= 1e-9
    assert np.ptp(np.array([original[t] for t in common]), axis=0).max() > 0.02  # the inputs moved it
