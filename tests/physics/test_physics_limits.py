"""The simulated robot's limits (issue 9 "the frame is solid", issue 10): the frame stops keep the
end-effector inside the footprint under any push, their reaction balances the push, the sliders'
and carriages' joints stop at the configured travel and stroke, and the spool robots' tension
distribution gives the preload that survives an unexpected push, as the analytic model says."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from cableloop_sim.physics import Simulator


def cable_force_on_P(sim) -> np.ndarray:
    """sum_j t_j s_j from the measured tensions and the free spans' directions."""
    m = sim.mech
    st = sim.state()
    starts, ends, cables = m.span_points(np.clip(st.ee_position, m.footprint.lower, m.footprint.upper))
    s = ends - st.ee_position
    s /= np.linalg.norm(s, axis=1)[:, None]
    t = st.tensions(m.cable_names)[cables]
    return (t[:, None] * s).sum(axis=0)


@pytest.mark.parametrize("name", ["planar_symmetric", "spatial_symmetric", "planar_three_loop", "planar_four_spool"])
@pytest.mark.parametrize("push", [60.0, 1000.0])
def test_the_frame_is_solid(name, push):
    """A 60 N and a 1000 N push (today the end-effector of planar_symmetric went to x = 0.74 m and
    1.89 m): the end-effector never leaves the footprint, and at the frame the force balance of P
    holds, push + cables + frame reaction = m_p a, with the frame taking what the cables cannot."""
    mech = load_mechanism(name)
    sim = Simulator(mech)
    d = np.zeros(mech.dof)
    d[0] = 1.0
    sim.apply_force(push * d)
    worst = -np.inf
    for _ in range(30):
        sim.step(100)
        worst = max(worst, -float(mech.footprint.margin(sim.state().ee_position[None])[0]))
    assert worst < 0.0  # strictly inside the footprint, all the time
    st = sim.state()
    reaction = sim.frame_reaction()
    acc = sim.data.qacc[sim._v_ee]
    balance = push * d + cable_force_on_P(sim) + reaction - mech.end_effector_mass * acc
    assert np.abs(balance).max() < 1e-3 * push + 0.05
    if push == 1000.0:
        assert reaction @ d < -0.7 * push  # the frame holds most of it
        assert -float(mech.footprint.margin(st.ee_position[None])[0]) > -2e-3 * mech.footprint.scale  # at the frame
    else:
        assert np.linalg.norm(reaction) < 1e-9 or reaction @ d < 0


def test_joint_stops_are_the_configured_travel_and_stroke():
    mech = load_mechanism("planar_symmetric", travel=[-0.05, 0.06], stroke=[0.0, 0.02])
    sim = Simulator(mech)
    m = sim.model
    import mujoco
    for name, lo, hi in (("slider1", -0.05, 0.06), ("slider2", -0.05, 0.06), ("spring1", 0.0, 0.02)):
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        assert m.jnt_limited[j] and tuple(m.jnt_range[j]) == pytest.approx((lo, hi))
    # pushed hard, the carriage stops at its stroke and the stop carries the load
    sim.apply_force([-80.0, 0.0])
    sim.step(2000)
    st = sim.state()
    assert st.spring_deformations.max() <= 0.02 + 1e-3
    assert max(abs(v) for v in sim.stop_forces().values()) > 1.0
    default = Simulator(load_mechanism("planar_symmetric"))
    j = mujoco.mj_name2id(default.model, mujoco.mjtObj.mjOBJ_JOINT, "spring1")
    np.testing.assert_allclose(default.model.jnt_range[j], default.mech.limits.stroke[0])


@pytest.mark.parametrize("name", ["planar_four_spool", "spatial_six_spool", "planar_three_loop"])
def test_the_spool_preload_survives_a_5_N_push_in_16_directions_in_simulation(name):
    """The default distribution: at home the simulated robot settles with t_m in every cable, and a
    5 N push from each of 16 directions leaves every cable above min_tension, at the tensions the
    held-robot model predicts; with minimum_norm the same push slackens a cable."""
    from cableloop_sim.analysis.disturbance import push_margin
    for method in ("reference", "minimum_norm"):
        mech = load_mechanism(name, tension_distribution=method)
        sim = Simulator(mech)
        b = mech.limits
        pm = push_margin(mech, mech.home[None])
        np.testing.assert_allclose(sim.state().tensions(mech.cable_names), pm.tensions[0], atol=0.01)
        lowest, error = np.inf, 0.0
        for k in range(16):
            th = 2 * np.pi * k / 16
            f = 5.0 * np.array([np.cos(th), np.sin(th), 0.3][: mech.dof])
            sim.apply_force(f)
            sim.settle(max_time=2.0)
            t = sim.state().tensions(mech.cable_names)
            lowest = min(lowest, float(t.min()))
            error = max(error, float(np.abs(t - (pm.tensions[0] + pm.response[0] @ f)).max()))
        if method == "reference":
            assert lowest >= b.min_tension
            assert error < 0.1
        else:
            assert lowest < 0.5 * b.min_tension  # slack
