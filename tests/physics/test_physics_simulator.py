"""The Simulator's interface (contract section 2): modes, set-points with velocity and
feed-forward, external force, state fields, stepping in one call."""
from __future__ import annotations

import numpy as np
import pytest


def test_force_mode_keeps_the_present_force_and_position_mode_the_present_position(simulator):
    sim = simulator("planar_symmetric")
    mech = sim.mech
    st = sim.reset([0.05, -0.03])
    sim.set_actuator_mode("force")
    assert sim.actuator_mode == "force"
    sim.step(50)
    st1 = sim.state()
    np.testing.assert_allclose(st1.actuator_forces, st.actuator_forces, atol=1e-6 * mech.preload)
    assert np.abs(st1.ee_position - st.ee_position).max() < 1e-6  # still the equilibrium
    sim.command(st.actuator_forces + [1.0, 0.0])  # force mode: forces
    sim.step(5)
    assert sim.state().actuator_forces[0] == pytest.approx(st.actuator_forces[0] + 1.0, abs=1e-9)
    st = sim.reset([0.05, -0.03])
    sim.set_actuator_mode("force")
    sim.step(20)
    sim.set_actuator_mode("position")  # from rest: same force, same place
    sim.step(200)
    st2 = sim.state()
    np.testing.assert_allclose(st2.actuator_forces, st.actuator_forces, atol=1e-6 * mech.preload)
    np.testing.assert_allclose(st2.actuator_positions, st.actuator_positions, atol=1e-7)


def test_feed_forward_removes_the_servo_error_and_forces_are_clamped(simulator):
    sim = simulator("planar_symmetric")
    mech = sim.mech
    p = np.array([0.12, 0.1])
    sim.reset(p)
    q = sim.state().actuator_positions
    f_m = mech.statics(p).actuator_forces
    sim.command(q)  # no feed-forward: the servo needs an error kp (q_d - q) = f_m
    sim.settle()
    err = sim.state().actuator_positions - q
    np.testing.assert_allclose(err, -f_m / sim.kp, rtol=0.15)  # (the pose, hence f_m, moves a little)
    sim.command(q, velocity=np.zeros(2), effort=f_m)
    sim.settle()
    assert np.abs(sim.state().actuator_positions - q).max() < 1e-3 * np.abs(err).max()
    sim.command(q + 1.0)  # 1 m away: the servo saturates
    sim.step(2)
    assert np.all(np.abs(sim.state().actuator_forces) <= sim.max_actuator_force + 1e-9)
    sim.reset()


def test_applied_force_persists_and_is_balanced_by_the_cables(simulator):
    sim = simulator("spatial_symmetric")
    mech = sim.mech
    f = np.array([2.0, -3.0, 1.0])
    sim.apply_force(f)
    st = sim.reset()
    np.testing.assert_allclose(sim.external_force, f)
    sim.step(200)
    st = sim.state()
    S = (mech.anchors - st.ee_position) / np.linalg.norm(mech.anchors - st.ee_position, axis=1)[:, None]
    np.testing.assert_allclose(S.T @ st.tensions(mech.cable_names) + f, 0.0, atol=1e-4 * mech.preload)
    assert np.all(sim.data.xfrc_applied[sim._ee_body, :3] == f)


def test_state_fields_and_time(simulator):
    sim = simulator("planar_nonsymmetric")
    mech = sim.mech
    st = sim.reset()
    assert st.time == 0.0 and sim.time == 0.0
    sim.step(123)
    st = sim.state()
    assert st.time == pytest.approx(123 * sim.timestep)
    for field in ("ee_position", "ee_velocity"):
        assert getattr(st, field).shape == (mech.dof,)
    for field in ("actuator_positions", "actuator_velocities", "actuator_forces"):
        assert getattr(st, field).shape == (len(mech.actuator_names),)
    np.testing.assert_allclose(st.spring_forces, mech.preload + mech.stiffness * st.spring_deformations)
    kin = mech.inverse_kinematics(st.ee_position)
    np.testing.assert_allclose([st.cable_lengths[c] for c in mech.cable_names], kin.cable_lengths, atol=1e-9)
    assert set(st.slack.values()) == {False}


def test_spring_less_mechanisms_report_empty_spring_arrays(simulator):
    for name in ("planar_four_spool", "planar_three_loop", "planar_decoupled"):
        st = simulator(name).reset()
        assert st.spring_deformations.shape == (0,) and st.spring_forces.shape == (0,)


def test_step_runs_many_steps_in_one_call(simulator, monkeypatch):
    import mujoco

    sim = simulator("planar_symmetric")
    sim.reset()
    calls = []
    real = mujoco.mj_step
    monkeypatch.setattr(mujoco, "mj_step", lambda m, d, nstep=1: (calls.append(nstep), real(m, d, nstep=nstep)))
    sim.step(500)
    assert calls == [500]
    assert sim.time == pytest.approx(500 * sim.timestep)


def test_timestep_from_config_or_argument():
    from cableloop_sim import load_mechanism
    from cableloop_sim.errors import InputError
    from cableloop_sim.physics import Simulator

    mech = load_mechanism("planar_symmetric")
    assert Simulator(mech).timestep == float(mech.config["timestep"])
    assert Simulator(mech, timestep=5e-4).timestep == 5e-4
    with pytest.raises(InputError, match="timestep"):
        Simulator(mech, timestep=-1)
