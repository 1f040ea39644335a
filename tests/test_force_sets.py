"""Force capabilities (ch. 5): zonotopes, r_f, spool against loop."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import closed_forms as cf
from cableloop_sim import load_mechanism
from helpers import random_poses

SEC5_2 = {  # Sec. 5.2: r = a = 1, f_o = 2, k = 0, f_min = 0, f_max = 1 (= f_s/2 - f_min)
    "planar_symmetric": dict(half_side=1.0, preload=2.0, stiffness=0.0),
    "spatial_symmetric": dict(circumradius=1.0, preload=2.0, stiffness=0.0),
    "planar_four_spool": dict(half_side=1.0, max_tension=1.0),
    "spatial_six_spool": dict(circumradius=1.0, max_tension=1.0),
}


@pytest.mark.parametrize("name", list(SEC5_2))
def test_sec5_2_rf_is_one_at_the_centre(name):
    mech = load_mechanism(name, **SEC5_2[name])
    f_max = None if "symmetric" in name else 1.0
    assert mech.max_isotropic_force(mech.home, 0.0, f_max) == pytest.approx(cf.SEC5_2_CENTRE_RF, abs=1e-12)


def test_sec5_2_planar_sets_identical_at_the_centre():
    loop = load_mechanism("planar_symmetric", **SEC5_2["planar_symmetric"]).available_force_set([0, 0], 0.0)
    spool = load_mechanism("planar_four_spool", **SEC5_2["planar_four_spool"]).available_force_set([0, 0], 0.0, 1.0)
    expect = {(0.0, round(np.sqrt(2), 9)), (0.0, -round(np.sqrt(2), 9)), (round(np.sqrt(2), 9), 0.0), (-round(np.sqrt(2), 9), 0.0)}
    assert {tuple(np.round(v, 9) + 0.0) for v in loop} == expect
    assert {tuple(np.round(v, 9) + 0.0) for v in spool} == expect


def test_sec5_2_1_2_spool_at_least_loop_elsewhere(rng):
    for loop_name, spool_name in (("planar_symmetric", "planar_four_spool"), ("spatial_symmetric", "spatial_six_spool")):
        loop = load_mechanism(loop_name, **SEC5_2[loop_name])
        spool = load_mechanism(spool_name, **SEC5_2[spool_name])
        p = random_poses(loop, 500, rng)
        r_loop = loop.max_isotropic_force(p, 0.0)
        r_spool = spool.max_isotropic_force(p, 0.0, 1.0)
        assert np.all(r_spool >= r_loop - 1e-12)
        assert np.mean(r_spool > r_loop + 1e-6) > 0.5  # strictly better almost everywhere


def support_by_corners(mech, p, f_min, f_max, directions):
    """h(u) = max over the corners of the tension box of u . f, independent of the facet code."""
    Z = mech.force_set(p, f_min, f_max)
    m = Z.generators.shape[2]
    signs = np.array(np.meshgrid(*([[-1.0, 1.0]] * m), indexing="ij")).reshape(m, -1).T
    pts = Z.center[0] + signs @ Z.generators[0].T
    return (directions @ pts.T).max(axis=1)


@pytest.mark.parametrize("name", list(SEC5_2))
def test_rf_is_the_minimum_support_over_all_directions(name, rng):
    mech = load_mechanism(name, **SEC5_2[name])
    f_max = None if "symmetric" in name else 1.0
    if mech.dof == 2:
        th = np.linspace(0, 2 * np.pi, 20001)
        u = np.column_stack([np.cos(th), np.sin(th)])
    else:
        u = rng.normal(size=(60000, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
    spacing = 2 * np.pi / 20000 if mech.dof == 2 else np.sqrt(4 * np.pi / len(u))
    for p in random_poses(mech, 6, rng, shrink=0.7):
        h = support_by_corners(mech, p, 0.05, f_max, u)
        r = mech.max_isotropic_force(p, 0.05, f_max)
        assert r <= max(h.min(), 0.0) + 1e-9  # every direction supports at least r_f
        # h has a kink at each facet normal, so a grid of directions overshoots by ~|g| spacing
        g = np.abs(mech.force_set(p, 0.05, f_max).generators).max()
        assert max(h.min(), 0.0) == pytest.approx(r, abs=2 * g * spacing)


def test_eq5_3_to_5_6_parallelogram_edges(rng):
    f_min, fo = 0.1, 2.0
    mech = load_mechanism("planar_symmetric", half_side=1.0, preload=fo, stiffness=0.0)
    for p in random_poses(mech, 5, rng):
        v = mech.available_force_set(p, f_min)
        fs = mech.statics(p).spring_forces
        f_max = fs / 2 - f_min  # (5.1)
        L, S = np.linalg.norm(mech.anchors - p, axis=1), (mech.anchors - p)
        S = S / L[:, None]
        edges = {tuple(np.round(e, 9)) for e in np.diff(np.vstack([v, v[:1]]), axis=0)}
        for i in range(2):  # (f_max - f_min)(s_ai - s_bi), not (f_max + f_min)
            g = (f_max[i] - f_min) * (S[2 * i] - S[2 * i + 1])
            assert tuple(np.round(g, 9)) in edges or tuple(np.round(-g, 9)) in edges


def test_force_set_contains_exactly_the_sustainable_forces(rng):
    mech = load_mechanism("planar_symmetric")
    p = random_poses(mech, 50, rng)
    f = rng.normal(scale=15.0, size=p.shape)
    Z = mech.force_set(p, 1.0)
    inside = Z.contains(-f)  # an external force f is sustainable iff -f is in the set
    st = mech.statics(p, f, f_min=1.0)
    assert np.array_equal(inside, st.feasible)
    assert 0 < inside.sum() < len(p)


@pytest.mark.parametrize("method, t_m", [("minimum_norm", 0.0), ("reference", 10.5)])
def test_spool_statics_is_the_bounded_least_distance_distribution(rng, method, t_m):
    """minimum_norm: min |t|^2; reference (the default): min |t - t_m|^2, t_m the window's middle;
    both with S t + f = 0 and 1 <= t <= 20, against scipy's trust-constr."""
    from scipy.optimize import Bounds, LinearConstraint, minimize
    mech = load_mechanism("planar_four_spool", tension_distribution=method)
    for p in random_poses(mech, 8, rng):
        f = rng.normal(scale=5.0, size=2)
        t = mech.statics(p, f).tensions
        S = (mech.anchors - p) / np.linalg.norm(mech.anchors - p, axis=1)[:, None]
        res = minimize(lambda x: (x - t_m) @ (x - t_m), np.full(4, 5.0), jac=lambda x: 2 * (x - t_m),
                       hess=lambda x: 2 * np.eye(4), method="trust-constr", bounds=Bounds(1.0, 20.0),
                       constraints=[LinearConstraint(S.T, -f, -f)], options={"gtol": 1e-12, "xtol": 1e-12, "maxiter": 5000})
        assert res.constr_violation < 1e-8
        np.testing.assert_allclose(t, res.x, atol=1e-5)


def test_spool_infeasible_force_is_reported_not_hidden():
    mech = load_mechanism("planar_four_spool")
    st = mech.statics([0.0, 0.0], [200.0, 0.0])  # beyond what 20 N cables can hold
    assert not st.feasible
    assert np.isfinite(st.tensions).all()


def test_rf_zero_outside_the_static_workspace():
    mech = load_mechanism("planar_symmetric", half_side=1.0, preload=1.0, stiffness=10.0, min_tension=0.0)  # kr/f_o = 10
    corner = np.array([-0.95, -0.95])
    assert not mech.in_workspace(corner)
    assert mech.max_isotropic_force(corner, 0.0) == 0.0
