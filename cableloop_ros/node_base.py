"""What every cableloop node shares: the mechanism from its parameters, parameter declaration,
guarded callbacks (bad input never kills a node), and publishing its own diagnostics."""
from __future__ import annotations

import functools
import traceback
from typing import Any, Callable, Mapping

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

from cableloop_sim import DEFAULT_MECHANISM, CableloopError, Mechanism, load_mechanism
from msgs_py import topics
from msgs_py.diagnostics import diagnostic_array, diagnostic_status

#: Contract section 1: flat mechanism overrides accepted as ROS parameters by every node.
OVERRIDE_NAMES = ("half_side", "half_width", "half_height", "circumradius", "preload", "stiffness",
                  "end_effector_mass", "actuator_mass", "carriage_mass", "min_tension", "max_tension",
                  "max_actuator_force", "cable_stiffness", "cable_damping", "gravity",
                  # issue 10: the redundant robots' tension distribution, the sliders' travel and the
                  # carriages' stroke (one [low, high] for all: a ROS parameter holds no list of
                  # ranges, a per-slider range belongs in the mechanism's YAML)
                  "tension_distribution", "tension_reference", "travel", "stroke")


def guarded(callback: Callable[..., Any]) -> Callable[..., Any]:
    """Run a callback so that no exception escapes into the executor: the node reports it on
    /diagnostics and in its log, and keeps running."""
    @functools.wraps(callback)
    def wrapper(self: "CableloopNode", *args: Any, **kwargs: Any) -> Any:
        try:
            return callback(self, *args, **kwargs)
        except CableloopError as exc:
            self.report("input", "ERROR", str(exc))
        except Exception as exc:  # a bug: keep the node alive, but make it loud
            self.get_logger().error(f"{callback.__name__} failed: {exc}\n{traceback.format_exc()}")
            self.report("internal", "ERROR", f"{callback.__name__} failed: {type(exc).__name__}: {exc}")
        return None
    return wrapper


class CableloopNode(Node):
    """A node of the suite: loads its mechanism from the ``mechanism`` parameter and overrides."""

    def __init__(self, name: str, *, mechanism: Mechanism | None = None, **node_kwargs: Any):
        super().__init__(name, **node_kwargs)
        self._diag_pub = self.create_publisher(topics.DIAGNOSTICS.msg_class, topics.DIAGNOSTICS.name,
                                               topics.DIAGNOSTICS.qos)
        self.mech = mechanism if mechanism is not None else self._load_mechanism()

    def _load_mechanism(self) -> Mechanism:
        name = self.declare_parameter("mechanism", DEFAULT_MECHANISM).value
        dynamic = ParameterDescriptor(dynamic_typing=True, description="mechanism config override")
        overrides = {}
        for key in OVERRIDE_NAMES:
            value = self.declare_parameter(key, None, dynamic).value
            if value is not None:
                overrides[key] = value
        return load_mechanism(name, **overrides)

    def declare(self, defaults: Mapping[str, Any]) -> dict[str, Any]:
        """Declare parameters with defaults (their types come from the defaults); return the values."""
        return {key: self.declare_parameter(key, value).value for key, value in defaults.items()}

    def stamp_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def report(self, topic: str, level: str, message: str, values: Mapping[str, Any] | None = None) -> None:
        """Publish one status ``<node name>: <topic>`` on /diagnostics."""
        status = diagnostic_status(f"{self.get_name()}: {topic}", level, message, values)
        self._diag_pub.publish(diagnostic_array([status], self.stamp_ns()))
        if level in ("WARN", "ERROR"):
            self.get_logger().warning(f"{topic}: {message}")


def node_parameters(params: Mapping[str, Any]) -> list[Parameter]:
    """rclpy Parameters from a plain dict (for ``parameter_overrides``)."""
    return [Parameter(k, value=v) for k, v in params.items()]
