"""The suite's closed loop without ROS: a goal source, the kinematics node's reference and
set-points, the simulated robot and its sensors, stepped in lock-step in one process.

Each cycle at simulation time t (period 1/``rate``), as ``cableloop run --fast`` (the lock-step
suite, :meth:`cableloop_ros.suite.Suite.cycle`) does it:

1. the goal source is polled at t with the target of the previous cycle (what the suite's goal
   feeder has heard), and its goals and twists are applied to the reference at t;
2. the reference generator (:class:`~cableloop_sim.reference.ReferenceGenerator`, the kinematics
   node's library) of the *controller's model* gives the target and the set-points: the nominal
   inverse kinematics with the stretch compensation (:class:`~cableloop_sim.compensation.StretchCompensation`),
   J v and the feed-forward force;
3. the simulator of the *robot* (the MuJoCo model of an as-built config) follows the set-points
   for one period in chunks of 1/``publish_rate`` and its sensors are read after each chunk
   (:class:`~cableloop_sim.sensors.Sensors`, the driver's).

The tracking error of a measured sample is its distance to the target of its time (linear between
the two latest targets, as the run summary judges it), and slack is the monitor's rule
(:class:`~cableloop_sim.supervision.SlackRule` through :class:`~cableloop_sim.supervision.SlackTracker`)
on the measured tensions. Campaigns run this on their workers (no ROS domain, no executor, no
discovery); ``tests/integration/test_closed_loop_suite.py`` checks it against the lock-step suite.

If MuJoCo diverges the run stops there (``diverged_at``): the driver would put the robot back at
home and carry on, which is no longer the trajectory asked for.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .compensation import StretchCompensation
from .errors import NotApplicableError, SolverError
from .mechanism import Mechanism
from .reference import ReferenceGenerator
from .sensors import Sensors
from .supervision import SlackEvent, SlackRule, SlackTracker, TrackingStats
from .trajectory import Limits

#: The suite's defaults (config/params/suite.yaml): kinematics rate, driver publish rate (Hz),
#: the reference's limits and the goal speed of ``cableloop run`` (60 % of max_velocity).
RATE = 250.0
PUBLISH_RATE = 250.0
MAX_VELOCITY = 0.2
MAX_ACCELERATION = 1.0
#: The driver's bound on how far a set-point is extrapolated with its velocity (s).
EXTRAPOLATE_AT_MOST = 0.1


@dataclass
class LoopResult:
    """What one closed-loop run gave (simulation seconds; metres; newtons)."""

    duration: float
    tracking_rms: float
    tracking_max: float
    final_error: float
    min_tension: float
    min_tension_cable: str
    slack_events: list[SlackEvent]
    diverged_at: float | None = None
    cycles: int = 0
    # time series, with record=True: targets (cycle times) and measurements (state times)
    series: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def slack(self) -> bool:
        return bool(self.slack_events)


def run_closed_loop(model: Mechanism, robot: Mechanism | None, source: Any, duration: float, *,
                    rate: float = RATE, publish_rate: float = PUBLISH_RATE,
                    limits: Limits | None = None, compensation: bool = True,
                    slack_rule: SlackRule | None = None, record: bool = False) -> LoopResult:
    """Drive ``robot`` (None: the model itself) with the set-points of ``model`` following
    ``source`` (a goal source, :mod:`cableloop_sim.goal_sources`) for ``duration`` seconds of
    simulation; see the module docstring. ``limits`` default to the suite's, with the model's
    ``min_tension`` as the tension floor; ``slack_rule`` to the monitor's default for the model."""
    from .physics import Simulator

    robot = model if robot is None else robot
    limits = limits or Limits(MAX_VELOCITY, MAX_ACCELERATION, float(model.config["min_tension"]))
    rule = slack_rule or SlackRule.for_mechanism(model)
    generator = ReferenceGenerator(model, limits)
    if compensation:
        try:
            generator.compensation = StretchCompensation(model)
        except NotApplicableError:
            pass  # the kinematics node then runs the rigid inverse kinematics too
    sim = Simulator(robot, timestep=float(model.config["timestep"]))
    sim.reset(model.home)
    sensors = Sensors.from_config(robot.config, list(model.cable_names))
    steps = max(1, int(round(1.0 / (publish_rate * sim.timestep))))
    chunks = max(1, int(round((1.0 / rate) / (steps * sim.timestep))))
    period = 1.0 / rate
    tracking, slack = TrackingStats(), SlackTracker(model.cable_names, rule)
    rec: dict[str, list] = {"target_t": [], "target": [], "measured_t": [], "measured": [], "tensions": []}

    def read() -> float:
        st = sim.state()
        r = sensors.read(st)
        t = int(round(st.time * 1e9)) * 1e-9  # the driver's stamp
        tracking.measured(t, np.array(r.ee_position, dtype=float))
        tensions = np.asarray(r.tensions, dtype=float)
        slack.update(t, dict(zip(model.cable_names, tensions)))
        if record:
            rec["measured_t"].append(t)
            rec["measured"].append(np.array(r.ee_position, dtype=float))
            rec["tensions"].append(tensions)
        return t

    t = read()
    last_target: np.ndarray | None = None
    cycles = 0
    diverged = None
    while t < duration - 1e-12:
        for item in source.poll(t, last_target):
            if item[0] == "goal":
                generator.set_goal(item[1], t)
            elif item[0] == "twist":
                generator.set_twist(item[1], t)
        sp = generator.update(t, period)
        last_target = sp.position.copy()
        tracking.target(t, last_target)
        if record:
            rec["target_t"].append(t)
            rec["target"].append(last_target)
        t_sp = t
        try:
            for _ in range(chunks):
                # the driver's command: the set-point's trajectory at the present time (bounded lead)
                lead = min(max(sim.time - t_sp, -EXTRAPOLATE_AT_MOST), EXTRAPOLATE_AT_MOST)
                sim.command(sp.actuator_positions + sp.actuator_velocities * lead,
                            velocity=sp.actuator_velocities, effort=sp.actuator_forces)
                sim.step(steps)
                t = read()
        except SolverError:
            diverged = float(sim.time)
            break
        cycles += 1
    tracking.flush()
    low = slack.lowest
    series = {k: np.asarray(v, dtype=float) for k, v in rec.items()} if record else {}
    return LoopResult(t, tracking.rms, tracking.max, tracking.final,
                      float("nan") if low is None else float(low[1]), "-" if low is None else low[0],
                      list(slack.events), diverged, cycles, series)


__all__ = ["LoopResult", "run_closed_loop"]
