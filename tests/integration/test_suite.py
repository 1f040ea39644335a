"""The node suite end to end (issue 4), launch-free, through the public pytest fixture.

Lock-step mode: the simulation only advances when the test says so, so every number here is
reproducible; each test gets a fresh ROS domain id from the plugin."""
from __future__ import annotations


import numpy as np
import pytest
from geometry_msgs.msg import PointStamped, TwistStamped

from cableloop_sim.compensation import StretchCompensation
from msgs_py import topics

from helpers import all_finite  # noqa: E402

MECHS = ["planar_symmetric", "spatial_symmetric"]
GOALS = {"planar_symmetric": [0.1, -0.06], "spatial_symmetric": [0.06, -0.04, 0.05]}
#: the end-effector sits within this of its goal once the path has ended: the cables stretch
#: under ~10 N (EA = 2e4 N over ~0.5 m: ~0.3 mm) and the servos need a small error.
REACH_TOL = 1.5e-3


@pytest.mark.parametrize("mechanism", MECHS)
def test_goal_inside_the_workspace_is_reached(cableloop_suite_factory, mechanism):
    h = cableloop_suite_factory(mechanism=mechanism)
    goal = np.array(GOALS[mechanism])
    h.publish_goal(goal)
    h.wait_for_status("cableloop_kinematics: goal", "OK", timeout=0.1)
    assert "following goal" in h.status("cableloop_kinematics: goal")[1]
    t_in, t_out = h.suite["kinematics"].last_goal_timing  # what the latency benchmark reads
    assert 0 < t_out - t_in < 5.0
    h.wait_until(lambda: np.allclose(h.target(), goal, atol=1e-12), timeout=5.0, what="the path to end")
    h.advance(0.5)
    sp = h.setpoints()
    # the rigid inverse kinematics plus each cable's stretch at its static tension (issue 12 §1)
    expected = StretchCompensation(h.mech).actuator_positions(goal, h.mech.statics(goal).tensions)
    np.testing.assert_allclose(sp.position, expected, atol=1e-12)
    assert np.abs(sp.position - h.mech.inverse_kinematics(goal).actuators).max() > 1e-5
    np.testing.assert_allclose(sp.velocity, 0.0, atol=1e-12)
    np.testing.assert_allclose(sp.effort, h.mech.statics(goal).actuator_forces, atol=1e-9)
    assert np.linalg.norm(h.ee_position() - goal) < REACH_TOL
    est = h.estimated_tensions()
    meas = h.measured_tensions()
    for name in h.mech.cable_names:  # the simulated robot agrees with the model it is driven by
        assert meas[name] == pytest.approx(est[name], abs=0.02 * h.mech.preload)
    for name in ("cable slack", "workspace", "tracking", "driver"):
        assert h.status(name)[0] == "OK", (name, h.status(name))


@pytest.mark.parametrize("mechanism", MECHS)
def test_the_path_is_smooth_and_within_the_limits(cableloop_suite_factory, mechanism):
    h = cableloop_suite_factory(mechanism=mechanism)
    kin = h.suite["kinematics"]
    h.publish_goal(GOALS[mechanism])
    h.advance(2.0)
    msgs = h.probe.messages(topics.TARGET.name)
    p = np.array([[m.point.x, m.point.y, m.point.z][: h.mech.dof] for m in msgs])
    t = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in msgs])
    v = np.diff(p, axis=0) / np.diff(t)[:, None]
    a = np.diff(v, axis=0) / np.diff(t)[1:, None]
    assert np.linalg.norm(v, axis=1).max() <= kin.limits.max_velocity * 1.01
    assert np.linalg.norm(a, axis=1).max() <= kin.limits.max_acceleration * 1.05
    assert np.linalg.norm(np.diff(p, axis=0), axis=1).max() < kin.limits.max_velocity * kin.period * 1.01  # no jump
    # the feed-forward keeps every model tension above the floor along the way
    tens = np.array([list(m.effort) for m in h.probe.messages(topics.TENSION_ESTIMATES.name)])
    assert tens.min() >= kin.limits.f_min - 1e-9


@pytest.mark.parametrize("mechanism", MECHS)
def test_velocity_teleop_moves_the_target_and_stops_after_the_timeout(cableloop_suite_factory, mechanism):
    h = cableloop_suite_factory(mechanism=mechanism)
    start = h.target().copy()
    v = np.zeros(h.mech.dof)
    v[0] = 0.05
    for _ in range(25):  # 0.5 s of commands at 50 Hz
        h.publish_twist(v)
        h.advance(0.02)
    moving = h.target().copy()
    assert moving[0] - start[0] > 0.015  # ~0.025 m minus the acceleration ramp
    h.advance(0.1 + 0.1)  # the timeout, then the braking ramp (0.05 m/s at 1 m/s^2: 0.05 s)
    stopped = h.target().copy()
    h.advance(0.3)
    np.testing.assert_allclose(h.target(), stopped, atol=1e-12)
    assert stopped[0] > moving[0]
    sp = h.setpoints()
    np.testing.assert_allclose(sp.velocity, 0.0, atol=1e-12)


@pytest.mark.parametrize("mechanism", MECHS)
def test_goal_outside_the_workspace_is_rejected_then_a_valid_goal_is_followed(cableloop_suite_factory, mechanism):
    h = cableloop_suite_factory(mechanism=mechanism, overrides={"stiffness": 1000.0})
    first = np.array(GOALS[mechanism]) * 0.5
    h.publish_goal(first)
    h.advance(2.0)
    outside = h.mech.footprint.upper * 0.97  # near a corner/vertex: k r/f_o large slackens a cable
    if h.mech.dof == 3:
        outside = np.array([0.0, 0.0, -0.97 * h.mech.circumradius])
    assert not h.mech.in_workspace(outside, f_min=h.suite["kinematics"].limits.f_min)
    h.publish_goal(outside)
    level, message = h.wait_for_status("workspace", ("WARN", "ERROR"), timeout=0.2)
    assert "rejected" in message and "slack" in message
    predicted = [n for n, s in zip(h.mech.cable_names, h.mech.statics(outside, f_min=1.0).slack) if s]
    assert any(name in message for name in predicted)
    h.advance(1.0)
    np.testing.assert_allclose(h.target(), first, atol=1e-12)  # the last valid target is held
    second = -first
    h.publish_goal(second)
    h.wait_for_status("workspace", "OK", timeout=0.2)
    h.advance(2.5)
    np.testing.assert_allclose(h.target(), second, atol=1e-12)
    assert np.linalg.norm(h.ee_position() - second) < REACH_TOL


def test_goal_outside_is_clamped_when_asked(cableloop_suite_factory):
    h = cableloop_suite_factory(parameters={"kinematics": {"out_of_workspace": "clamp"}})
    goal = np.array([0.4, 0.0])  # beyond the footprint edge x = 0.25
    h.publish_goal(goal)
    level, message = h.wait_for_status("workspace", "WARN", timeout=0.2)
    assert "clamped" in message
    h.advance(3.0)
    x = h.target()
    from cableloop_sim.analysis import boundary_along
    f_min = h.suite["kinematics"].limits.f_min
    edge = boundary_along(h.mech, [1.0, 0.0], f_min=f_min)  # where a cable would fall below f_min
    assert edge < 0.25  # so the clamp is the model's boundary, not just the footprint's
    assert x[0] == pytest.approx(edge, abs=1e-5) and abs(x[1]) < 1e-9
    assert h.mech.in_workspace(x, f_min=f_min)


@pytest.mark.parametrize("mechanism", MECHS)
def test_nan_inf_and_wrong_frame_are_rejected_and_nothing_non_finite_is_published(cableloop_suite_factory, mechanism):
    h = cableloop_suite_factory(mechanism=mechanism)
    good = np.array(GOALS[mechanism]) * 0.5
    h.publish_goal(good)
    h.advance(0.5)
    bad_msgs = []
    for value, frame in ((float("nan"), "world"), (float("inf"), "world"), (0.01, "map")):
        msg = PointStamped()
        msg.header.frame_id = frame
        msg.point.x, msg.point.y = value, 0.0
        bad_msgs.append(msg)
    if h.mech.dof == 2:  # a 3-D goal for a planar robot is the wrong dimension
        msg = PointStamped()
        msg.header.frame_id = "world"
        msg.point.x, msg.point.z = 0.01, 0.2
        bad_msgs.append(msg)
    for msg in bad_msgs:
        h.publish_raw(topics.GOAL.name, msg)
        level, text = h.wait_for_status("cableloop_kinematics: goal", "ERROR", timeout=0.1)
        assert "rejected" in text
        h.publish_goal(good)  # back to OK between the bad ones, so each ERROR is fresh
        h.wait_for_status("cableloop_kinematics: goal", "OK", timeout=0.1)
    twist = TwistStamped()
    twist.twist.linear.x = float("nan")
    h.publish_raw(topics.GOAL_TWIST.name, twist)
    h.wait_for_status("cableloop_kinematics: teleop", "ERROR", timeout=0.1)
    h.advance(2.0)
    assert np.linalg.norm(h.ee_position() - good) < REACH_TOL  # still following the good goal
    for topic in (topics.TARGET, topics.SLIDER_SETPOINTS, topics.TENSION_ESTIMATES, topics.SPRING_ESTIMATES,
                  topics.JOINT_STATES, topics.CABLE_TENSIONS, topics.EE_POSITION):
        msgs = h.probe.messages(topic.name)
        assert msgs, topic.name
        assert all(all_finite(m) for m in msgs), topic.name


@pytest.mark.parametrize("mechanism", MECHS)
def test_disturbance_that_slackens_a_cable_is_flagged_within_50_ms(cableloop_suite_factory, mechanism):
    h = cableloop_suite_factory(mechanism=mechanism)
    h.advance(0.2)
    mech = h.mech
    # the smallest push along an asymmetric direction that the model says slackens one cable
    d = np.array([-1.0, 0.6, 0.3])[: mech.dof]
    d /= np.linalg.norm(d)
    threshold = h.suite["monitor"].slack.threshold
    for scale in np.linspace(1.0, 200.0, 400):
        st = mech.statics(mech.home, scale * d, f_min=threshold)
        if st.slack.any():
            break
    predicted = [n for n, s in zip(mech.cable_names, st.slack) if s]
    assert len(predicted) == 1
    t0 = h.now()
    h.publish_disturbance(1.3 * scale * d)
    level, message = h.wait_for_status("cable slack", "ERROR", timeout=0.05)
    assert h.now() - t0 <= 0.05 + 1e-9
    assert predicted[0] in message
    first = message.split("cable ", 1)[1].split(" ")[0]
    assert first == predicted[0]


@pytest.mark.parametrize("mechanism", MECHS)
def test_driver_stopped_goes_stale_and_recovers(cableloop_suite_factory, mechanism):
    h = cableloop_suite_factory(mechanism=mechanism, parameters={"monitor": {"driver_timeout": 0.3}})
    h.advance(0.2)
    assert h.status("driver")[0] == "OK"
    h.pause_driver()
    h.idle(0.6)  # wall-clock: more than the timeout, plus a 10 Hz tick
    assert h.status("driver")[0] == "STALE"
    assert "no state from the driver" in h.status("driver")[1]
    h.resume_driver()
    h.advance(0.05)
    assert h.status("driver")[0] == "OK"


@pytest.mark.parametrize("mechanism", ["planar_symmetric", "planar_nonsymmetric", "spatial_symmetric",
                                       "planar_four_spool", "spatial_six_spool", "planar_three_loop",
                                       "planar_decoupled", "planar_simple_spool"])
def test_the_suite_runs_for_every_mechanism(cableloop_suite_factory, mechanism):
    h = cableloop_suite_factory(mechanism=mechanism)
    lo, hi = h.mech.footprint.lower, h.mech.footprint.upper
    goal = h.mech.home + 0.15 * (hi - lo) * np.where(np.arange(h.mech.dof) == 0, 1.0, -0.5)
    assert h.mech.in_workspace(goal, f_min=h.suite["kinematics"].limits.f_min)
    h.publish_goal(goal)
    h.advance(2.5)
    assert h.status("cableloop_kinematics: goal")[0] == "OK"
    np.testing.assert_allclose(h.target(), goal, atol=1e-12)
    assert np.linalg.norm(h.ee_position() - goal) < 3e-3
    errors = [(n, s) for n, s in h.statuses().items() if s[0] != "OK"]
    assert not errors
