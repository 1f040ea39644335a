"""The contract's topic table (section 3): the one place that names topics, types and QoS.

Importing this module needs rclpy importable, not initialised; message classes are loaded on
first use.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from rclpy.qos import QoSProfile

from .errors import MessageError, TypeDefinitionError
from .qos import CLOCK_QOS, COMMAND_QOS, INPUT_QOS, RECORD_QOS, ROSOUT_QOS, STATE_QOS


@lru_cache(maxsize=None)
def message_class(type_name: str) -> Any:
    """The rclpy message class of ``pkg/msg/Type`` (``pkg/Type`` accepted)."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or parts[1] != "msg" or not all(parts):
        raise TypeDefinitionError(f"message type {type_name!r} is not of the form pkg/msg/Type")
    try:
        module = importlib.import_module(f"{parts[0]}.msg")
        return getattr(module, parts[2])
    except (ImportError, AttributeError):
        raise TypeDefinitionError(f"message type {type_name!r} is not installed") from None


def type_name_of(msg_or_class: Any) -> str:
    """``pkg/msg/Type`` of an rclpy message instance or class."""
    cls = msg_or_class if isinstance(msg_or_class, type) else type(msg_or_class)
    package = cls.__module__.split(".")[0]
    return f"{package}/msg/{cls.__name__}"


@dataclass(frozen=True)
class Topic:
    """One row of the topic table."""

    name: str
    type: str  # pkg/msg/Type
    qos: QoSProfile
    direction: str  # from -> to
    meaning: str

    @property
    def msg_class(self) -> Any:
        """The rclpy message class (imported on first use)."""
        return message_class(self.type)


_P, _T, _W, _J = ("geometry_msgs/msg/PointStamped", "geometry_msgs/msg/TwistStamped",
                  "geometry_msgs/msg/WrenchStamped", "sensor_msgs/msg/JointState")

GOAL = Topic("/cableloop/goal", _P, INPUT_QOS, "user -> kinematics",
             "Cartesian goal (frame `world` or empty)")
GOAL_TWIST = Topic("/cableloop/goal_twist", _T, INPUT_QOS, "user -> kinematics",
                   "velocity teleop; linear part used; stops after 0.1 s without input")
#: The conventional teleop topic (teleop_twist_keyboard, teleop_twist_joy publish unstamped Twist on
#: ``cmd_vel``; remap it to this): the same limits, timeout and braking as ``goal_twist``.
CMD_VEL = Topic("/cableloop/cmd_vel", "geometry_msgs/msg/Twist", INPUT_QOS, "user -> kinematics",
                "velocity teleop as teleop_twist_keyboard/joy send it; as goal_twist, frame `world`")
PATH = Topic("/cableloop/path", "nav_msgs/msg/Path", INPUT_QOS, "user -> kinematics",
             "waypoints followed in order (pose stamps: arrival times, or 0: as fast as allowed)")
PAYLOAD_WRENCH = Topic("/cableloop/payload_wrench", _W, INPUT_QOS, "user -> kinematics",
                       "expected external force for the statics")
TARGET = Topic("/cableloop/target", _P, STATE_QOS, "kinematics",
               "the reference being tracked now")
SLIDER_SETPOINTS = Topic("/cableloop/slider_setpoints", _J, COMMAND_QOS, "kinematics -> driver",
                         "position = setpoint, velocity, effort = feed-forward actuator force")
TENSION_ESTIMATES = Topic("/cableloop/tension_estimates", _J, STATE_QOS, "kinematics",
                          "name = cable, position = length, effort = model tension")
SPRING_ESTIMATES = Topic("/cableloop/spring_estimates", _J, STATE_QOS, "kinematics",
                         "position = spring deformation, effort = spring force")
JOINT_STATES = Topic("/cableloop/joint_states", _J, STATE_QOS, "driver",
                     "sliders, spring carriages, end-effector axes ee_x ee_y [ee_z]")
CABLE_TENSIONS = Topic("/cableloop/cable_tensions", _J, STATE_QOS, "driver",
                       "measured in simulation: position = length, effort = tension")
EE_POSITION = Topic("/cableloop/ee_position", _P, STATE_QOS, "driver",
                    "measured end-effector position")
DISTURBANCE_WRENCH = Topic("/cableloop/disturbance_wrench", _W, INPUT_QOS, "user -> driver",
                           "external force applied in simulation")
MARKERS = Topic("/cableloop/markers", "visualization_msgs/msg/MarkerArray", STATE_QOS, "driver",
                "pulleys, cables coloured by tension")
DIAGNOSTICS = Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", STATE_QOS,
                    "all nodes, monitor", "statuses of the monitor and the nodes")
CLOCK = Topic("/clock", "rosgraph_msgs/msg/Clock", CLOCK_QOS, "driver",
              "simulation time (use_sim_time)")
# The record of every applied input (contract section 6): each input the suite acted on, as it
# was applied, stamped with the cycle (kinematics) or simulation time (driver) it took effect at.
# The publishers exist from start-up, so the recorder has them before the first input, and
# ``cableloop run --goals BAG`` re-drives a run from them.
APPLIED_GOAL = Topic("/cableloop/applied/goal", _P, RECORD_QOS, "kinematics",
                     "record: each goal applied, stamped with its cycle")
APPLIED_TWIST = Topic("/cableloop/applied/goal_twist", _T, RECORD_QOS, "kinematics",
                      "record: each teleop twist applied, stamped with its cycle")
APPLIED_CMD_VEL = Topic("/cableloop/applied/cmd_vel", _T, RECORD_QOS, "kinematics",
                        "record: each cmd_vel twist applied, stamped with its cycle (frame `world`)")
APPLIED_PATH = Topic("/cableloop/applied/path", "nav_msgs/msg/Path", RECORD_QOS, "kinematics",
                     "record: each path accepted, header stamped with its cycle, poses as sent")
APPLIED_PAYLOAD = Topic("/cableloop/applied/payload_wrench", _W, RECORD_QOS, "kinematics",
                        "record: each expected payload applied, stamped with its cycle")
APPLIED_DISTURBANCE = Topic("/cableloop/applied/disturbance_wrench", _W, RECORD_QOS, "driver",
                            "record: each disturbance applied, stamped with the simulation time")
# Contract section 6: the state estimate from what a robot measures (no ground truth in it).
EE_ESTIMATE = Topic("/cableloop/ee_estimate", "geometry_msgs/msg/PoseWithCovarianceStamped", STATE_QOS, "kinematics",
                    "end-effector position from encoders and load cells only (stretch-aware forward kinematics), "
                    "with its position covariance; orientation identity (not estimated)")
ROSOUT = Topic("/rosout", "rcl_interfaces/msg/Log", ROSOUT_QOS, "all nodes -> recorder",
               "log messages (recorded, not part of the contract table)")

#: The contract table in its order, the record of applied inputs, the standard inputs of issue 14
#: (``cmd_vel``, ``path``) and their record, the other section-6 topics, then ``/rosout``
#: (recorded too).
ALL_TOPICS: tuple[Topic, ...] = (
    GOAL, GOAL_TWIST, PAYLOAD_WRENCH, TARGET, SLIDER_SETPOINTS, TENSION_ESTIMATES,
    SPRING_ESTIMATES, JOINT_STATES, CABLE_TENSIONS, EE_POSITION, DISTURBANCE_WRENCH, MARKERS,
    DIAGNOSTICS, CLOCK, APPLIED_GOAL, APPLIED_TWIST, APPLIED_PAYLOAD, APPLIED_DISTURBANCE,
    CMD_VEL, PATH, APPLIED_CMD_VEL, APPLIED_PATH, EE_ESTIMATE, ROSOUT,
)
#: input topic -> the record of what was applied from it
APPLIED: dict[str, Topic] = {GOAL.name: APPLIED_GOAL, GOAL_TWIST.name: APPLIED_TWIST,
                             PAYLOAD_WRENCH.name: APPLIED_PAYLOAD, DISTURBANCE_WRENCH.name: APPLIED_DISTURBANCE,
                             CMD_VEL.name: APPLIED_CMD_VEL, PATH.name: APPLIED_PATH}
INPUTS: tuple[Topic, ...] = (GOAL, GOAL_TWIST, PAYLOAD_WRENCH, DISTURBANCE_WRENCH, CMD_VEL, PATH)
_BY_NAME = {t.name: t for t in ALL_TOPICS}


def topic(name: str) -> Topic:
    """The table entry of topic ``name``."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise MessageError(f"unknown topic {name!r}; known: {', '.join(_BY_NAME)}") from None


def find_topic(name: str) -> Topic | None:
    """The table entry of ``name``, or None for a topic outside the contract."""
    return _BY_NAME.get(name)


# Monitor statuses (contract section 3).
MONITOR_PREFIX = "cableloop_monitor: "
CABLE_SLACK, WORKSPACE, TRACKING, DRIVER = "cable slack", "workspace", "tracking", "driver"
CABLE_TENSION, MECHANISM = "cable tension", "mechanism"  # contract section 6
MONITOR_STATUSES = (CABLE_SLACK, WORKSPACE, TRACKING, DRIVER, CABLE_TENSION, MECHANISM)


def monitor_status_name(status: str) -> str:
    """The DiagnosticStatus.name of a monitor status, e.g. ``cableloop_monitor: tracking``."""
    if status not in MONITOR_STATUSES:
        raise MessageError(f"unknown monitor status {status!r}; known: {MONITOR_STATUSES}")
    return MONITOR_PREFIX + status
