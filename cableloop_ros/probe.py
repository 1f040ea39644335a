"""A node that watches every contract topic and can publish the user-side inputs: what the CLI's
summary and the pytest plugin's handle are built on."""
from __future__ import annotations

import threading
from collections import defaultdict, deque
from typing import Any, Callable, Iterable

import numpy as np
from rclpy.node import Node

from msgs_py import topics
from msgs_py.convert import point_stamped, time_ns, twist_stamped, wrench_stamped
from msgs_py.diagnostics import level_name

WATCHED = (topics.TARGET, topics.SLIDER_SETPOINTS, topics.TENSION_ESTIMATES, topics.SPRING_ESTIMATES,
           topics.JOINT_STATES, topics.CABLE_TENSIONS, topics.EE_POSITION, topics.MARKERS,
           topics.DIAGNOSTICS, topics.CLOCK, topics.GOAL, topics.GOAL_TWIST, topics.PAYLOAD_WRENCH,
           topics.DISTURBANCE_WRENCH, topics.APPLIED_GOAL, topics.APPLIED_TWIST, topics.APPLIED_PAYLOAD,
           topics.APPLIED_DISTURBANCE, topics.CMD_VEL, topics.PATH, topics.APPLIED_CMD_VEL, topics.APPLIED_PATH,
           topics.EE_ESTIMATE)


class Probe(Node):
    """Keeps the latest message of each topic, a bounded history, and the latest status by name."""

    def __init__(self, name: str = "cableloop_probe", history: int = 100_000, watch: Iterable[Any] = WATCHED,
                 **kwargs: Any):
        super().__init__(name, **kwargs)
        self._lock = threading.Lock()
        self.latest: dict[str, Any] = {}
        self.history: dict[str, deque] = defaultdict(lambda: deque(maxlen=history))
        self.counts: dict[str, int] = defaultdict(int)
        self.statuses: dict[str, Any] = {}
        self.status_log: list[tuple[int, str, str, str]] = []  # (stamp ns, name, level, message)
        self._listeners: list[Callable[[str, Any], None]] = []
        for t in watch:
            self.create_subscription(t.msg_class, t.name, lambda msg, name=t.name: self._on(name, msg), t.qos)
        pub = lambda t: self.create_publisher(t.msg_class, t.name, t.qos)  # noqa: E731
        self._pubs = {t.name: pub(t) for t in (topics.GOAL, topics.GOAL_TWIST, topics.PAYLOAD_WRENCH,
                                               topics.DISTURBANCE_WRENCH, topics.CMD_VEL, topics.PATH)}

    def _on(self, name: str, msg: Any) -> None:
        with self._lock:
            self.latest[name] = msg
            self.history[name].append(msg)
            self.counts[name] += 1
            if name == topics.DIAGNOSTICS.name:
                stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
                for s in msg.status:
                    previous = self.statuses.get(s.name)
                    self.statuses[s.name] = s
                    if previous is None or previous.level != s.level or previous.message != s.message:
                        self.status_log.append((stamp, s.name, level_name(s.level), s.message))
        for listener in self._listeners:
            listener(name, msg)

    def listen(self, callback: Callable[[str, Any], None]) -> None:
        self._listeners.append(callback)

    # -- queries --------------------------------------------------------------------
    def status(self, name: str) -> tuple[str, str] | None:
        """(level, message) of the latest status called ``name``, or None."""
        s = self.statuses.get(name)
        return None if s is None else (level_name(s.level), s.message)

    def messages(self, topic: str) -> list[Any]:
        with self._lock:
            return list(self.history.get(topic, ()))

    # -- inputs ---------------------------------------------------------------------
    def publish_goal(self, p: Iterable[float], stamp_ns: int = 0, frame_id: str = "world") -> None:
        self._pubs[topics.GOAL.name].publish(point_stamped(np.asarray(p, float), frame_id, stamp_ns))

    def publish_raw(self, topic: str, msg: Any) -> None:
        """Publish any message on one of the input topics (e.g. a deliberately malformed goal)."""
        self._pubs[topic].publish(msg)

    def publish_twist(self, v: Iterable[float], stamp_ns: int = 0, frame_id: str = "world") -> None:
        self._pubs[topics.GOAL_TWIST.name].publish(twist_stamped(np.asarray(v, float), frame_id, stamp_ns))

    def publish_payload(self, f: Iterable[float], stamp_ns: int = 0) -> None:
        self._pubs[topics.PAYLOAD_WRENCH.name].publish(wrench_stamped(np.asarray(f, float), "world", stamp_ns))

    def publish_disturbance(self, f: Iterable[float], stamp_ns: int = 0) -> None:
        self._pubs[topics.DISTURBANCE_WRENCH.name].publish(wrench_stamped(np.asarray(f, float), "world", stamp_ns))


class RunProbe(Node):
    """Feeds a :class:`~cableloop_ros.summary.RunStats` with the run's target, measured position,
    tensions and statuses as they arrive (nothing is kept beyond what the summary needs)."""

    def __init__(self, stats: Any, name: str = "cableloop_run_probe", **kwargs: Any):
        super().__init__(name, **kwargs)
        self.stats = stats
        self.dof = stats.mech.dof
        self._cables = list(stats.mech.cable_names)
        self._order: tuple[tuple[str, ...], list[int]] | None = None
        self.last_statuses: dict[str, tuple[str, str]] = {}
        self.closed = False
        T = topics
        for t, cb in ((T.TARGET, self._on_target), (T.EE_POSITION, self._on_measured),
                      (T.CABLE_TENSIONS, self._on_tensions), (T.DIAGNOSTICS, self._on_diagnostics)):
            self.create_subscription(t.msg_class, t.name, cb, t.qos)

    def close(self) -> None:
        """Stop feeding the stats (the run is over: what comes after, e.g. while the suite shuts
        down, is not part of it)."""
        self.closed = True

    def _point(self, msg: Any) -> np.ndarray:
        return np.array([msg.point.x, msg.point.y, msg.point.z][: self.dof])

    def _on_target(self, msg: Any) -> None:
        if self.closed:
            return
        self.stats.on_target(time_ns(msg.header.stamp) * 1e-9, self._point(msg))

    def _on_measured(self, msg: Any) -> None:
        if self.closed:
            return
        self.stats.on_measured(time_ns(msg.header.stamp) * 1e-9, self._point(msg))

    def _on_tensions(self, msg: Any) -> None:
        if self.closed:
            return
        names = tuple(msg.name)
        if self._order is None or self._order[0] != names:
            if not set(self._cables) <= set(names):
                return
            self._order = (names, [names.index(n) for n in self._cables])
        self.stats.on_tensions(time_ns(msg.header.stamp) * 1e-9, np.asarray(msg.effort)[self._order[1]])

    def _on_diagnostics(self, msg: Any) -> None:
        if self.closed:
            return
        t = time_ns(msg.header.stamp) * 1e-9
        for s in msg.status:
            level = level_name(s.level)
            self.last_statuses[s.name] = (level, s.message)
            self.stats.on_status(t, s.name, level, s.message)
