"""The redundantly actuated robots (spools, the ch. 2 three-loop mechanism) on stiff servos
(issue 11 §2): now that the kinematics node adds each cable's stretch at its planned tension,
they no longer need a soft servo to keep their internal tension, so the cables, not the servo,
set their stiffness."""
from __future__ import annotations

import numpy as np
import pytest

from helpers import random_poses
from physics_helpers import network_stiffness, simulated_stiffness

from cableloop_sim.compensation import StretchCompensation

REDUNDANT = ["planar_four_spool", "spatial_six_spool", "planar_three_loop"]


@pytest.mark.parametrize("name", REDUNDANT)
def test_the_cables_set_the_stiffness_of_the_redundant_robots(name, simulator):
    """At P_o, the simulated stiffness (settled displacements under +-2 N, the set-points left
    alone) is the cable network in series with the servo within 2 %, and that is over 70 % of
    the cables' own stiffness (a rigid servo); the former 2 kN/m servo gave 8 %."""
    sim = simulator(name)
    assert sim.kp >= 1e5
    K_sim = simulated_stiffness(sim, sim.mech.home, force=2.0)
    sim.reset(sim.mech.home)
    K = network_stiffness(sim)
    K_cables = network_stiffness(sim, servo_kp=1e15)
    sim.reset()
    np.testing.assert_allclose(K_sim, K, rtol=0, atol=0.02 * np.abs(np.diag(K)).max())
    assert np.all(np.diag(K_sim) > 0.7 * np.diag(K_cables)), (np.diag(K_sim), np.diag(K_cables))


def test_stiff_servos_hold_the_planned_internal_tension_of_the_three_loop_robot(simulator):
    """The redundant loop's internal tension is what the set-points imply: with the rigid inverse
    kinematics it settles away from the planned distribution, with the stretch-compensated
    set-points on the planned tensions (the statics' distribution), to 1 % of that error."""
    sim = simulator("planar_three_loop")
    mech = sim.mech
    comp = StretchCompensation(mech, elastic_lengths=[c.elastic_length for c in sim.cables])
    P = random_poses(mech, 16, np.random.default_rng(5), shrink=0.9)
    for p in P[mech.in_workspace(P)][:2]:
        st = mech.statics(p)
        settled = []
        for q in (mech.inverse_kinematics(p).actuators, comp.actuator_positions(p, st.tensions)):
            sim.set_configuration(p)
            sim.command(q, effort=st.actuator_forces)
            sim.settle(max_time=4.0, velocity=1e-7)
            settled.append(np.abs(sim.state().tensions(mech.cable_names) - st.tensions).max())
        rigid, compensated = settled
        assert rigid > 0.2, rigid  # N: the stretch matters at this stiffness
        assert compensated <= 0.01 * rigid, (rigid, compensated)
    sim.reset()
