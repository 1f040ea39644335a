"""rosbag2's offered_qos_profiles form, checked against rosbags' independent parser."""
import pytest
import yaml
from rclpy.duration import Duration, Infinite
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
from rosbags.interfaces import QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.rosbag2.metadata import parse_qos

from msgs_py import MessageError
from msgs_py.qos import (CLOCK_QOS, COMMAND_QOS, DEFAULT_REPLAY_DEPTH, RECORDER_DEPTH, ROSOUT_QOS,
                         offered_qos_yaml, parse_offered_qos, qos_to_dict, recording_qos,
                         replay_qos)

V9_KEYS = ["history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
           "liveliness_lease_duration", "avoid_ros_namespace_conventions"]


def test_profile_dict_has_rosbag2_v9_keys_in_encode_order():
    assert list(qos_to_dict(COMMAND_QOS)) == V9_KEYS


def test_offered_qos_yaml_reads_back_with_rosbags():
    text = offered_qos_yaml([ROSOUT_QOS, CLOCK_QOS])
    assert not text.endswith("\n") and text.startswith("- history: keep_last")
    rosout, clock = parse_qos(text)
    assert (rosout.history, rosout.depth) == (QosHistory.KEEP_LAST, 1000)
    assert rosout.reliability == QosReliability.RELIABLE
    assert rosout.durability == QosDurability.TRANSIENT_LOCAL
    assert (rosout.lifespan.sec, rosout.lifespan.nsec) == (10, 0)
    assert clock.reliability == QosReliability.BEST_EFFORT and clock.depth == 1
    assert clock.liveliness == QosLiveliness.SYSTEM_DEFAULT


def test_names_not_integers_in_v9():
    item = yaml.safe_load(offered_qos_yaml([COMMAND_QOS]))[0]
    assert item["history"] == "keep_last" and item["reliability"] == "reliable"
    assert item["durability"] == "volatile" and item["liveliness"] == "system_default"


def test_infinite_durations_are_rmw_duration_infinite():
    profile = QoSProfile(depth=5, deadline=Infinite, lifespan=Infinite,
                         liveliness_lease_duration=Infinite)
    item = qos_to_dict(profile)
    assert item["deadline"] == {"sec": 9223372036, "nsec": 854775807}
    back = parse_offered_qos(offered_qos_yaml([profile]))[0]
    assert back.deadline == Infinite and back.lifespan == Infinite


def test_parse_round_trip_and_v8_integers():
    profile = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=7,
                         reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         liveliness=LivelinessPolicy.AUTOMATIC,
                         deadline=Duration(seconds=1, nanoseconds=5))
    back = parse_offered_qos(offered_qos_yaml([profile]))[0]
    assert back == profile
    v8 = ("- history: 1\n  depth: 7\n  reliability: 2\n  durability: 1\n  deadline:\n    sec: 1\n"
          "    nsec: 5\n  lifespan:\n    sec: 0\n    nsec: 0\n  liveliness: 1\n"
          "  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n"
          "  avoid_ros_namespace_conventions: false")
    assert parse_offered_qos(v8)[0] == profile
    assert parse_offered_qos("") == [] and parse_offered_qos(None) == []


def test_parse_rejects_garbage_naming_the_policy():
    with pytest.raises(MessageError, match="reliability"):
        parse_offered_qos("- history: keep_last\n  depth: 1\n  reliability: sometimes")
    with pytest.raises(MessageError, match="sequence"):
        parse_offered_qos("history: keep_last")


def test_recording_qos_is_compatible_and_deep():
    for profile in (COMMAND_QOS, CLOCK_QOS, ROSOUT_QOS):
        request = recording_qos(profile)
        assert request.reliability == profile.reliability
        assert request.durability == profile.durability
        assert request.depth >= RECORDER_DEPTH


def test_replay_qos_follows_rosbag2_adapt_offer_to_recorded_offers():
    recorded = QoSProfile(history=HistoryPolicy.UNKNOWN, depth=0,
                          reliability=ReliabilityPolicy.BEST_EFFORT,
                          durability=DurabilityPolicy.VOLATILE)
    adapted = replay_qos([recorded, recorded], fallback=COMMAND_QOS)
    assert adapted.reliability == ReliabilityPolicy.BEST_EFFORT
    assert (adapted.history, adapted.depth) == (HistoryPolicy.KEEP_LAST, DEFAULT_REPLAY_DEPTH)
    mixed = QoSProfile(depth=3, reliability=ReliabilityPolicy.RELIABLE)
    assert replay_qos([recorded, mixed], fallback=COMMAND_QOS) is COMMAND_QOS
    assert replay_qos([], fallback=CLOCK_QOS) is CLOCK_QOS
