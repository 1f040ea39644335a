"""Dynamics and bandwidth (ch. 6): slack-search omega_max against the closed forms, and the
Sec. 6.5 natural frequencies."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import closed_forms as cf
from cableloop_sim import load_mechanism
from helpers import random_poses

S2 = np.sqrt(2.0)


def planar(k=0.0, r=1.0, fo=1.0, mp=1.0):
    return load_mechanism("planar_symmetric", half_side=r, preload=fo, stiffness=k, end_effector_mass=mp,
                          carriage_mass=0.0)


def spatial(k=0.0, a=1.0, fo=1.0, mp=1.0):
    return load_mechanism("spatial_symmetric", circumradius=a, preload=fo, stiffness=k, end_effector_mass=mp,
                          carriage_mass=0.0)


@pytest.mark.parametrize("r, fo, mp", [(1.0, 1.0, 1.0), (0.25, 40.0, 0.5), (2.0, 3.0, 0.2)])
def test_eq6_22_edge_normal_bandwidth(r, fo, mp):
    mech = planar(r=r, fo=fo, mp=mp)
    w = mech.max_trajectory_frequency([1.0, 0.0], r)
    assert w == pytest.approx(cf.eq6_22_omega_max(fo, mp, r), rel=1e-6)


@pytest.mark.parametrize("d", [1.0, -1.0, 0.5, 1.4])
def test_eq6_25_6_26_corrected_with_stiffness(d):
    r, fo, mp = 1.0, 1.0, 1.0
    mech = planar(k=d * fo / r, r=r, fo=fo, mp=mp)
    w = mech.max_trajectory_frequency([1.0, 0.0], r)
    assert w == pytest.approx(cf.eq6_26_omega_max(fo, mp, r, d * fo / r), rel=1e-6)
    assert cf.eq6_26_omega_max(fo, mp, r, 0.0) == pytest.approx(cf.eq6_22_omega_max(fo, mp, r), rel=1e-12)


@pytest.mark.parametrize("d", [0.0, -1.5, 1.0])
def test_eq6_36_diagonal_bandwidth(d):
    mech = planar(k=d)
    w = mech.max_trajectory_frequency([1.0, 1.0], 1.0)  # p = (sqrt2/2) r sin(wt) (1, 1)
    assert w == pytest.approx(cf.eq6_36_omega_max(1.0, 1.0, 1.0, d), rel=1e-6)


@pytest.mark.parametrize("rho", [0.0, -2.0, 1.0])
def test_eq6_42_6_43_face_normal_bandwidth(rho):
    mech = spatial(k=rho)
    w = mech.max_trajectory_frequency([1.0, 1.0, 1.0], 1.0 / np.sqrt(3))  # p = (a/3) sin(wt) (1, 1, 1)
    assert w == pytest.approx(cf.eq6_43_omega_max(1.0, 1.0, 1.0, rho), rel=1e-6)


@pytest.mark.parametrize("lam, rho", [(0.3, 0.0), (0.5, -2.0), (0.2, -5.0)])
def test_eq6_54_vertex_direction_bandwidth(lam, rho):
    mech = spatial(k=rho)
    w = mech.max_trajectory_frequency([1.0, 0.0, 0.0], lam)
    assert w == pytest.approx(cf.eq6_54_omega_max(1.0, 1.0, 1.0, lam, rho), rel=1e-6)


def test_eq6_13_dynamics_balance_newton(rng):
    for mech in (load_mechanism("planar_symmetric"), load_mechanism("spatial_symmetric", stiffness=-30.0)):
        p = random_poses(mech, 100, rng, shrink=0.6)
        v, a, f = (rng.normal(size=p.shape) for _ in range(3))
        dyn = mech.dynamics(p, v, a, f)
        S = mech.anchors[None] - p[:, None]
        S /= np.linalg.norm(S, axis=2, keepdims=True)
        resultant = np.einsum("nk,nkd->nd", dyn.tensions, S)
        np.testing.assert_allclose(resultant + f, mech.end_effector_mass * a, atol=1e-9)


def test_eq6_14_actuator_force_includes_slider_inertia(rng):
    mech = load_mechanism("planar_symmetric", actuator_mass=0.3, carriage_mass=0.0)
    p = random_poses(mech, 50, rng, shrink=0.6)
    v, a = rng.normal(size=p.shape), rng.normal(size=p.shape)
    dyn = mech.dynamics(p, v, a)
    # l_m_ddot by central differences of the IK along p(t) = p + v t + a t^2/2
    h = 1e-4
    lm = lambda t: mech.inverse_kinematics(p + v * t + 0.5 * a * t * t).actuators
    lmdd = (lm(h) - 2 * lm(0.0) + lm(-h)) / h**2
    fa, fb = dyn.tensions[:, 0::2], dyn.tensions[:, 1::2]
    np.testing.assert_allclose(dyn.actuator_forces, fa - fb + 0.3 * lmdd, atol=1e-5)  # (6.11)


def test_dynamics_at_rest_is_statics(rng):
    mech = load_mechanism("spatial_symmetric")
    p = random_poses(mech, 30, rng)
    np.testing.assert_allclose(mech.dynamics(p, 0.0 * p, 0.0 * p).tensions, mech.statics(p).tensions, atol=1e-12)


def test_eq6_58_planar_centre_natural_frequency():
    for r, fo, mp in ((1.0, 1.0, 1.0), (0.25, 40.0, 0.5)):
        mech = planar(r=r, fo=fo, mp=mp)
        w2, modes = mech.natural_frequencies([0.0, 0.0], include_inertia=False)
        np.testing.assert_allclose(w2, cf.eq6_58_omega2(fo, mp, r), rtol=1e-6)
    assert cf.eq6_58_omega2(1, 1, 1) == pytest.approx(0.353553, abs=1e-6)


def test_sec6_5_spatial_centre_natural_frequency():
    for a in (1.0, 2.0, 0.3):
        w2, modes = spatial(a=a, fo=4.0, mp=0.5).natural_frequencies([0, 0, 0], include_inertia=False)
        np.testing.assert_allclose(w2, cf.eq6_spatial_centre_omega2(4.0, 0.5, a), rtol=1e-6)


def test_eq6_59_modes_are_perpendicular_and_match_the_geometric_stiffness(rng):
    from cableloop_sim.geometry import Spans
    mech = load_mechanism("planar_symmetric", stiffness=0.0, actuator_mass=0.0, carriage_mass=0.0)
    p = random_poses(mech, 40, rng, shrink=0.8)
    w2, modes = mech.natural_frequencies(p)
    np.testing.assert_allclose(np.einsum("ni,ni->n", modes[:, :, 0], modes[:, :, 1]), 0.0, atol=1e-6)
    # frozen-tension stiffness from the span formula dS/dp = -(I - s s^T)/L (independent of the FD)
    G = Spans.from_points(mech.anchors, p).stiffness(mech.statics(p).tensions)
    expect = np.linalg.eigvalsh(-G / mech.end_effector_mass)
    np.testing.assert_allclose(w2, expect, rtol=1e-5)


def test_trajectory_outside_the_footprint_is_rejected():
    from cableloop_sim import WorkspaceError
    with pytest.raises(WorkspaceError):
        planar().max_trajectory_frequency([1.0, 0.0], 1.5)
