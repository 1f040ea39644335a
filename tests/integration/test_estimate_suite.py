"""Issue 12 §1: /cableloop/ee_estimate in the suite (lock-step), the monitor's tracking on the
estimate when there is no ground truth (wall clock: test_monitor_estimate.py), and the outer loop on a robot as built.

Truth: the driver's /cableloop/ee_position (MuJoCo), which the kinematics node never reads.
"""
from __future__ import annotations

import numpy as np

from msgs_py import topics
from msgs_py.convert import point_array, pose_with_covariance_arrays, time_ns

GOAL = np.array([0.1, -0.05])
FAST = {"kinematics": {"max_velocity": 1.0, "max_acceleration": 10.0}}


def estimate(h):
    return pose_with_covariance_arrays(h.latest(topics.EE_ESTIMATE.name), h.mech.dof)


def estimate_and_truth(h):
    """The latest estimate and the ground truth of the same simulation step (same stamp)."""
    msg = h.latest(topics.EE_ESTIMATE.name)
    p, cov = pose_with_covariance_arrays(msg, h.mech.dof)
    stamp = time_ns(msg.header.stamp)
    truth = [m for m in h.probe.messages(topics.EE_POSITION.name) if time_ns(m.header.stamp) == stamp]
    assert truth, "no ground truth at the estimate's stamp"
    return p, cov, point_array(truth[-1], h.mech.dof)


def go(h, goal, hold):
    h.publish_goal(goal)
    h.wait_until(lambda: np.allclose(h.target(), goal, atol=1e-12), timeout=10.0, what="the path to end")
    h.advance(hold)


def test_the_estimate_follows_the_simulated_robot_from_encoders_and_load_cells(cableloop_suite_factory):
    h = cableloop_suite_factory(mechanism="planar_symmetric", parameters=FAST)
    level, message = h.wait_for_status("cableloop_kinematics: estimate", "OK")
    assert "encoders and load cells" in message and "outer loop off" in message
    go(h, GOAL, 1.0)
    p, cov, truth = estimate_and_truth(h)
    assert np.linalg.norm(p - truth) < 1e-6
    assert cov.shape == (2, 2) and np.all(np.linalg.eigvalsh(cov) > 0)
    # rigid set-points: the robot sits off the goal by the stretch, and the estimate still follows it
    h.suite["kinematics"].generator.compensation = None
    h.advance(2.0)
    off = h.ee_position()
    assert np.linalg.norm(off - GOAL) > 2e-4
    p, _, truth = estimate_and_truth(h)
    assert np.linalg.norm(p - truth) < 1e-6
    # the rate: 50 Hz of simulation time by default
    n0 = h.probe.counts[topics.EE_ESTIMATE.name]
    h.advance(1.0)
    assert abs(h.probe.counts[topics.EE_ESTIMATE.name] - n0 - 50) <= 1


def test_with_noisy_sensors_the_estimate_scatters_within_its_covariance(cableloop_suite_factory):
    noisy = {"encoder_noise": 2e-6, "load_cell_noise": 0.05, "sensor_seed": 3}
    h = cableloop_suite_factory(mechanism="planar_symmetric", overrides=noisy, parameters=FAST)
    go(h, GOAL, 1.0)
    errs, stds = [], []
    for _ in range(60):
        h.advance(0.02)
        p, cov, truth = estimate_and_truth(h)
        errs.append(p - truth)
        stds.append(np.sqrt(np.diag(cov)))
    errs, std = np.array(errs), np.mean(stds, axis=0)
    assert 1e-7 < std.min() and std.max() < 1e-5  # the declared encoder noise, through the Jacobian
    assert np.all(np.abs(errs) < 5 * std)
    assert 0.5 < np.mean(errs.std(axis=0) / std) < 1.6


def test_the_estimate_can_be_turned_off_and_planar_decoupled_says_it_has_none(cableloop_suite_factory):
    h = cableloop_suite_factory(mechanism="planar_symmetric", parameters={"kinematics": {"estimate_rate": 0.0}})
    h.advance(0.5)
    assert h.probe.counts.get(topics.EE_ESTIMATE.name, 0) == 0
    assert "no state estimate" in h.status("cableloop_kinematics: estimate")[1]
    d = cableloop_suite_factory(mechanism="planar_decoupled")
    d.advance(0.3)
    level, message = d.status("cableloop_kinematics: estimate")
    assert level == "OK" and "no state estimate" in message and "routing" in message


def test_the_outer_loop_removes_the_static_error_the_estimate_sees_without_oscillating(cableloop_suite_factory):
    """A robot as built with a soft servo (kp 2e4 N/m) and a weaker spring (preload 34 N, not
    40): the nominal feed-forward is off by the force difference, so the sliders sit off their
    set-points by about (f_actual - f_ff)/kp, which the encoders see. The outer loop (gain 2/s)
    drives the estimate onto the goal and so removes that part of the true error, monotonically
    (no overshoot, no ringing), with the correction inside its bound. What remains is what the
    estimate shares with the nominal model: the cables were assembled at the robot's own home
    tensions (a 34 N spring), not the model's, a stretch offset of about 1.5 N x l/EA ~ 0.1 mm
    that only calibration removes."""
    as_built = {"servo_kp": 2.0e4, "servo_kv": 40.0, "preload": 34.0}
    off = {"kinematics": {**FAST["kinematics"], "outer_loop": False}}
    on = {"kinematics": {**FAST["kinematics"], "outer_loop": True, "outer_loop_gain": 2.0}}
    goal = np.array([0.12, 0.09])
    h = cableloop_suite_factory(mechanism="planar_symmetric", as_built=as_built, parameters=off)
    go(h, goal, 3.0)
    without = np.linalg.norm(h.ee_position() - goal)
    seen_without = np.linalg.norm(estimate(h)[0] - goal)
    h.suite.stop()
    h = cableloop_suite_factory(mechanism="planar_symmetric", as_built=as_built, parameters=on)
    assert "outer loop on" in h.wait_for_status("cableloop_kinematics: estimate", "OK")[1]
    go(h, goal, 0.0)
    trace = []
    for _ in range(30):
        h.advance(0.1)
        trace.append(np.linalg.norm(h.ee_position() - goal))
    trace = np.array(trace)
    assert seen_without > 5e-5, seen_without  # there is an error the estimate sees
    assert np.linalg.norm(estimate(h)[0] - goal) < 0.02 * seen_without  # the loop removed it
    assert trace[-1] < 0.5 * without, (without, trace)  # and so most of the true error
    assert np.all(np.diff(trace[2:]) <= 0.01 * without), trace  # it only shrinks: no oscillation
    c = h.suite["kinematics"].generator.correction
    assert 0 < np.linalg.norm(c) <= 0.005
