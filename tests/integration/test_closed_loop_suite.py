"""The ROS-free closed loop (:mod:`cableloop_sim.closed_loop`, what campaigns run on their workers)
against the lock-step suite on the same run: a sampled as-built robot driven by the nominal
model along a goal file and a circle. The suite is driven as ``cableloop run --fast`` drives it
(goal feeder in a before-cycle hook, the run probe feeding the run summary); both must give the
same tracking error and the same slack verdict, sample for sample."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from cableloop_sim.as_built import as_built_mechanism, parse_as_built
from cableloop_sim.closed_loop import run_closed_loop
from cableloop_sim.goal_sources import CircleSource, ScheduleSource

AS_BUILT = {"pulley_offsets": {"A1": [0.004, -0.002], "B2": [-0.003, 0.001]}, "cable_stiffness": 1.6e4,
            "preload": 36.0}


def suite_run(domain_id, source, duration):
    from cableloop_ros.feeder import GoalFeeder
    from cableloop_ros.probe import RunProbe
    from cableloop_ros.suite import Suite, SuiteConfig
    from cableloop_ros.summary import RunStats

    suite = Suite(SuiteConfig(nodes=["kinematics", "driver", "monitor"], mechanism="planar_symmetric",
                              mode="lockstep", domain_id=domain_id, as_built=AS_BUILT))
    nominal = suite.mech
    suite.start()
    try:
        feeder = GoalFeeder(source, nominal.dof, timer=False, context=suite.context)
        stats = RunStats(nominal, suite["monitor"].slack.rule)
        probe = RunProbe(stats, context=suite.context)
        suite.add_node(feeder)
        suite.add_node(probe)
        suite.before_cycle(feeder.hook(suite))
        while suite.sim_time_ns * 1e-9 < duration:
            suite.advance(min(0.2, duration - suite.sim_time_ns * 1e-9))
        suite.drain(0.1)
        probe.close()
        return stats.summary(), suite["driver"].robot
    finally:
        suite.stop()


@pytest.mark.parametrize("kind", ["goals", "circle"])
def test_the_ros_free_loop_agrees_with_the_lock_step_suite(domain_id, kind):
    nominal = load_mechanism("planar_symmetric")
    robot = as_built_mechanism(nominal, parse_as_built(AS_BUILT))

    def source():
        if kind == "goals":
            return ScheduleSource([(0.0, np.array([0.06, 0.03])), (0.6, np.array([-0.04, 0.05]))])
        return CircleSource(nominal, 0.12, laps=0.1)

    duration = 1.4 if kind == "goals" else source().end + 0.2
    summary, simulated = suite_run(domain_id, source(), duration)
    assert simulated.config.to_dict() == robot.config.to_dict()  # the suite simulated the same robot
    loop = run_closed_loop(nominal, robot, source(), duration)
    # the as-built robot tracks visibly worse than it would if the model were right: not a trivial run
    assert loop.tracking_max > 1e-4
    # same samples, same error (the suite may judge one sample more or less at the ends)
    np.testing.assert_allclose(loop.tracking_max, summary.tracking_max, rtol=1e-6)
    np.testing.assert_allclose(loop.tracking_rms, summary.tracking_rms, rtol=2e-2)
    np.testing.assert_allclose(loop.min_tension, summary.min_tension, rtol=1e-6)
    assert [(e.cable, e.start) for e in loop.slack_events] == [(e.cable, e.start) for e in summary.slack_events]
