"""A push beyond the force set, then let go: the robot comes back home and stops (issue 11 follow-up).

A 60 N push on ``planar_symmetric`` (its cables resist about 18 N at P_o) slackens one piece of
each loop. The other piece is then held taut by its spring carriage at f_s/beta whatever the pose,
a V-shaped potential around P_o, and none of the cables stretches as the end-effector moves: the
cables' dampers (2 % of critical) only act at the bounces. Without the carriages' losses
(``carriage_damping``) the end-effector roamed the workspace for tens of seconds with two cables
slack, though no energy was created: the mechanical energy (kinetic + cable elastic + springs)
decays the same at 0.5 ms as at 0.1 ms and with the sliders locked.

Energy bookkeeping, independent of MuJoCo's own: kinetic 1/2 v^T M v (``mj_mulM``), each cable's
1/2 (EA/L) (L - L_n)^2 while stretched, each spring's f_o delta + 1/2 k delta^2 (its force
-(f_o + k delta)), each servo's (:func:`servo_energy`); all relative to the settled state at P_o.
With the set-points held, every element but the dampers is conservative: the total can only fall.
"""
from __future__ import annotations

import numpy as np
import pytest

PUSH_N, PUSH_S = 60.0, 1.0


def mechanical_energy(sim) -> float:
    import mujoco

    m, d = sim.model, sim.data
    st = sim.state()
    mv = np.zeros(m.nv)
    mujoco.mj_mulM(m, d, mv, d.qvel)
    stretch = np.array([max(st.piece_lengths[c.name] - c.natural_length, 0.0) for c in sim.cables])
    cables = 0.5 * float(np.sum(np.array([c.stiffness for c in sim.cables]) * stretch ** 2))
    delta = st.spring_deformations
    mech = sim.mech
    springs = float(np.sum(mech.preload * delta + 0.5 * mech.stiffness * delta ** 2))
    return 0.5 * float(d.qvel @ mv) + cables + springs + servo_energy(sim)


def servo_energy(sim) -> float:
    """The servos' stored energy: a position servo at a fixed reference r is a spring of force
    sat(kp (r - q)), clamped at max_actuator_force (potential kp e^2/2, then linear), plus a
    damper; it gives back what a push stored in it (a slider dragged off its set-point)."""
    import mujoco

    m, d = sim.model, sim.data
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in sim.actuator_names]
    e = np.abs(d.act[m.actuator_actadr[ids]] - sim.state().actuator_positions)
    kp, fmax = sim.kp, sim.max_actuator_force
    e_sat = fmax / kp
    return float(np.sum(np.where(e <= e_sat, 0.5 * kp * e ** 2, fmax * (e - 0.5 * e_sat))))


@pytest.mark.parametrize("name", ["planar_symmetric", "spatial_symmetric"])
def test_a_push_beyond_the_force_set_dies_out_and_the_robot_settles_home(name, simulator):
    sim = simulator(name)
    mech = sim.mech
    sim.reset()
    e_home = mechanical_energy(sim)
    push = np.zeros(mech.dof)
    push[0] = PUSH_N
    sim.apply_force(push)
    sim.step(int(round(PUSH_S / sim.timestep)))
    st = sim.state()
    # beyond the force set: cables slack, the end-effector far from home
    assert any(st.slack.values()) and np.linalg.norm(st.ee_position - mech.home) > 0.1
    sim.apply_force(np.zeros(mech.dof))
    chunk = int(round(0.1 / sim.timestep))
    t, energy, dist, slack = [], [], [], []
    for _ in range(40):  # 4 s after the push ends
        sim.step(chunk)
        st = sim.state()
        t.append(sim.time)
        energy.append(mechanical_energy(sim) - e_home)
        dist.append(float(np.linalg.norm(st.ee_position - mech.home)))
        slack.append(sum(st.slack.values()))
    energy, dist = np.array(energy), np.array(dist)
    print(f"{name}: energy after release (J, every 0.5 s) {np.round(energy[4::5], 3)}; "
          f"|p - P_o| (mm) {np.round(1e3 * dist[4::5], 3)}")
    assert energy[0] > 1.0  # the push left joules to get rid of
    # nothing creates energy: it never grows from one 0.1 s sample to the next (allowance 0.5 %
    # of the initial energy: the 5 g carriages' bounces are not resolved by a 0.5 ms step; the
    # largest rise measured, without carriage damping, was 0.14 %, none at 0.1 ms)
    assert np.all(np.diff(energy) < 5e-3 * energy[0]), np.round(energy, 4)
    # and it is gone within 3 s: below 1 % of what the push left (without the carriages' losses
    # 80 % of it was still there)
    assert energy[29] < 1e-2 * energy[0], np.round(energy, 4)
    # the robot back home within 2 mm, every cable taut, from 3 s on
    assert np.all(dist[29:] < 2e-3), np.round(1e3 * dist, 2)
    assert not any(slack[29:]), slack
    sim.reset()
