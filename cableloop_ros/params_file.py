"""Checking a ROS parameter file (rcl's YAML format) against the nodes' parameter tables before
any node starts: an unknown node block (``cableloop_kinematic``), an unknown key (``preloa``,
``max_velocty``) or a value of the wrong type (``max_velocity: "fast"``) is one
:class:`~cableloop_sim.ConfigError` naming the file and the key. Mechanism keys are checked by
:func:`cableloop_sim.load_mechanism` (with the file named), in the ``/**`` block only."""
from __future__ import annotations

import difflib
import os
from pathlib import Path
from typing import Any

from cableloop_sim import ConfigError
from cableloop_sim.config import parse_yaml

from .parameters import ParameterTable

#: Parameters rclpy itself gives every node.
ROS_KEYS = ("use_sim_time",)
ALL_NODES = "/**"


def node_tables() -> dict[str, ParameterTable]:
    """Node name -> its parameter table (the node modules are imported on first use)."""
    from .driver_node import PARAMETERS as DRIVER
    from .kinematics_node import PARAMETERS as KINEMATICS
    from .monitor_node import PARAMETERS as MONITOR
    return {t.node: t for t in (KINEMATICS, DRIVER, MONITOR)}


def _flatten(params: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """rcl reads nested mappings under ``ros__parameters`` as dotted names."""
    out: dict[str, Any] = {}
    for key, value in params.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


def _suggest(word: str, choices: list[str]) -> str:
    close = difflib.get_close_matches(word, choices, n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


def read_params_file(path: str | os.PathLike[str]) -> dict[str, dict[str, Any]]:
    """Node block -> its flat ``ros__parameters`` (file shape checked, values not yet)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"parameter file {str(path)!r} does not exist")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"parameter file {str(path)!r} cannot be read ({exc})") from None
    data = parse_yaml(text, str(path))
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a ROS parameter file is a mapping of node names to 'ros__parameters'")
    out: dict[str, dict[str, Any]] = {}
    for node, block in data.items():
        params = (block or {}).get("ros__parameters") if isinstance(block, dict) else None
        if not isinstance(params, dict):
            raise ConfigError(f"{path}: '{node}' has no 'ros__parameters' mapping")
        out[str(node)] = _flatten(params)
    return out


def check_params_file(path: str | os.PathLike[str]) -> dict[str, dict[str, Any]]:
    """Check every block and key of a parameter file; returns :func:`read_params_file`."""
    from .node_base import OVERRIDE_NAMES
    blocks = read_params_file(path)
    tables = node_tables()
    mechanism_keys = ("mechanism", *OVERRIDE_NAMES)
    for node, params in blocks.items():
        name = node.lstrip("/") if node != ALL_NODES else node
        if name != ALL_NODES and name not in tables:
            known = [ALL_NODES, *tables]
            raise ConfigError(f"{path}: unknown node '{node}' (known: {', '.join(known)}){_suggest(name, known)}")
        mine = list(tables.values()) if name == ALL_NODES else [tables[name]]
        for key, value in params.items():
            where = f"{path}: '{node}.ros__parameters.{key}'"
            if key in mechanism_keys:
                if name != ALL_NODES:
                    raise ConfigError(f"{where} sets the mechanism for one node only; "
                                      f"put it under '{ALL_NODES}' so every node runs the same robot")
                continue
            if key in ROS_KEYS or key.startswith("qos_overrides."):
                continue
            owners = [t for t in mine if key in t]
            if not owners:
                known = sorted({n for t in mine for n in t.names} | set(mechanism_keys) | set(ROS_KEYS))
                who = "any node" if name == ALL_NODES else name
                raise ConfigError(f"{where}: unknown parameter for {who}{_suggest(key, known)}")
            for table in owners:
                table.check(key, value, where)
    return blocks
