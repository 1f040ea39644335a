"""The shipped Foxglove layout refers only to panels it defines, topics the suite publishes, and
message fields those topics' types have (checked against the installed message classes)."""
from __future__ import annotations

import json
import re

from cableloop_ros.live_view import layout_file
from msgs_py import topics
from msgs_py.topics import message_class

_PATH = re.compile(r"^(/[A-Za-z0-9_/]+?)\.(.+)$")


def _panels(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    return _panels(node["first"]) + _panels(node["second"])


def _resolve(cls, fields: str) -> str:
    """The ROS type of ``fields`` (a.b[0].c) in message class ``cls``."""
    kind = None
    for part in fields.split("."):
        name, index = re.fullmatch(r"([a-z_][a-z0-9_]*)(\[\d+\])?", part).groups()
        types = cls.get_fields_and_field_types()
        assert name in types, f"{cls.__name__} has no field {name!r}"
        kind = types[name]
        if index:
            assert kind.startswith("sequence<") or kind.endswith("]"), f"{name} is not an array"
            kind = kind[len("sequence<"):-1] if kind.startswith("sequence<") else kind.split("[")[0]
        if "/" in kind:
            package, type_name = kind.split("/")
            cls = message_class(f"{package}/msg/{type_name}")
    return kind


def test_the_layout_refers_to_what_exists():
    layout = json.loads(layout_file().read_text())
    panels = layout["configById"]
    assert sorted(_panels(layout["layout"])) == sorted(panels)
    kinds = {name.split("!")[0] for name in panels}
    assert {"3D", "Plot", "DiagnosticSummary"} <= kinds
    published = {t.name: t for t in topics.ALL_TOPICS}
    plotted = []
    for name, config in panels.items():
        if name.startswith("Plot!"):
            for path in config["paths"]:
                topic, fields = _PATH.match(path["value"]).groups()
                assert topic in published, f"{name} plots {topic}, which the suite does not publish"
                assert _resolve(message_class(published[topic].type), fields) in ("double", "float64")
                plotted.append(topic)
        if name.startswith("3D!"):
            assert set(config["topics"]) <= set(published)
            assert topics.MARKERS.name in config["topics"]
        if name.startswith("DiagnosticSummary!"):
            assert config["topicToRender"] == topics.DIAGNOSTICS.name
    assert {topics.CABLE_TENSIONS.name, topics.EE_POSITION.name, topics.TARGET.name} <= set(plotted)
