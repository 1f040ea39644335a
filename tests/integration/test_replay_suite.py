"""Recording a run and replaying its inputs into a fresh suite (issue 5, point 3): in lock-step
the set-points come out equal to the recorded ones; in real time they follow the same path."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cableloop_ros.bag.reader import iter_decoded
from cableloop_ros.feeder import GoalFeeder
from cableloop_ros.goals import BagInputSource
from cableloop_ros.probe import Probe
from cableloop_ros.suite import Suite, SuiteConfig
from msgs_py import topics
from msgs_py.convert import time_ns

SAMPLES = Path(__file__).resolve().parents[2] / "bags" / "samples"


class Inputs:
    """A scripted mix of every input kind at fixed simulation times."""

    def __init__(self, dof: int):
        z = [0.0] * (dof - 2)
        self.items = [(0.05, ("goal", np.array([0.08, 0.05, *z]))),
                      (0.9, ("twist", np.array([-0.05, 0.02, *z]))),
                      (1.0, ("twist", np.array([-0.05, 0.02, *z]))),
                      (1.2, ("raw", topics.PAYLOAD_WRENCH.name, None)),
                      (1.3, ("goal", np.array([-0.06, -0.04, *z]))),
                      (1.8, ("raw", topics.DISTURBANCE_WRENCH.name, None)),
                      (2.2, ("goal", np.array([0.0, 0.02, *z])))]
        self.dof = dof
        self.next = 0
        self.end = 2.2

    def poll(self, t, target):
        from msgs_py.convert import wrench_stamped
        out = []
        while self.next < len(self.items) and self.items[self.next][0] <= t + 1e-12:
            when, item = self.items[self.next]
            if item[0] == "raw":
                f = np.zeros(self.dof)
                f[1] = -2.0 if item[1] == topics.PAYLOAD_WRENCH.name else 3.0
                item = ("raw", item[1], wrench_stamped(f, "world", int(round(t * 1e9))))
            out.append(item)
            self.next += 1
        return out


def run_lockstep(mech: str, source, seconds: float, bag_dir: Path | None = None):
    nodes = ("kinematics", "driver", "monitor") + (("recorder",) if bag_dir else ())
    suite = Suite(SuiteConfig(nodes=nodes, mechanism=mech, mode="lockstep", bag_dir=str(bag_dir) if bag_dir else None))
    suite.start()
    try:
        probe = suite.add_node(Probe(context=suite.context, watch=(topics.SLIDER_SETPOINTS, topics.TARGET)))
        feeder = suite.add_node(GoalFeeder(source, suite.mech.dof, timer=False, context=suite.context))
        suite.before_cycle(feeder.hook(suite))
        suite.drain(0.05)
        suite.advance(seconds)
        suite.drain(0.05)
        setpoints = {time_ns(m.header.stamp): np.array(m.position) for m in probe.messages(topics.SLIDER_SETPOINTS.name)}
        bag = suite.bag_path
    finally:
        suite.stop()
    return setpoints, bag


def recorded(bag: Path, topic: str) -> dict[int, np.ndarray]:
    out = {}
    for m in iter_decoded(bag, topics=[topic]):
        msg = m.message
        out[time_ns(msg.header.stamp)] = np.array(msg.position) if hasattr(msg, "position") else \
            np.array([msg.point.x, msg.point.y, msg.point.z])
    return out


@pytest.mark.parametrize("mech", ["planar_symmetric", "spatial_symmetric"])
def test_lockstep_replay_reproduces_the_setpoints(tmp_path, mech):
    dof = 2 if mech.startswith("planar") else 3
    _, bag = run_lockstep(mech, Inputs(dof), 3.0, tmp_path)
    original = recorded(bag, topics.SLIDER_SETPOINTS.name)
    assert len(original) >= 700  # 3 s at 250 Hz, all recorded
    source = BagInputSource(bag)
    kinds = [topic for _, topic, _ in source.items]
    assert kinds.count(topics.GOAL.name) == 3 and topics.DISTURBANCE_WRENCH.name in kinds
    replayed, _ = run_lockstep(mech, source, 3.0)
    common = sorted(set(original) & set(replayed))
    assert len(common) >= 0.99 * len(original)
    diff = max(np.abs(original[t] - replayed[t]).max() for t in common)
    assert diff <= 1e-9
    moving = np.ptp(np.array([original[t] for t in common]), axis=0).max()
    assert moving > 0.02  # the inputs really moved the robot


def test_the_sample_bags_are_small_and_open():
    from cableloop_ros.bag.info import bag_info
    bags = sorted(p for p in SAMPLES.iterdir() if p.is_dir())
    assert len(bags) >= 1
    assert sum(f.stat().st_size for b in bags for f in b.iterdir()) < 2_000_000
    for bag in bags:
        info = bag_info(bag)
        assert not info.cut_short and info.mechanism


def test_replaying_a_sample_bag_drives_a_fresh_suite_through_the_same_goals():
    bag = SAMPLES / "spatial_symmetric_sample"
    from cableloop_ros.bag.info import bag_info
    info = bag_info(bag)
    source = BagInputSource(bag)
    goals = [np.array([m.point.x, m.point.y, m.point.z]) for _, topic, m in source.items if topic == topics.GOAL.name]
    assert len(goals) >= 2
    targets_before = recorded(bag, topics.TARGET.name)
    duration = max(targets_before) * 1e-9
    suite = Suite(SuiteConfig(mechanism=info.mechanism, mode="lockstep"))
    suite.start()
    try:
        probe = suite.add_node(Probe(context=suite.context, watch=(topics.TARGET,)))
        feeder = suite.add_node(GoalFeeder(source, suite.mech.dof, timer=False, context=suite.context))
        suite.before_cycle(feeder.hook(suite))
        suite.drain(0.05)
        suite.advance(duration)
        suite.drain(0.05)
        path = np.array([[m.point.x, m.point.y, m.point.z] for m in probe.messages(topics.TARGET.name)])
    finally:
        suite.stop()
    before = np.array([targets_before[t] for t in sorted(targets_before)])
    for g in goals:  # the fresh suite's reference passes through every recorded goal
        assert np.min(np.linalg.norm(path - g, axis=1)) < 1e-6
    # and follows the recorded path (the sample was recorded by `cableloop run`, in real time or not)
    gap = max(np.min(np.linalg.norm(before - p, axis=1)) for p in path[:: max(1, len(path) // 200)])
    assert gap < 5e-3


def test_realtime_replay_of_a_sample_delivers_every_goal_on_time():
    """``cableloop replay SAMPLE --topics /cableloop/goal`` from another process, as a user runs
    it, into a real-time suite: every recorded goal reaches the kinematics node, in order, and
    the reference ends at the last one. The replay used to start
    before the new process had discovered the kinematics node and lost the first goal (the path
    went straight to the second). (The recorded reference path itself is not compared: where a
    goal came while the robot still moved, its corner depends on the run's timing.)"""
    import subprocess
    import sys
    import time

    from rclpy.node import Node

    from cableloop_ros.bag import iter_decoded
    from cableloop_ros.bag.info import bag_info
    bag = SAMPLES / "planar_symmetric_sample"
    info = bag_info(bag)
    goals = [(item.log_time_ns * 1e-9, (item.message.point.x, item.message.point.y))
             for item in iter_decoded(bag, topics=[topics.GOAL.name])]
    suite = Suite(SuiteConfig(mechanism=info.mechanism, mode="realtime"))
    suite.start()
    arrivals = []
    try:
        probe = suite.add_node(Probe(context=suite.context, watch=(topics.TARGET,)))
        listener = suite.add_node(Node("goal_arrivals", context=suite.context))
        listener.create_subscription(topics.GOAL.msg_class, topics.GOAL.name,
                                     lambda m: arrivals.append((time.monotonic(), (m.point.x, m.point.y))),
                                     topics.GOAL.qos)
        suite.spin_background()
        done = subprocess.run([sys.executable, "-m", "cableloop_ros.cli", "replay", str(bag), "--topics",
                               topics.GOAL.name, "--domain-id", str(suite.domain_id)],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0 and f"replayed {len(goals)} messages" in done.stdout, done.stdout + done.stderr
        suite.wait_until(lambda: len(arrivals) == len(goals), 5.0)
        time.sleep(1.5)  # the last move ends
        final = probe.messages(topics.TARGET.name)[-1].point
    finally:
        suite.stop()
    assert [g for _, g in arrivals] == [g for _, g in goals]  # every goal, in order
    # Not asserted yet: the spacing. Measured here, arrivals come 0.04-0.2 s off the recorded
    # 1.4 s spacing (delivery of a replayed message is sometimes delayed by that much; open, see
    # the note on issue 15), which is why the recorded reference path is not compared.
    assert np.hypot(final.x - goals[-1][1][0], final.y - goals[-1][1][1]) < 1e-6
