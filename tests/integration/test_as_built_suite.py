"""The robot as built in the node suite (issue 11 section 4): only the driver simulates it, the
kinematics and monitor nodes keep the nominal model; the bag stores both and ``bag info`` shows
how they differ; ``cableloop run --as-built`` and its errors."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import yaml

from cableloop_sim import load_mechanism
from cableloop_sim.as_built import as_built_mechanism, load_as_built
from cableloop_sim.config import CONFIG_DIR

EXAMPLE = CONFIG_DIR / "as_built" / "planar_symmetric_example.yaml"
CLI = [sys.executable, "-m", "cableloop_ros.cli"]
OFFSET = {"pulley_offsets": {"A1": [0.003, 0.0]}}
#: equilibria do not depend on damping; more of it lets the suite settle in a short run
DAMPED = {"cable_damping": 50.0}


#: a brisk path, so that the run is short
FAST_PATH = {"kinematics": {"max_velocity": 0.5, "max_acceleration": 5.0}}


def test_without_as_built_the_driver_simulates_the_nominal_mechanism(cableloop_suite_factory):
    h = cableloop_suite_factory()
    drv = h.suite["driver"]
    assert drv.robot is drv.mech is h.suite.mech and drv.get_parameter("as_built").value == ""


def test_only_the_driver_runs_the_robot_as_built_and_it_settles_where_the_as_built_model_says(
        cableloop_suite_factory):
    """A 3 mm offset of pulley A1: the nominal controller's set-points; the end-effector moves
    from where the nominal robot settles on them (the same simulator, without the suite) by
    the displacement the as-built model's forward kinematics predicts, within 5 %."""
    from cableloop_sim.physics import Simulator
    goal = np.array([0.15, 0.15])
    # rigid set-points: what this test measures is the geometry the controller does not know,
    # not the cables' stretch (issue 12's compensation, tested on its own)
    rigid = {"kinematics": {**FAST_PATH["kinematics"], "stretch_compensation": False}}
    h = cableloop_suite_factory(overrides=DAMPED, as_built=OFFSET, parameters=rigid)
    kin, drv, mon = h.suite["kinematics"], h.suite["driver"], h.suite["monitor"]
    nominal = h.suite.mech
    assert kin.mech is nominal and mon.mech is nominal and drv.mech is nominal
    assert nominal.config["pulley_offsets"] == {} and drv.robot.config["pulley_offsets"] == OFFSET["pulley_offsets"]
    assert np.allclose(drv.robot.anchors[0] - nominal.anchors[0], [0.003, 0.0])
    h.publish_goal(goal)
    h.wait_for_status("cableloop_kinematics: goal", "OK", timeout=0.5)
    h.wait_until(lambda: np.allclose(h.target(), goal, atol=1e-12), timeout=20.0, what="the path to end")
    h.advance(0.8)
    q = nominal.inverse_kinematics(goal).actuators
    sp = h.setpoints()  # the controller does not know the robot as built
    np.testing.assert_allclose(sp.position, q, atol=1e-12)
    reference = Simulator(nominal)
    reference.reset(goal)
    reference.command(q, effort=np.asarray(sp.effort))
    reference.settle(max_time=8.0)
    modes = drv.robot.forward_kinematics(q)
    predicted = modes[np.argmin(np.linalg.norm(modes - goal, axis=1))] - goal
    moved = h.ee_position() - reference.state().ee_position
    print(f"predicted {predicted * 1e3} mm, simulated {moved * 1e3} mm")
    assert np.linalg.norm(predicted) > 4e-4
    assert np.linalg.norm(moved - predicted) < 0.05 * np.linalg.norm(predicted)


def test_the_bag_holds_the_nominal_config_and_the_as_built_file(cableloop_suite_factory, tmp_path):
    from mcap.reader import make_reader

    from cableloop_ros.bag.info import bag_info, format_info
    h = cableloop_suite_factory(nodes=("kinematics", "driver", "monitor", "recorder"), bag_dir=str(tmp_path),
                                run_id="ab", as_built=str(EXAMPLE))
    assert h.suite["driver"].get_parameter("as_built").value == str(EXAMPLE)
    h.advance(0.2)
    h.suite.stop()
    bag = tmp_path / "ab"
    with open(next(bag.glob("*.mcap")), "rb") as f:  # an independent reader
        record = next(m for m in make_reader(f).iter_metadata() if m.name == "cableloop").metadata
    nominal = yaml.safe_load(record["mechanism_config"])
    built = yaml.safe_load(record["as_built_config"])
    assert nominal == load_mechanism("planar_symmetric").config.to_dict()
    assert record["as_built"] == EXAMPLE.read_text() and record["as_built_source"] == str(EXAMPLE)
    expected = as_built_mechanism(load_mechanism("planar_symmetric"), load_as_built(EXAMPLE))
    assert built == expected.config.to_dict()
    info = bag_info(bag)
    keys = {k for k, _, _ in info.as_built.differences}
    assert {"pulleys.pulley_offsets.A1", "cables.cable_stiffness", "springs.preload", "actuators.servo_kp"} <= keys
    text = format_info(info)
    assert "As built:" in text and "differs from the nominal mechanism in" in text
    assert "cables.cable_stiffness: 20000 (nominal) -> 16000 (as built)" in text


def test_a_nominal_bag_has_no_as_built_record(cableloop_suite_factory, tmp_path):
    from cableloop_ros.bag.info import bag_info, format_info
    h = cableloop_suite_factory(nodes=("kinematics", "driver", "monitor", "recorder"), bag_dir=str(tmp_path),
                                run_id="nominal")
    h.advance(0.1)
    h.suite.stop()
    info = bag_info(tmp_path / "nominal")
    assert info.as_built is None and not any(k.startswith("as_built") for k in info.run_metadata)
    assert "As built" not in format_info(info)


def test_cli_run_as_built_and_bag_info_show_the_difference(tmp_path, domain_id):
    out = subprocess.run([*CLI, "run", "--fast", "--goals", "none", "--duration", "0.5", "--as-built", str(EXAMPLE),
                          "--bag", str(tmp_path), "--run-id", "r", "--domain-id", str(domain_id)],
                         capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stderr
    assert f"simulated as built: {EXAMPLE}" in out.stdout
    info = subprocess.run([*CLI, "bag", "info", str(tmp_path / "r")], capture_output=True, text=True, timeout=120)
    assert info.returncode == 0, info.stderr
    assert "As built:" in info.stdout and "pulleys.pulley_offsets.A1: - (nominal) -> [0.003, -0.002]" in info.stdout


def test_cli_rejects_an_unknown_as_built_key_with_exit_2(tmp_path, domain_id):
    bad = tmp_path / "robot.yaml"
    bad.write_text("cable_stifness: 1.5e4\n")
    out = subprocess.run([*CLI, "run", "--fast", "--no-bag", "--as-built", str(bad), "--domain-id", str(domain_id)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "unknown key 'cable_stifness'; did you mean 'cable_stiffness'?" in lines[0]
    assert str(bad) in lines[0] and "Traceback" not in out.stderr


def test_a_standalone_driver_reads_its_as_built_parameter(ros_context, tmp_path):
    """``python -m cableloop_ros.driver_node --ros-args -p as_built:=FILE``: the node loads its
    nominal mechanism from its parameters and simulates the robot of FILE; a bad file is a
    ConfigError naming it (the node does not start with a robot it cannot build)."""
    from rclpy.parameter import Parameter

    from cableloop_ros.driver_node import DriverNode
    from cableloop_sim import ConfigError
    context = ros_context()
    node = DriverNode(context=context, parameter_overrides=[Parameter("as_built", value=str(EXAMPLE)),
                                                            Parameter("mode", value="lockstep")])
    try:
        node.trigger_configure()  # a managed node: configure loads the simulation
        assert node.mech.config["pulley_offsets"] == {}
        assert np.allclose(node.robot.anchors - node.mech.anchors,
                           [[0.003, -0.002], [-0.001, 0.0025], [0.0, 0.0015], [-0.002, -0.001]])
        assert node.sim.mech is node.robot and node.robot.config["cable_stiffness"] == 1.6e4
    finally:
        node.destroy_node()
    bad = tmp_path / "bad.yaml"
    bad.write_text("preloda: 3\n")
    with pytest.raises(ConfigError, match="unknown key 'preloda'; did you mean 'preload'"):
        DriverNode(context=context, parameter_overrides=[Parameter("as_built", value=str(bad)),
                                                         Parameter("mode", value="lockstep")])
