"""``cableloop_monitor``: what happened to the robot, on ``/diagnostics``.

Statuses ``cableloop_monitor: cable slack | workspace | tracking | driver | cable tension |
mechanism`` (contract sections 3 and 6), published together at ``rate`` (10 Hz, wall clock) and
at once whenever a level changes, never once per sample. Slack follows the one rule of
:class:`cableloop_sim.supervision.SlackRule` (hysteresis, on the measurements' stamps, i.e.
simulation time); tracking and over-tension clear only after ``clear_after`` seconds below their
limits; driver staleness and node identities use the wall clock, since the simulation clock stops
with the driver. Tracking compares the target with the ground truth ``/cableloop/ee_position``;
on a robot without one (hardware, no motion capture: none for ``truth_timeout``) with the
state estimate ``/cableloop/ee_estimate`` instead, and its message and ``source`` value say which.
"""
from __future__ import annotations

import time
from typing import Any, Mapping

from cableloop_sim import ConfigError, InputError
from cableloop_sim.supervision import (LivenessCheck, MechanismCheck, PaceCheck, SlackCheck, SlackRule, Status,
                                       TensionCheck, TrackingCheck, WorkspaceCheck)
from msgs_py import topics, wire
from msgs_py.convert import force_array, joint_state_arrays, point_array, pose_with_covariance_arrays, time_ns
from msgs_py.diagnostics import diagnostic_array, diagnostic_status, level_name, status_values
from msgs_py.topics import (CABLE_SLACK, CABLE_TENSION, DRIVER, MECHANISM, TRACKING, WORKSPACE,
                            monitor_status_name)

from .node_base import CableloopNode, guarded
from .parameters import Param, ParameterTable, ordered

INF = float("inf")
PARAMETERS = ParameterTable("cableloop_monitor", [
    Param("rate", 10.0, "how often every status is published, wall clock", "Hz", 0.0, 1000.0, low_open=True),
    Param("slack_threshold", -1.0, "a cable is slack below this tension (for slack_debounce); negative: half the "
          "mechanism's min_tension", "N", -1.0, INF),
    Param("slack_release", -1.0, "a slack cable is taut again at or above this tension (for slack_debounce); "
          "negative: the mechanism's min_tension", "N", -1.0, INF),
    Param("slack_debounce", 0.01, "time below the threshold before a cable counts as slack (and above the release "
          "before it is taut again), simulation time", "s", 0.0, 10.0),
    Param("tracking_warn", 0.005, "tracking error above which tracking is WARN", "m", 0.0, INF, low_open=True),
    Param("tracking_error", 0.02, "tracking error above which tracking is ERROR", "m", 0.0, INF, low_open=True),
    Param("clear_after", 0.1, "tracking and cable tension clear after this long back below 80 % (tracking) or "
          "95 % (tension) of their limit, simulation time", "s", 0.0, 60.0),
    Param("driver_timeout", 0.5, "driver STALE after this long without state, wall clock", "s", 0.0, INF, low_open=True),
    Param("workspace_period", 0.02, "simulation time between workspace checks of the measured pose", "s", 0.0, 10.0),
    Param("truth_timeout", 0.5, "tracking uses /cableloop/ee_estimate when no /cableloop/ee_position (ground "
          "truth) has arrived for this long, wall clock", "s", 0.0, INF, low_open=True),
    Param("mechanism_timeout", 5.0, "a node whose mechanism status is this old (wall clock) is forgotten", "s",
          0.0, INF, low_open=True),
], relations=(ordered("tracking_warn", "tracking_error", "m"),))


class MonitorNode(CableloopNode):
    PARAMETERS = PARAMETERS

    def __init__(self, **kwargs: Any):
        super().__init__("cableloop_monitor", **kwargs)
        p, m = self.params, self.mech
        self.check_parameters(p)
        self.slack = SlackCheck(m.cable_names, self._slack_rule(p))
        self.tension = TensionCheck(m.cable_names, m.config["max_tension"], hold=p["clear_after"])
        self.workspace = WorkspaceCheck(m, 0.0)
        self.tracking = TrackingCheck(p["tracking_warn"], p["tracking_error"], hold=p["clear_after"])
        self.liveness = LivenessCheck(p["driver_timeout"])
        self.pace = PaceCheck()  # its target comes from the driver's 'pacing' status
        self.mechanism = MechanismCheck(self.get_name(), m.name, self.identity, p["mechanism_timeout"])
        now = time.monotonic()
        self.statuses: dict[str, Status] = {
            CABLE_SLACK: self.slack.status(), WORKSPACE: self.workspace.status(), TRACKING: self.tracking.status(),
            DRIVER: self.liveness.status(now), CABLE_TENSION: self.tension.status(), MECHANISM: self.mechanism.status(now)}
        self._published_levels: dict[str, str] = {}
        self._last_workspace_ns = -(1 << 62)
        self._workspace_dirty = False  # a goal answer changed what the workspace status says
        self.last_state_ns = -1  # stamp of the latest measured tensions (lock-step waits on it)
        self._truth_at = -INF  # wall-clock time of the latest ground truth (ee_position)
        T = topics
        # the per-cycle streams as CDR bytes, read by msgs_py.wire (rclpy's own decoding of every
        # message was most of this node's time)
        self._decode_tensions = wire.JointStateDecoder()
        for t, cb, raw in ((T.CABLE_TENSIONS, self._on_tensions, True), (T.EE_POSITION, self._on_position, True),
                           (T.TARGET, self._on_target, True), (T.JOINT_STATES, self._on_joint_states, True),
                           (T.DIAGNOSTICS, self._on_diagnostics, False), (T.APPLIED_PAYLOAD, self._on_payload, False),
                           (T.EE_ESTIMATE, self._on_estimate, False)):
            self.subscribe(t, cb, raw=raw)
        self._timer = self.create_timer(1.0 / p["rate"], self._tick, clock=self._steady)
        self.publish_all()

    # -- parameters -----------------------------------------------------------------
    def _slack_rule(self, p: Mapping[str, Any]) -> SlackRule:
        return SlackRule.for_mechanism(self.mech, p["slack_threshold"], p["slack_debounce"], p["slack_release"])

    def check_parameters(self, proposed: Mapping[str, Any]) -> None:
        try:
            self._slack_rule(proposed)
        except InputError as exc:
            raise ConfigError(f"cableloop_monitor: {exc}") from None

    def apply_parameters(self, changed: Mapping[str, Any]) -> None:
        p = self.params
        if {"slack_threshold", "slack_release", "slack_debounce"} & set(changed):
            self.slack = SlackCheck(self.mech.cable_names, self._slack_rule(p))
        if {"tracking_warn", "tracking_error", "clear_after"} & set(changed):
            self.tracking.hold = p["clear_after"]
            self.tracking.set_limits(p["tracking_warn"], p["tracking_error"])
        if "clear_after" in changed:
            self.tension = TensionCheck(self.mech.cable_names, self.mech.config["max_tension"], hold=p["clear_after"])
        self.liveness.timeout = p["driver_timeout"]
        self.mechanism.timeout = p["mechanism_timeout"]
        if "rate" in changed:
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(1.0 / p["rate"], self._tick, clock=self._steady)
        self.statuses[TRACKING] = self.tracking.status()
        self.publish_all()

    # -- inputs ---------------------------------------------------------------------
    @guarded("input")
    def _on_tensions(self, msg) -> None:
        self.liveness.beat(time.monotonic())
        if isinstance(msg, bytes):
            msg = self._decode_tensions(msg)
        arrays = joint_state_arrays(msg, self.mech.cable_names)
        tensions = dict(zip(self.mech.cable_names, arrays.effort))
        t = time_ns(msg.header.stamp) * 1e-9
        self._set(CABLE_SLACK, self.slack.update(t, tensions))
        self._set(CABLE_TENSION, self.tension.update(t, tensions))
        self.last_state_ns = max(self.last_state_ns, time_ns(msg.header.stamp))

    @guarded("input")
    def _on_position(self, msg) -> None:
        self.liveness.beat(time.monotonic())
        if isinstance(msg, bytes):
            msg = wire.decode_point_stamped(msg)
        p = point_array(msg, self.mech.dof, frame_ids=None)
        stamp = time_ns(msg.header.stamp)
        if self._workspace_dirty or stamp - self._last_workspace_ns >= self.params["workspace_period"] * 1e9 - 1:
            self._last_workspace_ns = stamp  # the statics check costs ~1 ms: not at every sample
            self._workspace_dirty = False
            self._set(WORKSPACE, self.workspace.update(p))
        self._truth_at = time.monotonic()
        self._set(TRACKING, self.tracking.update(measured=p, t=stamp * 1e-9, source="ee_position"))

    @guarded("input")
    def _on_estimate(self, msg) -> None:
        """The estimate stands in for the ground truth only when there is none."""
        if time.monotonic() - self._truth_at < self.params["truth_timeout"]:
            return
        p, _ = pose_with_covariance_arrays(msg, self.mech.dof, frame_ids=None)
        self._set(TRACKING, self.tracking.update(measured=p, t=time_ns(msg.header.stamp) * 1e-9, source="ee_estimate"))

    @guarded("input")
    def _on_target(self, msg) -> None:
        if isinstance(msg, bytes):
            msg = wire.decode_point_stamped(msg)
        self._set(TRACKING, self.tracking.update(target=point_array(msg, self.mech.dof, frame_ids=None),
                                                 target_t=time_ns(msg.header.stamp) * 1e-9))

    @guarded("input")
    def _on_joint_states(self, msg) -> None:
        now = time.monotonic()
        self.liveness.beat(now)
        self.pace.beat(now, (wire.stamp_ns_of(msg) if isinstance(msg, bytes) else time_ns(msg.header.stamp)) * 1e-9)
        self._set(DRIVER, self._driver_status(now))

    def _driver_status(self, now: float) -> Status:
        """STALE without state; else WARN with the achieved real-time factor when a real-time
        driver falls behind its target (:class:`~cableloop_sim.supervision.PaceCheck`)."""
        alive = self.liveness.status(now)
        if alive.level != "OK":
            return alive
        return self.pace.status(now) or alive

    @guarded("input")
    def _on_payload(self, msg) -> None:
        """The payload the kinematics node applied (its record), not every message sent to it:
        a payload it refused is not the robot's."""
        self.workspace.payload = force_array(msg, self.mech.dof)

    @guarded("input")
    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            node, _, what = status.name.partition(": ")
            if status.name == "cableloop_kinematics: goal":
                # A goal outside the workspace (WARN: rejected or clamped) is a workspace matter;
                # a malformed one (ERROR: NaN, wrong frame...) is the kinematics node's own status.
                level = level_name(status.level)
                if level in ("OK", "WARN"):
                    # judged with the next measured pose (or tick): a burst of goal answers then
                    # costs one statics check, not one each
                    self.workspace.goal_status(level, status.message)
                    self._workspace_dirty = True
            elif status.name == "cableloop_driver: pacing":
                values = status_values(status)
                target = values.get("real_time_factor") if values.get("mode") == "realtime" else None
                self.pace.set_target(None if target is None else float(target))
            elif what == MECHANISM and node != self.get_name():
                values = status_values(status)
                if "mechanism_id" in values:
                    self.mechanism.heard(node, values.get("mechanism", "?"), values["mechanism_id"], time.monotonic())
                    self._set(MECHANISM, self.mechanism.status(time.monotonic()))

    # -- output ---------------------------------------------------------------------
    def _set(self, name: str, status: Status) -> None:
        self.statuses[name] = status
        if self._published_levels.get(name) != status.level:
            self.publish_all()

    @guarded("internal")
    def _tick(self) -> None:
        now = time.monotonic()
        self._set(DRIVER, self._driver_status(now))
        self.statuses[MECHANISM] = self.mechanism.status(now)
        if self._workspace_dirty:
            self._workspace_dirty = False
            self.statuses[WORKSPACE] = self.workspace.status()
        self.publish_all()

    def publish_all(self) -> None:
        out = [diagnostic_status(monitor_status_name(n), s.level, s.message, s.values) for n, s in self.statuses.items()]
        self._diag_pub.publish(diagnostic_array(out, self.stamp_ns()))
        self._published_levels = {n: s.level for n, s in self.statuses.items()}


def main(args: list[str] | None = None) -> None:
    from .spin import run_single_node
    run_single_node(MonitorNode, args)


if __name__ == "__main__":
    main()
