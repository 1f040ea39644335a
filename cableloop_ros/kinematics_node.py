"""``cableloop_kinematics``: Cartesian goals in, slider set-points and tension estimates out.

Subscribes ``/cableloop/goal``, ``/cableloop/goal_twist``, ``/cableloop/payload_wrench``; each cycle
(``rate``, default 250 Hz, on the node clock, i.e. simulation time with ``use_sim_time``) publishes
``/cableloop/target``, ``/cableloop/slider_setpoints``, ``/cableloop/tension_estimates`` and
``/cableloop/spring_estimates``. Inputs are applied at the start of the next cycle, so a run is
reproducible from its inputs; each applied input is published on ``/cableloop/applied/...``
stamped with its cycle (the record ``cableloop run --goals BAG`` re-drives from). Statuses
``cableloop_kinematics: goal`` (OK following, WARN rejected/clamped outside the workspace, ERROR
malformed), ``...: teleop``, ``...: payload`` (ERROR malformed, cleared by the next valid one),
``...: mechanism``, ``...: compensation`` (whether the set-points include the cables' elastic
stretch, parameter ``stretch_compensation``; it says so where the family's routing is not known
to the compensation: ``planar_decoupled``), ``...: estimate`` (the state estimate on
``/cableloop/ee_estimate`` and the optional outer loop: :mod:`cableloop_ros.estimate_output`).
"""
from __future__ import annotations

import time
from typing import Any, Mapping

from cableloop_sim.compensation import StretchCompensation
from cableloop_sim.cycles import CycleClock
from cableloop_sim.errors import NotApplicableError
from cableloop_sim.reference import ReferenceGenerator
from cableloop_sim.trajectory import Limits
from msgs_py import topics, wire
from msgs_py.convert import (force_array, point_array, point_stamped, time_ns, twist_linear, twist_stamped,
                             wrench_stamped)
from msgs_py.errors import MessageError

from . import estimate_output
from .lifecycle import ManagedNode
from .node_base import INPUT_LIMIT, CableloopNode, check_magnitude, guarded
from .parameters import Param, ParameterTable

PARAMETERS = ParameterTable("cableloop_kinematics", [
    Param("rate", 250.0, "cycles per second of simulation time", "Hz", 0.0, 1e4, low_open=True),
    Param("max_velocity", 0.2, "largest speed of the reference (goals and teleop)", "m/s", 0.0, 100.0, low_open=True),
    Param("max_acceleration", 1.0, "largest acceleration of the reference", "m/s^2", 0.0, 1e4, low_open=True),
    Param("out_of_workspace", "reject", "a goal outside the workspace is rejected, or clamped to its boundary",
          choices=("reject", "clamp")),
    Param("teleop_timeout", 0.1, "teleop stops this long after the last /cableloop/goal_twist", "s", 0.0, 60.0,
          low_open=True),
    Param("max_payload", 1e4, "largest expected payload accepted on /cableloop/payload_wrench", "N", 0.0,
          float("inf"), low_open=True),
    Param("stretch_compensation", True, "position set-points include every cable's elastic stretch at its planned "
          "tension (EA = cable_stiffness, through the routing); false: rigid inverse kinematics"),
    Param("frame_id", "world", "frame of goals accepted (besides an empty one) and of the published points"),
    Param("cycle_source", "state", "state: a cycle each time the driver's joint states cross a period boundary of "
          "their stamps; timer: a timer on the node clock; external: the suite calls cycle()",
          choices=("state", "timer", "external"), read_only=True),
    *estimate_output.PARAMETERS,
])


class KinematicsNode(CableloopNode, ManagedNode):
    PARAMETERS = PARAMETERS

    def __init__(self, **kwargs: Any):
        super().__init__("cableloop_kinematics", **kwargs)
        p, m = self.params, self.mech
        # the tension floor is the mechanism's min_tension (itself a read-only parameter)
        self.limits = Limits(p["max_velocity"], p["max_acceleration"], m.config["min_tension"])
        self.generator: ReferenceGenerator | None = None  # the model: loaded by the lifecycle's configure
        self._compensation: StretchCompensation | None = None  # built on first use (a MuJoCo model)
        self._compensation_unavailable: str | None = None
        self.period = 1.0 / p["rate"]
        self.clock = CycleClock(int(round(self.period * 1e9)))
        self.frame = p["frame_id"]
        self._pending: list[tuple[str, Any]] = []
        self._goal_in: float | None = None
        self.inputs_received = 0
        self.cycles = 0
        self.last_goal_cycle_ns: int | None = None
        # perf_counter() when the last goal reached its callback and when its set-point was out
        self.last_goal_timing: tuple[float, float] | None = None
        T = topics
        self._pub_target, self._pub_set = self.publisher(T.TARGET), self.publisher(T.SLIDER_SETPOINTS)
        self._pub_ten, self._pub_spr = self.publisher(T.TENSION_ESTIMATES), self.publisher(T.SPRING_ESTIMATES)
        self._pub_applied = {kind: self.publisher(t) for kind, t in
                             (("goal", T.APPLIED_GOAL), ("twist", T.APPLIED_TWIST), ("payload", T.APPLIED_PAYLOAD),
                              ("cmd_vel", T.APPLIED_CMD_VEL), ("path", T.APPLIED_PATH))}
        self.subscribe(T.GOAL, self._on_goal)
        self.subscribe(T.GOAL_TWIST, self._on_twist)
        self.subscribe(T.CMD_VEL, self._on_twist)  # the same teleop as goal_twist, unstamped
        self.subscribe(T.PATH, self._on_path)
        self.subscribe(T.PAYLOAD_WRENCH, self._on_payload)
        self._timer = None
        if p["cycle_source"] == "timer":
            self._timer = self.create_timer(self.period, self.cycle)
        elif p["cycle_source"] == "state":
            # Timers on simulation time fire irregularly when /clock jumps (and /clock is best
            # effort); the driver's reliable state stream keeps the cycles on its time grid.
            self.subscribe(T.JOINT_STATES, self._on_state, raw=True)  # its stamp (and the estimate's encoders when due)
        else:
            self.subscribe(T.JOINT_STATES, lambda data: self.estimation.on_joint_states(data), raw=True)
        self.estimation = estimate_output.EstimateOutput(self)  # /cableloop/ee_estimate and the outer loop
        self.last_setpoint = None
        from .services import add_kinematics_services
        add_kinematics_services(self)  # /cableloop/stop, /cableloop/home
        self.report_mechanism()
        self.init_lifecycle()

    # -- lifecycle (cableloop_ros.lifecycle) ----------------------------------------
    def load_model(self) -> str:
        """configure: the reference generator at home, and the stretch compensation."""
        p = self.params
        self.generator = ReferenceGenerator(self.mech, self.limits, p["out_of_workspace"], p["teleop_timeout"])
        self._apply_compensation()
        self.estimation.configured()  # the outer loop starts again from zero on the new generator
        return f"reference at home {self._here()}, holding; inputs refused until active"

    def start_motion(self) -> str:
        return "taking goals, twists and paths"

    def hold(self) -> str:
        """deactivate: brake to rest within the limits and hold; inputs are refused."""
        self._pending = [item for item in self._pending if item[0] == "payload"]
        t = max(self.clock.stamp(self.stamp_ns()) * 1e-9, self.generator.t or 0.0)
        return self.generator.stop(t) + "; inputs refused until active"

    def release_model(self) -> str:
        self.generator, self._compensation, self._compensation_unavailable = None, None, None
        self.last_setpoint = None
        return "reference generator and compensation released; no set-points"

    def _apply_compensation(self) -> None:
        """Set the generator's stretch compensation from the parameter; status
        ``compensation`` says whether the set-points include the cables' stretch."""
        if not self.params["stretch_compensation"]:
            self.generator.compensation = None
            self.report("compensation", "OK", "stretch compensation off: rigid inverse kinematics")
            return
        if self._compensation is None and self._compensation_unavailable is None:
            try:
                self._compensation = StretchCompensation(self.mech)
            except NotApplicableError as exc:
                self._compensation_unavailable = str(exc)
        if self._compensation is None:
            # OK, not WARN: nothing is wrong with the robot; the set-points are today's rigid ones
            self.generator.compensation = None
            self.report("compensation", "OK", f"stretch compensation not available ({self._compensation_unavailable}): "
                        "rigid inverse kinematics")
            return
        self.generator.compensation = self._compensation
        self.report("compensation", "OK", f"stretch compensation on (EA {self._compensation.cable_stiffness:g} N)")

    # -- parameters -----------------------------------------------------------------
    def apply_parameters(self, changed: Mapping[str, Any]) -> None:
        p = self.params
        if {"max_velocity", "max_acceleration"} & set(changed):
            new = Limits(p["max_velocity"], p["max_acceleration"], self.limits.f_min)
            self.limits.max_velocity, self.limits.max_acceleration = new.max_velocity, new.max_acceleration
        if self.generator is not None and "out_of_workspace" in changed:
            self.generator.out_of_workspace = p["out_of_workspace"]
        if self.generator is not None and "teleop_timeout" in changed:
            self.generator.teleop.timeout = p["teleop_timeout"]
        if self.generator is not None and "stretch_compensation" in changed:
            self._apply_compensation()
        if "frame_id" in changed:
            self.frame = p["frame_id"]
        if set(estimate_output.NAMES) & set(changed):
            self.estimation.apply_parameters(changed)
        if "rate" in changed:
            self.period = 1.0 / p["rate"]
            self.clock.set_period(int(round(self.period * 1e9)))
            if self._timer is not None:
                self.destroy_timer(self._timer)
                self._timer = self.create_timer(self.period, self.cycle)

    # -- inputs: validated on arrival, applied at the next cycle ---------------------
    @guarded("goal", "goal rejected: {error}; keeping the last valid goal", clears=False)
    def _on_goal(self, msg) -> None:
        arrived = time.perf_counter()
        self.inputs_received += 1
        goal = point_array(msg, self.mech.dof, frame_ids=(self.frame, ""))
        check_magnitude("point", goal, INPUT_LIMIT, "m")
        self._pending.append(("goal", goal))
        if self._goal_in is None:  # several goals in one cycle: timed from the first
            self._goal_in = arrived
        if self.params["cycle_source"] != "external":
            # answer at once (an extra cycle, at the present stamp) rather than at the next grid
            # cycle: goal-to-set-point latency is then the planning time, not up to a period
            self.cycle()
            self.last_goal_cycle_ns = self.clock.last_ns

    @guarded("teleop", "twist rejected: {error}")
    def _on_twist(self, msg) -> None:
        """``goal_twist`` (TwistStamped) and ``cmd_vel`` (Twist, no header: frame ``world``)."""
        self.inputs_received += 1
        stamped = hasattr(msg, "header")
        if stamped:
            self._check_frame(msg)
        v = twist_linear(msg, self.mech.dof)
        check_magnitude("twist.linear", v, INPUT_LIMIT, "m/s")
        self._pending.append(("twist" if stamped else "cmd_vel", v))

    @guarded("path", "path rejected: {error}", clears=False)
    def _on_path(self, msg) -> None:
        self.inputs_received += 1
        from .path_input import path_input
        self._pending.append(("path", path_input(msg, self.mech.dof, self.frame)))

    @guarded("payload", "payload rejected: {error}; keeping the present payload")
    def _on_payload(self, msg) -> None:
        self.inputs_received += 1
        self._check_frame(msg)
        f = force_array(msg, self.mech.dof)
        check_magnitude("wrench.force", f, self.params["max_payload"], "N")  # max_payload
        self._pending.append(("payload", f))

    def _check_frame(self, msg) -> None:
        if msg.header.frame_id not in (self.frame, ""):
            raise MessageError(f"header.frame_id is {msg.header.frame_id!r}; accepted: {(self.frame, '')}")

    def _here(self) -> str:
        return "(" + ", ".join(f"{x:.4g}" for x in self.generator.p) + ")"

    def _apply_inputs(self, t: float, stamp: int) -> list[tuple]:
        """Apply queued inputs, each recorded on its ``/cableloop/applied/...`` topic with the
        cycle stamp; returns the statuses to report (after the set-points are out). Inactive, the
        motion inputs are refused (the payload, a fact about the robot, is kept)."""
        pending, self._pending = self._pending, []
        reports: list[tuple] = []
        if not self.active and any(kind != "payload" for kind, _ in pending):
            kinds = sorted({kind for kind, _ in pending if kind != "payload"})
            reports.append(("lifecycle", "WARN", f"{', '.join(kinds)} refused: {self.inactive_reason()}"))
            pending = [item for item in pending if item[0] == "payload"]
        for kind, value in pending:
            if kind == "payload":
                self.generator.set_payload(value)
                self._pub_applied[kind].publish(wrench_stamped(value, self.frame, stamp))
                reports.append(("payload", "OK", f"expected payload {value.tolist()} N"))
            elif kind in ("twist", "cmd_vel"):
                self.generator.set_twist(value, t)
                self._pub_applied[kind].publish(twist_stamped(value, self.frame, stamp))
            elif kind == "path":
                from .path_input import apply_path
                reports.append(apply_path(self, value, t, stamp))
            else:
                res = self.generator.set_goal(value, t)
                self._pub_applied[kind].publish(point_stamped(value, self.frame, stamp))
                values = {"goal": value.tolist(), "target": res.goal.tolist(), "cycle_ns": stamp}
                if res.rejection is not None and res.rejection.slack_cables:
                    values["slack_cables"] = " ".join(res.rejection.slack_cables)
                if res.rejection is not None and res.rejection.where is not None:
                    values["where"] = res.rejection.where.tolist()
                if res.rejection is not None and res.rejection.limit:
                    values["limit"] = res.rejection.limit  # the first limit the goal breaks (feasibility rule)
                level = "OK" if res.accepted and not res.clamped else "WARN"
                reports.append(("goal", level, res.message, values))
        return reports

    def _on_state(self, data) -> None:
        due = self.clock.due(wire.stamp_ns_of(data) if isinstance(data, bytes) else time_ns(data.header.stamp))
        if due is not None:
            self.cycle(now_ns=due)
        self.estimation.on_joint_states(data)

    # -- cycle ----------------------------------------------------------------------
    @guarded("cycle")
    def cycle(self, now_ns: int | None = None) -> None:
        """Apply pending inputs, advance the reference, publish target, set-points and estimates."""
        if self.generator is None:  # unconfigured: no model, no set-points
            self._pending, self._goal_in = [], None
            return
        stamp = self.clock.stamp(self.stamp_ns() if now_ns is None else now_ns)
        t = stamp * 1e-9
        goal_in, self._goal_in = self._goal_in, None  # cleared even if this cycle fails
        reports = self._apply_inputs(t, stamp)
        was_stopped = self.generator.teleop.stopped_at_boundary
        sp = self.generator.update(t, self.period)
        stopped = self.generator.teleop.stopped_at_boundary
        if stopped and not was_stopped:
            reports.append(("teleop", "WARN", f"teleop braked at the workspace boundary near {self._here()}"))
        elif was_stopped and not stopped and self.status_level("teleop") == "WARN":
            reports.append(("teleop", "OK", f"teleop free of the workspace boundary at {self._here()}"))
        m = self.mech
        # CDR bytes written directly (msgs_py.wire): rclpy message objects cost ~0.1 ms each
        self._pub_set.publish(wire.encode_joint_state(m.actuator_names, sp.actuator_positions, sp.actuator_velocities,
                                                      sp.actuator_forces, stamp))  # first: the driver waits for it
        if goal_in is not None:
            self.last_goal_timing = (goal_in, time.perf_counter())
        self._pub_target.publish(wire.encode_point_stamped(sp.position, self.frame, stamp))
        self._pub_ten.publish(wire.encode_joint_state(m.cable_names, sp.cable_lengths, None, sp.tensions, stamp))
        if m.spring_names:
            self._pub_spr.publish(wire.encode_joint_state(m.spring_names, sp.spring_deformations, None,
                                                          sp.spring_forces, stamp))
        for report in reports:
            self.report(*report, always=report[0] in ("goal", "path"))
        self.flush_statuses()
        self.last_setpoint = sp
        self.cycles += 1


def main(args: list[str] | None = None) -> None:
    """Run the node alone (``python -m cableloop_ros.kinematics_node --ros-args ...``)."""
    from .spin import run_single_node
    run_single_node(KinematicsNode, args)


if __name__ == "__main__":
    main()
