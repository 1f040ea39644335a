"""As-built descriptions (issue 11 section 4), library side: the one transformation
``apply_as_built(nominal config, deviations) -> config``, its errors, and the analytic model of
the robot as built (the mechanism of that config)."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import ConfigError, load_mechanism
from cableloop_sim.as_built import (AsBuiltError, apply_as_built, as_built_mechanism, config_differences,
                                    load_as_built)
from cableloop_sim.config import CONFIG_DIR

from helpers import SHIPPED

EXAMPLE = CONFIG_DIR / "as_built" / "planar_symmetric_example.yaml"


@pytest.mark.parametrize("name", SHIPPED)
def test_no_deviation_is_the_nominal_robot_exactly(name, rng):
    """An empty description changes nothing: same config, and a model whose kinematics and
    statics agree bit for bit with the nominal one."""
    nominal = load_mechanism(name)
    built = as_built_mechanism(nominal, {})
    assert built.config.to_dict() == nominal.config.to_dict()
    assert config_differences(nominal.config.to_dict(), built.config.to_dict()) == []
    lo, hi = nominal.footprint.lower, nominal.footprint.upper
    P = rng.uniform(lo, hi, size=(200, nominal.dof))
    P = P[nominal.footprint.margin(P) > 0.02 * nominal.footprint.scale][:20]
    a, b = nominal.inverse_kinematics(P), built.inverse_kinematics(P)
    assert np.array_equal(a.actuators, b.actuators) and np.array_equal(a.cable_lengths, b.cable_lengths)
    assert np.array_equal(nominal.statics(P).tensions, built.statics(P).tensions)


def test_a_pulley_offset_moves_that_pulley_only_and_adds_to_the_nominal_offset():
    nominal = load_mechanism("planar_symmetric", pulley_offsets={"B2": [0.001, 0.0]})
    built = as_built_mechanism(nominal, {"pulley_offsets": {"A1": [0.003, -0.001], "B2": [0.0, 0.002]}})
    moved = built.anchors - nominal.anchors
    assert np.allclose(moved[built.layout.index("A1")], [0.003, -0.001], atol=1e-15)
    assert np.allclose(moved[built.layout.index("B2")], [0.0, 0.002], atol=1e-15)
    assert np.array_equal(moved[[built.layout.index("B1"), built.layout.index("A2")]], np.zeros((2, 2)))
    assert built.config["pulley_offsets"]["B2"] == [0.001, 0.002]
    # the robot is assembled at P_o like the nominal one: same actuator zero there, not elsewhere
    assert np.allclose(built.inverse_kinematics(built.home).actuators, 0.0, atol=1e-15)
    assert not np.allclose(built.inverse_kinematics([0.15, 0.15]).actuators,
                           nominal.inverse_kinematics([0.15, 0.15]).actuators, atol=1e-6)


def test_three_loop_pulleys_are_named_a_ij_and_offset_like_the_others():
    nominal = load_mechanism("planar_three_loop")
    built = as_built_mechanism(nominal, {"pulley_offsets": {"A22": [0.0, 0.003]}})
    assert built.layout.names == ("A11", "A12", "A21", "A22", "A31", "A32")
    assert np.allclose(built.pulleys[1, 1] - nominal.pulleys[1, 1], [0.0, 0.003])
    assert not np.isclose(built.loop_lengths[1], nominal.loop_lengths[1])


def test_scalar_deviations_replace_the_nominal_values():
    nominal = load_mechanism("planar_symmetric")
    built = as_built_mechanism(nominal, {"cable_stiffness": 1.5e4, "preload": 38, "servo_kp": 5e5,
                                         "encoder_noise": 1e-5, "carriage_mass": 0.008, "gravity": True})
    assert built.config["cable_stiffness"] == 1.5e4 and built.preload == 38.0 and built.config["servo_kp"] == 5e5
    assert built.config["encoder_noise"] == 1e-5 and built.carriage_mass == 0.008 and built.config["gravity"] is True
    assert nominal.config["cable_stiffness"] == 2.0e4 and nominal.preload == 40.0  # the nominal is untouched
    keys = {k for k, _, _ in config_differences(nominal.config.to_dict(), built.config.to_dict())}
    assert keys == {"cables.cable_stiffness", "springs.preload", "actuators.servo_kp", "sensors.encoder_noise",
                    "masses.carriage_mass", "simulation.gravity"}


@pytest.mark.parametrize("deviation, words", [
    ({"cable_stifness": 1e4}, "unknown key 'cable_stifness'; did you mean 'cable_stiffness'?"),
    ({"pully_offsets": {}}, "did you mean 'pulley_offsets'?"),
    ({"half_side": 0.3}, "'half_side' is the nominal drawing's geometry"),
    ({"min_tension": 2.0}, "'min_tension' is the controller's tension floor"),
    ({"timestep": 1e-4}, "'timestep' is a simulator setting"),
    ({"drive_preload": 3.0}, "'drive_preload' does not apply to planar_spring_loaded_symmetric"),
    ({"pulley_offsets": {"C1": [0.0, 0.0]}}, "names pulley 'C1', which planar_symmetric does not have"),
    ({"pulley_offsets": {"A1": [0.001]}}, "'pulleys.pulley_offsets.A1' must be [dx, dy]"),
    ({"pulley_offsets": [0.003, 0.0]}, "expected a mapping of pulley names to offsets"),
    ({"pulley_kinds": {"B2": "swivel"}, "pulley_radius": 0.01}, "swivel pulleys are not modelled yet"),
    ({"pulley_radii": {"B2": 0.4}}, "pulley B2's radius 0.4 m reaches the reference pose"),
    ({"preload": "strong"}, "'springs.preload': expected a number"),
    ({"mechanism": "spatial_symmetric"}, "describes mechanism 'spatial_symmetric'"),
])
def test_a_bad_deviation_is_one_line_naming_the_key(tmp_path, deviation, words):
    path = tmp_path / "robot.yaml"
    import yaml
    path.write_text(yaml.safe_dump(deviation))
    with pytest.raises(AsBuiltError) as err:
        apply_as_built(load_mechanism("planar_symmetric").config, load_as_built(path))
    text = str(err.value)
    assert words in text and "\n" not in text and str(path) in text
    assert isinstance(err.value, ConfigError)


def test_pulley_offsets_do_not_apply_to_a_mechanism_without_frame_pulleys():
    with pytest.raises(AsBuiltError, match="planar_decoupled has no frame pulleys"):
        apply_as_built(load_mechanism("planar_decoupled").config, {"pulley_offsets": {"A1": [0.0, 0.0]}})
    built = as_built_mechanism(load_mechanism("planar_decoupled"), {"assist_preload": 9.0, "connector_mass": 0.02})
    assert built.config["assist_preload"] == 9.0


def test_a_missing_or_unreadable_file_is_named(tmp_path):
    with pytest.raises(AsBuiltError, match="does not exist"):
        load_as_built(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("pulley_offsets: {A1: [0.003, 0.0]\n")
    with pytest.raises(AsBuiltError, match="not valid YAML"):
        load_as_built(bad)
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(AsBuiltError, match="mapping of deviations"):
        load_as_built(bad)


def test_the_shipped_example_applies_to_its_mechanism():
    nominal = load_mechanism("planar_symmetric")
    example = load_as_built(EXAMPLE)
    assert example.mechanism == "planar_symmetric" and "pulley_offsets" in example.text
    built = as_built_mechanism(nominal, example)
    diffs = dict((k, (a, b)) for k, a, b in config_differences(nominal.config.to_dict(), built.config.to_dict()))
    assert "pulleys.pulley_offsets.A1" in diffs and "cables.cable_stiffness" in diffs
    assert built.name == nominal.name and built.cable_names == nominal.cable_names


@pytest.mark.parametrize("name, words", [
    ("spatial_symmetric", "spatial frames need swivel pulleys"),
    ("planar_three_loop", "cables leave their pulleys towards moving bodies"),
])
def test_a_radius_is_refused_where_it_is_not_modelled_yet(name, words):
    with pytest.raises(AsBuiltError, match=words):
        apply_as_built(load_mechanism(name).config, {"pulley_radius": 0.01})


def test_a_radius_on_the_planar_rectangle_gives_the_robot_round_pulleys():
    nominal = load_mechanism("planar_symmetric")
    built = as_built_mechanism(nominal, {"pulley_radii": {"A1": 0.01}})
    assert built.layout.radii.tolist() == [0.01, 0.0, 0.0, 0.0]
    p = np.array([0.1, -0.05])
    assert np.linalg.norm(built.span_points(p)[1][0] - built.anchors[0]) == pytest.approx(0.01)
    assert not np.allclose(built.inverse_kinematics(p).actuators, nominal.inverse_kinematics(p).actuators)
