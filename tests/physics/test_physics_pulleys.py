"""Round frame pulleys in MuJoCo (issue 11 section 1, planar frames): the cables wrap cylinder
geoms (with side sites) in the plane, so that the simulated span lengths equal the analytic
lengths (tangent + wrapped arc) along the inverse kinematics, each cable piece keeps its length
(the routing stays exact), and the settled tensions are the analytic statics' at the settled pose."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import load_mechanism

#: the planar families on the rectangle of ch. 3/5, each with a pulley radius
ROUND = [("planar_symmetric", 0.01), ("planar_nonsymmetric", 0.02), ("planar_four_spool", 0.01),
         ("planar_simple_spool", 0.005)]
POSES = np.array([[0.0, 0.0], [0.1, -0.05], [-0.15, 0.18], [0.2, 0.2], [-0.2, -0.1], [0.05, 0.21]])


@pytest.mark.parametrize("name, radius", ROUND, ids=[f"{n}-r{r * 1e3:g}mm" for n, r in ROUND])
def test_wrapped_tendons_have_the_analytic_lengths_along_the_ik(name, radius):
    from cableloop_sim.physics import Simulator
    mech = load_mechanism(name, pulley_radius=radius)
    sim = Simulator(mech)
    spans, pieces = [], []
    for p in POSES:
        sim.set_configuration(p)
        st = sim.state()
        spans.append([st.cable_lengths[n] for n in mech.cable_names])
        pieces.append([st.piece_lengths[n] for n in mech.cable_names])
    analytic = mech.inverse_kinematics(POSES).cable_lengths
    assert np.abs(np.array(spans) - analytic).max() < 1e-9
    assert np.ptp(np.array(pieces), axis=0).max() < 1e-9  # each piece keeps its length: exact routing
    point = load_mechanism(name).inverse_kinematics(POSES).cable_lengths
    assert np.abs(analytic - point).max() > 0.5 * radius  # the wrap is really there


@pytest.mark.parametrize("name, radius", ROUND[:2] + ROUND[2:3], ids=["planar_symmetric", "planar_nonsymmetric",
                                                                    "planar_four_spool"])
def test_settled_tensions_with_round_pulleys_match_the_statics(name, radius, rng):
    from cableloop_sim.physics import Simulator
    mech = load_mechanism(name, pulley_radius=radius, cable_damping=50.0)
    sim = Simulator(mech)
    scale = float(mech.config["max_tension"])
    for p, kick in zip(POSES[1:5] * 0.8, rng.normal(size=(4, 2))):
        sim.reset(p)
        sim.set_ee_velocity(0.05 * kick / np.linalg.norm(kick))  # knocked off, it returns
        sim.settle(max_time=5.0)
        st = sim.state()
        ref = mech.statics(st.ee_position)
        assert np.abs(st.tensions(mech.cable_names) - ref.tensions).max() < 0.005 * scale
