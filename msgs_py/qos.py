"""QoS profiles of the contract topics, and their rosbag2 YAML form.

Choices (contract section 3):
- commands (goal, twist, wrench, setpoints): reliable, keep-last 10, volatile. A lost goal or
  setpoint would be silently ignored; a backlog of 10 covers a slow subscriber for a few cycles.
- high-rate state (1 kHz driver state, 250 Hz estimates, markers, diagnostics): reliable,
  keep-last 10, volatile as well. On one host the cost of reliability is negligible and keeping
  every sample makes recordings complete; keep-last bounds memory if a reader stalls.
- ``/clock``: best effort, keep-last 1, volatile, as ``rclcpp::ClockQoS`` and rclpy's
  ``TimeSource`` subscription do (rclpy has no ``qos_profile_clock``).
- ``/rosout``: rcl's ``rcl_qos_profile_rosout_default`` (reliable, transient-local, depth 1000,
  lifespan 10 s). It is the only transient-local topic, because rcl publishes it that way; a
  transient-local request lets the recorder receive the start-up logs of nodes started before it.

rosbag2 (metadata version 9, Jazzy) writes offered profiles with policy *names*
(``keep_last``, ``reliable``...) and durations as ``{sec, nsec}``; version 8 used integers.
Both are read back here.
"""
from __future__ import annotations

from typing import Any, Iterable, Sequence

import yaml
from rclpy.duration import Duration, Infinite
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)

from .errors import MessageError

COMMAND_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
#: User inputs (goal, twist, payload, disturbance): as commands, with a history deep enough
#: that a client publishing a burst right after discovery loses nothing before the node takes it.
INPUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
#: The record of applied inputs: reliable, deep (a burst of inputs applied in one cycle reaches
#: the recorder), volatile (its publishers exist from start-up, before any input).
RECORD_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
ROSOUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL,
                        lifespan=Duration(seconds=10))

#: History depth of the recorder's subscriptions: 2 s of a topic at 10 kHz (the 1 kHz driver
#: topics at 10x the suite's rates), so a recorder process descheduled on a busy machine does
#: not overflow its reader histories (keep-last: the oldest would be lost). Memory grows only
#: with what is actually waiting (a few hundred bytes a sample).
RECORDER_DEPTH = 20000
#: rosbag2's default publisher depth when the recorded history is unknown (Rosbag2QoS()).
DEFAULT_REPLAY_DEPTH = 10

_INFINITE_NS = Infinite.nanoseconds  # 2**63 - 1, RMW_DURATION_INFINITE
_POLICIES = {"history": HistoryPolicy, "reliability": ReliabilityPolicy,
             "durability": DurabilityPolicy, "liveliness": LivelinessPolicy}
_DURATIONS = ("deadline", "lifespan", "liveliness_lease_duration")


def recording_qos(profile: QoSProfile) -> QoSProfile:
    """The profile the recorder requests for a topic offered with ``profile``: same
    reliability and durability (so it is compatible), deeper history."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(profile.depth, RECORDER_DEPTH),
                      reliability=profile.reliability, durability=profile.durability)


def qos_to_dict(profile: QoSProfile) -> dict[str, Any]:
    """One profile as rosbag2 v9 encodes it (``convert<rclcpp::QoS>::encode``), in its key order."""
    def policy(value: Any) -> str:
        return value.name.lower()  # rmw_qos_*_policy_to_str names, 'unknown' included

    def duration(value: Duration) -> dict[str, int]:
        sec, nsec = divmod(int(value.nanoseconds), 1_000_000_000)
        return {"sec": sec, "nsec": nsec}

    return {
        "history": policy(profile.history),
        "depth": int(profile.depth),
        "reliability": policy(profile.reliability),
        "durability": policy(profile.durability),
        "deadline": duration(profile.deadline),
        "lifespan": duration(profile.lifespan),
        "liveliness": policy(profile.liveliness),
        "liveliness_lease_duration": duration(profile.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions),
    }


def offered_qos_yaml(profiles: Iterable[QoSProfile]) -> str:
    """The ``offered_qos_profiles`` string of an MCAP channel: a YAML sequence of profiles, as
    ``rosbag2_storage::serialize_rclcpp_qos_vector`` dumps it (block style, no final newline)."""
    items = [qos_to_dict(p) for p in profiles]
    if not items:
        return ""
    return yaml.safe_dump(items, sort_keys=False, default_flow_style=False).rstrip("\n")


def _policy_from(field: str, value: Any) -> Any:
    enum = _POLICIES[field]
    try:
        if isinstance(value, bool):
            raise ValueError(value)
        if isinstance(value, int):
            return enum(value)  # metadata version <= 8
        return enum[str(value).upper()]
    except (KeyError, ValueError):
        raise MessageError(f"offered_qos_profiles: unknown {field} {value!r}") from None


def _duration_from(field: str, value: Any) -> Duration:
    try:
        ns = int(value["sec"]) * 1_000_000_000 + int(value["nsec"])
    except (KeyError, TypeError, ValueError):
        raise MessageError(f"offered_qos_profiles: {field} must be {{sec, nsec}}, got {value!r}")\
            from None
    return Infinite if ns >= _INFINITE_NS else Duration(nanoseconds=ns)


def parse_offered_qos(text_or_items: str | Sequence[dict] | None) -> list[QoSProfile]:
    """Profiles from an ``offered_qos_profiles`` value: a YAML string (MCAP channel, metadata
    version <= 8) or an already parsed sequence (metadata.yaml version 9)."""
    if text_or_items in (None, ""):
        return []
    items = yaml.safe_load(text_or_items) if isinstance(text_or_items, str) else text_or_items
    if not isinstance(items, list):
        raise MessageError(f"offered_qos_profiles: expected a YAML sequence, got {items!r}")
    profiles = []
    for item in items:
        if not isinstance(item, dict):
            raise MessageError(f"offered_qos_profiles: expected a mapping, got {item!r}")
        kwargs: dict[str, Any] = {f: _policy_from(f, item[f]) for f in _POLICIES if f in item}
        kwargs.update({f: _duration_from(f, item[f]) for f in _DURATIONS if f in item})
        kwargs["depth"] = int(item.get("depth", 0))
        kwargs["avoid_ros_namespace_conventions"] = bool(
            item.get("avoid_ros_namespace_conventions", False))
        profiles.append(QoSProfile(**kwargs))
    return profiles


def replay_qos(profiles: Sequence[QoSProfile], fallback: QoSProfile) -> QoSProfile:
    """The profile to publish a recorded topic with, as rosbag2's
    ``adapt_offer_to_recorded_offers``: the recorded offer if all offers agree on the policies
    that affect compatibility, with a usable history; else ``fallback``."""
    if not profiles:
        return fallback
    first = profiles[0]

    def key(p: QoSProfile) -> tuple:
        return (p.reliability, p.durability, p.deadline.nanoseconds, p.liveliness,
                p.liveliness_lease_duration.nanoseconds)

    if any(key(p) != key(first) for p in profiles[1:]):
        return fallback
    depth = first.depth if first.history == HistoryPolicy.KEEP_LAST and first.depth > 0 \
        else DEFAULT_REPLAY_DEPTH
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=first.reliability, durability=first.durability,
                      deadline=first.deadline, lifespan=first.lifespan,
                      liveliness=first.liveliness,
                      liveliness_lease_duration=first.liveliness_lease_duration)
