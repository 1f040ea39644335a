"""Spans around round planar pulleys (issue 11 section 1, the geometry primitive): tangency,
lengths against the closed form, gradients and the direction's rate by finite differences,
and radius 0 reproducing the point pulleys exactly."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim.geometry import Spans

CENTRES = np.array([[0.25, -0.25], [-0.25, 0.25], [-0.25, -0.25], [0.25, 0.25]])
#: each cable leaves its corner pulley along the frame edge (as drawn in the thesis)
EXITS = np.array([[0.0, 1.0], [0.0, -1.0], [1.0, 0.0], [-1.0, 0.0]])
SENSES = np.array([1.0, 1.0, -1.0, -1.0])


def poses(rng, n=50, half=0.2):
    return rng.uniform(-half, half, size=(n, 2))


@pytest.mark.parametrize("r", [0.005, 0.01, 0.02])
def test_tangent_points_touch_the_pulley_and_the_span_is_tangent(rng, r):
    P = poses(rng)
    sp = Spans.around_planar_pulleys(CENTRES, np.full(4, r), EXITS, SENSES, P)
    radial = sp.tangent - CENTRES[None]
    assert np.allclose(np.linalg.norm(radial, axis=-1), r, atol=1e-14)
    along = np.einsum("nkd,nkd->nk", sp.tangent - P[:, None], radial)
    assert np.abs(along).max() < 1e-14
    assert np.allclose(np.linalg.norm(sp.unit, axis=-1), 1.0, atol=1e-14)


@pytest.mark.parametrize("r", [0.005, 0.02])
def test_length_is_the_tangent_plus_the_wrapped_arc_in_closed_form(r):
    """P straight below a pulley at the origin, wrapped counter-clockwise: leaving upwards the
    cable wraps asin(r/D); leaving to the left over the top, pi - acos(r/D)."""
    D = 0.3
    P = np.array([[0.0, -D]])
    for exit_dir, theta in (([0.0, 1.0], np.arcsin(r / D)), ([-1.0, 0.0], np.pi - np.arccos(r / D))):
        sp = Spans.around_planar_pulleys(np.zeros((1, 2)), [r], [exit_dir], [1.0], P)
        assert sp.length[0, 0] == pytest.approx(np.sqrt(D * D - r * r) + r * theta, abs=1e-15)
        assert sp.tangent[0, 0, 0] > 0  # counter-clockwise: the cable passes the pulley's right side
    mirrored = Spans.around_planar_pulleys(np.zeros((1, 2)), [r], [[0.0, 1.0]], [-1.0], P)
    assert mirrored.length[0, 0] == pytest.approx(np.sqrt(D * D - r * r) + r * np.arcsin(r / D), abs=1e-15)
    assert mirrored.tangent[0, 0, 0] < 0


def test_the_length_gradient_is_minus_the_span_direction(rng):
    """d length_j/dp = -s_j (finite differences): the Jacobians keep their point-pulley form."""
    P = poses(rng, 20)
    r = np.array([0.01, 0.02, 0.005, 0.015])
    sp = Spans.around_planar_pulleys(CENTRES, r, EXITS, SENSES, P)
    h = 1e-7
    for k in range(2):
        dp = np.zeros(2)
        dp[k] = h
        fd = (Spans.around_planar_pulleys(CENTRES, r, EXITS, SENSES, P + dp).length
              - Spans.around_planar_pulleys(CENTRES, r, EXITS, SENSES, P - dp).length) / (2 * h)
        assert np.abs(fd + sp.unit[..., k]).max() < 1e-7


def test_the_direction_rate_and_geometric_stiffness_turn_about_the_tangent_point(rng):
    P = poses(rng, 10)
    r = np.full(4, 0.02)
    sp = Spans.around_planar_pulleys(CENTRES, r, EXITS, SENSES, P)
    f = rng.uniform(5, 20, size=(len(P), 4))
    v = rng.normal(size=(len(P), 2))
    h = 1e-7
    ahead = Spans.around_planar_pulleys(CENTRES, r, EXITS, SENSES, P + h * v)
    behind = Spans.around_planar_pulleys(CENTRES, r, EXITS, SENSES, P - h * v)
    assert np.abs((ahead.unit - behind.unit) / (2 * h) - sp.rate(v)).max() < 1e-6
    force = lambda s: np.einsum("nk,nkd->nd", f, s.unit)  # noqa: E731
    G = sp.stiffness(f)
    assert np.abs((force(ahead) - force(behind)) / (2 * h) - np.einsum("nij,nj->ni", G, v)).max() < 1e-5


def test_radius_zero_is_the_point_pulley(rng):
    P = poses(rng)
    round_ = Spans.around_planar_pulleys(CENTRES, np.zeros(4), EXITS, SENSES, P)
    point = Spans.from_points(CENTRES, P)
    assert np.abs(round_.length - point.length).max() < 1e-12
    assert np.abs(round_.unit - point.unit).max() < 1e-12
    small = Spans.around_planar_pulleys(CENTRES, np.full(4, 1e-9), EXITS, SENSES, P)
    assert np.abs(small.length - point.length).max() < 1e-8  # continuous as r -> 0


# ----------------------------------------------------------------------------- in the mechanisms
from cableloop_sim import WorkspaceError, load_mechanism  # noqa: E402

from helpers import random_poses  # noqa: E402


def test_round_pulleys_in_the_dynamics_balance_newton_and_carry_the_slider_inertia(rng):
    """Eq. 6.13 with the spans to the tangent points, and 6.11/6.14's l_m_ddot (finite
    differences of the IK along p(t)) with the free span as the direction's lever."""
    mech = load_mechanism("planar_symmetric", pulley_radius=0.02, actuator_mass=0.3, carriage_mass=0.0)
    p = random_poses(mech, 40, rng, shrink=0.6)
    v, a, f = (rng.normal(size=p.shape) for _ in range(3))
    dyn = mech.dynamics(p, v, a, f)
    S = mech.layout.spans(p).unit
    np.testing.assert_allclose(np.einsum("nk,nkd->nd", dyn.tensions, S) + f, mech.end_effector_mass * a, atol=1e-9)
    dyn = mech.dynamics(p, v, a)
    h = 1e-4
    lm = lambda t: mech.inverse_kinematics(p + v * t + 0.5 * a * t * t).actuators  # noqa: E731
    lmdd = (lm(h) - 2 * lm(0.0) + lm(-h)) / h**2
    fa, fb = dyn.tensions[:, 0::2], dyn.tensions[:, 1::2]
    np.testing.assert_allclose(dyn.actuator_forces, fa - fb + 0.3 * lmdd, atol=1e-5)


def test_round_pulleys_move_the_span_ends_to_the_tangent_points_and_shrink_the_footprint():
    mech = load_mechanism("planar_symmetric", pulley_radius=0.01)
    starts, ends, _ = mech.span_points([0.1, -0.05])
    assert np.allclose(np.linalg.norm(ends - mech.anchors, axis=1), 0.01)
    near = mech.anchors[0] + [-0.006, 0.006]  # inside the footprint, within the pulley's radius
    assert not mech.footprint.contains(near[None])[0]
    with pytest.raises(WorkspaceError):
        mech.inverse_kinematics(near)
    assert np.array_equal(load_mechanism("planar_symmetric", pulley_radius=0.0).inverse_kinematics([0.1, 0.2]).actuators,
                          load_mechanism("planar_symmetric").inverse_kinematics([0.1, 0.2]).actuators)
