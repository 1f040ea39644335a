"""Writing what rosbag2 reads: -o naming, split files (size and duration), chunk compression,
topic selection; every file a valid MCAP that rosbags and mcap_ros2 open."""
import yaml
import pytest
from mcap.reader import make_reader

from cableloop_sim.errors import BagError, InputError
from cableloop_ros.bag import BagWriter, bag_info, iter_messages
from cableloop_ros.bag.options import RecordingOptions, recording_options, suite_topics
from msgs_py import topics as T

from bag.helpers import read_with_mcap_ros2, read_with_rosbags, sample

T0 = 1_700_000_000_000_000_000
MS = 1_000_000


def write(writer, n=600, period_ns=10 * MS):
    sent = []
    for k in range(n):
        topic = (T.JOINT_STATES.name, T.EE_POSITION.name, T.DIAGNOSTICS.name)[k % 3]
        writer.write_message(topic, sample(topic, k), T0 + k * period_ns)
        sent.append((topic, T0 + k * period_ns))
    return writer.close(), sent


def check_every_reader(stats, sent):
    """Each file alone is a complete MCAP; together, in metadata order, they hold ``sent``."""
    metadata = yaml.safe_load((stats.path / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]
    names = [p.name for p in stats.files]
    assert metadata["relative_file_paths"] == names
    assert [f["path"] for f in metadata["files"]] == names
    per_file = []
    for path, entry in zip(stats.files, metadata["files"]):
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()  # a footer and a summary: complete
        assert summary.statistics.message_count == entry["message_count"]
        assert entry["starting_time"]["nanoseconds_since_epoch"] == \
            summary.statistics.message_start_time
        per_file.append(sum(len(v) for v in read_with_mcap_ros2(path).values()))
    assert per_file == [f["message_count"] for f in metadata["files"]]
    assert sum(per_file) == len(sent) == metadata["message_count"]
    theirs = sorted((topic, t) for topic, items in read_with_rosbags(stats.path).items()
                    for t, _ in items)
    assert theirs == sorted(sent)
    ours = [(m.topic, m.log_time_ns) for m in iter_messages(stats.path)]
    assert ours == sent  # file after file, in order
    info = bag_info(stats.path)
    assert not info.problems and info.files == tuple(stats.files)


def test_split_by_duration(tmp_path):
    writer = BagWriter(output=tmp_path / "by_time", max_bag_duration=1.5)
    stats, sent = write(writer)  # 6 s of log time
    assert [p.name for p in stats.files] == [f"by_time_{k}.mcap" for k in range(4)]
    check_every_reader(stats, sent)
    for path in stats.files:
        with open(path, "rb") as f:
            s = make_reader(f).get_summary().statistics
        assert s.message_end_time - s.message_start_time < 1.5e9


def test_split_by_size(tmp_path):
    limit = 60_000
    writer = BagWriter(output=tmp_path / "by_size", max_bag_size=limit, compression="none")
    stats, sent = write(writer, n=3000)
    assert len(stats.files) >= 3
    sizes = [p.stat().st_size for p in stats.files]
    assert all(size <= 1.2 * limit for size in sizes), sizes  # about the limit, never far past
    check_every_reader(stats, sent)


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_chunk_compression(tmp_path, compression):
    stats, sent = write(BagWriter(tmp_path, compression, compression=compression), n=90)
    with open(stats.files[0], "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert {c.compression for c in chunks} == {"" if compression == "none" else compression}
    check_every_reader(stats, sent)


def test_output_is_the_bag_directory_itself(tmp_path):
    stats, _ = write(BagWriter(output=tmp_path / "deep" / "my bag"), n=3)
    assert stats.path == tmp_path / "deep" / "my bag"
    assert [p.name for p in stats.files] == ["my bag_0.mcap"]
    with pytest.raises(BagError, match="already exists"):
        BagWriter(output=tmp_path / "deep" / "my bag")
    with pytest.raises(InputError, match="not both"):
        BagWriter(tmp_path, "x", output=tmp_path / "y")


def test_topic_selection():
    names = [t.name for t in suite_topics()]
    assert [t.name for t in RecordingOptions(topics=("/cableloop/*",)).select(suite_topics())] \
        == [n for n in names if n.startswith("/cableloop/")]
    chosen = RecordingOptions(exclude=("/cableloop/markers", "/rosout")).select(suite_topics())
    assert [t.name for t in chosen] == [n for n in names if n not in ("/cableloop/markers",
                                                                      "/rosout")]
    with pytest.raises(InputError, match="'/nope' matches no topic"):
        RecordingOptions(topics=("/nope",)).select(suite_topics())
    with pytest.raises(InputError, match="leave no topic"):
        RecordingOptions(exclude=("*",)).select(suite_topics())


def test_recorded_topics_come_from_msgs_py(monkeypatch):
    """A topic added to msgs_py.topics is recorded without an edit in the recorder."""
    extra = T.Topic("/cableloop/applied_inputs_test", "geometry_msgs/msg/PointStamped",
                    T.COMMAND_QOS if hasattr(T, "COMMAND_QOS") else T.GOAL.qos, "x", "y")
    monkeypatch.setattr(T, "APPLIED_TEST", extra, raising=False)
    assert extra.name in [t.name for t in suite_topics()]
    assert {t.name for t in T.ALL_TOPICS} <= {t.name for t in suite_topics()}


def test_cli_recording_options():
    from cableloop_ros.cli import build_parser
    parser = build_parser()
    args = parser.parse_args(["run", "-o", "out/x", "--max-bag-size", "1000000",
                              "--max-bag-duration", "30", "--exclude", "/cableloop/markers",
                              "--chunk-compression", "lz4"])
    options = recording_options(args)
    assert options == RecordingOptions(output="out/x", max_bag_size=1_000_000,
                                       max_bag_duration=30.0, exclude=("/cableloop/markers",),
                                       compression="lz4")
    for argv, match in ((["-o", "x", "--bag", "elsewhere"], "not both"),
                        (["-o", "x", "--run-id", "r"], "no --run-id"),
                        (["-o", "x", "--no-bag"], "--no-bag"),
                        (["--topics", "/nope"], "matches no topic")):
        with pytest.raises(InputError, match=match):
            recording_options(parser.parse_args(["run", *argv]))
    for bad in (["--max-bag-size", "-1"], ["--max-bag-duration", "nan"],
                ["--chunk-compression", "bz2"]):
        with pytest.raises(SystemExit) as exit_info:
            parser.parse_args(["run", *bad])
        assert exit_info.value.code == 2
