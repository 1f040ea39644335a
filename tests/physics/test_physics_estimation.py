"""Issue 12 §1: the state estimate against MuJoCo's ground truth.

The simulator's cables are elastic tendons and its end-effector position is the truth the
estimator never sees: it gets only the encoders (sliders, spring carriages) and load cells. With
rigid set-points the end-effector sits off the rigid model by the cables' stretch (0.1-1 mm),
which a rigid forward kinematics misses and the stretch-aware one must not; with sensor noise
the spread of the estimates must be the covariance the estimator reports.
"""
from __future__ import annotations

import numpy as np
import pytest
from helpers import random_poses

from cableloop_sim import load_mechanism
from cableloop_sim.as_built import EXAMPLE, as_built_mechanism, load_as_built
from cableloop_sim.compensation import StretchCompensation
from cableloop_sim.estimation import StateEstimator
from cableloop_sim.sensors import Corruption, Sensors


def settled_off_target(sim, p):
    """The simulator settled at the rigid set-points of pose p (end-effector off p by the stretch)."""
    mech = sim.mech
    st = mech.statics(p)
    sim.set_configuration(p)
    sim.command(mech.inverse_kinematics(p).actuators, effort=st.actuator_forces)
    sim.settle(max_time=4.0, velocity=1e-7)
    return sim.state()


def readings(state, mech):
    T = np.array([state.cable_tensions[c] for c in mech.cable_names])
    return state.actuator_positions, (state.spring_deformations if mech.spring_names else None), T


def estimator_of(sim, mech=None, **kw) -> StateEstimator:
    mech = sim.mech if mech is None else mech
    return StateEstimator(mech, StretchCompensation(mech, elastic_lengths=[c.elastic_length for c in sim.cables]), **kw)


@pytest.mark.parametrize("name", ["planar_symmetric", "spatial_symmetric", "planar_four_spool"])
def test_the_estimate_is_the_simulated_position_within_a_micrometre(simulator, name):
    sim = simulator(name)
    mech = sim.mech
    est = estimator_of(sim)
    P = random_poses(mech, 30, np.random.default_rng(21), shrink=0.8)
    P = P[mech.in_workspace(P)][:4]
    for p in P:
        s = settled_off_target(sim, p)
        q, d, T = readings(s, mech)
        e = est.estimate(q, d, T, guess=mech.home)
        rigid = est.estimate(q, d, None, guess=mech.home).position
        stretch_error = np.linalg.norm(rigid - s.ee_position)
        assert stretch_error > 5e-5  # what a rigid forward kinematics gets wrong
        assert np.linalg.norm(e.position - s.ee_position) < 1e-6, (p, e.position, s.ee_position)


def test_on_the_robot_as_built_the_estimate_of_its_own_model_is_exact_and_the_nominal_one_is_not(simulator):
    """Round pulleys (8 mm), pulleys a few mm off, softer cables, weaker spring: the as-built
    model's estimate follows the simulated robot; the nominal model's is off by the model error
    (what calibration is for)."""
    nominal = load_mechanism("planar_symmetric")
    robot = as_built_mechanism(nominal, load_as_built(EXAMPLE))
    from cableloop_sim.physics import Simulator
    sim = Simulator(robot)
    own = estimator_of(sim)
    nom = StateEstimator(nominal, StretchCompensation(nominal))
    for p in ([0.12, -0.08], [-0.1, 0.15]):
        s = settled_off_target(sim, np.array(p))
        q, d, T = readings(s, robot)
        assert np.linalg.norm(own.estimate(q, d, T).position - s.ee_position) < 1e-6
        assert np.linalg.norm(nom.estimate(q, d, T).position - s.ee_position) > 5e-4


@pytest.mark.parametrize("name", ["planar_symmetric", "planar_four_spool"])
def test_with_sensor_noise_the_estimates_scatter_as_their_covariance(simulator, name):
    """300 noisy readings of one settled state (encoder std 3 um, load cells 0.2 N): the
    estimates' std per axis is the reported one within 20 %, and their mean is the truth within
    4 standard errors."""
    sim = simulator(name)
    mech = sim.mech
    est = estimator_of(sim, encoder_std=3e-6, load_cell_std=0.2)
    s = settled_off_target(sim, np.array([0.07, 0.1]))
    sensors = Sensors({"encoders": Corruption(noise=3e-6), "load_cells": Corruption(noise=0.2)}, seed=4,
                      cable_names=mech.cable_names)
    X, covs = [], []
    for k in range(300):
        r = sensors.read(s)
        e = est.estimate(r.actuator_positions, r.spring_deformations if mech.spring_names else None, r.tensions)
        X.append(e.position)
        covs.append(e.covariance)
    X = np.array(X)
    predicted = np.sqrt(np.diag(np.mean(covs, axis=0)))
    np.testing.assert_allclose(X.std(axis=0, ddof=1), predicted, rtol=0.2)
    assert np.all(np.abs(X.mean(axis=0) - s.ee_position) < 4 * predicted / np.sqrt(len(X)) + 1e-7)
