"""The feasibility rule in a running suite (issue 10): goals that need more than the cables or
the sliders can give are rejected with the limit named (kinematics goal status and the monitor's
workspace status, WARN), and a goal just inside every limit is accepted and reached."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim.analysis import boundary_along

REACH_TOL = 1.5e-3


@pytest.mark.parametrize("goal, cable, slider", [((0.0, -0.24), 446, 426), ((0.0, -0.22), 148, 128)])
def test_a_goal_beyond_the_cable_and_slider_limits_is_rejected_naming_the_limit(cableloop_suite_factory, goal,
                                                                                 cable, slider):
    h = cableloop_suite_factory(mechanism="planar_nonsymmetric")
    h.publish_goal(goal)
    level, message = h.wait_for_status("cableloop_kinematics: goal", "WARN", timeout=0.2)
    assert "rejected" in message
    assert f"cable a1 would need {cable} N (max 100 N)" in message
    assert f"slider 1 would need {slider} N (max 60 N)" in message
    level, message = h.wait_for_status("workspace", "WARN", timeout=0.2)
    assert f"cable a1 would need {cable} N (max 100 N)" in message
    h.advance(1.0)
    np.testing.assert_allclose(h.target(), [0.0, 0.0], atol=1e-12)  # held where it was


def test_a_goal_just_inside_every_limit_is_accepted_and_reached(cableloop_suite_factory):
    """Along -y the slider force limit (60 N) binds first, at y = -0.194 m (the cables then carry
    77 N of their 100 N): a goal 1 % inside it is followed and reached within 1.5 mm, with the shipped
    2e4 N line and time step (the set-points compensate the cables' stretch, ~4 mm at 77 N over
    their ~2 m pieces; issue 12 §1)."""
    h = cableloop_suite_factory(mechanism="planar_nonsymmetric")
    f_min = h.suite["kinematics"].limits.f_min
    edge = boundary_along(h.mech, [0.0, -1.0], f_min=f_min)
    goal = np.array([0.0, -0.99 * edge])
    st = h.mech.statics(goal)
    assert st.feasible and np.abs(st.actuator_forces).max() > 0.93 * 60.0 and st.tensions.max() > 70.0
    assert not h.mech.statics([0.0, -1.01 * edge]).feasible
    h.publish_goal(goal)
    h.wait_for_status("cableloop_kinematics: goal", "OK", timeout=0.2)
    h.wait_until(lambda: np.allclose(h.target(), goal, atol=1e-12), timeout=10.0, what="the path to end")
    h.advance(1.0)
    assert np.linalg.norm(h.ee_position() - goal) < REACH_TOL
    assert h.status("workspace")[0] == "OK" and h.status("tracking")[0] == "OK"


def test_per_slider_travel_and_stroke_reach_every_node(cableloop_suite_factory):
    """Overrides ROS parameters cannot carry (a list of ranges) still configure every node's robot."""
    h = cableloop_suite_factory(mechanism="planar_nonsymmetric",
                                overrides={"travel": [-0.2, 0.2], "stroke": [[0, 0.1], [0, 0.12]]})
    for kind in ("kinematics", "driver", "monitor"):
        np.testing.assert_allclose(h.suite[kind].mech.limits.stroke, [[0, 0.1], [0, 0.12]])
        np.testing.assert_allclose(h.suite[kind].mech.limits.travel, [[-0.2, 0.2], [-0.2, 0.2]])
    h.publish_goal([0.2, -0.2])  # slider 1 would travel 0.283 m: only the travel forbids it
    level, message = h.wait_for_status("cableloop_kinematics: goal", "WARN", timeout=0.2)
    assert "slider 1 would need to move to 0.2828 m (travel -0.2 to 0.2 m)" in message
    h.publish_goal([0.12, -0.12])
    h.wait_for_status("cableloop_kinematics: goal", "OK", timeout=0.2)


def test_a_goal_beyond_the_limits_is_clamped_to_the_nearest_feasible_point_when_asked(cableloop_suite_factory):
    """out_of_workspace: clamp, and the goal that needs 446 N: the node follows the nearest feasible
    point along the path (where the slider force reaches 60 N), and says which limit it clamped for."""
    h = cableloop_suite_factory(mechanism="planar_nonsymmetric", parameters={"kinematics": {"out_of_workspace": "clamp"}})
    h.publish_goal([0.0, -0.24])
    level, message = h.wait_for_status("cableloop_kinematics: goal", "WARN", timeout=0.2)
    assert "nearest feasible point" in message and "cable a1 would need 446 N (max 100 N)" in message
    level, message = h.wait_for_status("workspace", "WARN", timeout=0.2)
    assert "clamped" in message
    f_min = h.suite["kinematics"].limits.f_min
    edge = boundary_along(h.mech, [0.0, -1.0], f_min=f_min)
    assert edge < 0.2  # the actuator force binds well before the footprint's edge (0.25 m)
    h.wait_until(lambda: abs(h.target()[1] + edge) < 1e-5, timeout=10.0, what="the clamped path to end")
    x = h.target()
    assert abs(x[0]) < 1e-9 and h.mech.in_workspace(x, f_min=f_min)
    assert h.mech.feasibility(x - [0.0, 2e-4], f_min=f_min).violated("actuator_force")[0]


def test_the_new_limit_and_distribution_keys_are_ros_parameters(tmp_path, domain_id):
    """tension_distribution, tension_reference, travel and stroke are flat overrides like the others
    (contract section 1): as ROS parameters of a standalone node, and in a parameter file's '/**'."""
    import rclpy
    from cableloop_ros.kinematics_node import KinematicsNode
    from cableloop_ros.node_base import node_parameters
    from cableloop_ros.suite import Suite, SuiteConfig
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        node = KinematicsNode(context=context, parameter_overrides=node_parameters(
            {"mechanism": "planar_four_spool", "tension_distribution": "closed_form", "tension_reference": 6.0}))
        assert node.mech.tension_distribution == "closed_form" and node.mech.tension_reference == 6.0
        node.destroy_node()
        node = KinematicsNode(context=context, parameter_overrides=node_parameters(
            {"mechanism": "planar_symmetric", "travel": [-0.2, 0.2], "stroke": [0.0, 0.05]}))
        np.testing.assert_allclose(node.mech.limits.travel, [[-0.2, 0.2]] * 2)
        np.testing.assert_allclose(node.mech.limits.stroke, [[0.0, 0.05]] * 2)
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    path = tmp_path / "params.yaml"
    path.write_text("/**:\n  ros__parameters:\n    mechanism: planar_three_loop\n"
                    "    tension_distribution: minimum_norm\n    travel: [0.3, 0.8]\n")  # rho, home 0.5 m
    with Suite(SuiteConfig(params_file=str(path), mode="lockstep")) as suite:
        for kind in ("kinematics", "driver", "monitor"):
            assert suite[kind].mech.tension_distribution == "minimum_norm"
            np.testing.assert_allclose(suite[kind].mech.limits.travel, [[0.3, 0.8]] * 3)
