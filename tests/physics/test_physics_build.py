"""Every mechanism's MuJoCo model: builds, resets, steps, renders; names from the domain; the
routing holds the thesis's length relations exactly; the package stays importable without
MuJoCo or ROS being loaded."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from cableloop_sim.errors import InputError, NotApplicableError, WorkspaceError
from helpers import random_poses
from physics_helpers import ALL_MECHANISMS, SPRING_LOADED


@pytest.mark.parametrize("name", ALL_MECHANISMS)
def test_model_builds_resets_steps_one_second_and_renders(name, simulator, tmp_path):
    sim = simulator(name)
    mech = sim.mech
    st = sim.reset()
    assert st.time == 0.0
    sim.step(int(round(1.0 / sim.timestep)))
    st = sim.state()
    assert st.time == pytest.approx(1.0)
    assert np.all(np.isfinite(st.ee_position)) and np.linalg.norm(st.ee_position - mech.home) < 1e-3 * mech.footprint.scale
    assert not any(st.slack.values())
    assert st.actuator_positions.shape == (len(mech.actuator_names),)
    assert st.spring_deformations.shape == st.spring_forces.shape == (len(mech.spring_names),)
    assert list(st.cable_tensions) == list(mech.cable_names) == list(st.cable_lengths) == list(st.slack)
    png = sim.render_png(tmp_path / f"{name}.png", width=320, height=240)
    from PIL import Image

    img = np.asarray(Image.open(png))
    assert img.shape == (240, 320, 3) and img.std() > 5  # a picture, not a blank frame


@pytest.mark.parametrize("name", ALL_MECHANISMS)
def test_mjcf_export_reloads_with_domain_names(name, tmp_path):
    import mujoco

    from cableloop_sim.physics import export_xml

    mech = load_mechanism(name)
    path = tmp_path / f"{name}.xml"
    xml = export_xml(mech, path)
    assert path.read_text() == xml
    m = mujoco.MjModel.from_xml_string(xml)
    names = lambda obj, n: {mujoco.mj_id2name(m, obj, i) for i in range(n)}  # noqa: E731
    tendons, actuators = names(mujoco.mjtObj.mjOBJ_TENDON, m.ntendon), names(mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu)
    sensors = names(mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor)
    for c in mech.cable_names:
        assert f"cable_{c}" in tendons and f"tension_{c}" in sensors
    for a in mech.actuator_names + mech.spring_names:
        assert a in actuators and f"{a}_force" in sensors
    assert "end_effector" in names(mujoco.mjtObj.mjOBJ_BODY, m.nbody)


def test_domain_names_of_planar_symmetric():
    import mujoco

    from cableloop_sim.physics import build_model

    m = build_model(load_mechanism("planar_symmetric")).model
    for obj, name in [(mujoco.mjtObj.mjOBJ_JOINT, "slider1"), (mujoco.mjtObj.mjOBJ_JOINT, "spring2"),
                      (mujoco.mjtObj.mjOBJ_TENDON, "cable_a1"), (mujoco.mjtObj.mjOBJ_SITE, "pulley_A1"),
                      (mujoco.mjtObj.mjOBJ_SITE, "pulley_B2"), (mujoco.mjtObj.mjOBJ_SENSOR, "tension_b2"),
                      (mujoco.mjtObj.mjOBJ_ACTUATOR, "spring1"), (mujoco.mjtObj.mjOBJ_CAMERA, "overview")]:
        assert mujoco.mj_name2id(m, obj, name) >= 0, name


@pytest.mark.parametrize("name", SPRING_LOADED)
def test_eqs_3_24_3_25_and_3_2_3_3_hold_by_construction(name, simulator):
    """Each piece's length is |PA_i| - alpha l_m - beta delta + const: at the inverse kinematics
    of any pose the tendon lengths equal those of the reference pose (to rounding), and the
    routing coefficients are the thesis's (slider -alpha, carriage -beta)."""
    sim = simulator(name)
    mech = sim.mech
    aa, ba, ab, bb = mech.routing
    for j, c in enumerate(sim.cables):
        i = j // 2 + 1
        alpha, beta = (aa, ba) if j % 2 == 0 else (ab, bb)
        expected = {k: v for k, v in ((f"slider{i}", -alpha), (f"spring{i}", -beta)) if v}
        assert {k: v for k, v in c.coefficients.items() if v} == expected
    _lengths_constant_along_ik(sim, random_poses(mech, 25, np.random.default_rng(7), shrink=0.98))


@pytest.mark.parametrize("name", ["planar_four_spool", "spatial_six_spool", "planar_three_loop", "planar_decoupled"])
def test_other_routings_keep_every_piece_length_along_the_ik(name, simulator):
    """Spool: |PA_j| + q_j constant (q = L0 - L); ch. 2: the loop closure (2.2); ch. 7: (7.1)-(7.6)."""
    sim = simulator(name)
    mech = sim.mech
    P = random_poses(mech, 60, np.random.default_rng(8), shrink=0.9)
    if name == "planar_three_loop":
        P = P[mech.reachable(P)][:20]
        loop = mech.loop_lengths
        sim.set_configuration(P[0])
        assert np.allclose([sim.state().piece_lengths[c] for c in mech.cable_names], loop, atol=1e-12)
    _lengths_constant_along_ik(sim, P[:20])


def _lengths_constant_along_ik(sim, P):
    mech = sim.mech
    sim.set_configuration(mech.home)
    home = np.array([sim.state().piece_lengths[c] for c in mech.cable_names])
    spans, lengths = [], []
    for p in P:
        sim.set_configuration(p)
        st = sim.state()
        lengths.append([st.piece_lengths[c] for c in mech.cable_names])
        spans.append([st.cable_lengths[c] for c in mech.cable_names])
    scale = mech.footprint.scale
    np.testing.assert_allclose(np.array(lengths), np.broadcast_to(home, (len(P), home.size)), rtol=0, atol=1e-12 * scale)
    if all(c.has_span for c in sim.cables):
        np.testing.assert_allclose(np.array(spans), mech.inverse_kinematics(P).cable_lengths, rtol=0, atol=1e-12 * scale)
    sim.reset()


def test_bad_input_is_an_input_error(simulator):
    sim = simulator("planar_symmetric")
    with pytest.raises(InputError, match="position"):
        sim.command([0.0, np.nan])
    with pytest.raises(InputError, match="shape"):
        sim.command([0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="effort"):
        sim.command([0.0, 0.0], effort=[1.0])
    with pytest.raises(InputError, match="mode"):
        sim.set_actuator_mode("velocity")
    with pytest.raises(InputError, match="f"):
        sim.apply_force([np.inf, 0.0])
    with pytest.raises(InputError, match="step count"):
        sim.step(0)
    with pytest.raises(InputError, match="step count"):
        sim.step(2.5)
    with pytest.raises(WorkspaceError):
        sim.reset([1.0, 0.0])
    with pytest.raises(InputError, match="image size"):
        sim.render_png("x.png", width=5)
    sim.set_actuator_mode("force")
    with pytest.raises(InputError, match="velocity"):
        sim.command([0.0, 0.0], velocity=[0.0, 0.0])
    sim.set_actuator_mode("position")


def test_unknown_family_is_not_applicable():
    from cableloop_sim.physics import build_model

    mech = load_mechanism("planar_symmetric")
    mech.family = "no_such_family"
    with pytest.raises(NotApplicableError, match="no_such_family"):
        build_model(mech)


def test_importing_the_package_loads_neither_mujoco_nor_ros():
    code = ("import sys, cableloop_sim, cableloop_sim.physics; from cableloop_sim.physics import ROUTINGS; "
            "assert 'mujoco' not in sys.modules, 'mujoco'; assert 'rclpy' not in sys.modules, 'rclpy'")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_cli_export_xml_and_render(tmp_path, capsys):
    import argparse

    from cableloop_ros.sim_cli import register_cli

    parser = argparse.ArgumentParser()
    register_cli(parser.add_subparsers(dest="command"))
    out = tmp_path / "m.xml"
    args = parser.parse_args(["sim", "export-xml", "--mechanism", "planar_nonsymmetric", "--out", str(out)])
    assert args.func(args) == 0 and out.read_text().startswith("<mujoco")
    args = parser.parse_args(["sim", "export-xml", "--mechanism", "spatial_symmetric", "--set", "preload=30"])
    assert args.func(args) == 0 and "<mujoco" in capsys.readouterr().out
    png = tmp_path / "m.png"
    args = parser.parse_args(["sim", "render", "--mechanism", "planar_three_loop", "--pose", "0.02", "0.01",
                              "--out", str(png), "--width", "160", "--height", "120"])
    assert args.func(args) == 0 and png.read_bytes()[:4] == b"\x89PNG"
    from cableloop_ros.cli import main  # errors are reported by the entry point, in one line
    assert main(["sim", "export-xml", "--mechanism", "no_such_mechanism"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("cableloop sim: error:") and "no_such_mechanism" in err and "Traceback" not in err
