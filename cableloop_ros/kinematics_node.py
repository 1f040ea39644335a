"""``cableloop_kinematics``: Cartesian goals in, slider set-points and tension estimates out.

Subscribes ``/cableloop/goal``, ``/cableloop/goal_twist``, ``/cableloop/payload_wrench``; each cycle
(``rate``, default 250 Hz, on the node clock, i.e. simulation time with ``use_sim_time``) publishes
``/cableloop/target``, ``/cableloop/slider_setpoints``, ``/cableloop/tension_estimates`` and
``/cableloop/spring_estimates``. Inputs are applied at the start of the next cycle, so a run is
reproducible from its inputs. Statuses ``cableloop_kinematics: goal`` (OK following, WARN
rejected/clamped outside the workspace, ERROR malformed) and ``...: teleop``.
"""
from __future__ import annotations

import time
from typing import Any

from cableloop_sim.reference import ReferenceGenerator
from cableloop_sim.trajectory import Limits
from msgs_py import topics
from msgs_py.convert import force_array, joint_state, point_array, point_stamped, twist_linear
from msgs_py.errors import MessageError

from .node_base import CableloopNode, guarded

DEFAULTS = {
    "rate": 250.0,  # Hz
    "max_velocity": 0.2,  # m/s
    "max_acceleration": 1.0,  # m/s^2
    "out_of_workspace": "reject",  # or "clamp"
    "teleop_timeout": 0.1,  # s
    "frame_id": "world",
    "cycle_source": "state",  # state: a cycle each time the driver's joint states cross a period
    # boundary of their stamps; timer: a timer on the node clock; external: the suite calls cycle()
}
CYCLE_SOURCES = ("state", "timer", "external")


class KinematicsNode(CableloopNode):
    def __init__(self, **kwargs: Any):
        super().__init__("cableloop_kinematics", **kwargs)
        self.params = self.declare(DEFAULTS)
        m = self.mech
        # the tension floor is the mechanism's min_tension (itself a ROS parameter override)
        self.limits = Limits(self.params["max_velocity"], self.params["max_acceleration"], m.config["min_tension"])
        self.generator = ReferenceGenerator(m, self.limits, self.params["out_of_workspace"],
                                            self.params["teleop_timeout"])
        self.period = 1.0 / self.params["rate"]
        self.frame = self.params["frame_id"]
        self._pending: list[tuple[str, Any]] = []
        self._goal_in: float | None = None
        self.inputs_received = 0
        self.cycles = 0
        self._last_t: float | None = None
        self._last_stamp: int | None = None
        self.last_goal_cycle_ns: int | None = None
        # perf_counter() when the last goal reached its callback and when its set-point was out
        self.last_goal_timing: tuple[float, float] | None = None
        T = topics
        self._pub_target = self.create_publisher(T.TARGET.msg_class, T.TARGET.name, T.TARGET.qos)
        self._pub_set = self.create_publisher(T.SLIDER_SETPOINTS.msg_class, T.SLIDER_SETPOINTS.name, T.SLIDER_SETPOINTS.qos)
        self._pub_ten = self.create_publisher(T.TENSION_ESTIMATES.msg_class, T.TENSION_ESTIMATES.name, T.TENSION_ESTIMATES.qos)
        self._pub_spr = self.create_publisher(T.SPRING_ESTIMATES.msg_class, T.SPRING_ESTIMATES.name, T.SPRING_ESTIMATES.qos)
        for t, cb in ((T.GOAL, self._on_goal), (T.GOAL_TWIST, self._on_twist), (T.PAYLOAD_WRENCH, self._on_payload)):
            self.create_subscription(t.msg_class, t.name, cb, t.qos)
        source = self.params["cycle_source"]
        if source not in CYCLE_SOURCES:
            raise ValueError(f"cableloop_kinematics: cycle_source must be one of {CYCLE_SOURCES}, got {source!r}")
        self._period_ns = int(round(self.period * 1e9))
        self._next_ns: int | None = None
        if source == "timer":
            self.create_timer(self.period, self.cycle)
        elif source == "state":
            # Timers on simulation time fire irregularly when /clock jumps (and /clock is best
            # effort); the driver's reliable state stream keeps the cycles on its time grid.
            self.create_subscription(T.JOINT_STATES.msg_class, T.JOINT_STATES.name, self._on_state, T.JOINT_STATES.qos)
        self.last_setpoint = None

    # -- inputs: validated on arrival, applied at the next cycle ---------------------
    @guarded
    def _on_goal(self, msg) -> None:
        arrived = time.perf_counter()
        self.inputs_received += 1
        try:
            goal = point_array(msg, self.mech.dof, frame_ids=(self.frame, ""))
        except MessageError as exc:
            self.report("goal", "ERROR", f"goal rejected: {exc}; keeping the last valid goal")
            return
        self._pending.append(("goal", goal))
        if self._goal_in is None:  # several goals in one cycle: timed from the first
            self._goal_in = arrived
        if self.params["cycle_source"] != "external":
            # answer at once (an extra cycle off the grid) rather than at the next grid cycle:
            # goal-to-set-point latency is then the planning time, not up to a whole period
            self.cycle()
            self.last_goal_cycle_ns = self._last_stamp

    @guarded
    def _on_twist(self, msg) -> None:
        self.inputs_received += 1
        try:
            if msg.header.frame_id not in (self.frame, ""):
                raise MessageError(f"header.frame_id is {msg.header.frame_id!r}; accepted: {(self.frame, '')}")
            v = twist_linear(msg, self.mech.dof)
        except MessageError as exc:
            self.report("teleop", "ERROR", f"twist rejected: {exc}")
            return
        self._pending.append(("twist", v))

    @guarded
    def _on_payload(self, msg) -> None:
        self.inputs_received += 1
        try:
            f = force_array(msg, self.mech.dof)
        except MessageError as exc:
            self.report("payload", "ERROR", f"payload rejected: {exc}")
            return
        self._pending.append(("payload", f))

    def _here(self) -> str:
        return "(" + ", ".join(f"{x:.4g}" for x in self.generator.p) + ")"

    def _apply_inputs(self, t: float) -> list[tuple]:
        """Apply queued inputs; returns the statuses to report (after the set-points are out)."""
        pending, self._pending = self._pending, []
        reports: list[tuple] = []
        for kind, value in pending:
            if kind == "payload":
                self.generator.set_payload(value)
                reports.append(("payload", "OK", f"expected payload {value.tolist()} N"))
            elif kind == "twist":
                self.generator.set_twist(value, t)
            else:
                res = self.generator.set_goal(value, t)
                values = {"goal": value.tolist(), "target": res.goal.tolist()}
                if res.rejection is not None and res.rejection.slack_cables:
                    values["slack_cables"] = " ".join(res.rejection.slack_cables)
                if res.rejection is not None and res.rejection.where is not None:
                    values["where"] = res.rejection.where.tolist()
                if res.rejection is not None and res.rejection.limit:
                    values["limit"] = res.rejection.limit  # the first limit the goal breaks (feasibility rule)
                level = "OK" if res.accepted and not res.clamped else "WARN"
                reports.append(("goal", level, res.message, values))
        return reports

    def _on_state(self, msg) -> None:
        now = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if self._next_ns is None:
            self._next_ns = now - now % self._period_ns
        if now >= self._next_ns:
            due = now - (now - self._next_ns) % self._period_ns  # the latest boundary reached
            self._next_ns = due + self._period_ns
            self.cycle(now_ns=due)

    # -- cycle ----------------------------------------------------------------------
    @guarded
    def cycle(self, now_ns: int | None = None) -> None:
        """Apply pending inputs, advance the reference, publish target, set-points and estimates."""
        stamp = self.stamp_ns() if now_ns is None else int(now_ns)
        if self._last_stamp is not None and stamp < self._last_stamp:
            stamp = self._last_stamp  # never publish back in time (an off-grid cycle ran ahead)
        self._last_stamp = stamp
        t = stamp * 1e-9
        dt = self.period if self._last_t is None or t <= self._last_t else t - self._last_t
        self._last_t = t
        goal_in, self._goal_in = self._goal_in, None  # cleared even if this cycle fails
        reports = self._apply_inputs(t)
        was_stopped = self.generator.teleop.stopped_at_boundary
        sp = self.generator.update(t, dt)
        if self.generator.teleop.stopped_at_boundary and not was_stopped:
            reports.append(("teleop", "WARN", f"teleop braked at the workspace boundary near {self._here()}"))
        m = self.mech
        self._pub_set.publish(joint_state(m.actuator_names, sp.actuator_positions, sp.actuator_velocities,
                                          sp.actuator_forces, stamp))  # first: the driver waits for it
        if goal_in is not None:
            self.last_goal_timing = (goal_in, time.perf_counter())
        self._pub_target.publish(point_stamped(sp.position, self.frame, stamp))
        self._pub_ten.publish(joint_state(m.cable_names, sp.cable_lengths, None, sp.tensions, stamp))
        if m.spring_names:
            self._pub_spr.publish(joint_state(m.spring_names, sp.spring_deformations, None, sp.spring_forces, stamp))
        for report in reports:
            self.report(*report)
        self.last_setpoint = sp
        self.cycles += 1


def main(args: list[str] | None = None) -> None:
    """Run the node alone (``python -m cableloop_ros.kinematics_node --ros-args ...``)."""
    from .suite import run_single_node
    run_single_node(KinematicsNode, args)


if __name__ == "__main__":
    main()
