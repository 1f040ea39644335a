"""Issue 12 §2: ``cableloop run --goals calibration`` and ``cableloop calibrate BAG``.

The bag of the calibration test is written here from the simulated robot as built (the shipped
example) through its sensors, message by message as the driver and kinematics node stamp them
(encoders on /cableloop/joint_states, load cells on /cableloop/cable_tensions, motion capture on
/cableloop/ee_position, the reference on /cableloop/target): the full suite takes 15 min of a
loaded host for the 108 s path (benchmarks/calibration.py runs it). The truth is the as-built
file; the command must find it from the bag alone.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from cableloop_sim import load_mechanism
from cableloop_sim.as_built import EXAMPLE, as_built_mechanism, load_as_built
from cableloop_sim.calibration import excitation_poses, excitation_schedule
from cableloop_sim.compensation import StretchCompensation
from cableloop_sim.sensors import Sensors
from cableloop_ros.bag.writer import BagWriter
from cableloop_ros.cli import main as cableloop
from msgs_py import topics
from msgs_py.convert import joint_state, point_stamped

SAMPLES = Path("/work/shared/data/rosbag2-samples")


def write_calibration_bag(path: Path, poses: np.ndarray, settle: float = 2.0, dwell: float = 0.8) -> None:
    from cableloop_sim.physics import Simulator
    nominal = load_mechanism("planar_symmetric")
    robot = as_built_mechanism(nominal, load_as_built(EXAMPLE))
    sim, comp = Simulator(robot), StretchCompensation(nominal)
    sensors = Sensors.from_config(robot.config, robot.cable_names)
    names = [*nominal.actuator_names, *nominal.spring_names, "ee_x", "ee_y"]
    writer = BagWriter(path.parent, path.name)
    t_ns = 0
    for p in poses:
        st = nominal.statics(p)
        sim.set_configuration(p)
        sim.command(comp.actuator_positions(p, st.tensions), effort=st.actuator_forces)
        for k in range(int(round((settle + dwell) / 0.01))):  # 100 Hz readings while it settles and dwells
            t_ns += 10_000_000
            writer.write_message(topics.TARGET.name, point_stamped(p, "world", t_ns), t_ns)
            sim.step(int(round(0.01 / sim.timestep)))
            s = sim.state()
            r = sensors.read(s)
            pos = np.concatenate([r.actuator_positions, r.spring_deformations, r.ee_position])
            writer.write_message(topics.JOINT_STATES.name, joint_state(names, pos, None, None, t_ns), t_ns)
            writer.write_message(topics.CABLE_TENSIONS.name,
                                 joint_state(nominal.cable_names, None, None, r.tensions, t_ns), t_ns)
            writer.write_message(topics.EE_POSITION.name, point_stamped(r.ee_position, "world", t_ns), t_ns)
    writer.close()


@pytest.fixture(scope="module")
def calibration_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("cal") / "example"
    write_calibration_bag(path, excitation_poses(load_mechanism("planar_symmetric")))
    return path


def estimates(out: str) -> dict[str, tuple[float, float]]:
    rows = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 4 and (parts[0].startswith("pulleys.") or parts[0] in ("pulley_radius", "cable_stiffness",
                                                                                 "preload", "stiffness", "load_cell_bias")):
            rows[parts[0]] = (float(parts[2]), float(parts[3]))
    return rows


def test_calibrate_recovers_the_shipped_example_from_its_bag(calibration_bag, tmp_path, capsys):
    out = tmp_path / "calibrated.yaml"
    assert cableloop(["calibrate", str(calibration_bag), "--mechanism", "planar_symmetric", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    found = estimates(text)
    truth = load_as_built(EXAMPLE).deviations
    for name, (value, std) in found.items():
        if name.startswith("pulleys."):
            _, pulley, axis = name.split(".")
            expected = truth["pulley_offsets"][pulley]["xy".index(axis)]
            assert abs(value - expected) < 5e-4
        else:
            expected = truth[name]
        assert abs(value - expected) <= 3 * std, (name, value, std, expected)
    assert len(found) == 13 and "25 static samples" in text and "with an external measurement" in text
    calibrated = load_mechanism(str(out))  # what --mechanism accepts
    assert calibrated.config["pulley_radius"] == pytest.approx(found["pulley_radius"][0], rel=1e-5)
    assert yaml.safe_load(out.read_text())["mechanism"] == "planar_symmetric_calibrated"
    assert out.with_suffix(".png").stat().st_size > 10_000
    # the residuals: the nominal model misses the readings by far more than the calibrated one
    enc = [line for line in text.splitlines() if line.strip().startswith("encoders")][0].split()
    assert float(enc[1]) > 100 * float(enc[3])


def test_calibrate_without_motion_capture_flags_what_it_cannot_see(calibration_bag, tmp_path, capsys):
    out = tmp_path / "c.yaml"
    assert cableloop(["calibrate", str(calibration_bag), "--mechanism", "planar_symmetric", "--out", str(out),
                      "--no-ee", "--estimate", "pulleys,pulley_radius,cable_stiffness,preload,stiffness,load_cell_bias"]) == 0
    text = capsys.readouterr().out
    assert "without an external measurement" in text and "unidentifiable from these data: pulleys." in text
    load_mechanism(str(out))


def test_calibrate_refuses_bad_input_in_one_line(tmp_path, capsys):
    args = ["calibrate", str(SAMPLES / "talker"), "--mechanism", "planar_symmetric", "--out", str(tmp_path / "c.yaml")]
    assert cableloop(args) == 2  # a rosbag2 bag of someone else's run: nothing to calibrate from
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no encoder and load-cell readings" in err
    assert cableloop(["calibrate", str(tmp_path / "nope"), "--mechanism", "planar_symmetric"]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert cableloop(["calibrate", str(SAMPLES / "talker"), "--mechanism", "planar_symmetric",
                      "--estimate", "pulleys,friction"]) == 2
    assert "unknown group 'friction'" in capsys.readouterr().err
    assert cableloop(["calibrate", str(SAMPLES / "talker"), "--mechanism", "planar_symmetric", "--out", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_a_run_on_the_calibration_path_records_its_goals(tmp_path, domain_id, capfd):
    mech = load_mechanism("planar_symmetric")
    code = cableloop(["run", "--fast", "--goals", "calibration", "--duration", "4", "--bag", str(tmp_path),
                      "--run-id", "cal", "--domain-id", str(domain_id)])
    assert code == 0
    assert "goals calibration" in capfd.readouterr().out
    from cableloop_ros.bag.reader import iter_decoded
    from msgs_py.convert import point_array
    goals = [point_array(m.message, 2) for m in iter_decoded(tmp_path / "cal", topics=[topics.APPLIED_GOAL.name])]
    schedule = excitation_schedule(mech, 0.6 * 0.2)
    due = [g for t, g in schedule if t <= 4.0]
    assert len(goals) == len(due) >= 1
    np.testing.assert_allclose(goals, due, atol=1e-12)
