"""CSV export: columns and values checked against the decoded messages."""
import csv

from cableloop_ros.bag import BagWriter, export_csv, iter_decoded
from msgs_py import topics as T

T0 = 1_400_000_000_000_000_000


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [dict(zip(rows[0], row)) for row in rows[1:]]


def test_one_csv_per_topic_with_flattened_columns(tmp_path, samples):
    writer = BagWriter(tmp_path, "csv")
    for k, (topic, message) in enumerate(samples):
        writer.write_message(topic, message, T0 + k, T0 + k - 3)
    writer.close()
    files = export_csv(writer.path, tmp_path / "out").files
    assert set(files) == {t.name for t in T.ALL_TOPICS}
    assert files[T.JOINT_STATES.name].name == "cableloop.joint_states.csv"
    assert files[T.CLOCK.name] == tmp_path / "out" / "clock.csv"
    decoded = {}
    for item in iter_decoded(writer.path):
        decoded.setdefault(item.topic, []).append(item)

    header, rows = read_csv(files[T.JOINT_STATES.name])
    assert header == ["log_time_ns", "publish_time_ns", "header.stamp.sec",
                      "header.stamp.nanosec", "header.frame_id", "name.0", "name.1",
                      "position.0", "position.1", "velocity.0", "velocity.1", "effort.0",
                      "effort.1"]
    for row, item in zip(rows, decoded[T.JOINT_STATES.name], strict=True):
        msg = item.message
        assert int(row["log_time_ns"]) == item.log_time_ns
        assert int(row["publish_time_ns"]) == item.publish_time_ns
        assert int(row["header.stamp.nanosec"]) == msg.header.stamp.nanosec
        assert [row["name.0"], row["name.1"]] == list(msg.name)
        assert [float(row["position.0"]), float(row["position.1"])] == list(msg.position)
        assert float(row["effort.1"]) == msg.effort[1]


def test_variable_length_arrays_leave_cells_empty(tmp_path, samples):
    writer = BagWriter(tmp_path, "var")
    for k, (topic, message) in enumerate(samples):
        if topic == T.SPRING_ESTIMATES.name:
            writer.write_message(topic, message, T0 + k)
    writer.close()
    header, rows = read_csv(export_csv(writer.path, tmp_path / "out").files[T.SPRING_ESTIMATES.name])
    assert "name.1" in header and "position.1" in header
    lengths = [len(item.message.name) for item in iter_decoded(writer.path)]
    assert sorted(set(lengths)) == [1, 2]
    for row, n in zip(rows, lengths, strict=True):
        assert (row["name.1"] != "") == (n == 2)


def test_nested_messages_bytes_and_floats(tmp_path, samples):
    writer = BagWriter(tmp_path, "nested")
    for k, (topic, message) in enumerate(samples):
        if topic in (T.MARKERS.name, T.DIAGNOSTICS.name):
            writer.write_message(topic, message, T0 + k)
    writer.close()
    files = export_csv(writer.path, tmp_path / "out").files
    decoded = {}
    for item in iter_decoded(writer.path):
        decoded.setdefault(item.topic, []).append(item.message)
    _, rows = read_csv(files[T.DIAGNOSTICS.name])
    for row, msg in zip(rows, decoded[T.DIAGNOSTICS.name], strict=True):
        status = msg.status[0]
        assert int(row["status.0.level"]) == status.level[0]  # a byte, written as its value
        assert row["status.0.name"] == status.name
        assert row["status.0.values.0.value"] == status.values[0].value
    header, rows = read_csv(files[T.MARKERS.name])
    assert "markers.2.points.1.y" in header and "markers.2.colors.0.g" in header
    for row, msg in zip(rows, decoded[T.MARKERS.name], strict=True):
        cable = msg.markers[2]
        assert float(row["markers.2.points.1.y"]) == cable.points[1].y  # exact: repr of floats
        assert float(row["markers.2.colors.0.g"]) == cable.colors[0].g
        assert row["markers.0.ns"] == "pulleys" and int(row["markers.2.type"]) == cable.type
        assert row["markers.0.frame_locked"] == "False"


def test_cli_export(tmp_path, samples, capsys):
    import argparse

    from cableloop_ros.bag.cli import register_cli
    writer = BagWriter(tmp_path, "cli")
    for k, (topic, message) in enumerate(samples):
        writer.write_message(topic, message, T0 + k)
    writer.close()
    parser = argparse.ArgumentParser()
    register_cli(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["bag", "export", str(writer.path), "--csv", str(tmp_path / "o")])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert f"{T.CLOCK.name} -> {tmp_path / 'o' / 'clock.csv'}" in out
    _, rows = read_csv(tmp_path / "o" / "clock.csv")
    assert [int(r["clock.nanosec"]) for r in rows] == [
        item.message.clock.nanosec for item in iter_decoded(writer.path, [T.CLOCK.name])]
