"""Issue 12 §1: the monitor's tracking status uses /cableloop/ee_estimate when no ground truth
(/cableloop/ee_position) arrives, a hardware run, and says which it uses. Wall-clock timing
(``truth_timeout``): in the Makefile's SERIAL_TESTS."""
from __future__ import annotations

import time

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from msgs_py import topics
from msgs_py.convert import point_stamped, pose_with_covariance_stamped


def test_tracking_uses_the_estimate_without_ground_truth_and_says_so(ros_context):
    """A hardware run (no /cableloop/ee_position): the monitor judges tracking on
    /cableloop/ee_estimate and names it; once ground truth arrives it uses that."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from cableloop_ros.monitor_node import MonitorNode
    ctx = ros_context()
    mech = load_mechanism("planar_symmetric")
    mon = MonitorNode(mechanism=mech, context=ctx)
    src = Node("fake_robot", context=ctx)
    pubs = {t.name: src.create_publisher(t.msg_class, t.name, t.qos)
            for t in (topics.TARGET, topics.EE_ESTIMATE, topics.EE_POSITION)}
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(mon)
    ex.add_node(src)

    def spin_until(pred, timeout=10.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.02)
            if pred():
                return
        raise AssertionError("condition not reached")

    try:
        target, est = np.array([0.1, 0.0]), np.array([0.1, 0.008])
        def send_estimate():
            pubs[topics.TARGET.name].publish(point_stamped(target))
            pubs[topics.EE_ESTIMATE.name].publish(pose_with_covariance_stamped(est, 1e-12 * np.eye(2)))
            return mon.tracking.source == "ee_estimate" and mon.tracking.measured is not None
        spin_until(send_estimate)
        status = mon.tracking.status()
        assert status.values["source"] == "ee_estimate" and "(ee_estimate)" in status.message
        assert status.values["error_m"] == pytest.approx(0.008)
        def send_truth():
            pubs[topics.EE_POSITION.name].publish(point_stamped(target + [0.0, 0.001]))
            pubs[topics.EE_ESTIMATE.name].publish(pose_with_covariance_stamped(est, 1e-12 * np.eye(2)))
            return mon.tracking.source == "ee_position"
        spin_until(send_truth)
        for _ in range(20):  # estimates keep coming: ground truth wins while it is fresh
            send_truth()
            ex.spin_once(timeout_sec=0.01)
        status = mon.tracking.status()
        assert status.values["source"] == "ee_position" and status.values["error_m"] == pytest.approx(0.001)
    finally:
        ex.shutdown()
        mon.destroy_node()
        src.destroy_node()
