"""Issue 9, section 3: every parameter takes effect at once or is read-only and refused with the
reason, through the standard rcl parameter services (``AsyncParameterClient`` from another
node in another context, as ``ros2 param`` would); values are validated as at start-up, with
the same message; every parameter is described (unit, range); parameter files are checked; the
nodes check that they run the same robot."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from cableloop_sim import ConfigError, load_mechanism
from cableloop_sim.config import MECHANISM_DIR, parse_overrides
from cableloop_ros.suite import Suite, SuiteConfig, SuiteError
from msgs_py import topics

PARAMS = Path(__file__).resolve().parents[2] / "config" / "params" / "suite.yaml"
NODES = {"kinematics": "cableloop_kinematics", "driver": "cableloop_driver", "monitor": "cableloop_monitor"}


@contextmanager
def parameter_tool(h, node: str):
    """An AsyncParameterClient for ``node`` from a node of its own context on the suite's domain;
    ``call(future)`` waits for the answer (spinning the suite too when it is in lock-step)."""
    context = Context()
    rclpy.init(context=context, domain_id=h.domain_id)
    tool = rclpy.create_node("param_tool", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(tool)
    client = AsyncParameterClient(tool, node)

    def call(future, timeout: float = 20.0):
        deadline = time.monotonic() + timeout
        while not future.done():
            assert time.monotonic() < deadline, f"no answer from {node}"
            executor.spin_once(timeout_sec=0.005)
            h.idle(0.002)
        return future.result()
    try:
        deadline = time.monotonic() + 20
        while not client.services_are_ready():
            assert time.monotonic() < deadline, f"{node}'s parameter services"
            executor.spin_once(timeout_sec=0.01)
            h.idle(0.005)
        yield client, call
    finally:
        executor.shutdown(timeout_sec=1.0)
        tool.destroy_node()
        rclpy.shutdown(context=context)


def set_one(client, call, name: str, value):
    result = call(client.set_parameters([Parameter(name, value=value)])).results[0]
    return result.successful, result.reason


def target_speeds(h, since_ns: int) -> np.ndarray:
    msgs = [m for m in h.probe.messages(topics.TARGET.name) if m.header.stamp.sec * 10**9 + m.header.stamp.nanosec >= since_ns]
    p = np.array([[m.point.x, m.point.y] for m in msgs])
    t = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in msgs])
    keep = np.diff(t) > 0
    return np.linalg.norm(np.diff(p, axis=0)[keep], axis=1) / np.diff(t)[keep]


def test_limits_apply_at_once_and_bad_values_are_refused_with_the_start_up_message(cableloop_suite_factory):
    h = cableloop_suite_factory(mechanism="planar_symmetric")
    with pytest.raises(ConfigError) as start_up:
        Suite(SuiteConfig(mechanism="planar_symmetric", mode="lockstep",
                          parameters={"kinematics": {"max_velocity": -1.0}})).start()
    with parameter_tool(h, NODES["kinematics"]) as (client, call):
        assert set_one(client, call, "max_velocity", 0.02) == (True, "")
        assert h.suite["kinematics"].params["max_velocity"] == 0.02
        ok, reason = set_one(client, call, "max_velocity", -1.0)
        assert not ok and reason == str(start_up.value)
        assert "cableloop_kinematics: parameter 'max_velocity'" in reason and "m/s" in reason
        ok, reason = set_one(client, call, "max_velocity", "fast")
        assert not ok and "must be a number (m/s), got 'fast'" in reason
        assert set_one(client, call, "max_acceleration", 2) == (True, "")  # an integer where a float is expected
        ok, reason = set_one(client, call, "mechanism", "spatial_symmetric")
        assert not ok and "read-only" in reason and "mechanism" in reason
        ok, reason = set_one(client, call, "preload", 30.0)
        assert not ok and "read-only" in reason
        values = call(client.get_parameters(["max_velocity", "max_acceleration", "mechanism", "preload"])).values
        assert [v.double_value for v in values[:2]] == [0.02, 2.0] and values[2].string_value == "planar_symmetric"
        assert values[3].double_value == h.mech.config["preload"]
    assert h.mech.name == "planar_symmetric" and h.suite["kinematics"].mech.name == "planar_symmetric"
    # the next goal follows the new speed limit: 0.1 m at 0.02 m/s takes at least 5 s (on main,
    # with the limit acknowledged and ignored, it arrived in 0.942 s)
    t0 = h.suite.sim_time_ns
    h.publish_goal([0.1, 0.0])
    h.advance(1.0)
    level, message = h.status("cableloop_kinematics: goal")
    arrives = float(re.search(r"arrives in ([\d.]+) s", message).group(1))
    assert level == "OK" and arrives >= 0.1 / 0.02
    speeds = target_speeds(h, t0)
    assert 0 < speeds.max() <= 0.02 * (1 + 1e-6)


def test_thresholds_and_policy_apply_at_once_and_rules_between_parameters_hold(cableloop_suite_factory):
    h = cableloop_suite_factory(mechanism="planar_symmetric")
    h.publish_goal([0.05, 0.0])
    h.advance(1.0)
    assert h.status("tracking")[0] == "OK"
    with parameter_tool(h, NODES["monitor"]) as (client, call):
        ok, reason = set_one(client, call, "tracking_warn", 0.05)  # above tracking_error (0.02)
        assert not ok and "'tracking_warn' (0.05 m) must not exceed 'tracking_error' (0.02 m)" in reason
        assert set_one(client, call, "tracking_warn", 1e-7) == (True, "")
    h.advance(0.1)  # the servos always leave more than 0.1 um of error
    assert h.status("tracking")[0] == "WARN"
    with parameter_tool(h, NODES["kinematics"]) as (client, call):
        assert set_one(client, call, "out_of_workspace", "clamp") == (True, "")
        ok, reason = set_one(client, call, "out_of_workspace", "teleport")
        assert not ok and "one of reject, clamp" in reason
        assert set_one(client, call, "rate", 125) == (True, "")
    h.publish_goal([0.4, 0.0])  # outside the footprint: clamped now, not rejected
    h.advance(0.2)
    level, message = h.status("cableloop_kinematics: goal")
    assert level == "WARN" and "clamped" in message
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in h.probe.messages(topics.TARGET.name)[-10:]]
    assert set(np.diff(stamps)) == {8_000_000}  # 125 Hz cycles


def rigid_static_error(mech, goal) -> np.ndarray:
    """The end-effector's static error (m) at ``goal`` for the rigid inverse kinematics with the
    static feed-forward, in a Simulator alone (no ROS): what the kinematics node commanded before
    the stretch compensation."""
    from cableloop_sim.physics import Simulator

    sim = Simulator(mech)
    sim.set_configuration(goal)
    sim.command(mech.inverse_kinematics(goal).actuators, effort=mech.statics(goal).actuator_forces)
    sim.settle(max_time=4.0, velocity=1e-7)
    return sim.state().ee_position - goal


def test_stretch_compensation_is_on_by_default_and_a_runtime_parameter_turns_it_off(cableloop_suite_factory):
    """Issue 12 §1: with compensation the end-effector ends on the goal (within 20 um); turned off
    at run time the set-points are the rigid inverse kinematics (what main commands) and the
    end-effector ends off by the cables' stretch (0.36 mm here, as the simulator alone gives for
    those set-points); turned on again, back on target."""
    h = cableloop_suite_factory(mechanism="planar_symmetric")
    goal = np.array([0.1, -0.05])
    rigid_q = h.mech.inverse_kinematics(goal).actuators
    assert h.status("cableloop_kinematics: compensation")[0] == "OK"
    h.publish_goal(goal)
    h.wait_until(lambda: np.allclose(h.target(), goal, atol=1e-12), timeout=10.0, what="the path to end")
    h.advance(1.5)
    on = h.ee_position() - goal
    assert np.linalg.norm(on) < 2e-5 and np.abs(h.setpoints().position - rigid_q).max() > 2e-4
    with parameter_tool(h, NODES["kinematics"]) as (client, call):
        assert set_one(client, call, "stretch_compensation", False) == (True, "")
        h.advance(3.0)  # the cables' axial modes (2 % of critical) ring down to ~0.1 % of the step
        level, message = h.status("cableloop_kinematics: compensation")
        assert level == "OK" and "off" in message
        np.testing.assert_array_equal(h.setpoints().position, rigid_q)
        off = h.ee_position() - goal
        today = rigid_static_error(h.mech, goal)  # main's set-points, in a simulator of our own
        assert np.linalg.norm(today) > 2e-4  # the stretch, uncompensated
        np.testing.assert_allclose(off, today, atol=0.02 * np.linalg.norm(today) + 2e-6)
        ok, reason = set_one(client, call, "stretch_compensation", "yes")
        assert not ok and "true or false" in reason
        assert set_one(client, call, "stretch_compensation", True) == (True, "")
        h.advance(1.5)
    assert np.linalg.norm(h.ee_position() - goal) < 2e-5
    assert "on" in h.status("cableloop_kinematics: compensation")[1]


def test_real_time_factor_applies_at_once(cableloop_suite_factory):
    h = cableloop_suite_factory(mechanism="planar_symmetric", mode="realtime")

    def rate(seconds: float) -> float:
        t0, w0 = h.now(), time.monotonic()
        time.sleep(seconds)
        return (h.now() - t0) / (time.monotonic() - w0)
    with parameter_tool(h, NODES["driver"]) as (client, call):
        # slower than real time, so that a loaded host (CI, other jobs) still keeps the pace
        assert set_one(client, call, "real_time_factor", 0.25) == (True, "")
        time.sleep(0.3)
        assert rate(2.0) == pytest.approx(0.25, abs=0.04)
        ok, reason = set_one(client, call, "real_time_factor", 0.0)
        assert not ok and "real_time_factor" in reason
        ok, reason = set_one(client, call, "mode", "fast")
        assert not ok and "read-only" in reason


@pytest.mark.parametrize("kind", list(NODES))
def test_every_parameter_is_described_with_its_unit_and_range(cableloop_suite_factory, kind):
    h = cableloop_suite_factory(mechanism="planar_symmetric")
    node = h.suite[kind]
    with parameter_tool(h, NODES[kind]) as (client, call):
        names = list(call(client.list_parameters()).result.names)
        described = {d.name: d for d in call(client.describe_parameters(names)).descriptors}
    table = type(node).PARAMETERS
    assert set(table.names) <= set(names)
    for p in table.params:
        d = described[p.name]
        assert d.description and d.read_only == p.read_only
        if p.unit:
            assert f"[{p.unit}]" in d.description and f"unit: {p.unit}" in d.additional_constraints
        if isinstance(p.default, float):
            assert len(d.floating_point_range) == 1
            r = d.floating_point_range[0]
            assert r.from_value <= p.default <= r.to_value
    for key in ("mechanism", "preload", "stiffness", "servo_kp", "timestep", "min_tension"):
        assert described[key].read_only and described[key].description, key


def test_start_up_errors_are_config_errors_naming_node_and_parameter():
    for kind, name, value, words in (("driver", "mode", "warp", "one of realtime, fast, lockstep"),
                                     ("kinematics", "rate", 0.0, "> 0"),
                                     ("monitor", "tracking_warn", 0.5, "must not exceed 'tracking_error'")):
        with pytest.raises(ConfigError) as err:
            Suite(SuiteConfig(nodes=(kind,), mechanism="planar_symmetric", parameters={kind: {name: value}})).start()
        assert NODES[kind] in str(err.value) and name in str(err.value) and words in str(err.value)


# --- parameter files -----------------------------------------------------------------------

def edited(tmp_path, old: str, new: str) -> Path:
    text = PARAMS.read_text()
    assert old in text
    path = tmp_path / "params.yaml"
    path.write_text(text.replace(old, new))
    return path


@pytest.mark.parametrize("old, new, words", [
    ("    mechanism: planar_symmetric", "    mechanism: planar_symmetric\n    preloa: 30.0",
     ["'/**.ros__parameters.preloa'", "unknown parameter", "did you mean 'preload'"]),
    ("    max_velocity: 0.2", "    max_velocty: 0.2",
     ["'cableloop_kinematics.ros__parameters.max_velocty'", "did you mean 'max_velocity'"]),
    ("cableloop_kinematics:", "cableloop_kinematic:", ["unknown node 'cableloop_kinematic'"]),
    ("    max_velocity: 0.2", '    max_velocity: "fast"',
     ["'cableloop_kinematics.ros__parameters.max_velocity' must be a number (m/s), got 'fast'"]),
])
def test_a_parameter_file_with_an_unknown_key_or_a_wrong_type_is_a_clear_error(tmp_path, old, new, words):
    path = edited(tmp_path, old, new)
    with pytest.raises(SuiteError) as err:
        Suite(SuiteConfig(params_file=str(path), mode="lockstep"))
    for word in [str(path), *words]:
        assert word in str(err.value)


def test_an_integer_where_a_float_is_expected_is_accepted(tmp_path):
    path = edited(tmp_path, "    rate: 250.0", "    rate: 125")
    path.write_text(path.read_text().replace("    max_velocity: 0.2", "    max_velocity: 1"))
    with Suite(SuiteConfig(params_file=str(path), mode="lockstep")) as suite:
        assert suite["kinematics"].period == pytest.approx(1 / 125) and suite["kinematics"].limits.max_velocity == 1.0


def test_a_bad_parameter_file_is_one_line_from_the_cli_and_a_standalone_node(tmp_path, domain_id):
    path = edited(tmp_path, "    max_velocity: 0.2", '    max_velocity: "fast"')
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id)}
    for argv in ([sys.executable, "-m", "cableloop_ros.cli", "run", "--params", str(path), "--no-bag", "--fast"],
                 [sys.executable, "-m", "cableloop_ros.kinematics_node", "--ros-args", "--params-file", str(path)]):
        out = subprocess.run(argv, capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path)
        assert out.returncode == 1, out.stderr
        lines = [line for line in out.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and str(path) in lines[0] and "max_velocity" in lines[0] and "'fast'" in lines[0], lines


def test_numbers_written_as_text_are_numbers():
    assert parse_overrides(["preload=1e2", "stiffness=-2.5E1"]) == {"preload": 100.0, "stiffness": -25.0}
    mech = load_mechanism("planar_symmetric", preload="1e2", gravity="true")
    assert mech.config["preload"] == 100.0 and mech.config["gravity"] is True
    with pytest.raises(ConfigError, match="springs.preload.*expected a number.*lots"):
        load_mechanism("planar_symmetric", preload="lots")


def test_the_override_names_are_every_key_of_every_shipped_config():
    """The flat keys read straight from the YAML files (the independent truth) are all accepted
    as overrides and ROS parameters; on main the hand-kept list missed servo_kp, timestep..."""
    from cableloop_ros.node_base import OVERRIDE_NAMES
    keys = set()
    for path in MECHANISM_DIR.glob("*.yaml"):
        for section, values in yaml.safe_load(path.read_text()).items():
            if isinstance(values, dict):
                keys |= set(values)
    assert keys - set(OVERRIDE_NAMES) == set()
    assert {"servo_kp", "servo_kv", "timestep", "half_side"} <= set(OVERRIDE_NAMES)


def test_a_mechanism_key_given_as_a_ros_parameter_reaches_the_node(ros_context):
    from cableloop_ros.driver_node import DriverNode
    node = DriverNode(context=ros_context(), parameter_overrides=[
        Parameter("mode", value="lockstep"), Parameter("servo_kp", value=12345), Parameter("timestep", value=0.002)])
    node.trigger_configure()  # a managed node: configure loads the simulation
    assert node.mech.config["servo_kp"] == 12345.0 and node.sim.kp == 12345.0
    assert node.sim.timestep == 0.002 and node.get_parameter("servo_kp").value == 12345.0
    node.destroy_node()


# --- nodes that run different robots ----------------------------------------------------------

def test_the_monitor_reports_nodes_that_run_another_robot_and_clears_when_they_go(cableloop_suite_factory):
    """On main a kinematics node on spatial_symmetric and a planar driver reported "OK: following
    goal" while the end-effector settled elsewhere."""
    from cableloop_ros.kinematics_node import KinematicsNode
    h = cableloop_suite_factory(mechanism="planar_symmetric", nodes=("driver", "monitor"), mode="realtime",
                                parameters={"monitor": {"mechanism_timeout": 1.5}})
    h.wait_for_status("mechanism", "OK", timeout=5.0)
    stray = KinematicsNode(context=h.context, parameter_overrides=[
        Parameter("mechanism", value="spatial_symmetric"), Parameter("use_sim_time", value=True)])
    h.add_node(stray)
    level, message = h.wait_for_status("mechanism", "ERROR", timeout=10.0)
    assert "cableloop_kinematics runs spatial_symmetric" in message and "planar_symmetric" in message
    h.suite.executor.remove_node(stray)  # it goes quiet (destroyed when the suite stops)
    h.wait_for_status("mechanism", "OK", timeout=10.0)
    same = KinematicsNode(context=h.context, parameter_overrides=[
        Parameter("mechanism", value="planar_symmetric"), Parameter("preload", value=30.0),
        Parameter("use_sim_time", value=True)])
    h.add_node(same)  # the same family, another preload: another robot
    level, message = h.wait_for_status("mechanism", "ERROR", timeout=10.0)
    assert "cableloop_kinematics runs planar_symmetric (id" in message
