"""Schema texts parsed back by rosbags' .msg parser and compared with the rclpy classes; type
hashes recomputed by rosbags' RIHS01 implementation."""
import re

import pytest
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.msg import get_types_from_msg

from msgs_py import ALL_TOPICS, TypeDefinitionError, message_class
from msgs_py import schemas as S

TYPES = sorted({t.type for t in ALL_TOPICS})
SEPARATOR_LINE = "=" * 80
# rosbags base names -> rosidl (rclpy) names
_BASE = {"float64": "double", "float32": "float", "bool": "boolean", "byte": "octet",
         "char": "uint8"}


def _rclpy_style(node: tuple) -> str:
    """A rosbags field definition written as rclpy's get_fields_and_field_types does."""
    kind, detail = node
    if kind.name == "BASE":
        name, bound = detail
        name = _BASE.get(name, name)
        return f"{name}<={bound}" if bound else name
    if kind.name == "NAME":
        package, _, short = detail.split("/")
        return f"{package}/{short}"
    inner, size = detail
    if kind.name == "ARRAY":
        return f"{_rclpy_style(inner)}[{size}]"
    return f"sequence<{_rclpy_style(inner)}" + (f", {size}>" if size else ">")


def _blocks(text: str) -> list[tuple[str, str]]:
    """(name, body) of each block; the first is named by the caller."""
    parts = text.split(f"\n{SEPARATOR_LINE}\n")
    out = [("", parts[0])]
    for part in parts[1:]:
        first, _, body = part.partition("\n")
        assert first.startswith("MSG: "), first
        out.append((first[5:], body))
    return out


@pytest.mark.parametrize("type_name", TYPES)
def test_schema_parses_back_to_the_rclpy_field_lists(type_name):
    parsed = get_types_from_msg(S.schema_text(type_name), type_name)
    assert type_name in parsed
    for name, (_, fields) in parsed.items():
        expected = message_class(name).get_fields_and_field_types()
        assert {f: _rclpy_style(node) for f, node in fields} == expected, name


@pytest.mark.parametrize("type_name", TYPES)
def test_dependency_blocks_appear_once_each_after_a_block_that_uses_them(type_name):
    blocks = _blocks(S.schema_text(type_name))
    names = [name for name, _ in blocks[1:]]
    assert len(names) == len(set(names))
    defined = {type_name.replace("/msg/", "/")}
    for index, (name, _) in enumerate(blocks):
        own = name or type_name.replace("/msg/", "/")
        if index:
            assert name not in defined  # not repeated
            assert any(name in S.dependencies(user) for user in defined), name
        defined.add(own)
    # every dependency of every block is defined somewhere
    for name in defined:
        assert set(S.dependencies(name)) <= defined


@pytest.mark.parametrize("type_name", TYPES)
def test_each_block_is_the_installed_msg_file_verbatim(type_name):
    for name, body in _blocks(S.schema_text(type_name)):
        text = S.msg_text(name or type_name)
        assert body == text


@pytest.mark.parametrize("type_name", TYPES)
def test_type_hash_is_rihs01_of_the_schema(type_name):
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(S.schema_text(type_name), type_name))
    assert S.type_hash(type_name) == store.hash_rihs01(type_name)
    assert re.fullmatch(r"RIHS01_[0-9a-f]{64}", S.type_hash(type_name))


def test_schema_record_fields():
    record = S.schema("geometry_msgs/PointStamped")
    assert record.name == "geometry_msgs/msg/PointStamped" and record.encoding == "ros2msg"
    assert record.data.decode().startswith(S.msg_text("geometry_msgs/msg/PointStamped"))


def test_point_stamped_is_laid_out_as_rosbag2_writes_it():
    text = S.schema_text("geometry_msgs/msg/PointStamped")
    # rosbag2_storage_mcap: sorted dependencies, depth first, "MSG: pkg/Type" headers
    assert [n for n, _ in _blocks(text)[1:]] == [
        "geometry_msgs/Point", "std_msgs/Header", "builtin_interfaces/Time"]
    assert f"\n\n{SEPARATOR_LINE}\nMSG: geometry_msgs/Point\n" in text


@pytest.fixture
def fake_share(tmp_path, monkeypatch):
    """An install prefix with a package of hand-written .msg files."""
    msg = tmp_path / "share" / "fake_msgs" / "msg"
    msg.mkdir(parents=True)
    (msg / "Inner.msg").write_text("float64 x\n")
    (msg / "Outer.msg").write_text(
        "# a comment: geometry_msgs/Point is not a field\n"
        "Header header   # trailing comment naming std_msgs/Bad\n"
        "int32 LIMIT=3\n"
        "string NAME=\"a # b\"\n"
        "Inner[] unbounded\n"
        "Inner[3] fixed\n"
        "fake_msgs/Inner[<=5] bounded\n"
        "string<=8 short_name\n"
        "builtin_interfaces/msg/Time stamp\n"
        "\n")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    for cached in (S.msg_text, S.schema_text):
        cached.cache_clear()
    yield msg
    for cached in (S.msg_text, S.schema_text):
        cached.cache_clear()


def test_field_types_resolve_with_arrays_bounds_constants_comments(fake_share):
    assert S.dependencies("fake_msgs/msg/Outer") == [
        "builtin_interfaces/Time", "fake_msgs/Inner", "std_msgs/Header"]
    text = S.schema_text("fake_msgs/msg/Outer")
    assert [n for n, _ in _blocks(text)[1:]] == [
        "builtin_interfaces/Time", "fake_msgs/Inner", "std_msgs/Header"]
    parsed = get_types_from_msg(text, "fake_msgs/msg/Outer")
    assert set(parsed) == {"fake_msgs/msg/Outer", "fake_msgs/msg/Inner", "std_msgs/msg/Header",
                           "builtin_interfaces/msg/Time"}


def test_missing_definitions_name_the_type(fake_share):
    with pytest.raises(TypeDefinitionError, match="Missing"):
        S.msg_text("fake_msgs/msg/Missing")
    (fake_share / "Broken.msg").write_text("Nowhere field\n")
    with pytest.raises(TypeDefinitionError, match="Nowhere"):
        S.schema_text("fake_msgs/msg/Broken")
    with pytest.raises(TypeDefinitionError, match="no type hash|Outer.json"):
        S.type_hash("fake_msgs/msg/Outer")
    with pytest.raises(TypeDefinitionError, match="pkg/msg/Type"):
        S.schema_text("Outer")
