"""Issue 12 §2-3: calibration recovers the robot as built, in the simulator (no ROS).

The truth is the shipped as-built example (config/as_built/planar_symmetric_example.yaml):
pulleys 1-3 mm off, 8 mm pulleys where the drawing has points, EA -20 %, preload -7.5 %,
stiffness +10 %, noisy, biased and quantised sensors. The nominal controller drives the
simulated robot through the excitation poses; the calibration sees only the sensor readings
(encoders, load cells and, as motion capture, ee_position) and must find each deviation within
3 of its reported standard deviations, the pulleys within 0.5 mm; the calibrated model must then
put the end-effector where the nominal one could not (static error below 0.1 mm).
"""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from cableloop_sim.as_built import EXAMPLE, as_built_mechanism, load_as_built
from cableloop_sim.calibration import (calibrate, dwell_samples, excitation_poses, excitation_schedule,
                                       residual_as_built, samples_from_simulation)
from cableloop_sim.compensation import StretchCompensation
from cableloop_sim.errors import InputError, NotApplicableError
from cableloop_sim.sensors import Sensors


@pytest.fixture(scope="module")
def bench():
    from cableloop_sim.physics import Simulator
    nominal = load_mechanism("planar_symmetric")
    robot = as_built_mechanism(nominal, load_as_built(EXAMPLE))
    sim = Simulator(robot)
    sensors = Sensors.from_config(robot.config, robot.cable_names)
    samples = samples_from_simulation(sim, excitation_poses(nominal), sensors=sensors,
                                      compensation=StretchCompensation(nominal), controller=nominal)
    return nominal, robot, sim, samples, calibrate(nominal, samples)


def truth_of(robot, name: str) -> float:
    cfg = robot.config
    if name.startswith("pulleys."):
        _, pulley, axis = name.split(".")
        return float(cfg["pulley_offsets"].get(pulley, [0.0, 0.0])["xy".index(axis)])
    if name == "load_cell_bias":
        return float(cfg["load_cell_bias"])
    return float(cfg[name])


def test_the_as_built_deviations_are_recovered_within_three_standard_deviations(bench):
    nominal, robot, _, samples, result = bench
    assert len(samples) >= 20 and not result.unidentifiable
    names = [p.name for p in result.parameters]
    assert names[:8] == [f"pulleys.{n}.{a}" for n in ("A1", "B1", "A2", "B2") for a in "xy"]
    assert {"pulley_radius", "cable_stiffness", "preload", "stiffness", "load_cell_bias"} <= set(names)
    for p in result.parameters:
        truth = truth_of(robot, p.name)
        assert p.std > 0 and abs(p.value - truth) <= 3 * p.std, (p, truth)
        if p.name.startswith("pulleys."):
            assert abs(p.value - truth) < 5e-4
    # the fit explains the readings: residuals at the sensors' noise of a dwell's mean
    assert result.rms_after["encoders"] < 1e-6 < result.rms_before["encoders"]
    assert result.rms_after["springs"] < 0.05 < result.rms_before["springs"]


def test_the_calibrated_model_holds_the_robot_within_a_tenth_of_a_millimetre(bench):
    """Static error at 6 random feasible poses, stretch-compensated set-points of each model."""
    nominal, robot, sim, _, result = bench
    from helpers import random_poses
    calibrated = result.calibrated_mechanism()
    rng = np.random.default_rng(8)
    P = random_poses(nominal, 40, rng, shrink=0.8)
    P = P[nominal.in_workspace(P) & calibrated.in_workspace(P)][:6]
    errors = {}
    for label, model in (("nominal", nominal), ("calibrated", calibrated)):
        comp = StretchCompensation(model)
        out = []
        for p in P:
            st = model.statics(p)
            sim.set_configuration(p)
            sim.command(comp.actuator_positions(p, st.tensions), effort=st.actuator_forces)
            sim.settle(max_time=3.0, velocity=1e-7)
            out.append(np.linalg.norm(sim.state().ee_position - p))
        errors[label] = np.array(out)
    assert np.median(errors["nominal"]) > 1e-3  # several mm with the nominal model
    assert errors["calibrated"].max() < 1e-4, errors


def test_the_calibrated_yaml_loads_and_the_residual_as_built_is_the_truth(bench, tmp_path):
    nominal, robot, _, _, result = bench
    path = tmp_path / "calibrated.yaml"
    path.write_text(result.to_yaml("test"))
    loaded = load_mechanism(str(path))
    assert loaded.config["cable_stiffness"] == pytest.approx(result.parameter("cable_stiffness").value)
    text = path.read_text()
    assert "cable_stiffness" in text and "nominal 20000" in text and "load_cell_bias" in text
    rest = residual_as_built(loaded, robot)
    from cableloop_sim.as_built import apply_as_built, config_differences, parse_as_built
    rebuilt = apply_as_built(loaded.config, parse_as_built(rest))
    left = [k for k, a, b in config_differences(rebuilt.to_dict(), robot.config.to_dict())
            if not k.startswith(("mechanism", "description")) and not (isinstance(a, float) and abs(a - b) < 1e-12)]
    assert left == []


def test_without_motion_capture_the_frame_rotation_is_flagged_unidentifiable(bench):
    """Encoders zeroed at P_o and load cells see lengths and directions relative to the frame:
    turning every pulley about P_o (with the poses) changes almost none of them (only the round
    pulleys' fixed exits do), so one pulley coordinate is flagged, kept nominal, and the rest
    still fit the readings to the sensors' noise."""
    nominal, _, _, samples, with_mocap = bench
    result = calibrate(nominal, samples.without_ee())
    assert len(result.unidentifiable) == 1 and result.unidentifiable[0].startswith("pulleys."), result.report()
    flagged = result.parameter(result.unidentifiable[0])
    assert not flagged.identifiable and flagged.value == flagged.nominal and flagged.std == np.inf
    assert "unidentifiable" in result.report() and "mocap" not in result.rms_after
    assert result.rms_after["encoders"] < 1e-6
    assert not with_mocap.unidentifiable


def test_dwells_are_found_in_time_series_and_bad_input_is_refused():
    t = np.arange(0, 10, 0.01)
    target = np.where(t[:, None] < 4, [[0.0, 0.0]], [[0.1, 0.0]]) + np.where(t[:, None] > 4.5, 0.0, 0.0)
    target = np.where((t > 4) & (t < 4.5), 1, 0)[:, None] * t[:, None] * [1e-2, 0] + target  # a move
    q = np.where(t < 4, 1.0, 2.0)[:, None] * np.ones((1, 2))
    S = dwell_samples(t, target, q, None, np.ones((len(t), 4)), None, min_dwell=1.5, average=0.5)
    assert len(S) == 2 and np.allclose(S.actuator_positions, [[1, 1], [2, 2]])
    assert np.all(np.abs(S.counts - 50) <= 1)  # the last 0.5 s at 100 Hz, ends included
    with pytest.raises(InputError, match="no dwell"):
        dwell_samples(t[:100], target[:100], q[:100], None, np.ones((100, 4)), min_dwell=5.0)
    mech = load_mechanism("planar_symmetric")
    with pytest.raises(InputError, match="unknown parameter group"):
        calibrate(mech, S, ["pulleyz"], elastic_lengths=1.7)
    with pytest.raises(NotApplicableError):
        calibrate(load_mechanism("planar_three_loop"), S, ["cable_stiffness"], elastic_lengths=1.7)


def test_the_excitation_path_dwells_at_feasible_poses_spread_over_the_workspace():
    mech = load_mechanism("planar_symmetric")
    P = excitation_poses(mech)
    assert len(P) == 25 and np.all(mech.in_workspace(P))
    r = np.linalg.norm(P, axis=1)
    assert r.max() > 0.15 and len(np.unique(np.round(np.arctan2(P[1:, 1], P[1:, 0]), 3))) == 16  # rings turned half a step
    sched = excitation_schedule(mech, 0.12, dwell=2.5)
    times = np.array([t for t, _ in sched])
    assert np.all(np.diff(times) > 2.5) and np.allclose(sched[-1][1], mech.home)
    spatial = load_mechanism("spatial_symmetric")
    assert np.all(spatial.in_workspace(excitation_poses(spatial)))
