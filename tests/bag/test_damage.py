"""Damaged data is reported as damaged (issue 9, 5): bags with bytes overwritten in the middle.

The bags are real: the recorded sample run of the repository (11714 messages, 13 chunks) and
rosbag2's own ``talker`` bag. The truth is an independent reader (rosbags) of the undamaged
original and the original's chunk index read by the mcap package.
"""
import shutil
from collections import Counter
from pathlib import Path

import pytest
from mcap.reader import make_reader

from cableloop_sim.errors import BagError
from cableloop_ros.bag import bag_info, iter_messages, rebuild_metadata
from cableloop_ros.bag.info import format_info

from bag.helpers import read_with_mcap_ros2, read_with_rosbags

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "bags" / "samples" / "planar_symmetric_sample"
TALKER = ROOT / "tests" / "data" / "rosbag2" / "talker"


def mcap_file(bag: Path) -> Path:
    [path] = sorted(bag.glob("*.mcap"))
    return path


def chunk_indexes(path: Path):
    with open(path, "rb") as f:
        return make_reader(f).get_summary().chunk_indexes


def damaged_copy(bag: Path, tmp_path: Path, chunk: int, length: int = 64) -> tuple[Path, object]:
    """A copy of ``bag`` whose chunk number ``chunk`` has ``length`` bytes overwritten in its
    middle; returns the copy and that chunk's index entry (from the original)."""
    target = tmp_path / bag.name
    shutil.copytree(bag, target)
    path = mcap_file(target)
    index = chunk_indexes(path)[chunk]
    data = bytearray(path.read_bytes())
    middle = index.chunk_start_offset + index.chunk_length // 2
    data[middle:middle + length] = bytes((b ^ 0x5A) for b in data[middle:middle + length])
    path.write_bytes(bytes(data))
    return target, index


def original_messages(bag: Path) -> list[tuple[str, int]]:
    """(topic, log time) of every message, by rosbags from the undamaged bag."""
    return sorted((topic, t) for topic, items in read_with_rosbags(bag).items() for t, _ in items)


def run_cli(argv, capsys):
    from cableloop_ros.cli import main
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("bag", [SAMPLE, TALKER], ids=["ours", "rosbag2_talker"])
def test_info_reports_the_damaged_chunk_and_what_it_lost(bag, tmp_path):
    chunks = chunk_indexes(mcap_file(bag))
    which = len(chunks) // 2
    damaged, index = damaged_copy(bag, tmp_path, which)
    truth = original_messages(bag)
    in_chunk = [m for m in truth
                if index.message_start_time <= m[1] <= index.message_end_time]
    info = bag_info(damaged)
    assert info.damaged and info.verified
    assert (info.chunks_damaged, info.chunks) == (1, len(chunks))
    assert info.lost_messages == len(in_chunk) > 0
    assert info.message_count == len(truth) - len(in_chunk)
    assert f"damaged: 1 of {len(chunks)} chunks unreadable" in info.damage
    assert f"{index.message_start_time / 1e9:.3f} s" in info.damage
    assert f"{index.message_end_time / 1e9:.3f} s" in info.damage
    assert f"({len(in_chunk)} messages)" in info.damage
    text = format_info(info)
    assert "(damaged)" in text and "Status:            closed\n" not in text
    # what is read is exactly the rest of the original, nothing invented
    read = sorted((m.topic, m.log_time_ns) for m in iter_messages(damaged, strict=False))
    assert read == sorted(set(truth) - set(in_chunk))
    with pytest.raises(BagError, match="damaged: 1 of"):
        list(iter_messages(damaged))


def test_info_without_verification_says_so(tmp_path):
    damaged, _ = damaged_copy(SAMPLE, tmp_path, 5)
    info = bag_info(damaged, verify=False)
    assert not info.verified and not info.damaged
    assert "not verified" in format_info(info)


def test_chunks_without_crc_are_reported_unverified():
    info = bag_info(ROOT / "tests" / "data" / "rosbag2" / "cdr_test")  # libmcap 0.8: no CRC
    assert info.chunks_unverified == info.chunks == 1 and not info.damaged
    assert "without a CRC" in format_info(info)


def test_export_and_replay_skip_damage_with_a_warning_and_exit_1(tmp_path, capsys,
                                                                 ros_context, monkeypatch):
    damaged, index = damaged_copy(SAMPLE, tmp_path, 6)
    truth = Counter(topic for topic, _ in original_messages(SAMPLE))
    code, out, err = run_cli(["bag", "export", str(damaged), "--csv", str(tmp_path / "a")], capsys)
    assert code == 1 and "damaged: 1 of 13 chunks" in err and "--skip-damaged" in err
    code, _, err = run_cli(["bag", "export", str(damaged), "--csv", str(tmp_path / "b"),
                            "--skip-damaged"], capsys)
    assert code == 0 and "damaged: 1 of 13 chunks" in err
    rows = {p.name: len(p.read_text().splitlines()) - 1 for p in (tmp_path / "b").iterdir()}
    assert sum(rows.values()) == bag_info(damaged).message_count < sum(truth.values())

    context = ros_context()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(context.get_domain_id()))
    argv = ["replay", str(damaged), "--rate", "1000", "--topics", "/diagnostics",
            "--wait-for-subscribers", "0"]
    code, out, err = run_cli(argv, capsys)
    assert code == 1 and "damaged" in err
    replayed = int(out.split("replayed ")[1].split()[0])
    survivors = sum(1 for m in iter_messages(damaged, ["/diagnostics"], strict=False))
    assert replayed == survivors < truth["/diagnostics"]
    code, _, _ = run_cli(argv + ["--skip-damaged"], capsys)
    assert code == 0


@pytest.mark.parametrize("bag", [SAMPLE, TALKER], ids=["ours", "rosbag2_talker"])
def test_rebuild_metadata_writes_what_is_readable(bag, tmp_path):
    damaged, index = damaged_copy(bag, tmp_path, len(chunk_indexes(mcap_file(bag))) // 2)
    readable = sorted((m.topic, m.log_time_ns, m.data)
                      for m in iter_messages(damaged, strict=False))
    info = rebuild_metadata(damaged)
    assert info.message_count == len(readable) and info.status == "recovered"
    assert not info.damaged and any("dropped what was unreadable" in p for p in info.problems)
    assert sorted((m.topic, m.log_time_ns, m.data) for m in iter_messages(damaged)) == readable
    # every reader opens the repaired bag, with the same messages
    assert sum(len(v) for v in read_with_rosbags(damaged).values()) == len(readable)
    assert sum(len(v) for v in read_with_mcap_ros2(mcap_file(damaged)).values()) == len(readable)
    assert (damaged / (mcap_file(damaged).name + ".damaged")).is_file()  # the original is kept


def test_damaged_and_cut_short_is_read_around_the_damage(tmp_path):
    """No summary to follow: the reader resynchronises on the chunk after the damage."""
    damaged, index = damaged_copy(SAMPLE, tmp_path, 4)
    path = mcap_file(damaged)
    chunks = chunk_indexes(mcap_file(SAMPLE))
    path.write_bytes(path.read_bytes()[:chunks[9].chunk_start_offset + 100])  # cut in chunk 9
    truth = original_messages(SAMPLE)
    lost = {m for m in truth if index.message_start_time <= m[1] <= index.message_end_time}
    kept = [m for m in truth if m[1] < chunks[9].message_start_time and m not in lost]
    read = sorted((m.topic, m.log_time_ns) for m in iter_messages(damaged, strict=False))
    assert read == sorted(kept)
    info = bag_info(damaged)
    assert info.damaged and info.cut_short and info.chunks_damaged == 1
    assert info.lost_messages == len(lost)  # from the message index after the damaged chunk
    assert any("truncated" in p for p in info.problems)
