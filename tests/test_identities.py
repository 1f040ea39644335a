"""Physics identities every mechanism must satisfy, at seeded random poses: virtual work,
Jacobians against finite differences, FK(IK(p)) contains p, batch = per pose, bad input."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import InputError, NotApplicableError, WorkspaceError, load_mechanism
from helpers import SHIPPED, random_poses


#: the planar frames with round pulleys (issue 11 section 1): spans to the tangent points, wrapped arcs
ROUND = [("planar_symmetric", 0.01), ("planar_nonsymmetric", 0.02), ("planar_four_spool", 0.01),
         ("planar_simple_spool", 0.005)]


@pytest.fixture(scope="module", params=SHIPPED + ROUND,
                ids=lambda p: p if isinstance(p, str) else f"{p[0]}-r{p[1] * 1e3:g}mm")
def mech(request):
    if isinstance(request.param, tuple):
        name, radius = request.param
        return load_mechanism(name, pulley_radius=radius)
    return load_mechanism(request.param)


def test_virtual_work_balances(mech, rng):
    """f_m . q_dot - f_s . delta_dot + f_ext . p_dot = 0 for every velocity (2.13-2.15)."""
    p = random_poses(mech, 60, rng, shrink=0.6)
    f = rng.normal(scale=2.0, size=p.shape)
    pdot = rng.normal(size=p.shape)
    st = mech.statics(p, f)
    power = np.einsum("na,nai,ni->n", st.actuator_forces, mech.jacobian(p), pdot) + np.einsum("ni,ni->n", f, pdot)
    if mech.spring_names:
        power -= np.einsum("na,nai,ni->n", st.spring_forces, mech.spring_jacobian(p), pdot)
    np.testing.assert_allclose(power, 0.0, atol=1e-8 * (1 + np.abs(st.actuator_forces).max()))


def test_jacobian_is_the_derivative_of_the_ik(mech, rng):
    p = random_poses(mech, 40, rng, shrink=0.8)
    h = 1e-6 * mech.footprint.scale
    J = mech.jacobian(p)
    for j in range(mech.dof):
        dp = np.zeros(mech.dof)
        dp[j] = h
        fd = (mech.inverse_kinematics(p + dp).actuators - mech.inverse_kinematics(p - dp).actuators) / (2 * h)
        np.testing.assert_allclose(J[:, :, j], fd, atol=1e-6 * (1 + np.abs(J).max()))
        if mech.spring_names:
            fd = (mech.inverse_kinematics(p + dp).springs - mech.inverse_kinematics(p - dp).springs) / (2 * h)
            np.testing.assert_allclose(mech.spring_jacobian(p)[:, :, j], fd, atol=1e-6)


def test_forward_kinematics_contains_the_pose(mech, rng):
    p = random_poses(mech, 8, rng, shrink=0.8)
    q = mech.inverse_kinematics(p).actuators
    sols = mech.forward_kinematics(q)
    for pi, qi, s in zip(p, q, sols):
        assert len(s) >= 1
        assert np.min(np.linalg.norm(s - pi, axis=1)) < 1e-7 * mech.footprint.scale
        np.testing.assert_allclose(mech.inverse_kinematics(s).actuators, np.broadcast_to(qi, (len(s), len(qi))), atol=1e-8)


def test_batch_equals_per_pose(mech, rng):
    p = random_poses(mech, 5, rng, shrink=0.7)
    f = rng.normal(size=p.shape)
    batch = mech.statics(p, f)
    ik = mech.inverse_kinematics(p)
    rf = mech.max_isotropic_force(p, 0.0)
    for i in range(len(p)):
        one = mech.statics(p[i], f[i])
        np.testing.assert_allclose(one.tensions, batch.tensions[i], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(one.actuator_forces, batch.actuator_forces[i], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(mech.inverse_kinematics(p[i]).actuators, ik.actuators[i])
        assert mech.max_isotropic_force(p[i], 0.0) == pytest.approx(rf[i], abs=1e-12)
        assert bool(mech.in_workspace(p[i])) == bool(mech.in_workspace(p)[i])


def test_shapes_follow_the_names(mech):
    ik = mech.inverse_kinematics(mech.home)
    assert ik.actuators.shape == (len(mech.actuator_names),)
    assert ik.cable_lengths.shape == (len(mech.cable_names),)
    st = mech.statics(np.stack([mech.home, mech.home]))
    assert st.tensions.shape == (2, len(mech.cable_names))
    assert st.slack.shape == (2, len(mech.cable_names))
    assert mech.jacobian(mech.home).shape == (len(mech.actuator_names), mech.dof)
    if mech.spring_names:
        assert ik.springs.shape == (len(mech.spring_names),)
    else:
        with pytest.raises(NotApplicableError, match=f"{mech.name} has no springs"):
            ik.springs
        with pytest.raises(NotApplicableError):
            st.spring_forces


@pytest.mark.parametrize("bad, kind, words", [
    ([np.nan, 0.0, 0.0], InputError, "not finite"),
    ([np.inf, 0.0, 0.0], InputError, "not finite"),
    ([[0.0]], InputError, "shape"),
    ("abc", InputError, "numeric"),
    ([9.0, 9.0, 9.0], WorkspaceError, "outside the footprint"),
])
def test_bad_poses_raise_clear_errors(mech, bad, kind, words):
    if isinstance(bad, list) and len(bad) == 3 and not isinstance(bad[0], list):
        bad = bad[: mech.dof]
    with pytest.raises(kind, match=words):
        mech.statics(bad)
    with pytest.raises(kind, match=words):
        mech.inverse_kinematics(bad)


def test_bad_force_raises(mech):
    with pytest.raises(InputError, match="f_ext"):
        mech.statics(mech.home, [np.nan] * mech.dof)
    with pytest.raises(InputError, match="f_ext"):
        mech.statics(mech.home, [1.0] * (mech.dof + 1))


def test_outside_footprint_is_not_in_workspace(mech):
    assert not mech.in_workspace(mech.footprint.upper * 3)
    assert mech.in_workspace(mech.home)
