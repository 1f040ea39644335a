"""The Recorder node: every contract topic recorded, readable by rosbags and mcap_ros2."""
import time

import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from cableloop_ros.bag import bag_info, iter_decoded
from cableloop_ros.bag.recorder import Recorder
from msgs_py import topics as T

from bag.helpers import (assert_fields_equal, published, read_with_mcap_ros2, read_with_rosbags,
                         sample)

CONTRACT = [t for t in T.ALL_TOPICS if t is not T.ROSOUT]  # /rosout is fed by rcl itself


def spin_until(executor, predicate, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.01)
    return predicate()


def test_recorder_records_what_was_published(ros_context, tmp_path):
    context = ros_context()
    recorder = Recorder(tmp_path, "rec", {"mechanism": "planar_symmetric",
                                          "parameters": {"rate_hz": 250}}, context=context)
    talker = Node("talker", context=context)
    publishers = {t.name: talker.create_publisher(t.msg_class, t.name, t.qos) for t in CONTRACT}
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(recorder)
    executor.add_node(talker)
    assert spin_until(executor, lambda: all(p.get_subscription_count() >= 1
                                            for p in publishers.values()))
    sent = []
    for i in range(5):
        for entry in CONTRACT:
            message = sample(entry.name, i)
            publishers[entry.name].publish(message)
            sent.append((entry.name, message))
            executor.spin_once(timeout_sec=0.0)
        talker.get_logger().info(f"round {i}")
    assert spin_until(executor, lambda: sum(recorder.writer.counts.get(t.name, 0)
                                            for t in CONTRACT) >= len(sent)
                      and recorder.writer.counts.get(T.ROSOUT.name, 0) >= 5)
    stats = recorder.close()
    assert stats.dropped == 0
    recorder.destroy_node()

    mine = [item for item in iter_decoded(stats.path) if item.topic != T.ROSOUT.name]
    for entry in CONTRACT:
        expected = [published(m) for topic, m in sent if topic == entry.name]
        got = [item.message for item in mine if item.topic == entry.name]
        assert got == expected, entry.name  # count, content and order
    assert all(item.publish_time_ns <= item.log_time_ns for item in mine)
    logs = [item.message.msg for item in iter_decoded(stats.path, [T.ROSOUT.name])]
    assert [f"round {i}" for i in range(5)] == [m for m in logs if m.startswith("round")]

    theirs = read_with_rosbags(stats.path)
    for entry in CONTRACT:
        expected = [published(m) for topic, m in sent if topic == entry.name]
        assert len(theirs[entry.name]) == len(expected)
        for message, (_, other) in zip(expected, theirs[entry.name]):
            assert_fields_equal(message, other, entry.name)
    decoded = read_with_mcap_ros2(stats.path / "rec_0.mcap")
    for entry in CONTRACT:
        expected = [published(m) for topic, m in sent if topic == entry.name]
        assert len(decoded[entry.name]) == len(expected)
        for message, (schema, channel, _, other) in zip(expected, decoded[entry.name]):
            assert schema.name == entry.type and channel.message_encoding == "cdr"
            assert_fields_equal(message, other, entry.name)


def test_recorder_stores_offered_qos_and_run_metadata(ros_context, tmp_path):
    context = ros_context()
    recorder = Recorder(tmp_path, "qos", {"mechanism": "planar_nonsymmetric",
                                          "mechanism_config": {"half_side": 0.25}},
                        context=context, topics=[T.CLOCK, T.GOAL])
    talker = Node("qos_talker", context=context)
    clock = talker.create_publisher(T.CLOCK.msg_class, T.CLOCK.name, T.CLOCK.qos)
    goal = talker.create_publisher(T.GOAL.msg_class, T.GOAL.name, T.GOAL.qos)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(recorder)
    executor.add_node(talker)
    assert spin_until(executor, lambda: clock.get_subscription_count() and
                      goal.get_subscription_count())
    clock.publish(sample(T.CLOCK.name, 0))
    goal.publish(sample(T.GOAL.name, 0))
    assert spin_until(executor, lambda: len(recorder.writer.counts) == 2)
    recorder.destroy_node()
    info = bag_info(recorder.bag_path)
    offered = {t.name: yaml.safe_load(t.offered_qos_profiles) for t in info.topics}
    assert [p["reliability"] for p in offered[T.CLOCK.name]] == ["best_effort"]
    assert [p["reliability"] for p in offered[T.GOAL.name]] == ["reliable"]
    assert all(p["durability"] == "volatile" for ps in offered.values() for p in ps)
    assert info.mechanism == "planar_nonsymmetric" and info.status == "closed"
    assert yaml.safe_load(info.run_metadata["mechanism_config"]) == {"half_side": 0.25}
    assert info.run_metadata["run_id"] == "qos" and info.run_metadata["software_version"]


def test_recorder_poll_takes_without_an_executor(ros_context, tmp_path):
    """The recorder process's path: ``poll`` takes what arrived, no executor spins."""
    context = ros_context()
    recorder = Recorder(tmp_path, "poll", context=context, topics=[T.JOINT_STATES, T.GOAL])
    talker = Node("poll_talker", context=context)
    pubs = {t.name: talker.create_publisher(t.msg_class, t.name, t.qos)
            for t in (T.JOINT_STATES, T.GOAL)}
    deadline = time.monotonic() + 20
    while not all(p.get_subscription_count() for p in pubs.values()) \
            and time.monotonic() < deadline:
        time.sleep(0.01)
    sent = [(T.JOINT_STATES.name if k % 4 else T.GOAL.name, k) for k in range(400)]
    for topic, k in sent:
        pubs[topic].publish(sample(topic, k))
    got = 0
    while got < len(sent) and time.monotonic() < deadline:
        got += recorder.poll()
        time.sleep(0.001)
    stats = recorder.close()
    recorder.destroy_node()
    assert (got, stats.message_count, stats.dropped) == (400, 400, 0)
    assert stats.topic_counts == {T.JOINT_STATES.name: 300, T.GOAL.name: 100}
    mine = [(m.topic, m.message) for m in iter_decoded(stats.path)]
    assert [m for t, m in mine if t == T.GOAL.name] == [
        published(sample(T.GOAL.name, k)) for t, k in sent if t == T.GOAL.name]


def test_suite_records_with_the_recording_options(tmp_path):
    """What `cableloop run -o NAME --max-bag-size B --exclude T --chunk-compression lz4`
    asks: the bag is NAME itself, split, without T, lz4 chunks, opened by rosbags. (Size, not
    duration: the log time is the recorder's receive time, which a loaded machine bunches.)"""
    from cableloop_ros.bag.options import RecordingOptions
    from cableloop_ros.suite import Suite, SuiteConfig
    options = RecordingOptions(output=str(tmp_path / "named"), max_bag_size=50_000,
                               exclude=(T.MARKERS.name,), compression="lz4")
    suite = Suite(SuiteConfig(nodes=("kinematics", "driver", "monitor", "recorder"),
                              mode="lockstep", recording=options))
    suite.start()
    try:
        assert T.MARKERS.name not in suite.recorder.topics
        assert T.JOINT_STATES.name in suite.recorder.topics
        suite.advance(1.0)
        suite.drain(0.1)
    finally:
        suite.stop()
    bag = tmp_path / "named"
    assert suite.bag_path == bag
    info = bag_info(bag)
    assert len(info.files) >= 2 and info.files[0].name == "named_0.mcap" and not info.problems
    assert info.topic(T.MARKERS.name) is None and info.topic(T.JOINT_STATES.name).message_count
    theirs = read_with_rosbags(bag)
    assert sum(len(v) for v in theirs.values()) == info.message_count
    from mcap.reader import make_reader
    with open(info.files[0], "rb") as f:
        assert {c.compression for c in make_reader(f).get_summary().chunk_indexes} == {"lz4"}
