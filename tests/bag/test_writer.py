"""BagWriter against independent readers (rosbags, mcap + mcap_ros2) and contract section 5."""
import time
from collections import Counter

import pytest
import yaml
from mcap.reader import make_reader

from cableloop_sim.errors import BagError, InputError
from cableloop_ros.bag import BagWriter, bag_info, iter_decoded, iter_messages
from msgs_py import MessageError
from msgs_py import topics as T
from msgs_py.cdr import serialize
from msgs_py.qos import offered_qos_yaml
from msgs_py.schemas import schema_text, type_hash

from bag.helpers import assert_fields_equal, published, read_with_mcap_ros2, read_with_rosbags

T0 = 1_700_000_000_000_000_000


def write_samples(directory, samples, run_id="run", **options):
    writer = BagWriter(directory, run_id, **options)
    writer.add_metadata("cableloop", {"mechanism": "planar_symmetric",
                                      "mechanism_config": {"half_side": 0.2, "preload": 50.0,
                                                           "cable_names": ["a1", "b1"]},
                                      "parameters": {"rate_hz": 250, "use_sim_time": True}})
    for k, (topic, message) in enumerate(samples):
        assert writer.write_message(topic, message, T0 + 1000 * k, T0 + 1000 * k - 7)
    return writer, writer.close()


def test_every_topic_round_trips_through_rosbags(tmp_path, samples):
    _, stats = write_samples(tmp_path, samples)
    assert stats.message_count == len(samples) and stats.dropped == 0
    decoded = read_with_rosbags(stats.path)
    expected = {}
    for k, (topic, message) in enumerate(samples):
        expected.setdefault(topic, []).append((T0 + 1000 * k, published(message)))
    assert set(decoded) == set(expected) == {t.name for t in T.ALL_TOPICS}
    for topic, items in expected.items():
        assert len(decoded[topic]) == len(items), topic
        for (log_ns, message), (got_ns, got) in zip(items, decoded[topic]):
            assert got_ns == log_ns
            assert_fields_equal(message, got, topic)


def test_every_topic_round_trips_through_mcap_ros2(tmp_path, samples):
    writer, _ = write_samples(tmp_path, samples)
    decoded = read_with_mcap_ros2(writer.mcap_path)
    for k, (topic, message) in enumerate(samples):
        schema, channel, record, got = decoded[topic].pop(0)
        assert (record.log_time, record.publish_time) == (T0 + 1000 * k, T0 + 1000 * k - 7)
        assert schema.name == T.topic(topic).type
        assert_fields_equal(published(message), got, topic)
    assert all(not items for items in decoded.values())


def test_schemas_channels_and_header_follow_the_contract(tmp_path, samples):
    writer, _ = write_samples(tmp_path, samples)
    with open(writer.mcap_path, "rb") as f:
        reader = make_reader(f)
        header, summary = reader.get_header(), reader.get_summary()
    assert header.profile == "ros2" and "cableloop" in header.library
    names = [s.name for s in summary.schemas.values()]
    assert sorted(names) == sorted({t.type for t in T.ALL_TOPICS})  # one schema per type
    for schema in summary.schemas.values():
        assert schema.encoding == "ros2msg"
        assert schema.data.decode() == schema_text(schema.name)
    for channel in summary.channels.values():
        entry = T.topic(channel.topic)
        assert channel.message_encoding == "cdr"
        assert summary.schemas[channel.schema_id].name == entry.type
        assert set(channel.metadata) == {"offered_qos_profiles", "topic_type_hash"}
        assert channel.metadata["offered_qos_profiles"] == offered_qos_yaml([entry.qos])
        assert channel.metadata["topic_type_hash"] == type_hash(entry.type)
    assert summary.chunk_indexes and {c.compression for c in summary.chunk_indexes} == {"zstd"}


def test_metadata_yaml_agrees_with_the_mcap(tmp_path, samples):
    writer, stats = write_samples(tmp_path, samples)
    info = yaml.safe_load((stats.path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert (stats.path.name, writer.mcap_path.name) == ("run", "run_0.mcap")
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["ros_distro"] == "jazzy"
    assert info["compression_format"] == "" and info["compression_mode"] == ""
    assert info["relative_file_paths"] == ["run_0.mcap"]
    last = T0 + 1000 * (len(samples) - 1)
    assert info["starting_time"] == {"nanoseconds_since_epoch": T0}
    assert info["duration"] == {"nanoseconds": last - T0}
    assert info["message_count"] == len(samples)
    assert info["files"] == [{"path": "run_0.mcap",
                              "starting_time": {"nanoseconds_since_epoch": T0},
                              "duration": {"nanoseconds": last - T0},
                              "message_count": len(samples)}]
    counts = Counter(topic for topic, _ in samples)
    with open(writer.mcap_path, "rb") as f:
        summary = make_reader(f).get_summary()
    channels = {c.topic: c for c in summary.channels.values()}
    for entry in info["topics_with_message_count"]:
        meta = entry["topic_metadata"]
        assert entry["message_count"] == counts[meta["name"]]
        assert summary.statistics.channel_message_counts[channels[meta["name"]].id] \
            == entry["message_count"]
        assert meta["type"] == T.topic(meta["name"]).type
        assert meta["serialization_format"] == "cdr"
        assert meta["type_description_hash"] == channels[meta["name"]].metadata["topic_type_hash"]
        # version 9: a YAML sequence here, the same profiles as the channel's string
        assert meta["offered_qos_profiles"] == yaml.safe_load(
            channels[meta["name"]].metadata["offered_qos_profiles"])
    assert sorted(e["topic_metadata"]["name"] for e in info["topics_with_message_count"]) \
        == sorted(counts)


def test_rosbag2_record_at_open_and_at_close(tmp_path, samples):
    writer, stats = write_samples(tmp_path, samples)
    with open(writer.mcap_path, "rb") as f:
        records = [m for m in make_reader(f).iter_metadata() if m.name == "rosbag2"]
    assert len(records) == 2
    for record in records:
        assert record.metadata["ROS_DISTRO"] == "jazzy"
    first, last = (yaml.safe_load(r.metadata["serialized_metadata"]) for r in records)
    assert first["message_count"] == 0
    assert first["custom_data"]["cableloop.status"] == "recording"
    on_disk = yaml.safe_load((stats.path / "metadata.yaml").read_text())
    assert last == on_disk["rosbag2_bagfile_information"]


def test_run_metadata_is_stored_twice_and_reads_back(tmp_path, samples):
    writer, stats = write_samples(tmp_path, samples)
    with open(writer.mcap_path, "rb") as f:
        record = next(m for m in make_reader(f).iter_metadata() if m.name == "cableloop")
    config = {"half_side": 0.2, "preload": 50.0, "cable_names": ["a1", "b1"]}
    assert record.metadata["mechanism"] == "planar_symmetric"
    assert yaml.safe_load(record.metadata["mechanism_config"]) == config
    custom = yaml.safe_load((stats.path / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]["custom_data"]
    assert yaml.safe_load(custom["cableloop.mechanism_config"]) == config
    assert yaml.safe_load(custom["cableloop.parameters"]) == {"rate_hz": 250,
                                                              "use_sim_time": True}
    assert custom["cableloop.status"] == "closed"
    info = bag_info(stats.path)
    assert info.mechanism == "planar_symmetric" and not info.cut_short


def test_placeholder_metadata_marks_an_open_bag_incomplete(tmp_path):
    writer = BagWriter(tmp_path, "open")
    try:
        placeholder = yaml.safe_load((writer.path / "metadata.yaml").read_text())
        assert placeholder["rosbag2_bagfile_information"]["custom_data"][
            "cableloop.status"] == "recording"
    finally:
        writer.close()
    assert bag_info(writer.path).status == "closed"


def test_full_queue_drops_and_counts(tmp_path, samples):
    writer = BagWriter(tmp_path, "full", queue_size=0)
    assert not any(writer.write_message(t, m, T0) for t, m in samples)
    stats = writer.close()
    assert (stats.dropped, stats.message_count) == (len(samples), 0)
    assert writer.dropped == len(samples)


def test_time_based_flush_makes_messages_readable_before_close(tmp_path, samples):
    writer = BagWriter(tmp_path, "live", flush_period=0.05)
    try:
        for k, (topic, message) in enumerate(samples[:10]):
            writer.write_message(topic, message, T0 + k)
        deadline = time.monotonic() + 20
        seen = 0
        while seen < 10 and time.monotonic() < deadline:
            time.sleep(0.05)
            seen = sum(1 for _ in iter_messages(writer.path, strict=False))
        assert seen == 10
    finally:
        writer.close()


def test_chunks_close_at_the_size_limit(tmp_path, samples):
    writer = BagWriter(tmp_path, "chunks", chunk_size=2048, flush_period=1e9)
    for k in range(200):
        writer.write_message(T.JOINT_STATES.name, samples[7][1], T0 + k)
    writer.close()
    with open(writer.mcap_path, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    record = len(serialize(samples[7][1])) + 31  # a message record: 31 bytes of framing
    assert len(chunks) > 5
    for chunk in chunks[:-1]:  # closed once past the limit, by size (never by time here)
        assert chunk.uncompressed_size > 2048
    for chunk in chunks[1:]:  # the first also holds the schema and channel records
        assert chunk.uncompressed_size <= 2048 + record


def test_unknown_topics_need_a_type(tmp_path):
    from std_msgs.msg import String
    writer = BagWriter(tmp_path, "extra")
    with pytest.raises(MessageError, match="/chatter"):
        writer.write_message("/chatter", String(data="x"), T0)
    writer.register_topic("/chatter", "std_msgs/msg/String")
    writer.write_message("/chatter", String(data="hi"), T0)
    writer.close()
    [item] = list(iter_decoded(writer.path))
    assert (item.topic, item.type, item.message.data) == ("/chatter", "std_msgs/msg/String", "hi")
    assert read_with_rosbags(writer.path)["/chatter"][0][1].data == "hi"


def test_refuses_existing_bags_bad_ids_and_writes_after_close(tmp_path, samples):
    writer, _ = write_samples(tmp_path, samples, run_id="once")
    with pytest.raises(BagError, match="already exists"):
        BagWriter(tmp_path, "once")
    with pytest.raises(InputError, match="run id"):
        BagWriter(tmp_path, "../escape")
    with pytest.raises(BagError, match="closed"):
        writer.write_message(*samples[0], T0)
    assert writer.close() is writer.close()
