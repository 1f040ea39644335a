"""Feeds a goal schedule to ``/cableloop/goal`` on simulation time (``cableloop run``'s sources)."""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from rclpy.node import Node
from rclpy.parameter import Parameter

from msgs_py import topics
from msgs_py.convert import point_stamped


class GoalFeeder(Node):
    """Publishes each (t, goal) of ``schedule`` once the clock reaches ``offset + t``, stamped
    with that time. Real-time suites call :meth:`publish_due` from a sim-time timer; lock-step
    suites register it as a ``before_cycle`` hook."""

    def __init__(self, schedule: Sequence[tuple[float, np.ndarray]], *, timer: bool = True,
                 offset_ns: int = 0, **kwargs: Any):
        kwargs.setdefault("parameter_overrides", [Parameter("use_sim_time", value=True)])
        super().__init__("cableloop_goal_feeder", **kwargs)
        self.schedule = [(int(round(t * 1e9)) + offset_ns, np.asarray(g, float)) for t, g in schedule]
        self.next = 0
        self.published = 0
        self._pub = self.create_publisher(topics.GOAL.msg_class, topics.GOAL.name, topics.GOAL.qos)
        if timer:
            self.create_timer(0.004, lambda: self.publish_due(self.get_clock().now().nanoseconds))

    @property
    def done(self) -> bool:
        return self.next >= len(self.schedule)

    @property
    def end_ns(self) -> int:
        return self.schedule[-1][0] if self.schedule else 0

    def publish_due(self, now_ns: int) -> int:
        """Publish every goal due at ``now_ns``; returns how many."""
        n = 0
        while self.next < len(self.schedule) and self.schedule[self.next][0] <= now_ns:
            t, goal = self.schedule[self.next]
            self._pub.publish(point_stamped(goal, "world", max(t, 0)))
            self.next += 1
            n += 1
        self.published += n
        return n
