"""Bad bags give BagError naming the problem, never a traceback from inside mcap."""
import os
import shutil

import pytest
from mcap.writer import Writer

from cableloop_sim.errors import BagError
from cableloop_ros.bag import (BagWriter, bag_info, export_csv, iter_decoded, iter_messages,
                               open_bag, rebuild_metadata)
from msgs_py import topics as T

from bag.helpers import read_with_mcap_ros2, read_with_rosbags

T0 = 1_500_000_000_000_000_000


@pytest.fixture
def good_bag(tmp_path, samples):
    writer = BagWriter(tmp_path / "bags", "good", chunk_size=1024)
    for k in range(20):
        for topic, message in samples[:15]:
            writer.write_message(topic, message, T0 + 1000 * k)
    return writer.close().path


def cut_copy(bag, tmp_path, keep: int):
    """A copy of ``bag`` whose MCAP file keeps only its first ``keep`` bytes."""
    target = tmp_path / f"cut{keep}"
    shutil.copytree(bag, target)
    mcap = target / f"{bag.name}_0.mcap"
    data = mcap.read_bytes()
    mcap.write_bytes(data[:keep])
    return target, len(data)


def run_cli(argv, capsys):
    from cableloop_ros.cli import main
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_truncated_bag_reads_up_to_the_cut_then_raises(good_bag, tmp_path):
    size = (good_bag / "good_0.mcap").stat().st_size
    cut, _ = cut_copy(good_bag, tmp_path, size // 2)
    complete = list(iter_messages(good_bag))
    partial = list(iter_messages(cut, strict=False))
    assert 0 < len(partial) < len(complete)
    assert partial == complete[:len(partial)]  # a prefix: nothing invented, nothing skipped
    with pytest.raises(BagError, match="truncated.*cut short") as err:
        list(iter_messages(cut))
    assert "rebuild-metadata" in str(err.value)
    info = bag_info(cut)
    assert info.cut_short and any("no footer" in p for p in info.problems)
    assert info.message_count == len(partial)
    assert any("metadata.yaml counts" in p for p in info.problems)


def test_cut_at_a_record_boundary_is_still_cut_short(good_bag, tmp_path):
    """A crash can leave the file ending exactly after a complete record (a flushed chunk and its
    indexes, without the provisional end): that is a recording cut short, not a complete bag."""
    from mcap.reader import make_reader
    with open(good_bag / "good_0.mcap", "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert len(chunks) > 2
    complete = list(iter_messages(good_bag))
    for index in chunks[:-1]:
        keep = index.chunk_start_offset + index.chunk_length + index.message_index_length
        cut, _ = cut_copy(good_bag, tmp_path, keep)
        partial = list(iter_messages(cut, strict=False))
        assert 0 < len(partial) < len(complete) and partial == complete[:len(partial)]
        with pytest.raises(BagError, match="truncated.*cut short"):
            list(iter_messages(cut))
        assert bag_info(cut).cut_short
        shutil.rmtree(cut)


def test_truncated_inside_the_header(good_bag, tmp_path):
    cut, _ = cut_copy(good_bag, tmp_path, 12)
    with pytest.raises(BagError, match="cut short inside its header"):
        bag_info(cut)


def test_random_bytes_are_not_mcap(tmp_path, good_bag):
    bag = tmp_path / "random"
    shutil.copytree(good_bag, bag)
    (bag / "good_0.mcap").write_bytes(os.urandom(4096))
    for call in (bag_info, open_bag, lambda p: list(iter_messages(p)), rebuild_metadata):
        with pytest.raises(BagError, match="not an MCAP file"):
            call(bag)


def test_empty_and_zero_length_files(tmp_path, good_bag):
    bag = tmp_path / "zero"
    shutil.copytree(good_bag, bag)
    (bag / "good_0.mcap").write_bytes(b"")
    with pytest.raises(BagError, match="not an MCAP file"):
        bag_info(bag)


def test_unknown_schema(tmp_path):
    bag = tmp_path / "foreign"
    bag.mkdir()
    with open(bag / "foreign_0.mcap", "wb") as f:
        writer = Writer(f)
        writer.start("ros2", "someone else")
        schema = writer.register_schema("foo_msgs/msg/Bar", "ros2msg", b"int32 x\n")
        channel = writer.register_channel("/bar", "cdr", schema, {"offered_qos_profiles": ""})
        writer.add_message(channel, T0, b"\x00\x01\x00\x00\x07\x00\x00\x00", T0)
        writer.finish()
    info = rebuild_metadata(bag)  # readable as raw data, listed with its type
    assert [(t.name, t.type, t.message_count, t.installed) for t in info.topics] == [
        ("/bar", "foo_msgs/msg/Bar", 1, False)]
    [item] = list(iter_decoded(bag))  # decoded from the embedded definition
    assert (item.type, item.message.x) == ("foo_msgs/msg/Bar", 7)
    result = export_csv(bag, tmp_path / "csv")
    assert result.complete and (tmp_path / "csv" / "bar.csv").read_text().splitlines() == [
        "log_time_ns,publish_time_ns,x", f"{T0},{T0},7"]


def test_type_without_definition_is_skipped_by_export(tmp_path):
    bag = tmp_path / "nodef"
    bag.mkdir()
    with open(bag / "nodef_0.mcap", "wb") as f:
        writer = Writer(f)
        writer.start("ros2", "someone else")
        bad = writer.register_schema("foo_msgs/msg/Bar", "ros2msg", b"")
        good = writer.register_schema("std_msgs/msg/String", "ros2msg", b"string data\n")
        channels = [writer.register_channel(t, "cdr", s) for t, s in (("/bar", bad),
                                                                       ("/chatter", good))]
        writer.add_message(channels[0], T0, b"\x00\x01\x00\x00\x07\x00\x00\x00", T0)
        writer.add_message(channels[1], T0 + 1, b"\x00\x01\x00\x00\x03\x00\x00\x00hi\x00", T0)
        writer.finish()
    with pytest.raises(BagError, match="foo_msgs/msg/Bar.*not installed.*no definition"):
        list(iter_decoded(bag, topics=["/bar"]))
    result = export_csv(bag, tmp_path / "csv")  # the other topic is exported all the same
    assert list(result.skipped) == ["/bar"] and list(result.files) == ["/chatter"]
    assert (tmp_path / "csv" / "chatter.csv").read_text().splitlines()[1].endswith(",hi")


def test_schema_of_another_encoding(tmp_path):
    bag = tmp_path / "json"
    bag.mkdir()
    with open(bag / "json_0.mcap", "wb") as f:
        writer = Writer(f)
        writer.start("ros2", "someone else")
        schema = writer.register_schema("Thing", "jsonschema", b"{}")
        channel = writer.register_channel("/thing", "json", schema)
        writer.add_message(channel, T0, b"{}", T0)
        writer.finish()
    with pytest.raises(BagError, match="'jsonschema', not 'ros2msg'"):
        rebuild_metadata(bag)


def test_other_profile(tmp_path):
    bag = tmp_path / "ros1"
    bag.mkdir()
    with open(bag / "ros1_0.mcap", "wb") as f:
        writer = Writer(f)
        writer.start("ros1", "someone else")
        writer.finish()
    with pytest.raises(BagError, match="profile 'ros1' is not 'ros2'"):
        open_bag(bag, require_metadata=False)


def test_missing_metadata_yaml(good_bag):
    (good_bag / "metadata.yaml").unlink()
    assert len(list(iter_messages(good_bag))) == 300  # read from the MCAP file alone
    info = bag_info(good_bag)
    assert info.message_count == 300 and info.metadata_version is None
    assert any("metadata.yaml is missing" in p and "rebuild-metadata" in p for p in info.problems)
    with pytest.raises(BagError, match="metadata.yaml is missing"):
        open_bag(good_bag, require_metadata=True)
    assert rebuild_metadata(good_bag).message_count == 300
    assert not bag_info(good_bag).problems


def test_metadata_yaml_that_is_not_rosbag2(good_bag):
    (good_bag / "metadata.yaml").write_text("just: [a, list\n")
    with pytest.raises(BagError, match="not valid YAML"):
        bag_info(good_bag)
    (good_bag / "metadata.yaml").write_text("other: 1\n")
    with pytest.raises(BagError, match="not a rosbag2 metadata file"):
        bag_info(good_bag)


def test_empty_directory_and_missing_path(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="no .mcap file.*empty directory"):
        open_bag(tmp_path / "empty", require_metadata=False)
    with pytest.raises(BagError, match="no .mcap file"):
        bag_info(tmp_path / "empty")
    with pytest.raises(BagError, match="no bag at"):
        bag_info(tmp_path / "nowhere")


def test_rebuild_repairs_a_truncated_bag_for_every_reader(good_bag, tmp_path):
    size = (good_bag / "good_0.mcap").stat().st_size
    cut, _ = cut_copy(good_bag, tmp_path, size - size // 3)
    partial = list(iter_messages(cut, strict=False))
    info = rebuild_metadata(cut)
    assert info.message_count == len(partial) and info.status == "recovered"
    assert info.cut_short  # still says it was cut short ...
    assert info.problems == ("recovered with rebuild-metadata after an interrupted recording",)
    assert list(iter_messages(cut)) == partial  # ... but reads to the end without error
    assert sum(len(v) for v in read_with_rosbags(cut).values()) == len(partial)
    assert sum(len(v) for v in read_with_mcap_ros2(cut / "good_0.mcap").values()) == len(partial)


def test_cli_prints_clean_errors(tmp_path, capsys, good_bag):
    (tmp_path / "empty").mkdir()
    for argv in (["bag", "info", str(tmp_path / "empty")],
                 ["bag", "export", str(tmp_path / "nowhere"), "--csv", str(tmp_path / "c")],
                 ["bag", "rebuild-metadata", str(tmp_path / "empty")],
                 ["replay", str(tmp_path / "nowhere")]):
        code, out, err = run_cli(argv, capsys)
        assert code == 1 and "Traceback" not in err
        assert err.startswith(f"cableloop {argv[0]}: error: ") and err.count("\n") == 1


def test_cli_info_and_rebuild(capsys, good_bag, tmp_path):
    code, out, _ = run_cli(["bag", "info", str(good_bag)], capsys)
    assert code == 0 and "Messages:          300" in out and T.GOAL.name in out
    cut, _ = cut_copy(good_bag, tmp_path, 5000)
    code, out, _ = run_cli(["bag", "info", str(cut)], capsys)
    assert code == 0 and "cut short" in out
    code, out, _ = run_cli(["bag", "rebuild-metadata", str(cut)], capsys)
    assert code == 0 and "status recovered" in out
