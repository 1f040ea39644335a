"""``cableloop_driver``: the MuJoCo simulator standing in for the hardware.

Follows ``/cableloop/slider_setpoints`` (position, extrapolated with the velocity between set-points,
plus the feed-forward force), applies ``/cableloop/disturbance_wrench`` (each applied force is
recorded on ``/cableloop/applied/disturbance_wrench``), and publishes ``/cableloop/joint_states``,
``/cableloop/cable_tensions``, ``/cableloop/ee_position``, ``/cableloop/markers`` and ``/clock``
(it is the suite's time source). Modes (parameter ``mode``): ``realtime`` (paced to the wall
clock), ``fast`` (as fast as the host allows) and ``lockstep`` (no timer: the suite calls
:meth:`advance` after each set-point, for reproducible runs).

The physics keeps running whatever the robot does: every topic is computed for any pose (outside
the footprint too), and if MuJoCo diverges the robot is put back at home (status ``simulation``
ERROR) with the clock running on. Statuses: ``setpoint``, ``disturbance`` (ERROR for a malformed
or too large input, cleared by the next valid one), ``simulation``, ``mechanism``.
"""
from __future__ import annotations

import time
from typing import Any, Mapping

import numpy as np

from cableloop_sim import ConfigError, Mechanism, SolverError
from cableloop_sim.as_built import as_built_mechanism, load_as_built
# Longest a set-point is extrapolated with its velocity (s): one bound for the driver and the ROS-free loop
from cableloop_sim.closed_loop import EXTRAPOLATE_AT_MOST
from cableloop_sim.physics import Simulator
from cableloop_sim.sensors import Sensors
from msgs_py import topics, wire
from msgs_py.convert import force_array, joint_state_arrays, time_msg, time_ns, wrench_stamped
from msgs_py.errors import MessageError
from msgs_py.markers import cable_marker, marker_array, pulley_markers

from .lifecycle import ManagedNode
from .node_base import CableloopNode, check_magnitude, guarded
from .services import rejoin
from .parameters import Param, ParameterTable, ordered

PARAMETERS = ParameterTable("cableloop_driver", [
    Param("mode", "realtime", "realtime (paced to the wall clock), fast (free-running) or lockstep (the suite "
          "steps it)", choices=("realtime", "fast", "lockstep"), read_only=True),
    Param("publish_rate", 250.0, "rate of the state topics and /clock, in simulation time", "Hz", 0.0, 1e5, low_open=True),
    Param("marker_rate", 30.0, "rate of /cableloop/markers, in simulation time", "Hz", 0.0, 1e5, low_open=True),
    Param("frame_id", "world", "frame of the published positions and markers"),
    Param("real_time_factor", 1.0, "realtime mode: simulated seconds per wall-clock second", "", 0.0, 1000.0, low_open=True),
    Param("max_setpoint_lag", 0.025, "realtime mode: the simulated robot holds its clock while its last set-point "
          "arrived longer ago than this in simulated time, so that a controller that cannot keep up slows the "
          "simulation (the monitor's driver status WARNs with the achieved real-time factor) instead of leaving "
          "the stiff servos on stale set-points; 0: never holds, as hardware", "s", 0.0, 10.0),
    Param("fast_publish_rate", 20.0, "fast mode: how often the state is published, in wall-clock time", "Hz",
          0.0, 1e4, low_open=True),
    Param("max_disturbance", 1e4, "largest disturbance force accepted; a larger one is refused as an input error "
          "(it would only make the simulation diverge)", "N", 0.0, float("inf"), low_open=True),
    Param("as_built", "", "as-built file of the simulated robot (cableloop_sim.as_built); empty: the nominal "
          "mechanism", read_only=True),
], relations=(ordered("marker_rate", "publish_rate", "Hz"),))
#: Largest set-point value accepted (m, m/s, N): a larger one is malformed, not a command (and
#: could only overflow the servo law).
SETPOINT_LIMIT = 1e6
#: A set-point stamp within this of the simulated time (s) is on the robot's clock (see _on_setpoint).
STAMP_ON_OUR_CLOCK = 1.0
CATCH_UP_CHUNKS = 3  # publish periods a real-time tick steps at once when it is late
RECOVERED_AFTER = 1.0  # s of simulation without divergence before ``simulation`` is OK again


def catch_up(behind: int) -> int:
    """Publish periods to step in one real-time tick when ``behind`` are due. A small lateness
    is made up at once; a longer stall by half the backlog per tick (at most 50), so that one
    callback never holds the shared executor (and every goal behind it) for long, while the
    backlog still shrinks whenever the host can keep up at all."""
    if behind <= CATCH_UP_CHUNKS:
        return max(behind, 0)
    return min(max(CATCH_UP_CHUNKS, (behind + 1) // 2), 50)


class DriverNode(CableloopNode, ManagedNode):
    """The simulated robot. ``self.mech`` is the nominal model (the one the kinematics and
    monitor nodes run, and whose names the topics carry); ``self.robot`` is the robot as built
    (parameter ``as_built``: a file of deviations, :mod:`cableloop_sim.as_built`; or the
    ``robot`` keyword of an in-process suite), which the simulator, its sensors and the markers
    use. Without an as-built description the two are the same object."""

    PARAMETERS = PARAMETERS

    def __init__(self, *, robot: Mechanism | None = None, **kwargs: Any):
        super().__init__("cableloop_driver", **kwargs)
        p, m = self.params, self.mech
        if robot is None and p["as_built"]:  # checked here: a node never starts with a robot it cannot build
            robot = as_built_mechanism(m, load_as_built(p["as_built"]))
        self.robot = m if robot is None else robot
        self.sim: Simulator | None = None  # the model: loaded by the lifecycle's configure
        self.dt = float(m.config["timestep"])
        self.check_parameters(p)
        self._rates(p)
        self._setpoint: tuple[float, np.ndarray, np.ndarray | None, np.ndarray | None] | None = None
        self.setpoints_received = 0  # valid ones
        self.setpoint_messages = 0  # all
        self.inputs_received = 0  # disturbances (lock-step suites wait for them)
        self.last_setpoint_stamp = -1
        self._setpoint_arrived: float | None = None  # simulated time the last set-point answers
        self.clock_holds = 0  # real-time ticks the clock was held for a set-point (max_setpoint_lag)
        self.publishes = 0
        self._diverged_at: float | None = None
        self._t0_sim = 0.0
        self._stamp_ns = 0
        T = topics
        self._pub_js, self._pub_ten, self._pub_ee = self.publisher(T.JOINT_STATES), self.publisher(T.CABLE_TENSIONS), \
            self.publisher(T.EE_POSITION)
        self._pub_mk, self._pub_clock = self.publisher(T.MARKERS), self.publisher(T.CLOCK)
        self._pub_applied = self.publisher(T.APPLIED_DISTURBANCE)
        self._decode_setpoint = wire.JointStateDecoder()
        self.subscribe(T.SLIDER_SETPOINTS, self._on_setpoint, raw=True)
        self.subscribe(T.DISTURBANCE_WRENCH, self._on_disturbance)
        self.joint_names = m.actuator_names + m.spring_names + ["ee_x", "ee_y", "ee_z"][: m.dof]
        self.actuators_enabled = True  # /cableloop/enable: false releases them (no actuator force)
        self.rejoin_from = None  # (time, actuator positions) of the last enable
        from .services import add_driver_services
        add_driver_services(self)
        self._wall0: float | None = None
        self._pulley_cache: tuple | None = None
        self._timer = None
        self._report_pacing()
        self.following = False  # set-points followed (active), else the servos hold
        self._held_at: float | None = None  # when the last deactivate began holding
        self.report_mechanism()
        self.init_lifecycle()

    # -- lifecycle (cableloop_ros.lifecycle) ----------------------------------------
    def load_model(self) -> str:
        """configure: the simulated robot (as built, if given), at home, its clock running."""
        m = self.mech
        self.sim = Simulator(self.robot, timestep=self.dt)
        self.sim.reset(m.home)
        # what the robot's sensors report (their models are part of the robot as built)
        self.sensors = Sensors.from_config(self.robot.config, m.cable_names)
        self._t0_sim = self.sim.time
        self._stamp_ns = int(round(self._t0_sim * 1e9))
        self._wall0 = None
        self._start_timer()
        self.report("simulation", "OK", f"{m.name} at home, time step {self.dt:g} s")
        self.publish_state()
        return f"{self.robot.name} simulated at home (MuJoCo, time step {self.dt:g} s), holding"

    def start_motion(self) -> str:
        """activate: follow the set-points (from where the servos hold, smoothly)."""
        if self._held_at is not None:  # re-activated: from the held pose back to the set-points
            self.rejoin_from = (self.sim.time, self.sim.state().actuator_positions.copy())
        self.following, self._held_at = True, None
        return "following /cableloop/slider_setpoints"

    def hold(self) -> str:
        """deactivate: the servos hold the present actuator positions; set-points are ignored."""
        self.following, self._held_at = False, self.sim.time
        if self.actuators_enabled:
            self.sim.command(self.sim.state().actuator_positions)
        return "holding the present position; set-points ignored"

    def release_model(self) -> str:
        """cleanup: stop the simulation and release it."""
        if self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = None
        self.sim, self.sensors, self._setpoint = None, None, None
        self.report("simulation", "WARN", "no simulation (the driver is unconfigured)")
        return "simulation released"

    # -- parameters -----------------------------------------------------------------
    def check_parameters(self, proposed: Mapping[str, Any]) -> None:
        if proposed["publish_rate"] * self.dt > 1.0 + 1e-9:
            raise ConfigError(f"cableloop_driver: parameter 'publish_rate' ({proposed['publish_rate']:g} Hz) exceeds "
                              f"the simulation rate 1/timestep = {1.0 / self.dt:g} Hz")

    def _rates(self, p: Mapping[str, Any]) -> None:
        self.steps_per_publish = max(1, int(round(1.0 / (p["publish_rate"] * self.dt))))
        self.marker_every = max(1, int(round(p["publish_rate"] / p["marker_rate"])))
        self.frame = p["frame_id"]

    def _report_pacing(self) -> None:
        """Status ``pacing``: the mode and real-time factor the monitor judges the achieved pace
        against (its ``driver`` status WARNs with the achieved factor when it falls behind)."""
        mode, rtf = self.params["mode"], self.params["real_time_factor"]
        text = f"paced to the wall clock at {rtf:g}x" if mode == "realtime" else f"{mode}: not paced to the wall clock"
        self.report("pacing", "OK", text, {"mode": mode, "real_time_factor": rtf})

    def _start_timer(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = None
        mode = self.params["mode"]
        if mode == "realtime":
            self._timer = self.create_timer(self.steps_per_publish * self.dt / self.params["real_time_factor"],
                                            self._realtime_tick, clock=self._steady)
        elif mode == "fast":
            self._timer = self.create_timer(0.0, self._fast_tick, clock=self._steady)

    def apply_parameters(self, changed: Mapping[str, Any]) -> None:
        self._rates(self.params)
        if {"publish_rate", "real_time_factor"} & set(changed):
            if self.sim is not None:  # unconfigured: the timer starts at configure
                self._wall0 = None  # re-anchor the pacing at the present simulation time
                self._start_timer()
            self._report_pacing()

    # -- inputs ---------------------------------------------------------------------
    @guarded("setpoint", "slider set-point rejected: {error}")
    def _on_setpoint(self, data) -> None:
        self.setpoint_messages += 1
        msg = self._decode_setpoint(data) if isinstance(data, bytes) else data
        arrays = joint_state_arrays(msg, self.mech.actuator_names)
        if arrays.position is None:
            raise MessageError("position: a slider set-point needs positions")
        for field in arrays._fields:  # every joint of the message, as for finiteness
            values = np.asarray(getattr(msg, field), dtype=float)
            if values.size and np.abs(values).max() > SETPOINT_LIMIT:
                k = int(np.argmax(np.abs(values)))
                raise MessageError(f"{field}[{k}] = {values[k]:g} is beyond +-{SETPOINT_LIMIT:g} (not a set-point of this robot)")
        stamp = time_ns(msg.header.stamp)
        self._setpoint = (stamp * 1e-9, arrays.position, arrays.velocity, arrays.effort)
        self.setpoints_received += 1
        self.last_setpoint_stamp = stamp
        # the simulated time the set-point answers: its stamp when that is on this robot's clock
        # (the kinematics node stamps each one with the state it answers, so one computed from a
        # queued, older state counts as late), else (unstamped, wall-clock or far-off stamps) its arrival
        t_sp, now = stamp * 1e-9, self.sim.time
        self._setpoint_arrived = t_sp if stamp > 0 and abs(t_sp - now) <= STAMP_ON_OUR_CLOCK else now

    @guarded("disturbance", "disturbance rejected: {error}; keeping the present force")
    def _on_disturbance(self, msg) -> None:
        self.inputs_received += 1
        if msg.header.frame_id not in (self.frame, ""):
            raise MessageError(f"header.frame_id is {msg.header.frame_id!r}; accepted: {(self.frame, '')}")
        f = force_array(msg, self.mech.dof)
        check_magnitude("wrench.force", f, self.params["max_disturbance"], "N")  # max_disturbance
        if self.sim is None:
            raise MessageError("the driver is unconfigured: no simulated robot to push")
        self.sim.apply_force(f)
        self._pub_applied.publish(wrench_stamped(f, self.frame, int(round(self.sim.time * 1e9))))
        self.report("disturbance", "OK", f"applying {f.tolist()} N to the end-effector", always=True)

    # -- stepping -------------------------------------------------------------------
    def _command(self) -> None:
        if self._setpoint is None or not self.actuators_enabled or not self.following:
            return
        t_sp, q, v, f = self._setpoint
        t = self.sim.time
        # the set-point's trajectory at the present time, also before its stamp (a lock-step
        # kinematics cycle may stamp it ahead): a stiff servo turns any lead into force. Bounded
        # both ways: a stale or oddly stamped set-point is held, not run away with.
        lead = min(max(t - t_sp, -EXTRAPOLATE_AT_MOST), EXTRAPOLATE_AT_MOST)
        ahead = q if v is None else q + v * lead
        if self.rejoin_from is not None:  # re-enabled: back to the set-points smoothly
            ahead = rejoin(self, ahead, t)
        self.sim.command(ahead, velocity=v, effort=f)

    def _step(self, n: int) -> None:
        """``n`` physics steps. If MuJoCo diverges (it resets its state), the robot is put back
        at home without the disturbance, at the time the step would have reached: the clock
        never jumps back and the suite keeps running."""
        t_end = self.sim.time + n * self.dt
        try:
            self.sim.step(n)
        except SolverError as exc:
            self.sim.apply_force(np.zeros(self.mech.dof))
            self.sim.reset(self.mech.home)
            self.sim.data.time = t_end
            self.sim.forward()
            self._diverged_at = t_end
            self.report("simulation", "ERROR", f"{exc}: the robot was put back at home and the disturbance removed")

    def _run(self, chunks: int) -> None:
        for _ in range(chunks):
            self._command()
            self._step(self.steps_per_publish)
            self.publish_state()

    def advance(self, seconds: float) -> None:
        """Step the simulation by ``seconds`` (whole publish periods), publishing as it goes."""
        if self.sim is None:
            raise SolverError("the driver is unconfigured: no simulation to advance (configure it first)")
        self._run(max(1, int(round(seconds / (self.steps_per_publish * self.dt)))))

    @guarded("simulation")
    def _realtime_tick(self) -> None:
        now = self._steady.now().nanoseconds * 1e-9
        rtf = self.params["real_time_factor"]
        if self._wall0 is None:
            self._wall0 = now - (self.sim.time - self._t0_sim) / rtf
        due = (now - self._wall0) * rtf - (self.sim.time - self._t0_sim)
        for _ in range(catch_up(int(due / (self.steps_per_publish * self.dt) + 1e-9))):
            if self._waiting_for_setpoint():
                # the controller is behind: hold the clock rather than run the stiff servos on a
                # stale set-point (a 50 ms lag at 0.1 m/s is 5 mm of error and, at kp = 1e6 N/m,
                # kilonewtons); pace on from here once it answers, with no burst to catch up
                self._wall0 = None
                self.clock_holds += 1
                break
            self._run(1)

    def _waiting_for_setpoint(self) -> bool:
        """Whether the last set-point answers a time ``max_setpoint_lag`` or more of simulated
        time ago (never before the first set-point, nor with the parameter 0: a robot with no
        controller yet, or one paced like hardware, runs on)."""
        lag = self.params["max_setpoint_lag"]
        return lag > 0 and self._setpoint_arrived is not None and self.sim.time - self._setpoint_arrived >= lag - 1e-12

    @guarded("simulation")
    def _fast_tick(self) -> None:
        """Free-running physics: step for one publish period of *wall* time, then publish once,
        so the simulation runs as fast as the host allows and topics come at their wall rates."""
        end = time.perf_counter() + 1.0 / self.params["fast_publish_rate"]
        chunk = max(self.steps_per_publish, int(round(0.05 / self.dt)))  # 50 ms of physics per call
        while time.perf_counter() < end:
            self._command()
            self._step(chunk)
        self.publish_state()

    # -- output ---------------------------------------------------------------------
    def stamp_ns(self) -> int:
        """The driver's statuses are stamped with simulation time too (it is the clock)."""
        return getattr(self, "_stamp_ns", 0)

    def sim_time_ns(self) -> int:
        """Simulation time of the latest published state. Safe from any thread: MjData is only
        touched by the executor thread that steps it."""
        return self._stamp_ns

    def publish_state(self) -> None:
        m, st = self.mech, self.sim.state()
        r = self.sensors.read(st)  # encoders, load cells, motion capture (cableloop_sim.sensors)
        stamp = int(round(st.time * 1e9))
        self._stamp_ns = stamp
        # CDR bytes written directly (msgs_py.wire): building rclpy messages cost more than the physics
        self._pub_clock.publish(wire.encode_clock(stamp))
        pos = np.concatenate([r.actuator_positions, r.spring_deformations, r.ee_position])
        vel = np.concatenate([r.actuator_velocities, np.zeros(len(m.spring_names)), st.ee_velocity])
        eff = np.concatenate([st.actuator_forces, st.spring_forces, np.zeros(m.dof)])
        self._pub_js.publish(wire.encode_joint_state(self.joint_names, pos, vel, eff, stamp))
        lengths = [st.cable_lengths[n] for n in m.cable_names]
        tensions = r.tensions.tolist()
        self._pub_ten.publish(wire.encode_joint_state(m.cable_names, lengths, None, tensions, stamp))
        self._pub_ee.publish(wire.encode_point_stamped(r.ee_position, self.frame, stamp))
        if self.publishes % self.marker_every == 0:
            self._publish_markers(st, stamp, tensions)
        self.publishes += 1
        if self._diverged_at is not None and st.time - self._diverged_at >= RECOVERED_AFTER:
            self._diverged_at = None
            self.report("simulation", "OK", f"running again since the reset at home ({RECOVERED_AFTER:g} s without divergence)")
        self.flush_statuses()

    def _publish_markers(self, st, stamp: int, tensions: list[float]) -> None:
        """Pulleys as spheres, each cable span P -> first pulley coloured from red (slack) to
        green (at the preload-level tension, twice the slack threshold at least). Drawn wherever
        the end-effector is, outside the footprint too."""
        m = self.robot  # the pulleys where they are, not where the drawing puts them
        starts, ends, cable = m.span_points(st.ee_position)
        span_tension = np.asarray(tensions)[cable]
        slack = float(m.config["min_tension"])
        taut = max(2 * slack, float(np.median(span_tension)), 1e-6 + slack)
        markers = self._pulley_markers(ends, stamp)
        markers.append(cable_marker(np.stack([starts, ends], axis=1), span_tension, slack, taut, self.frame, stamp))
        self._pub_mk.publish(marker_array(markers))

    def _pulley_markers(self, ends: np.ndarray, stamp: int) -> list:
        """The pulley spheres: built again only when a pulley moved (on a slider or carriage)
        or the frame changed; otherwise the same markers with the new stamp (building a Marker
        costs ~0.3 ms here, a cycle's budget is 4 ms)."""
        cached = self._pulley_cache
        if cached is None or cached[0] != self.frame or not np.array_equal(cached[1], ends):
            cached = self._pulley_cache = (self.frame, np.array(ends), pulley_markers(ends, self.frame, stamp))
        t = time_msg(stamp)
        for marker in cached[2]:
            marker.header.stamp = t
        return list(cached[2])


def main(args: list[str] | None = None) -> None:
    from .spin import run_single_node
    run_single_node(DriverNode, args)


if __name__ == "__main__":
    main()
