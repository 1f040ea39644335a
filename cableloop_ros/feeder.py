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
        self._pubs = {t.name: self.create_publisher(t.msg_class, t.name, t.qos)
                      for t in (topics.GOAL, topics.GOAL_TWIST, topics.PAYLOAD_WRENCH, topics.DISTURBANCE_WRENCH,
                                topics.CMD_VEL, topics.PATH)}
        self.driver_inputs = 0  # of the messages published, those meant for the driver
        self.create_subscription(topics.TARGET.msg_class, topics.TARGET.name, self._on_target, topics.TARGET.qos)
        if timer:
            self.create_timer(0.004, lambda: self.publish_due(self.get_clock().now().nanoseconds))

    def _on_target(self, msg: Any) -> None:
        self.target = point_array(msg, self.dof, frame_ids=None)

    @property
    def end_s(self) -> float:
        return float(self.source.end)

    def publish_due(self, now_ns: int) -> tuple[int, int]:
        """Publish what the source has for time ``now_ns``; returns how many messages went to
        the kinematics node and how many to the driver (lock-step suites wait for them)."""
        items = self.source.poll(now_ns * 1e-9, self.target)
        to_driver = 0
        for item in items:
            if item[0] == "goal":
                self._pubs[topics.GOAL.name].publish(point_stamped(item[1], "world", now_ns))
            elif item[0] == "twist":
                self._pubs[topics.GOAL_TWIST.name].publish(twist_stamped(item[1], "world", now_ns))
            else:  # ("raw", topic, message): a recorded input, stamps kept
                self._pubs[item[1]].publish(item[2])
                to_driver += item[1] == topics.DISTURBANCE_WRENCH.name
        self.published += len(items)
        self.driver_inputs += to_driver
        return len(items) - to_driver, to_driver

    def hook(self, suite: Any) -> Any:
        """A ``before_cycle`` hook feeding ``suite`` in lock-step."""
        def feed(t_ns: int) -> None:
            n_kin, n_drv = self.publish_due(t_ns)
            suite.count_input(n_kin)
            suite.count_driver_input(n_drv)
        return feed
