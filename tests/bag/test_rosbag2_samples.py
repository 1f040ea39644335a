"""Bags that rosbag2 itself wrote (tests/data/rosbag2, rosbag2's own test resources): info, export
and replay on each, checked against rosbags reading the same bag independently; every metadata
version 4 to 9; bare .mcap files and split bags without metadata.yaml."""
import csv
import dataclasses
import shutil
import threading
import time
from pathlib import Path

import pytest
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile

from cableloop_sim.errors import BagError
from cableloop_ros.bag import bag_info, iter_decoded, open_bag

from bag.helpers import read_with_rosbags

DATA = Path(__file__).resolve().parents[1] / "data" / "rosbag2"
TALKER, CDR_TEST = DATA / "talker", DATA / "cdr_test"


def run_cli(argv, capsys):
    from cableloop_ros.cli import main
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def leaves(value, prefix=""):
    """Leaf values of a rosbags message, named as our CSV columns."""
    if dataclasses.is_dataclass(value):
        for field in dataclasses.fields(value):  # not the constants (ClassVar)
            # not rosbags' type name and constants (rosidl: constants upper case, fields
            # lower case), nor rosidl's filler of empty types
            if field.name not in ("__msgtype__", "structure_needs_at_least_one_member") \
                    and not field.name.isupper():
                yield from leaves(getattr(value, field.name), f"{prefix}{field.name}.")
    elif isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
        for i, item in enumerate(value.tolist() if hasattr(value, "tolist") else value):
            yield from leaves(item, f"{prefix}{i}.")
    else:
        yield prefix[:-1], value


def same(cell: str, value, column: str = "") -> bool:
    if isinstance(value, bool):
        return cell == str(value)
    if isinstance(value, float):
        return float(cell) == value
    if isinstance(value, int):
        # rosbags reads ROS 2 `byte` (an octet, 0..255 in rclpy) as int8
        return int(cell) == value or ("byte_" in column and int(cell) == value % 256)
    return cell == str(value)


@pytest.mark.parametrize("bag", [TALKER, CDR_TEST], ids=["talker", "cdr_test"])
def test_info_matches_rosbags(bag, capsys):
    theirs = read_with_rosbags(bag)
    info = bag_info(bag)
    assert {t.name: t.message_count for t in info.topics if t.message_count} == {
        topic: len(items) for topic, items in theirs.items()}
    assert not info.problems and not info.damaged
    assert info.metadata_version == yaml.safe_load((bag / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]["version"]
    code, out, _ = run_cli(["bag", "info", str(bag)], capsys)
    assert code == 0 and f"Messages:          {info.message_count}" in out


def test_types_known_only_from_the_schema_are_decoded():
    info = bag_info(CDR_TEST)
    assert {t.name: t.installed for t in info.topics} == {"/test_topic": False,
                                                          "/array_topic": False}
    ours = {}
    for item in iter_decoded(CDR_TEST):
        ours.setdefault(item.topic, []).append(item.message)
    theirs = read_with_rosbags(CDR_TEST)
    for topic, items in theirs.items():
        assert len(ours[topic]) == len(items)
        for mine, (_, their) in zip(ours[topic], items):
            mine, their = dict(leaves_of_dynamic(mine)), dict(leaves(their))
            assert mine.keys() == their.keys()
            for key, value in their.items():
                assert same(str(mine[key]), value, key), (topic, key)


def leaves_of_dynamic(message, prefix=""):
    if hasattr(message, "_full_text"):
        for name in type(message).__slots__:
            yield from leaves_of_dynamic(getattr(message, name), f"{prefix}{name}.")
    elif isinstance(message, (list, tuple, bytes)):
        for i, item in enumerate(message):
            yield from leaves_of_dynamic(item, f"{prefix}{i}.")
    else:
        yield prefix[:-1], message


@pytest.mark.parametrize("bag", [TALKER, CDR_TEST], ids=["talker", "cdr_test"])
def test_export_matches_rosbags(bag, tmp_path, capsys):
    code, out, err = run_cli(["bag", "export", str(bag), "--csv", str(tmp_path)], capsys)
    assert code == 0, err
    theirs = read_with_rosbags(bag)
    for topic, items in theirs.items():
        with open(tmp_path / (topic.strip("/").replace("/", ".") + ".csv")) as f:
            rows = list(csv.DictReader(f))
        assert len(rows) == len(items)
        for row, (stamp, message) in zip(rows, items):
            assert int(row["log_time_ns"]) == stamp
            for column, value in leaves(message):
                assert same(row[column], value, column), (topic, column)


def test_replay_talker_publishes_what_rosbags_reads(ros_context, capsys, monkeypatch):
    from std_msgs.msg import String
    context = ros_context()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(context.get_domain_id()))
    node = Node("listener", context=context)
    got = []
    node.create_subscription(String, "/topic", lambda m: got.append(m.data), QoSProfile(depth=100))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.01)
                                               for _ in iter(stop.is_set, True)])
    spinner.start()
    try:
        code, out, err = run_cli(["replay", str(TALKER), "--rate", "20"], capsys)
        deadline = time.monotonic() + 10
        while len(got) < 10 and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        stop.set()
        spinner.join()
    assert code == 0 and "replayed 20 messages" in out
    assert got == [m.data for _, m in read_with_rosbags(TALKER)["/topic"]]


def test_replay_names_the_topics_it_cannot_publish(ros_context, capsys, monkeypatch):
    context = ros_context()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(context.get_domain_id()))
    code, out, err = run_cli(["replay", str(CDR_TEST), "--wait-for-subscribers", "0"], capsys)
    assert code == 1 and "Traceback" not in err
    assert "/test_topic: test_msgs/msg/BasicTypes is not installed" in err
    assert "/array_topic: test_msgs/msg/Arrays is not installed" in err


# --- layouts ------------------------------------------------------------------------------------

def versioned(information: dict, version: int) -> dict:
    """The talker's metadata rewritten as rosbag2 wrote version ``version`` (rosbag2_storage
    yaml.hpp: files from 5, custom_data from 6, ros_distro from 7, type_description_hash from
    8, offered_qos_profiles as a sequence with policy names from 9)."""
    out = {k: v for k, v in information.items()}
    out["version"] = version
    if version >= 5:
        out["files"] = [{"path": p, "starting_time": out["starting_time"],
                         "duration": out["duration"], "message_count": out["message_count"]}
                        for p in out["relative_file_paths"]]
    if version >= 6:
        out["custom_data"] = {"note": "v6+"}
    if version >= 7:
        out["ros_distro"] = "rolling"
    topics = []
    for entry in out["topics_with_message_count"]:
        meta = dict(entry["topic_metadata"])
        if version >= 8:
            meta["type_description_hash"] = ""
        if version >= 9:
            meta["offered_qos_profiles"] = [{"history": "keep_last", "depth": 10,
                                             "reliability": "reliable",
                                             "durability": "volatile"}]
        topics.append({"topic_metadata": meta, "message_count": entry["message_count"]})
    out["topics_with_message_count"] = topics
    return out


@pytest.mark.parametrize("version", [4, 5, 6, 7, 8, 9])
def test_every_metadata_version(version, tmp_path):
    bag = tmp_path / "talker"
    shutil.copytree(TALKER, bag)
    information = yaml.safe_load((TALKER / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]
    (bag / "metadata.yaml").write_text(yaml.safe_dump(
        {"rosbag2_bagfile_information": versioned(information, version)}))
    info = bag_info(bag)
    assert (info.metadata_version, info.message_count, info.problems) == (version, 20, ())


def test_version_4_file_names_with_the_bag_directory(tmp_path):
    bag = tmp_path / "talker"
    shutil.copytree(TALKER, bag)
    text = (bag / "metadata.yaml").read_text().replace("- talker.mcap", "- talker/talker.mcap")
    (bag / "metadata.yaml").write_text(text)
    assert open_bag(bag).files == (bag / "talker.mcap",)


def test_bare_mcap_file_without_metadata(tmp_path, capsys):
    shutil.copy(CDR_TEST / "cdr_test_0.mcap", tmp_path / "lonely.mcap")
    info = bag_info(tmp_path / "lonely.mcap")
    assert info.message_count == 7 and info.metadata_version is None and not info.problems
    code, _, err = run_cli(["bag", "export", str(tmp_path / "lonely.mcap"), "--csv",
                            str(tmp_path / "csv")], capsys)
    assert code == 0, err


def test_split_bag_without_metadata_is_read_in_split_order(tmp_path):
    """rosbag2 numbers split files _0 .. _N: _10 comes after _9, not after _1."""
    bag = tmp_path / "split"
    bag.mkdir()
    for k in (0, 1, 2, 9, 10):
        shutil.copy(TALKER / "talker.mcap", bag / f"split_{k}.mcap")
    assert [p.name for p in open_bag(bag).files] == [f"split_{k}.mcap" for k in (0, 1, 2, 9, 10)]
    assert bag_info(bag).message_count == 100


def test_file_compressed_bags_are_refused_clearly(tmp_path):
    bag = tmp_path / "talker"
    shutil.copytree(TALKER, bag)
    text = (bag / "metadata.yaml").read_text().replace("compression_mode: ''",
                                                       "compression_mode: FILE")
    (bag / "metadata.yaml").write_text(text)
    with pytest.raises(BagError, match="compression_mode FILE"):
        bag_info(bag)
