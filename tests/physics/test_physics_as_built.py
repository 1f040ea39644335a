"""The simulated robot as built against the analytic model of that robot (issue 11 section 4).

The controller commands the actuator positions of the nominal model's inverse kinematics; the
robot as built (here: one frame pulley 3 mm off its drawn position) settles elsewhere. Where,
is predicted by the library alone: the forward kinematics of the as-built mechanism
(``as_built_mechanism``, the same config the MuJoCo builder reads) at the commanded positions.
The simulated displacement is measured against the nominal robot driven the same way, which
removes the common cable stretch; the rest of the stretch (the two robots' tensions differ a
little) is what separates the rigid prediction from the elastic simulation: 1.5-2.5 % at the
shipped EA = 2e4 N (and four times less at 4 EA).
"""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from cableloop_sim.as_built import as_built_mechanism

#: Equilibria do not depend on damping; more of it settles the lightly damped axial modes fast.
SETTLING_DAMPING = 50.0


def settled_at(sim, p_start, q, effort):
    sim.reset(p_start)
    sim.command(q, effort=effort)
    sim.settle(max_time=8.0)
    return sim.state().ee_position


@pytest.mark.parametrize("pulley, offset, poses", [
    ("A1", [0.003, 0.0], [[0.15, 0.15], [0.18, 0.1]]),
    ("B2", [0.0, -0.003], [[-0.15, 0.15]]),
], ids=["A1_x", "B2_y"])
def test_a_3mm_pulley_offset_moves_the_settled_end_effector_as_the_as_built_model_predicts(pulley, offset, poses):
    from cableloop_sim.physics import Simulator
    nominal = load_mechanism("planar_symmetric", cable_damping=SETTLING_DAMPING)
    built = as_built_mechanism(nominal, {"pulley_offsets": {pulley: offset}})
    sim_nominal, sim_built = Simulator(nominal), Simulator(built)
    for p in np.array(poses):
        q = nominal.inverse_kinematics(p).actuators  # what the nominal controller commands
        effort = nominal.statics(p).actuator_forces  # and its feed-forward
        modes = built.forward_kinematics(q)
        predicted = modes[np.argmin(np.linalg.norm(modes - p, axis=1))] - p
        moved = settled_at(sim_built, p, q, effort) - settled_at(sim_nominal, p, q, effort)
        err = np.linalg.norm(moved - predicted) / np.linalg.norm(predicted)
        print(f"{pulley} {offset} at {p}: predicted {predicted * 1e3} mm, simulated {moved * 1e3} mm, error {err:.2%}")
        assert np.linalg.norm(predicted) > 4e-4  # a displacement worth measuring (0.5-0.7 mm here)
        assert err < 0.05


def test_the_as_built_model_is_what_the_simulator_builds():
    """The MuJoCo model of the robot as built has its pulley where the as-built config puts it,
    and its tendon spans have the as-built mechanism's lengths along its inverse kinematics."""
    from cableloop_sim.physics import Simulator
    nominal = load_mechanism("planar_symmetric")
    built = as_built_mechanism(nominal, {"pulley_offsets": {"A1": [0.003, -0.002]}})
    sim = Simulator(built)
    mj = sim._mj
    site = sim.model.site_pos[mj.mj_name2id(sim.model, mj.mjtObj.mjOBJ_SITE, "pulley_A1")]
    assert np.allclose(site[:2], nominal.anchors[0] + [0.003, -0.002], atol=1e-12)
    for p in ([0.1, -0.05], [-0.12, 0.13]):
        sim.set_configuration(p)
        lengths = np.array([sim.state().cable_lengths[n] for n in built.cable_names])
        assert np.allclose(lengths, built.inverse_kinematics(p).cable_lengths, atol=1e-9)
