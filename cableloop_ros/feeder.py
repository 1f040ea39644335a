"""Feeds a goal source (``cableloop run --goals``) to ``/cableloop/goal`` and
``/cableloop/goal_twist`` on simulation time."""
from __future__ import annotations

from typing import Any

import numpy as np
from rclpy.node import Node
from rclpy.parameter import Parameter

from msgs_py import topics
from msgs_py.convert import point_array, point_stamped, twist_stamped


class GoalFeeder(Node):
    """Polls ``source.poll(t, target)`` (see :mod:`cableloop_ros.goals`) and publishes what it
    returns, stamped with the simulation time. Real-time suites poll from a sim-time timer;
    lock-step suites call :meth:`publish_due` from a ``before_cycle`` hook."""

    def __init__(self, source: Any, dof: int, *, timer: bool = True, **kwargs: Any):
        kwargs.setdefault("parameter_overrides", [Parameter("use_sim_time", value=True)])
        super().__init__("cableloop_goal_feeder", **kwargs)
        self.source, self.dof = source, dof
        self.published = 0
        self.target: np.ndarray | None = None
        self._goal = self.create_publisher(topics.GOAL.msg_class, topics.GOAL.name, topics.GOAL.qos)
        self._twist = self.create_publisher(topics.GOAL_TWIST.msg_class, topics.GOAL_TWIST.name, topics.GOAL_TWIST.qos)
        self.create_subscription(topics.TARGET.msg_class, topics.TARGET.name, self._on_target, topics.TARGET.qos)
        if timer:
            self.create_timer(0.004, lambda: self.publish_due(self.get_clock().now().nanoseconds))

    def _on_target(self, msg: Any) -> None:
        self.target = point_array(msg, self.dof, frame_ids=None)

    @property
    def end_s(self) -> float:
        return float(self.source.end)

    def publish_due(self, now_ns: int) -> int:
        """Publish what the source has for time ``now_ns``; returns how many messages."""
        items = self.source.poll(now_ns * 1e-9, self.target)
        for kind, value in items:
            if kind == "goal":
                self._goal.publish(point_stamped(value, "world", now_ns))
            else:
                self._twist.publish(twist_stamped(value, "world", now_ns))
        self.published += len(items)
        return len(items)
