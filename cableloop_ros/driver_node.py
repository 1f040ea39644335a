"""``cableloop_driver``: the MuJoCo simulator standing in for the hardware.

Follows ``/cableloop/slider_setpoints`` (position, extrapolated with the velocity between set-points,
plus the feed-forward force), applies ``/cableloop/disturbance_wrench``, and publishes
``/cableloop/joint_states``, ``/cableloop/cable_tensions``, ``/cableloop/ee_position``,
``/cableloop/markers`` and ``/clock`` (it is the suite's time source). Modes (parameter ``mode``):
``realtime`` (paced to the wall clock), ``fast`` (as fast as the host allows) and ``lockstep``
(no timer: the suite calls :meth:`advance` after each set-point, for reproducible runs).
"""
from __future__ import annotations

import time
from typing import Any

import numpy as np
from rclpy.clock import Clock, ClockType

from cableloop_sim import Mechanism
from cableloop_sim.as_built import as_built_mechanism, load_as_built
from cableloop_sim.physics import Simulator
from cableloop_sim.sensors import Sensors
from msgs_py import topics
from msgs_py.convert import force_array, joint_state, joint_state_arrays, point_stamped, time_msg, time_ns
from msgs_py.markers import cable_marker, marker_array, pulley_markers

from .node_base import CableloopNode, guarded

DEFAULTS = {
    "mode": "realtime",  # realtime | fast | lockstep
    "timestep": -1.0,  # s; negative: the mechanism config's timestep
    "publish_rate": 250.0,  # Hz of simulation time: state topics and /clock
    "marker_rate": 30.0,  # Hz of simulation time
    "frame_id": "world",
    "real_time_factor": 1.0,  # realtime mode: simulated seconds per wall-clock second
    "fast_publish_rate": 20.0,  # Hz of wall-clock time: how often fast mode publishes
    "as_built": "",  # as-built file of the simulated robot ('': the nominal mechanism)
}
MODES = ("realtime", "fast", "lockstep")
CATCH_UP_CHUNKS = 3  # publish periods a real-time tick steps at once when it is late


def catch_up(behind: int) -> int:
    """Publish periods to step in one real-time tick when ``behind`` are due. A small lateness
    is made up at once; a longer stall by half the backlog per tick (at most 50), so that one
    callback never holds the shared executor (and every goal behind it) for long, while the
    backlog still shrinks whenever the host can keep up at all."""
    if behind <= CATCH_UP_CHUNKS:
        return max(behind, 0)
    return min(max(CATCH_UP_CHUNKS, (behind + 1) // 2), 50)


class DriverNode(CableloopNode):
    """The simulated robot. ``self.mech`` is the nominal model (the one the kinematics and
    monitor nodes run, and whose names the topics carry); ``self.robot`` is the robot as built
    (parameter ``as_built``: a file of deviations, :mod:`cableloop_sim.as_built`; or the
    ``robot`` keyword of an in-process suite), which the simulator, its sensors and the markers
    use. Without an as-built description the two are the same object."""

    def __init__(self, *, robot: Mechanism | None = None, **kwargs: Any):
        super().__init__("cableloop_driver", **kwargs)
        p = self.params = self.declare(DEFAULTS)
        if p["mode"] not in MODES:
            raise ValueError(f"cableloop_driver: mode must be one of {MODES}, got {p['mode']!r}")
        m = self.mech
        if robot is None and p["as_built"]:
            robot = as_built_mechanism(m, load_as_built(p["as_built"]))
        self.robot = m if robot is None else robot
        self.sim = Simulator(self.robot, timestep=None if p["timestep"] <= 0 else p["timestep"])
        self.sim.reset(m.home)
        # what the robot's sensors report (their models are part of the robot as built)
        self.sensors = Sensors.from_config(self.robot.config, m.cable_names)
        self.dt = self.sim.timestep
        self.steps_per_publish = max(1, int(round(1.0 / (p["publish_rate"] * self.dt))))
        self.marker_every = max(1, int(round(p["publish_rate"] / p["marker_rate"])))
        self.frame = p["frame_id"]
        self._setpoint: tuple[float, np.ndarray, np.ndarray | None, np.ndarray | None] | None = None
        self.setpoints_received = 0
        self.inputs_received = 0  # disturbances (lock-step suites wait for them)
        self.last_setpoint_stamp = -1
        self.publishes = 0
        self._t0_sim = self.sim.state().time
        self._stamp_ns = int(round(self._t0_sim * 1e9))
        T = topics
        pub = lambda t: self.create_publisher(t.msg_class, t.name, t.qos)  # noqa: E731
        self._pub_js, self._pub_ten, self._pub_ee = pub(T.JOINT_STATES), pub(T.CABLE_TENSIONS), pub(T.EE_POSITION)
        self._pub_mk, self._pub_clock = pub(T.MARKERS), pub(T.CLOCK)
        self.create_subscription(T.SLIDER_SETPOINTS.msg_class, T.SLIDER_SETPOINTS.name, self._on_setpoint, T.SLIDER_SETPOINTS.qos)
        self.create_subscription(T.DISTURBANCE_WRENCH.msg_class, T.DISTURBANCE_WRENCH.name, self._on_disturbance, T.DISTURBANCE_WRENCH.qos)
        self.joint_names = m.actuator_names + m.spring_names + ["ee_x", "ee_y", "ee_z"][: m.dof]
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._wall0: float | None = None
        if p["mode"] == "realtime":
            self.create_timer(self.steps_per_publish * self.dt / p["real_time_factor"], self._realtime_tick, clock=self._steady)
        elif p["mode"] == "fast":
            self.create_timer(0.0, self._fast_tick, clock=self._steady)
        self.publish_state()

    # -- inputs ---------------------------------------------------------------------
    @guarded
    def _on_setpoint(self, msg) -> None:
        arrays = joint_state_arrays(msg, self.mech.actuator_names)
        if arrays.position is None:
            self.report("setpoint", "ERROR", "slider set-point without positions ignored")
            return
        stamp = time_ns(msg.header.stamp)
        self._setpoint = (stamp * 1e-9, arrays.position, arrays.velocity, arrays.effort)
        self.setpoints_received += 1
        self.last_setpoint_stamp = stamp

    @guarded
    def _on_disturbance(self, msg) -> None:
        self.inputs_received += 1
        f = force_array(msg, self.mech.dof)
        self.sim.apply_force(f)
        self.report("disturbance", "OK", f"applying {f.tolist()} N to the end-effector")

    # -- stepping -------------------------------------------------------------------
    def _command(self) -> None:
        if self._setpoint is None:
            return
        t_sp, q, v, f = self._setpoint
        t = self.sim.time
        # the set-point's trajectory at the present time, also before its stamp (a lock-step
        # kinematics cycle may stamp it ahead): a stiff servo turns any lead into force
        ahead = q if v is None else q + v * (t - t_sp)
        self.sim.command(ahead, velocity=v, effort=f)

    def advance(self, seconds: float) -> None:
        """Step the simulation by ``seconds`` (whole publish periods), publishing as it goes."""
        chunks = max(1, int(round(seconds / (self.steps_per_publish * self.dt))))
        for _ in range(chunks):
            self._command()
            self.sim.step(self.steps_per_publish)
            self.publish_state()

    @guarded
    def _realtime_tick(self) -> None:
        now = self._steady.now().nanoseconds * 1e-9
        if self._wall0 is None:
            self._wall0 = now - (self.sim.state().time - self._t0_sim) / self.params["real_time_factor"]
        due = (now - self._wall0) * self.params["real_time_factor"] - (self.sim.state().time - self._t0_sim)
        chunks = int(due / (self.steps_per_publish * self.dt) + 1e-9)
        for _ in range(catch_up(chunks)):
            self._command()
            self.sim.step(self.steps_per_publish)
            self.publish_state()

    @guarded
    def _fast_tick(self) -> None:
        """Free-running physics: step for one publish period of *wall* time, then publish once,
        so the simulation runs as fast as the host allows and topics come at their wall rates."""
        end = time.perf_counter() + 1.0 / self.params["fast_publish_rate"]
        chunk = max(self.steps_per_publish, int(round(0.05 / self.dt)))  # 50 ms of physics per call
        while time.perf_counter() < end:
            self._command()
            self.sim.step(chunk)
        self.publish_state()

    # -- output ---------------------------------------------------------------------
    def sim_time_ns(self) -> int:
        """Simulation time of the latest published state. Safe from any thread: MjData is only
        touched by the executor thread that steps it."""
        return self._stamp_ns

    def publish_state(self) -> None:
        m, st = self.mech, self.sim.state()
        r = self.sensors.read(st)  # encoders, load cells, motion capture (cableloop_sim.sensors)
        stamp = int(round(st.time * 1e9))
        self._stamp_ns = stamp
        self._pub_clock.publish(topics.CLOCK.msg_class(clock=time_msg(stamp)))
        pos = np.concatenate([r.actuator_positions, r.spring_deformations, r.ee_position])
        vel = np.concatenate([r.actuator_velocities, np.zeros(len(m.spring_names)), st.ee_velocity])
        eff = np.concatenate([st.actuator_forces, st.spring_forces, np.zeros(m.dof)])
        self._pub_js.publish(joint_state(self.joint_names, pos, vel, eff, stamp))
        lengths = [st.cable_lengths[n] for n in m.cable_names]
        tensions = r.tensions.tolist()
        self._pub_ten.publish(joint_state(m.cable_names, lengths, None, tensions, stamp))
        self._pub_ee.publish(point_stamped(r.ee_position, self.frame, stamp))
        if self.publishes % self.marker_every == 0:
            self._publish_markers(st, stamp, tensions)
        self.publishes += 1

    def _publish_markers(self, st, stamp: int, tensions: list[float]) -> None:
        """Pulleys as spheres, each cable span P -> first pulley coloured from red (slack) to
        green (at the preload-level tension, twice the slack threshold at least)."""
        m = self.robot  # the pulleys where they are, not where the drawing puts them
        starts, ends, cable = m.span_points(st.ee_position)
        span_tension = np.asarray(tensions)[cable]
        slack = float(m.config["min_tension"])
        taut = max(2 * slack, float(np.median(span_tension)), 1e-6 + slack)
        markers = pulley_markers(ends, self.frame, stamp)
        markers.append(cable_marker(np.stack([starts, ends], axis=1), span_tension, slack, taut, self.frame, stamp))
        self._pub_mk.publish(marker_array(markers))


def main(args: list[str] | None = None) -> None:
    from .suite import run_single_node
    run_single_node(DriverNode, args)


if __name__ == "__main__":
    main()
