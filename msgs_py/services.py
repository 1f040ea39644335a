"""The suite's services (std_srvs), beside the topic table: the one place that names them.

Each answers with ``success`` and a ``message`` saying what happened (or why nothing did).
The managed nodes' lifecycle services (``/<node>/get_state``, ``/<node>/change_state``, ...) are
rclpy's own (:mod:`rclpy.lifecycle`, lifecycle_msgs), named by the node, not listed here.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from .errors import TypeDefinitionError


@lru_cache(maxsize=None)
def service_class(type_name: str) -> Any:
    """The rclpy service class of ``pkg/srv/Type``."""
    parts = type_name.split("/")
    if len(parts) != 3 or parts[1] != "srv" or not all(parts):
        raise TypeDefinitionError(f"service type {type_name!r} is not of the form pkg/srv/Type")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.srv"), parts[2])
    except (ImportError, AttributeError):
        raise TypeDefinitionError(f"service type {type_name!r} is not installed") from None


@dataclass(frozen=True)
class Service:
    """One row of the service table."""

    name: str
    type: str  # pkg/srv/Type
    node: str  # the node that serves it
    meaning: str

    @property
    def srv_class(self) -> Any:
        return service_class(self.type)


STOP = Service("/cableloop/stop", "std_srvs/srv/Trigger", "cableloop_kinematics",
               "brake to rest within the acceleration limit and hold there (until the next goal, twist or path)")
HOME = Service("/cableloop/home", "std_srvs/srv/Trigger", "cableloop_kinematics",
               "move to the mechanism's home pose P_o (as a goal: limits and feasibility apply)")
ENABLE = Service("/cableloop/enable", "std_srvs/srv/SetBool", "cableloop_driver",
                 "true: the actuators hold and follow the set-points; false: released (no actuator force)")

ALL_SERVICES: tuple[Service, ...] = (STOP, HOME, ENABLE)
