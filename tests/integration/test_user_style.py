"""Written as a user of the project would write it: only the public ``cableloop_suite`` fixture
and an rclpy node of the user's own, speaking the documented topics with standard messages."""
from __future__ import annotations

import rclpy.node
from geometry_msgs.msg import PointStamped
from sensor_msgs.msg import JointState


def test_my_client_node_drives_the_robot_to_a_goal(cableloop_suite):
    node = rclpy.node.Node("my_goal_client", context=cableloop_suite.context)
    goals = node.create_publisher(PointStamped, "/cableloop/goal", 10)
    positions: list[PointStamped] = []
    tensions: list[JointState] = []
    node.create_subscription(PointStamped, "/cableloop/ee_position", positions.append, 10)
    node.create_subscription(JointState, "/cableloop/cable_tensions", tensions.append, 10)
    cableloop_suite.add_node(node)
    cableloop_suite.wait_until(lambda: goals.get_subscription_count() > 0, what="the kinematics node")

    goal = PointStamped()
    goal.header.frame_id = "world"
    goal.point.x, goal.point.y = 0.12, 0.05
    goals.publish(goal)
    cableloop_suite.advance(3.0)

    here = positions[-1].point
    assert abs(here.x - 0.12) < 2e-3 and abs(here.y - 0.05) < 2e-3
    assert set(tensions[-1].name) == {"a1", "b1", "a2", "b2"}
    assert min(tensions[-1].effort) > 1.0  # every cable still taut
    assert cableloop_suite.status("cable slack")[0] == "OK"
