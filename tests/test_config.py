"""Configs: every shipped mechanism loads; broken files and overrides give errors naming file and key."""
from __future__ import annotations

import numpy as np
import pytest
import yaml

from cableloop_sim import ConfigError, available_mechanisms, load_mechanism
from cableloop_sim.config import MECHANISM_DIR

from helpers import SHIPPED


def test_every_contract_mechanism_is_shipped():
    assert set(SHIPPED) <= set(available_mechanisms())


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_config_loads_with_contract_names(name):
    mech = load_mechanism(name)
    assert mech.name == name
    assert mech.dof in (2, 3)
    assert len(mech.cable_names) == len(set(mech.cable_names))
    assert mech.bounds.shape == (2, mech.dof)
    assert np.all(mech.bounds[0] < mech.bounds[1])
    assert mech.footprint.contains(mech.home[None])[0]


def test_cable_names_follow_the_contract():
    assert load_mechanism("planar_symmetric").cable_names == ["a1", "b1", "a2", "b2"]
    assert load_mechanism("spatial_symmetric").cable_names == ["a1", "b1", "a2", "b2", "a3", "b3"]
    assert load_mechanism("planar_four_spool").cable_names == ["a1", "b1", "a2", "b2"]
    assert load_mechanism("spatial_six_spool").cable_names == ["a1", "b1", "a2", "b2", "a3", "b3"]


def _write(tmp_path, mutate):
    data = yaml.safe_load((MECHANISM_DIR / "planar_symmetric.yaml").read_text())
    mutate(data)
    path = tmp_path / "broken.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("mutate, words", [
    (lambda d: d["springs"].pop("preload"), ["broken.yaml", "springs.preload", "missing"]),
    (lambda d: d["springs"].update(colour="red"), ["broken.yaml", "springs.colour", "unknown"]),
    (lambda d: d.update(extras={}), ["broken.yaml", "extras", "unknown"]),
    (lambda d: d["masses"].update(end_effector_mass=-1.0), ["broken.yaml", "masses.end_effector_mass", "> 0"]),
    (lambda d: d["geometry"].update(half_width=0.0), ["broken.yaml", "geometry.half_width", "> 0"]),
    (lambda d: d["springs"].update(preload=-5.0), ["broken.yaml", "springs.preload", ">= 0"]),
    (lambda d: d["springs"].update(stiffness="stiff"), ["broken.yaml", "springs.stiffness", "number"]),
    (lambda d: d["simulation"].update(gravity="yes"), ["broken.yaml", "simulation.gravity", "true or false"]),
    (lambda d: d["cables"].update(max_tension=float("nan")), ["broken.yaml", "cables.max_tension", "finite"]),
    (lambda d: d.update(family="warp_drive"), ["broken.yaml", "warp_drive", "unknown family"]),
    (lambda d: d.pop("mechanism"), ["broken.yaml", "mechanism", "missing"]),
])
def test_broken_config_is_an_error_naming_file_and_key(tmp_path, mutate, words):
    path = _write(tmp_path, mutate)
    with pytest.raises(ConfigError) as err:
        load_mechanism(path)
    for word in words:
        assert word in str(err.value)


def test_not_yaml_and_not_a_mapping(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("geometry: [1, 2\n")
    with pytest.raises(ConfigError, match="bad.yaml.*YAML"):
        load_mechanism(bad)
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_mechanism(bad)


def test_unknown_mechanism_and_missing_file():
    with pytest.raises(ConfigError, match="unknown mechanism 'planar_symetric'.*planar_symmetric"):
        load_mechanism("planar_symetric")
    with pytest.raises(ConfigError, match="does not exist"):
        load_mechanism("/nonexistent/robot.yaml")


def test_overrides_replace_values_and_half_side_sets_both():
    mech = load_mechanism("planar_symmetric", half_side=1.0, preload=2.0, stiffness=-0.5)
    assert (mech.half_width, mech.half_height) == (1.0, 1.0)
    assert mech.preload == 2.0 and mech.stiffness == -0.5
    assert mech.config.overrides == {"half_side": 1.0, "preload": 2.0, "stiffness": -0.5}


def test_override_that_does_not_apply_is_an_error_naming_it():
    with pytest.raises(ConfigError, match="'preload' does not apply"):
        load_mechanism("planar_four_spool", preload=10.0)
    with pytest.raises(ConfigError, match="'circumradius' does not apply"):
        load_mechanism("planar_symmetric", circumradius=1.0)
    with pytest.raises(ConfigError, match="'warp' does not apply"):
        load_mechanism("spatial_symmetric", warp=1.0)


def test_tension_window_must_not_be_empty():
    with pytest.raises(ConfigError, match="min_tension.*exceeds.*max_tension"):
        load_mechanism("planar_symmetric", min_tension=50.0, max_tension=10.0)


def test_override_is_validated_like_the_file():
    with pytest.raises(ConfigError, match="end_effector_mass.*> 0"):
        load_mechanism("planar_symmetric", end_effector_mass=0.0)


def test_yaml_exponent_floats_are_numbers(tmp_path):
    path = _write(tmp_path, lambda d: d["cables"].update(cable_stiffness="2.5e4"))
    text = path.read_text().replace("'2.5e4'", "2.5e4")
    path.write_text(text)
    assert load_mechanism(path).config["cable_stiffness"] == 25000.0


def test_config_round_trips_through_yaml(tmp_path):
    mech = load_mechanism("spatial_symmetric", preload=12.0)
    path = tmp_path / "copy.yaml"
    path.write_text(mech.config.to_yaml())
    again = load_mechanism(path)
    assert again.config.sections == mech.config.sections
