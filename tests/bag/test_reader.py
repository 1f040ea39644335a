"""Reading, summarising and re-indexing complete bags."""
from collections import Counter

import yaml

from cableloop_ros.bag import BagWriter, bag_info, iter_decoded, iter_messages, open_bag
from cableloop_ros.bag import rebuild_metadata
from msgs_py import topics as T

from bag.helpers import assert_fields_equal, published, read_with_rosbags

T0 = 1_600_000_000_000_000_000


def make_bag(tmp_path, samples, run_id="r"):
    writer = BagWriter(tmp_path, run_id)
    writer.add_metadata("cableloop", {"mechanism": "spatial_symmetric"})
    for k, (topic, message) in enumerate(samples):
        writer.write_message(topic, message, T0 + 10 * k, T0 + 10 * k - 1)
    return writer.close()


def test_open_bag_from_directory_or_file(tmp_path, samples):
    stats = make_bag(tmp_path, samples)
    by_dir, by_file = open_bag(stats.path), open_bag(stats.path / "r_0.mcap")
    assert by_dir.mcap_path == by_file.mcap_path == stats.path / "r_0.mcap"
    assert by_dir.path == by_file.path == stats.path
    assert by_dir.metadata["message_count"] == len(samples)


def test_iter_messages_in_receive_order_with_topic_filter(tmp_path, samples):
    stats = make_bag(tmp_path, samples)
    items = list(iter_messages(stats.path))
    assert [(m.topic, m.log_time_ns, m.publish_time_ns) for m in items] == [
        (topic, T0 + 10 * k, T0 + 10 * k - 1) for k, (topic, _) in enumerate(samples)]
    assert all(m.type == T.topic(m.topic).type for m in items)
    wanted = {T.CLOCK.name, T.MARKERS.name}
    filtered = list(iter_messages(stats.path, topics=wanted))
    assert [m.topic for m in filtered] == [t for t, _ in samples if t in wanted]


def test_iter_decoded_gives_the_written_messages(tmp_path, samples):
    stats = make_bag(tmp_path, samples)
    decoded = list(iter_decoded(stats.path))
    assert len(decoded) == len(samples)
    for (topic, message), item in zip(samples, decoded):
        assert item.topic == topic and isinstance(item.message, type(message))
        assert item.message == published(message)


def test_bag_info_of_a_closed_bag(tmp_path, samples):
    stats = make_bag(tmp_path, samples)
    info = bag_info(stats.path)
    counts = Counter(topic for topic, _ in samples)
    assert {t.name: t.message_count for t in info.topics} == dict(counts)
    assert {t.name: t.type for t in info.topics} == {t: T.topic(t).type for t in counts}
    assert info.message_count == len(samples)
    assert (info.start_ns, info.duration_ns) == (T0, 10 * (len(samples) - 1))
    assert info.mechanism == "spatial_symmetric" and info.status == "closed"
    assert not info.cut_short and info.problems == ()
    assert info.run_metadata["mechanism"] == "spatial_symmetric"


def test_rebuild_metadata_of_a_complete_bag_restores_the_same_file(tmp_path, samples):
    stats = make_bag(tmp_path, samples)
    path = stats.path / "metadata.yaml"
    original = yaml.safe_load(path.read_text())
    path.unlink()
    info = rebuild_metadata(stats.path)
    assert yaml.safe_load(path.read_text()) == original
    assert info.status == "closed" and not info.cut_short
    assert sum(len(v) for v in read_with_rosbags(stats.path).values()) == len(samples)


def test_decoded_equals_rosbags_view(tmp_path, samples):
    stats = make_bag(tmp_path, samples[:15])
    theirs = read_with_rosbags(stats.path)
    for item in iter_decoded(stats.path):
        log_ns, other = theirs[item.topic].pop(0)
        assert log_ns == item.log_time_ns
        assert_fields_equal(item.message, other, item.topic)
