"""Issue 12 §1: set-points that compensate the cables' elastic stretch, checked in the simulator.

The truth is the MuJoCo model's equilibrium: its cables are elastic tendons (EA = cable_stiffness
over each piece's natural length) and its servos are stiff, so commanding the rigid inverse
kinematics leaves the end-effector off target by the stretch (about 1 mm here); commanding
:class:`StretchCompensation`'s positions (with the static actuator forces as feed-forward, as
the kinematics node does) must put it on target, and a model whose EA is 25 % too stiff (so the
compensated stretch is 20 % short) must leave exactly 20 % of the uncompensated error.
"""
from __future__ import annotations

import numpy as np
import pytest
from helpers import random_poses

from cableloop_sim import load_mechanism
from cableloop_sim.compensation import StretchCompensation
from cableloop_sim.reference import ReferenceGenerator
from cableloop_sim.trajectory import Limits

SETTLE = 4.0  # s of simulated time: the lightly damped cable modes (2 % of critical) die out


def feasible_poses(mech, n: int, seed: int) -> np.ndarray:
    P = random_poses(mech, 8 * n, np.random.default_rng(seed), shrink=0.9)
    return P[mech.in_workspace(P)][:n]


def static_error(sim, p, q) -> np.ndarray:
    """End-effector error (m) after commanding actuator positions q at pose p, with the static
    actuator forces as feed-forward, starting from the bodies where rigid cables put them."""
    st = sim.mech.statics(p)
    sim.set_configuration(p)
    sim.command(q, effort=st.actuator_forces)
    sim.settle(max_time=SETTLE, velocity=1e-7)
    return sim.state().ee_position - p


def compensation_of(sim, mech=None) -> StretchCompensation:
    """The compensation of ``mech`` (default: the simulated one) with the simulated pieces' lengths."""
    return StretchCompensation(sim.mech if mech is None else mech, elastic_lengths=[c.elastic_length for c in sim.cables])


@pytest.mark.parametrize("name", ["planar_symmetric", "spatial_symmetric"])
def test_compensated_setpoints_put_the_end_effector_on_target_within_10_micrometres(simulator, name):
    sim = simulator(name)
    mech = sim.mech
    comp = compensation_of(sim)
    P = feasible_poses(mech, 10, seed=12)
    assert len(P) == 10
    errors = []
    for p in P:
        q = comp.actuator_positions(p, mech.statics(p).tensions)
        errors.append(np.linalg.norm(static_error(sim, p, q)))
    assert max(errors) <= 1e-5, f"static errors {np.round(np.array(errors) * 1e3, 4)} mm"


def test_with_ea_off_by_20_percent_the_error_is_20_percent_of_the_uncompensated_one(simulator):
    """The model's EA is 1/0.8 of the truth, so it compensates 80 % of each stretch: the
    end-effector error is 0.2 x the rigid set-points' error, vector for vector."""
    sim = simulator("planar_symmetric")
    mech = sim.mech
    stiff = load_mechanism("planar_symmetric", cable_stiffness=float(mech.config["cable_stiffness"]) / 0.8)
    wrong = compensation_of(sim, stiff)
    for p in feasible_poses(mech, 3, seed=7):
        rigid = static_error(sim, p, mech.inverse_kinematics(p).actuators)
        assert np.linalg.norm(rigid) > 2e-4  # the stretch is there to compensate
        short = static_error(sim, p, wrong.actuator_positions(p, mech.statics(p).tensions))
        np.testing.assert_allclose(short, 0.2 * rigid, atol=0.02 * np.linalg.norm(rigid) + 2e-6)


@pytest.mark.parametrize("name", ["planar_nonsymmetric", "planar_four_spool", "spatial_six_spool",
                                  "planar_three_loop"])
def test_the_other_routings_are_compensated_too(simulator, name):
    """Spools (q = reeled cable), the non-symmetric loops and the 3-loop closure: error at most
    2 % of the rigid one."""
    sim = simulator(name)
    mech = sim.mech
    comp = compensation_of(sim)
    for p in feasible_poses(mech, 2, seed=3):
        rigid = static_error(sim, p, mech.inverse_kinematics(p).actuators)
        err = static_error(sim, p, comp.actuator_positions(p, mech.statics(p).tensions))
        assert np.linalg.norm(err) <= 0.02 * np.linalg.norm(rigid) + 1e-6, (rigid, err)


def test_the_stretch_is_t_l_over_ea_from_the_assembly_tensions():
    mech = load_mechanism("planar_symmetric")
    comp = StretchCompensation(mech, elastic_lengths=2.0)
    T0 = mech.statics(mech.home).tensions
    np.testing.assert_allclose(comp.stretch(T0), 0.0, atol=1e-15)
    np.testing.assert_allclose(comp.stretch(T0 + 10.0), 10.0 * 2.0 / float(mech.config["cable_stiffness"]))
    np.testing.assert_allclose(comp.stretch(np.full(4, -5.0)), -T0 * 2.0 / float(mech.config["cable_stiffness"]))
    # at P_o, for its own tensions, the compensated set-points are the rigid ones
    np.testing.assert_allclose(comp.actuator_positions(mech.home, T0), mech.inverse_kinematics(mech.home).actuators,
                               atol=1e-15)


def test_the_reference_generator_compensates_only_when_given_a_compensation():
    """Without one its set-points are the rigid inverse kinematics (today's); with one, those of
    :meth:`StretchCompensation.actuator_positions` at the planned tensions."""
    mech = load_mechanism("planar_symmetric")
    comp = StretchCompensation(mech, elastic_lengths=2.0)
    p = np.array([0.1, -0.05])
    gen = ReferenceGenerator(mech, Limits(0.2, 1.0, mech.config["min_tension"]), start=p)
    rigid = gen.update(0.0)
    np.testing.assert_array_equal(rigid.actuator_positions, mech.inverse_kinematics(p).actuators)
    gen.compensation = comp
    sp = gen.update(0.0)
    np.testing.assert_allclose(sp.actuator_positions, comp.actuator_positions(p, sp.tensions), rtol=0, atol=1e-15)
    assert np.abs(sp.actuator_positions - rigid.actuator_positions).max() > 1e-4
    _, delta = comp.coordinates(p, sp.tensions)
    np.testing.assert_allclose(sp.spring_deformations, delta, atol=1e-15)


@pytest.mark.parametrize("name", ["planar_symmetric", "spatial_symmetric", "planar_four_spool", "planar_three_loop"])
def test_the_simulators_own_placement_agrees_with_the_routing(simulator, name):
    """``Simulator.stretch_compensation`` (least squares on MuJoCo's tendon-length Jacobian, which
    places every body at reset) and the analytic routing give the same actuator offsets, up to
    the linearisation (exact for the linear routings; 1e-4 relative for the 3-loop closure)."""
    sim = simulator(name)
    mech = sim.mech
    comp = compensation_of(sim)
    for p in feasible_poses(mech, 3, seed=5):
        T = mech.statics(p).tensions
        sim.set_configuration(p)
        expected = comp.actuator_positions(p, T) - mech.inverse_kinematics(p).actuators
        np.testing.assert_allclose(sim.stretch_compensation(T), expected, rtol=1e-3, atol=1e-10)
