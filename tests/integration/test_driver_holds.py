"""A controller that cannot keep up slows the simulated robot instead of leaving its stiff
servos on stale set-points (driver parameter ``max_setpoint_lag``; issue 15 target 1).

Found on main: with the kinematics node taking ~8 ms per 4 ms cycle (a loaded 2-core host), the
driver ran on alone; the set-point in use was 244 ms old at the median, and the circle's
tracking error was 35 mm rms with 46 slack events. Holding the driver's clock for a set-point
brought it to 0.24 mm and no slack, at a lower real-time factor that the monitor reports."""
from __future__ import annotations

import time

import numpy as np
import pytest

from cableloop_ros.testing import start_suite

PERIOD = 0.004  # s, the driver's publish period (250 Hz) and the kinematics cycle


def slowed_controller(handle, seconds: float) -> list[float]:
    """Make every kinematics cycle take ``seconds`` longer; returns the list the driver fills
    with the age (simulated s) of the set-point it commands at each publish period."""
    drv, kin = handle.suite["driver"], handle.suite["kinematics"]
    ages: list[float] = []
    command, cycle = drv._command, kin.cycle

    def logged() -> None:
        if drv._setpoint is not None:
            ages.append(drv.sim.time - drv._setpoint[0])
        command()

    def slow(now_ns=None) -> None:
        time.sleep(seconds)
        cycle(now_ns=now_ns)

    drv._command, kin.cycle = logged, slow
    return ages


@pytest.mark.parametrize("lag", [0.025, 0.0], ids=["holds", "runs_on_as_hardware"])
def test_a_controller_that_falls_behind_slows_the_robot_instead_of_lagging_it(lag):
    handle = start_suite(mode="realtime", parameters={"driver": {"max_setpoint_lag": lag}})
    try:
        drv = handle.suite["driver"]
        handle.wait_for_status("driver", "OK", timeout=10)
        ages = slowed_controller(handle, 3 * PERIOD)  # a controller 4x slower than its period
        handle.publish_goal([0.1, 0.05])
        time.sleep(3.0)
        a = np.array(ages[len(ages) // 4:])  # past the start
        assert len(a) > 20
        if lag > 0:
            # every set-point the servos run on answers a state at most lag (+ one period) ago
            assert a.max() <= lag + PERIOD + 1e-9, a.max()
            assert drv.clock_holds > 0
            level, message = handle.wait_for_status("driver", "WARN", timeout=10)
            assert "x real time" in message and "set-points arrive late" in message
        else:
            assert drv.clock_holds == 0
            assert a.max() > 4 * 0.025, a.max()  # as hardware: the robot ran on, far ahead of its controller
    finally:
        handle.suite.stop()


def test_the_robot_holds_its_clock_only_for_a_set_point_on_its_own_clock():
    """Set-points stamped 0 (unstamped) or far from the simulated time (a controller on the
    wall clock) count from their arrival; the robot never waits for its first set-point."""
    handle = start_suite(mode="realtime", nodes=("driver", "monitor"))
    try:
        drv = handle.suite["driver"]
        t0 = drv.sim.time
        time.sleep(0.5)
        assert drv.sim.time - t0 > 0.2 and drv.clock_holds == 0  # no controller yet: runs on
        from msgs_py import topics
        from msgs_py.convert import joint_state
        names = handle.suite.mech.actuator_names
        q = handle.suite.mech.inverse_kinematics(handle.suite.mech.home).actuators
        T = topics.SLIDER_SETPOINTS
        pub = handle.probe.create_publisher(T.msg_class, T.name, T.qos)  # a controller of the user's
        for stamp_ns in (0, int(2e18)):  # unstamped; a wall-clock stamp in 2033
            before = drv.setpoints_received
            pub.publish(joint_state(names, q, stamp=stamp_ns))
            handle.wait_until(lambda: drv.setpoints_received > before, 5.0, "the set-point")
            assert abs(drv._setpoint_arrived - drv.sim.time) < 0.1  # its arrival, not its stamp
        time.sleep(0.3)  # no more set-points: after max_setpoint_lag the clock holds
        held = drv.sim.time
        assert drv.clock_holds > 0
        time.sleep(0.3)
        assert drv.sim.time == held
    finally:
        handle.suite.stop()
