"""Issue 14, section 2: the driver and the kinematics node are managed (lifecycle) nodes.

The transitions are walked through the standard lifecycle_msgs services (``get_state``,
``change_state``, ``get_available_transitions``) from a separate client node, in a lock-step
suite; the truth for what each state does is the robot itself: the set-points published (or
not), the measured end-effector and actuator positions, the statuses. A node run as its own
process (``python -m cableloop_ros.<node>``) is active without anyone configuring it.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
import pytest
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetAvailableTransitions, GetState

from cableloop_ros.lifecycle import ManagedNode
from msgs_py import topics


def state(h, node: str) -> str:
    return h.call_raw(GetState, f"/{node}/get_state").current_state.label


def change(h, node: str, transition: int) -> bool:
    return h.call_raw(ChangeState, f"/{node}/change_state",
                      ChangeState.Request(transition=Transition(id=transition))).success


def setpoint_count(h) -> int:
    return h.probe.counts.get(topics.SLIDER_SETPOINTS.name, 0)


def test_the_suite_starts_both_nodes_active_and_the_monitor_is_not_managed(cableloop_suite):
    h = cableloop_suite
    assert state(h, "cableloop_driver") == "active" and state(h, "cableloop_kinematics") == "active"
    assert not isinstance(h.suite["monitor"], ManagedNode)
    labels = {t.transition.label for t in h.call_raw(GetAvailableTransitions,
                                                     "/cableloop_driver/get_available_transitions").available_transitions}
    assert labels == {"deactivate", "shutdown"}


def test_walking_the_kinematics_node_through_its_lifecycle(cableloop_suite):
    h = cableloop_suite
    kin = "cableloop_kinematics"
    goal = h.mech.home.copy()
    goal[0] += 0.05
    # deactivate: the reference holds, inputs are refused with a status
    assert change(h, kin, Transition.TRANSITION_DEACTIVATE) and state(h, kin) == "inactive"
    h.wait_for_status(f"{kin}: lifecycle", "WARN", timeout=0.1)
    h.publish_goal(goal)
    level, text = h.wait_for_status(f"{kin}: lifecycle", "WARN", timeout=0.1)
    h.advance(0.3)
    assert "goal refused: the node is inactive" in h.status(f"{kin}: lifecycle")[1]
    np.testing.assert_allclose(h.target(), h.mech.home, atol=1e-12)
    # cleanup: no model, no set-points
    assert change(h, kin, Transition.TRANSITION_CLEANUP) and state(h, kin) == "unconfigured"
    assert h.suite[kin.split("_")[1]].generator is None
    n = setpoint_count(h)
    h.advance(0.2)
    assert setpoint_count(h) == n
    assert h.call("/cableloop/home").success is False  # refused, with the reason
    # configure, activate: set-points again, and goals followed
    assert change(h, kin, Transition.TRANSITION_CONFIGURE) and state(h, kin) == "inactive"
    assert change(h, kin, Transition.TRANSITION_ACTIVATE) and state(h, kin) == "active"
    h.publish_goal(goal)
    h.advance(1.5)
    assert setpoint_count(h) > n
    assert np.linalg.norm(h.ee_position() - goal) < 3e-3
    # an impossible transition is refused by the state machine, the node stays active
    assert not change(h, kin, Transition.TRANSITION_CONFIGURE)
    assert state(h, kin) == "active"


def test_a_deactivated_driver_holds_the_robot_where_it_is(cableloop_suite):
    h = cableloop_suite
    drv = "cableloop_driver"
    goal = h.mech.home.copy()
    goal[0] += 0.06
    h.publish_goal(goal)
    h.advance(0.3)  # half-way
    assert change(h, drv, Transition.TRANSITION_DEACTIVATE) and state(h, drv) == "inactive"
    held = h.ee_position().copy()
    h.advance(1.0)
    # the set-points went on to the goal; the robot stayed (within the servo's sag under load)
    assert np.linalg.norm(h.target() - goal) < 1e-9
    assert np.linalg.norm(h.ee_position() - held) < 2e-3 and np.linalg.norm(h.ee_position() - goal) > 0.01
    assert h.wait_for_status(f"{drv}: lifecycle", "WARN", timeout=0.1)[1].startswith("inactive: holding")
    assert change(h, drv, Transition.TRANSITION_ACTIVATE) and state(h, drv) == "active"
    h.advance(1.0)
    assert np.linalg.norm(h.ee_position() - goal) < 3e-3  # back to following


@pytest.mark.parametrize("module", ["driver_node", "kinematics_node"])
def test_a_node_run_as_its_own_process_is_active(tmp_path, domain_id, module):
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    log = open(tmp_path / "node.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", f"cableloop_ros.{module}", "--ros-args", "-p",
                             "mechanism:=planar_symmetric"], env=env, stdout=log, stderr=subprocess.STDOUT)
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        client_node = Node("lifecycle_client", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(client_node)
        name = "cableloop_driver" if module == "driver_node" else "cableloop_kinematics"
        client = client_node.create_client(GetState, f"/{name}/get_state")
        deadline = time.monotonic() + 60
        while not client.service_is_ready() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert client.service_is_ready(), (tmp_path / "node.log").read_text()
        future = client.call_async(GetState.Request())
        while not future.done() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert future.result().current_state.label == "active"
    finally:
        rclpy.shutdown(context=context)
        proc.terminate()
        assert proc.wait(timeout=30) == 0, (tmp_path / "node.log").read_text()
        log.close()
