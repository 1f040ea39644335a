"""The Replayer: recorded messages republished in order, at the recorded times."""
import threading
import time

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from cableloop_sim.errors import BagError, InputError
from cableloop_ros.bag import BagWriter
from cableloop_ros.bag import replay as replay_module
from cableloop_ros.bag.replay import Replayer, parse_remaps
from msgs_py import topics as T
from msgs_py.convert import time_ns
from msgs_py.qos import recording_qos

from bag.helpers import published, sample

T0 = 1_300_000_000_000_000_000
MS = 1_000_000
JOINT, EE = T.JOINT_STATES.name, T.EE_POSITION.name
REMAPPED = "/replayed/joint_states"


@pytest.fixture
def timed_bag(tmp_path):
    """joint_states at T0 + 100 ms k, ee_position at T0 + 50 ms + 100 ms k, /clock at both."""
    writer = BagWriter(tmp_path, "timed")
    timeline = []
    for k in range(10):
        for topic, t in ((JOINT, T0 + 100 * MS * k), (EE, T0 + 100 * MS * k + 50 * MS)):
            message = sample(topic, k)
            writer.write_message(topic, message, t)
            writer.write_message(T.CLOCK.name, sample(T.CLOCK.name, k), t)
            timeline.append((t, topic, published(message)))
    writer.close()
    return writer.path, timeline


class Listener:
    """Subscribes to the replayed topics and keeps what arrives, in arrival order."""

    def __init__(self, context, topics):
        self.node = Node("replay_listener", context=context)
        self.got = []
        for name, entry in topics.items():
            self.node.create_subscription(entry.msg_class, name,
                                          lambda m, name=name: self.got.append((name, m)),
                                          recording_qos(entry.qos))

    def of(self, name):
        return [m for n, m in self.got if n == name]


def spin_until(executor, predicate, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.01)
    return predicate()


def test_stepwise_replay_publishes_exactly_what_is_due(ros_context, timed_bag):
    path, timeline = timed_bag
    context = ros_context()
    node = Node("replayer", context=context)
    replayer = Replayer(node, path, topics=[JOINT, EE], remaps={JOINT: REMAPPED},
                        publish_clock=True)
    listener = Listener(context, {REMAPPED: T.JOINT_STATES, EE: T.EE_POSITION,
                                  T.CLOCK.name: T.CLOCK})
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(listener.node)
    assert spin_until(executor, lambda: all(node.count_subscribers(n) >= 1
                                            for n in (REMAPPED, EE, T.CLOCK.name)))
    assert replayer.next_time_ns == T0
    expected_so_far = []
    for t in (T0 - 1, T0, T0 + 49 * MS, T0 + 50 * MS, T0 + 420 * MS, T0 + 10**10):
        due = [(topic, m) for s, topic, m in timeline
               if s <= t and (topic, m) not in expected_so_far]
        assert replayer.publish_until(t) == len(due)
        expected_so_far += due
        assert spin_until(executor, lambda: len(listener.got) - len(listener.of(T.CLOCK.name))
                          == len(expected_so_far))
        assert listener.of(REMAPPED) == [m for topic, m in expected_so_far if topic == JOINT]
        assert listener.of(EE) == [m for topic, m in expected_so_far if topic == EE]
    assert replayer.done and replayer.published == len(timeline) == 20
    assert spin_until(executor, lambda: len(listener.of(T.CLOCK.name)) == 6)
    clock = [time_ns(m.clock) for m in listener.of(T.CLOCK.name)]
    assert clock == [T0 - 1, T0, T0 + 49 * MS, T0 + 50 * MS, T0 + 420 * MS, T0 + 10**10]
    assert listener.of(JOINT) == []  # remapped away


def test_rate_offset_and_loop(ros_context, timed_bag, monkeypatch):
    path, timeline = timed_bag
    context = ros_context()
    node = Node("replayer_rate", context=context)
    now = [100.0]
    monkeypatch.setattr(replay_module.time, "monotonic", lambda: now[0])

    fast = Replayer(node, path, rate=2.0, topics=[JOINT, EE])
    fast.start()
    now[0] = 100.25  # a quarter second of wall time is half a second of bag time
    assert fast.bag_time_now() == T0 + 500 * MS
    assert fast.publish_until(fast.bag_time_now()) == 11  # 0 .. 500 ms inclusive
    assert fast.next_time_ns == T0 + 550 * MS
    fast.stop()

    late = Replayer(node, path, start_offset=0.3, topics=[EE])
    assert (late.first_ns, late.next_time_ns) == (T0 + 300 * MS, T0 + 350 * MS)
    message = late.publish_next()
    assert (message.topic, message.log_time_ns) == (EE, T0 + 350 * MS)

    looping = Replayer(node, path, loop=True, topics=[JOINT])
    for n in (1, 2):
        assert looping.publish_until(T0 + 10**10) == 10  # one pass per call at most
        assert looping.passes == n and not looping.done and looping.next_time_ns == T0


def test_real_time_replay_reproduces_the_messages(ros_context, timed_bag):
    path, timeline = timed_bag
    context = ros_context()
    node = Node("replayer_rt", context=context)
    replayer = Replayer(node, path, rate=5.0, topics=[JOINT, EE])
    listener = Listener(context, {JOINT: T.JOINT_STATES, EE: T.EE_POSITION})
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(listener.node)
    assert spin_until(executor, lambda: node.count_subscribers(JOINT) >= 1
                      and node.count_subscribers(EE) >= 1)
    replayer.start(period=0.002)
    assert spin_until(executor, lambda: replayer.done and len(listener.got) == 20)
    replayer.stop()
    assert listener.of(JOINT) == [m for _, topic, m in timeline if topic == JOINT]
    assert listener.of(EE) == [m for _, topic, m in timeline if topic == EE]


def test_cli_replay(ros_context, timed_bag, monkeypatch, capsys):
    import argparse

    from cableloop_ros.bag.cli import register_cli
    path, timeline = timed_bag
    context = ros_context()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(context.get_domain_id()))
    listener = Listener(context, {REMAPPED: T.JOINT_STATES})
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(listener.node)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.01)
                                               for _ in iter(stop.is_set, True)])
    spinner.start()
    try:
        parser = argparse.ArgumentParser()
        register_cli(parser.add_subparsers(dest="command"))
        args = parser.parse_args(["replay", str(path), "--rate", "10", "--topics", JOINT,
                                  "--remap", f"{JOINT}:={REMAPPED}"])
        assert args.func(args) == 0
        deadline = time.monotonic() + 10
        while len(listener.got) < 10 and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        stop.set()
        spinner.join()
    assert "replayed 10 messages" in capsys.readouterr().out
    assert listener.of(REMAPPED) == [m for _, topic, m in timeline if topic == JOINT]


def test_bad_replay_options(ros_context, timed_bag):
    path, _ = timed_bag
    node = Node("replayer_bad", context=ros_context())
    with pytest.raises(BagError, match="/nope"):
        Replayer(node, path, topics=["/nope"])
    with pytest.raises(BagError, match="/nope"):
        Replayer(node, path, remaps={"/nope": "/x"})
    with pytest.raises(InputError, match="rate"):
        Replayer(node, path, rate=0)
    with pytest.raises(InputError, match="start_offset"):
        Replayer(node, path, start_offset=-1)
    assert parse_remaps(["/a:=/b", "/c:=/d"]) == {"/a": "/b", "/c": "/d"}
    with pytest.raises(InputError, match="FROM:=/TO"):
        parse_remaps(["/a=/b"])


def test_cli_remap_gives_no_rcl_deprecation_warning(ros_context, timed_bag, monkeypatch,
                                                    capfd):
    """`--remap FROM:=TO` is ours: it must not reach rcl, which read it as a deprecated remap
    rule of the replay node (a warning, and the rule applied to the node itself)."""
    import argparse

    from cableloop_ros.bag.cli import register_cli
    path, _ = timed_bag
    context = ros_context()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(context.get_domain_id()))
    argv = ["replay", str(path), "--rate", "50", "--topics", JOINT, "--remap",
            f"{JOINT}:={REMAPPED}"]
    monkeypatch.setattr("sys.argv", ["cableloop", *argv])  # what rclpy.init() would parse
    parser = argparse.ArgumentParser()
    register_cli(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    assert args.func(args) == 0
    err = capfd.readouterr().err
    assert "deprecated" not in err and "remap rule" not in err


def test_wait_for_subscribers_waits_for_the_match(ros_context, timed_bag):
    """Before the first message the replayer waits until the publisher has matched every
    subscription the ROS graph shows (a new participant's subscription included), and names
    the topics it could not match in time."""
    import rclpy
    from rclpy.context import Context
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    path, _ = timed_bag
    context = ros_context()
    node = Node("replayer_wait", context=context)
    replayer = Replayer(node, path, topics=[JOINT])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def spin(seconds):
        executor.spin_once(timeout_sec=seconds)
    # nobody there: waited for until the timeout (a first message sent into a graph that is
    # still being discovered is lost), and named
    start = time.monotonic()
    assert replayer.wait_for_subscribers(spin, timeout=1.0, settle=0.1) == [JOINT]
    assert time.monotonic() - start >= 1.0
    peer = Context()  # another participant on the same domain: discovery over the middleware
    rclpy.init(args=[], context=peer, domain_id=context.get_domain_id())
    try:
        listener = Node("late_listener", context=peer)
        listener.create_subscription(T.JOINT_STATES.msg_class, JOINT, lambda m: None,
                                     recording_qos(T.JOINT_STATES.qos))
        # asks for transient-local from a volatile publisher: shown in the graph, never matched
        picky = Node("picky_listener", context=peer)
        picky.create_subscription(T.JOINT_STATES.msg_class, JOINT, lambda m: None, QoSProfile(
            depth=10, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        deadline = time.monotonic() + 10
        while node.count_subscribers(JOINT) < 2 and time.monotonic() < deadline:
            spin(0.05)
        assert node.count_subscribers(JOINT) == 2
        assert replayer.wait_for_subscribers(spin, timeout=2.0, settle=0.2) == [JOINT]
        assert replayer._publishers[JOINT].get_subscription_count() == 1  # the compatible one
    finally:
        rclpy.shutdown(context=peer)
