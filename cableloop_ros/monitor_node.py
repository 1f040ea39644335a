"""``cableloop_monitor``: flags slack cables and workspace violations on ``/diagnostics``.

Statuses ``cableloop_monitor: cable slack | workspace | tracking | driver`` (contract section 3),
published together at ``rate`` (10 Hz, wall clock) and at once whenever a level changes. Slack
debouncing uses the measurements' stamps (simulation time); driver staleness the wall clock,
since the simulation clock stops with the driver.
"""
from __future__ import annotations

import time
from typing import Any

from rclpy.clock import Clock, ClockType

from cableloop_sim.supervision import LivenessCheck, SlackCheck, Status, TrackingCheck, WorkspaceCheck
from msgs_py import topics
from msgs_py.convert import force_array, joint_state_arrays, point_array, time_ns
from msgs_py.diagnostics import diagnostic_array, diagnostic_status, level_name
from msgs_py.topics import CABLE_SLACK, DRIVER, TRACKING, WORKSPACE, monitor_status_name

from .node_base import CableloopNode, guarded

DEFAULTS = {
    "rate": 10.0,  # Hz, wall clock
    "slack_threshold": -1.0,  # N; negative: half the mechanism's min_tension (the floor the
    # kinematics node keeps every cable at), so servo and stretch errors do not read as slack
    "slack_debounce": 0.01,  # s of simulation time
    "tracking_warn": 0.005,  # m
    "tracking_error": 0.02,  # m
    "driver_timeout": 0.5,  # s of wall-clock time
    "workspace_period": 0.02,  # s of simulation time between workspace checks of the measured pose
}


class MonitorNode(CableloopNode):
    def __init__(self, **kwargs: Any):
        super().__init__("cableloop_monitor", **kwargs)
        p = self.params = self.declare(DEFAULTS)
        m = self.mech
        threshold = 0.5 * m.config["min_tension"] if p["slack_threshold"] < 0 else p["slack_threshold"]
        self.slack = SlackCheck(m.cable_names, threshold, p["slack_debounce"])
        self.workspace = WorkspaceCheck(m, 0.0)
        self.tracking = TrackingCheck(p["tracking_warn"], p["tracking_error"])
        self.liveness = LivenessCheck(p["driver_timeout"])
        self.statuses: dict[str, Status] = {
            CABLE_SLACK: self.slack.status(0.0), WORKSPACE: self.workspace.status(),
            TRACKING: self.tracking.status(), DRIVER: self.liveness.status(time.monotonic())}
        self._published_levels: dict[str, str] = {}
        self._last_workspace_ns = -(1 << 62)
        self.last_state_ns = -1  # stamp of the latest measured tensions (lock-step waits on it)
        T = topics
        subs = ((T.CABLE_TENSIONS, self._on_tensions), (T.EE_POSITION, self._on_position),
                (T.TARGET, self._on_target), (T.JOINT_STATES, self._on_joint_states),
                (T.DIAGNOSTICS, self._on_diagnostics), (T.PAYLOAD_WRENCH, self._on_payload))
        for t, cb in subs:
            self.create_subscription(t.msg_class, t.name, cb, t.qos)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / p["rate"], self._tick, clock=self._steady)
        self.publish_all()

    # -- inputs ---------------------------------------------------------------------
    @guarded
    def _on_tensions(self, msg) -> None:
        self.liveness.beat(time.monotonic())
        arrays = joint_state_arrays(msg, self.mech.cable_names)
        tensions = dict(zip(self.mech.cable_names, arrays.effort))
        stamp = time_ns(msg.header.stamp)
        self._set(CABLE_SLACK, self.slack.update(stamp * 1e-9, tensions))
        self.last_state_ns = max(self.last_state_ns, stamp)

    @guarded
    def _on_position(self, msg) -> None:
        self.liveness.beat(time.monotonic())
        p = point_array(msg, self.mech.dof, frame_ids=None)
        stamp = time_ns(msg.header.stamp)
        if stamp - self._last_workspace_ns >= self.params["workspace_period"] * 1e9 - 1:
            self._last_workspace_ns = stamp  # the statics check costs ~1 ms: not at every sample
            self._set(WORKSPACE, self.workspace.update(p))
        self._set(TRACKING, self.tracking.update(measured=p))

    @guarded
    def _on_target(self, msg) -> None:
        self._set(TRACKING, self.tracking.update(target=point_array(msg, self.mech.dof, frame_ids=None)))

    @guarded
    def _on_joint_states(self, msg) -> None:
        self.liveness.beat(time.monotonic())
        self._set(DRIVER, self.liveness.status(time.monotonic()))

    @guarded
    def _on_payload(self, msg) -> None:
        self.workspace.payload = force_array(msg, self.mech.dof)

    @guarded
    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            if status.name == "cableloop_kinematics: goal":
                self.workspace.goal_status(level_name(status.level), status.message)
                self._set(WORKSPACE, self.workspace.status())

    # -- output ---------------------------------------------------------------------
    def _set(self, name: str, status: Status) -> None:
        self.statuses[name] = status
        if self._published_levels.get(name) != status.level:
            self.publish_all()

    @guarded
    def _tick(self) -> None:
        self.statuses[DRIVER] = self.liveness.status(time.monotonic())
        self.publish_all()

    def publish_all(self) -> None:
        out = [diagnostic_status(monitor_status_name(n), s.level, s.message, s.values) for n, s in self.statuses.items()]
        self._diag_pub.publish(diagnostic_array(out, self.stamp_ns()))
        self._published_levels = {n: s.level for n, s in self.statuses.items()}


def main(args: list[str] | None = None) -> None:
    from .suite import run_single_node
    run_single_node(MonitorNode, args)


if __name__ == "__main__":
    main()
