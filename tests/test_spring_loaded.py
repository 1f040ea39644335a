"""Spring-loaded mechanisms (ch. 3 and 4) against the thesis's definitions and closed forms."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import closed_forms as cf
from cableloop_sim import load_mechanism
from cableloop_sim.analysis import boundary_along
from helpers import random_poses

SQ2 = np.sqrt(2.0)


def unit_square(name="planar_symmetric", **kw):
    kw.setdefault("preload", 1.0)
    kw.setdefault("min_tension", 0.0)  # the thesis workspace: f >= 0
    kw.setdefault("stiffness", 0.0)
    return load_mechanism(name, half_side=kw.pop("r", 1.0), **kw)


def spans(anchors, p):
    """|PA| and unit vectors, computed here independently of the library."""
    d = anchors[None, :, :] - p[:, None, :]
    L = np.linalg.norm(d, axis=2)
    return L, d / L[..., None]


# ----------------------------------------------------------------------------- kinematics
def test_eq3_4_3_5_nonsymmetric_ik_matches_its_definition(rng):
    mech = unit_square("planar_nonsymmetric", r=0.7)
    p = random_poses(mech, 200, rng)
    A, B = np.array([[0.7, -0.7], [-0.7, -0.7]]), np.array([[-0.7, 0.7], [0.7, 0.7]])
    na = spans(A, p)[0] - spans(A, np.zeros((1, 2)))[0]
    nb = spans(B, p)[0] - spans(B, np.zeros((1, 2)))[0]
    ik = mech.inverse_kinematics(p)
    np.testing.assert_allclose(ik.springs, (na + nb) / 2, atol=1e-12)  # (3.4)
    np.testing.assert_allclose(ik.actuators, -na, atol=1e-12)  # (3.5)


def test_eq3_26_3_27_symmetric_ik_matches_its_definition(rng):
    mech = load_mechanism("planar_symmetric", half_width=0.4, half_height=0.3)
    p = random_poses(mech, 200, rng)
    A, B = np.array([[0.4, -0.3], [-0.4, -0.3]]), np.array([[-0.4, 0.3], [0.4, 0.3]])
    na = spans(A, p)[0] - spans(A, np.zeros((1, 2)))[0]
    nb = spans(B, p)[0] - spans(B, np.zeros((1, 2)))[0]
    ik = mech.inverse_kinematics(p)
    np.testing.assert_allclose(ik.springs, (na + nb) / 4, atol=1e-12)  # (3.26)
    np.testing.assert_allclose(ik.actuators, (nb - na) / 2, atol=1e-12)  # (3.27)
    np.testing.assert_allclose(ik.cable_lengths[:, 0::2], spans(A, p)[0], atol=1e-12)


def test_eq4_3_4_4_spatial_ik_matches_its_definition(rng):
    mech = load_mechanism("spatial_symmetric", circumradius=0.5)
    p = random_poses(mech, 200, rng)
    a = 0.5 * np.eye(3)
    oa = spans(-a, p)[0] - 0.5
    ob = spans(a, p)[0] - 0.5
    ik = mech.inverse_kinematics(p)
    np.testing.assert_allclose(ik.springs, (oa + ob) / 4, atol=1e-12)  # (4.4)
    np.testing.assert_allclose(ik.actuators, -(oa - ob) / 2, atol=1e-12)  # minus (4.3): sign of (3.27)


def test_eq3_29_largest_spring_deformation_at_the_other_loops_pulley():
    mech = unit_square(r=0.8)
    near_a2 = np.array([-0.8, -0.8]) * (1 - 1e-10)
    delta = mech.inverse_kinematics(near_a2).springs
    np.testing.assert_allclose(delta[0], (2 - SQ2) / 2 * 0.8, rtol=1e-8)  # (3.29)


# ----------------------------------------------------------------------------- statics
def test_eq3_6_equilibrium_residual_vanishes(rng):
    for name in ("planar_symmetric", "planar_nonsymmetric", "spatial_symmetric"):
        mech = load_mechanism(name, stiffness=-20.0)
        p = random_poses(mech, 300, rng, shrink=0.6)
        f = rng.normal(scale=3.0, size=p.shape)
        st = mech.statics(p, f)
        _, S = spans(mech.anchors, p)
        resultant = np.einsum("nk,nkd->nd", st.tensions, S)
        np.testing.assert_allclose(resultant + f, 0.0, atol=1e-10)


def test_eq3_32_spring_carries_twice_both_pieces(rng):
    mech = load_mechanism("planar_symmetric")
    p = random_poses(mech, 100, rng)
    st = mech.statics(p, rng.normal(size=p.shape))
    fa, fb = st.tensions[:, 0::2], st.tensions[:, 1::2]
    np.testing.assert_allclose(st.spring_forces, 2 * fa + 2 * fb, rtol=1e-12)
    np.testing.assert_allclose(st.actuator_forces, fa - fb, atol=1e-12)  # (3.42)
    delta = mech.inverse_kinematics(p).springs
    np.testing.assert_allclose(st.spring_forces, mech.preload + mech.stiffness * delta)  # (3.31)


def test_eq3_10_3_11_nonsymmetric_cable_forces(rng):
    mech = unit_square("planar_nonsymmetric", stiffness=0.7)
    p = random_poses(mech, 100, rng, shrink=0.5)
    fe_thesis = rng.normal(scale=0.1, size=p.shape)  # the thesis's f_e = -f_ext
    st = mech.statics(p, -fe_thesis)
    delta = mech.inverse_kinematics(p).springs
    fb = 0.5 * (1.0 + 0.7 * delta)  # (3.10)
    np.testing.assert_allclose(st.tensions[:, 1::2], fb, atol=1e-12)
    _, S = spans(mech.anchors, p)
    sa1, sb1, sa2, sb2 = S[:, 0], S[:, 1], S[:, 2], S[:, 3]
    E = np.array([[0.0, -1.0], [1.0, 0.0]])
    ff = fe_thesis - fb[:, :1] * sb1 - fb[:, 1:] * sb2
    theta = -np.einsum("ni,ij,nj->n", sa1, E, sa2)
    theta1 = -np.einsum("ni,ij,nj->n", ff, E, sa2)
    theta2 = np.einsum("ni,ij,nj->n", ff, E, sa1)
    np.testing.assert_allclose(st.tensions[:, 0], theta1 / theta, atol=1e-10)  # (3.11)
    np.testing.assert_allclose(st.tensions[:, 2], theta2 / theta, atol=1e-10)
    assert np.all(theta < 0)  # Theta = sin(alpha2 - alpha1) < 0 inside the footprint


def test_eq3_38_to_3_41_symmetric_cramer_form(rng):
    mech = unit_square(stiffness=0.4)
    p = random_poses(mech, 100, rng)
    fe = rng.normal(scale=0.1, size=p.shape)
    st = mech.statics(p, -fe)
    _, S = spans(mech.anchors, p)
    sa1, sb1, sa2, sb2 = S[:, 0], S[:, 1], S[:, 2], S[:, 3]
    fs = st.spring_forces
    E = np.array([[0.0, -1.0], [1.0, 0.0]])
    fq = fe - 0.5 * (fs[:, :1] * sa1 + fs[:, 1:] * sa2)  # (3.34)
    D = -np.einsum("ni,ij,nj->n", sb1 - sa1, E, sb2 - sa2)  # (3.41)
    D1 = -np.einsum("ni,ij,nj->n", fq, E, sb2 - sa2)  # (3.39)
    D2 = np.einsum("ni,ij,nj->n", fq, E, sb1 - sa1)  # (3.40)
    np.testing.assert_allclose(st.tensions[:, 1], D1 / D, atol=1e-10)
    np.testing.assert_allclose(st.tensions[:, 3], D2 / D, atol=1e-10)
    assert np.all(D < 0)  # (3.56)
    _, S0 = spans(mech.anchors, np.zeros((1, 2)))  # at the centre Delta = -4 (sum of four sin(pi/2))
    D0 = -np.einsum("i,ij,j->", S0[0, 1] - S0[0, 0], E, S0[0, 3] - S0[0, 2])
    assert D0 == pytest.approx(-4.0, abs=1e-12)


def test_eq3_20_boundary_point_is_independent_of_the_spring():
    x = cf.eq3_20_boundary_x()
    assert x == pytest.approx(-0.644584273, abs=1e-9)
    assert round(x, 4) == -0.6446
    for k in (0.0, 0.5, -0.5, 2.0):
        mech = unit_square("planar_nonsymmetric", stiffness=k)
        f_a1 = mech.statics(np.array([[x, 0.0], [x + 1e-6, 0.0], [x - 1e-6, 0.0]])).tensions[:, 0]
        assert abs(f_a1[0]) < 1e-8
        assert f_a1[1] > 0 > f_a1[2]  # a1 goes slack just beyond the root
        assert boundary_along(mech, [-1.0, 0.0]) == pytest.approx(-x, abs=1e-9)


def test_eq3_46_corner_condition_kr_over_fo_at_most_sqrt2():
    corner = np.array([-1.0, -1.0]) * (1 - 1e-9)  # P -> A2 along the diagonal
    for ratio, ok in ((SQ2 - 0.05, True), (SQ2 + 0.05, False), (0.0, True), (-1.0, True)):
        mech = unit_square(stiffness=ratio)
        assert bool(mech.statics(corner).feasible) is ok
    # the limit of f_b2 there is half the printed (3.45); its zero is (3.46) as printed
    for k in (0.0, 0.7, 1.3):
        fb2 = unit_square(stiffness=k).statics(corner).tensions[3]
        assert fb2 == pytest.approx(cf.eq3_45_corner_fb2(1.0, k, 1.0), abs=1e-7)
    assert cf.eq3_45_corner_fb2(1.0, cf.EQ3_46_CORNER_LIMIT, 1.0) == pytest.approx(0.0, abs=1e-15)


def test_eq3_47_corner_forces_corrected():
    corner = np.array([-1.0, -1.0]) * (1 - 1e-9)
    mech = unit_square()
    t = mech.statics(corner).tensions
    np.testing.assert_allclose(t, [0.25, 0.25, 0.25 + SQ2 / 8, 0.25 - SQ2 / 8], atol=1e-7)
    fs1 = mech.statics(corner).spring_forces[0]
    assert t[0] == pytest.approx(fs1 / 4, abs=1e-7)  # f_a1 = f_b1 = f_s1/4, not f_s1/2


def eq3_61_lhs(x, y, xb, yb):
    return (yb * (x - xb) * np.hypot(x + xb, y + yb) + (yb * x - xb * y) * np.hypot(x - xb, y + yb)
            - xb * (y + yb) * np.hypot(x - xb, y - yb))


def test_eq3_61_k0_whole_footprint_is_workspace(rng):
    for xb, yb in ((1.0, 1.0), (1.0, 1.3), (0.25, 0.2)):
        mech = load_mechanism("planar_symmetric", half_width=xb, half_height=yb, preload=1.0, stiffness=0.0, min_tension=0.0)
        ax = np.linspace(-1, 1, 81)[1:-1]
        grid = np.stack(np.meshgrid(ax * xb, ax * yb), axis=-1).reshape(-1, 2)
        assert mech.statics(grid).tensions.min() > 0
        assert np.all(mech.in_workspace(grid))
        assert np.all(eq3_61_lhs(grid[:, 0], grid[:, 1], xb, yb) <= 1e-12)
    # and (3.61) has the sign of f_b1 everywhere once a force moves the boundary inside
    mech = load_mechanism("planar_symmetric", half_width=1.0, half_height=1.3, preload=1.0, stiffness=0.0, min_tension=0.0)
    p = random_poses(mech, 2000, rng)
    fb1 = mech.statics(p).tensions[:, 1]
    lhs = eq3_61_lhs(p[:, 0], p[:, 1], 1.0, 1.3)
    assert np.all((lhs < 0) == (fb1 > 0))


def test_eq3_70_diagonal_boundary_under_force():
    mech = unit_square()
    # below rho = (sqrt2 - 1)/4 the whole diagonal stays in the workspace
    assert cf.eq3_70_x_lim((SQ2 - 1) / 4) == pytest.approx(1.0, abs=1e-12)
    f_small = -0.09 * np.array([1.0, -1.0])
    assert boundary_along(mech, [1.0, -1.0], f_ext_box=np.stack([f_small, f_small])) == pytest.approx(SQ2)
    for rho in (0.11, 0.15, 0.2, 0.3):
        x_lim = cf.eq3_70_x_lim(rho)
        assert cf.eq3_70_rho(x_lim) == pytest.approx(rho, abs=1e-12)
        f_ext = -rho * np.array([1.0, -1.0])  # thesis f_e = rho f_o (1, -1)
        box = np.stack([f_ext, f_ext])
        d = boundary_along(mech, [1.0, -1.0], f_ext_box=box)
        assert d == pytest.approx(SQ2 * x_lim, abs=1e-9)
        t = mech.statics([x_lim, -x_lim], f_ext).tensions
        assert t[1] == pytest.approx(0.0, abs=1e-10)  # it is f_b1 that bounds
    assert cf.eq3_70_rho(0.0) == pytest.approx(SQ2 / 4)  # rho_max


def test_eqA_13_A_14_roots_on_the_diagonals():
    mech = unit_square()
    for k_fe in (0.12, 0.2, 0.3):
        # (A.13): f_a2 on y = x with f_e = k_fe f_o (1, 1)
        f_ext = -k_fe * np.array([1.0, 1.0])
        x = cf.eqA_13_root(k_fe)
        assert mech.statics([x, x], f_ext).tensions[2] == pytest.approx(0.0, abs=1e-10)
        assert boundary_along(mech, [1.0, 1.0], f_ext_box=np.stack([f_ext, f_ext])) == pytest.approx(SQ2 * x, abs=1e-9)
        # (A.14): f_b2 on y = x with f_e = k_fe f_o (-1, -1)
        x = cf.eqA_14_root(k_fe)
        assert x < 0
        assert mech.statics([x, x], -f_ext).tensions[3] == pytest.approx(0.0, abs=1e-10)


def test_eq3_74_corrected_boundary_with_stiffness():
    for r in (1.0, 2.0, 0.5):
        mech = unit_square(r=r, stiffness=SQ2 / r)  # k r/f_o = sqrt2
        for rho, expect in ((0.1, 0.717157), (0.2, 0.434315)):
            x_lim = r * (1 - 2 * SQ2 * rho)  # the closed form at kr/f_o = sqrt2
            assert x_lim / r == pytest.approx(expect, abs=1e-6)
            f_ext = -rho * np.array([1.0, 1.0])  # (A.16): f_a2 on y = x, f_e = rho f_o (1, 1)
            d = boundary_along(mech, [1.0, 1.0], f_ext_box=np.stack([f_ext, f_ext]))
            assert d / SQ2 == pytest.approx(x_lim, abs=1e-8)
            assert cf.eq3_74_q(x_lim, rho, r) * r == pytest.approx(SQ2, rel=1e-9)
    # general rho and k: the corrected q puts the boundary where the model does
    mech_q = cf.eq3_74_q(0.6, 0.12)
    mech = unit_square(stiffness=mech_q)
    f_ext = -0.12 * np.array([1.0, 1.0])
    assert mech.statics([0.6, 0.6], f_ext).tensions[2] == pytest.approx(0.0, abs=1e-10)


def test_eq3_46_limit_of_the_corrected_eq3_74():
    assert cf.eq3_74_q(1.0 - 1e-9, 0.0) == pytest.approx(SQ2, rel=1e-6)


def test_workspace_corner_check_equals_the_force_set_containment(rng):
    mech = load_mechanism("planar_symmetric", stiffness=60.0)
    p = random_poses(mech, 400, rng, shrink=1.0)
    box = [8.0, 5.0]
    fast = mech.in_workspace(p, box, f_min=1.0)
    generic = super(type(mech), mech)._in_workspace(p, mech.box_corners(box), 1.0)
    assert np.array_equal(fast, generic)
    assert 0 < fast.sum() < len(p)  # the check is not trivially all-in or all-out


# ----------------------------------------------------------------------------- chapter 4
def test_spatial_centre_all_tensions_fo_over_4():
    for a, fo in ((1.0, 1.0), (0.3, 40.0)):
        mech = load_mechanism("spatial_symmetric", circumradius=a, preload=fo, stiffness=0.0, min_tension=0.0)
        np.testing.assert_allclose(mech.statics([0, 0, 0]).tensions, fo / 4, rtol=1e-12)


def test_eq4_20_det_Mb_positive_inside(rng):
    mech = load_mechanism("spatial_symmetric", circumradius=1.0)
    p = random_poses(mech, 500, rng)
    L, S = spans(mech.anchors, p)
    Mb = (S[:, 1::2] - S[:, 0::2]).transpose(0, 2, 1)
    X_a, X_b, Y_a, Y_b, Z_a, Z_b = L.T
    x, y, z = p.T
    closed = (1.0 / (X_a * X_b * Y_a * Y_b * Z_a * Z_b)) * (
        (X_a + X_b) * (Y_a + Y_b) * (Z_a + Z_b) - x * (X_a - X_b) * (Y_a + Y_b) * (Z_a + Z_b)
        - y * (X_a + X_b) * (Y_a - Y_b) * (Z_a + Z_b) - z * (X_a + X_b) * (Y_a + Y_b) * (Z_a - Z_b))
    np.testing.assert_allclose(np.linalg.det(Mb), closed, rtol=1e-10)
    assert np.all(closed > 0)


@pytest.mark.parametrize("a", [1.0, 0.3])
def test_eq4_23_axis_boundary_at_minus_a_over_sqrt3(a):
    mech = load_mechanism("spatial_symmetric", circumradius=a, preload=1.0, stiffness=0.0, min_tension=0.0)
    assert boundary_along(mech, [-1.0, 0.0, 0.0]) == pytest.approx(-cf.eq4_23_x_lim(a), abs=1e-9)
    # along the face normals the boundary is the face itself (insphere radius a/sqrt3)
    assert boundary_along(mech, [1.0, 1.0, 1.0]) == pytest.approx(a / np.sqrt(3), abs=1e-9)


@pytest.mark.parametrize("x_lim", [-0.65, -0.75, -0.85])  # q_s(x) is monotone on (-0.8806, -a/sqrt3)
def test_eq4_32_stiffness_moves_the_axis_boundary(x_lim):
    q_s = cf.eq4_32_qs(x_lim)
    mech = load_mechanism("spatial_symmetric", circumradius=1.0, preload=1.0, stiffness=q_s, min_tension=0.0)
    assert boundary_along(mech, [-1.0, 0.0, 0.0]) == pytest.approx(-x_lim, abs=1e-8)


def test_eq4_32_whole_axis_below_the_threshold():
    xs = np.linspace(-0.999, -0.6, 4000)
    q_min = min(cf.eq4_32_qs(x) for x in xs)
    assert q_min == pytest.approx(-1.464435, abs=1e-5)
    inside = load_mechanism("spatial_symmetric", circumradius=1.0, preload=1.0, stiffness=q_min - 0.01, min_tension=0.0)
    assert boundary_along(inside, [-1.0, 0.0, 0.0]) == pytest.approx(1.0, abs=1e-9)
    outside = load_mechanism("spatial_symmetric", circumradius=1.0, preload=1.0, stiffness=q_min + 0.01, min_tension=0.0)
    assert boundary_along(outside, [-1.0, 0.0, 0.0]) < 0.99


@pytest.mark.parametrize("q_f", [0.05, 0.1, 0.2, 0.3])
def test_eq4_39_force_box_moves_the_axis_boundary(q_f):
    mech = load_mechanism("spatial_symmetric", circumradius=1.0, preload=1.0, stiffness=0.0, min_tension=0.0)
    x_lim = cf.eq4_39_x_lim(q_f)
    assert cf.eq4_39_qf(x_lim) == pytest.approx(q_f, abs=1e-12)
    assert boundary_along(mech, [-1.0, 0.0, 0.0], f_ext_box=q_f) == pytest.approx(-x_lim, abs=1e-8)


@pytest.mark.parametrize("x_lim, q_f", [(-0.5, 0.1), (-0.4, 0.2), (-0.3, 0.1)])
def test_eq4_45_force_and_stiffness_axis_boundary(x_lim, q_f):
    q_s = cf.eq4_45_qs(x_lim, q_f)
    mech = load_mechanism("spatial_symmetric", circumradius=1.0, preload=1.0, stiffness=q_s, min_tension=0.0)
    assert boundary_along(mech, [-1.0, 0.0, 0.0], f_ext_box=q_f) == pytest.approx(-x_lim, abs=1e-8)


def test_eq4_36_centre_force_window():
    mech = load_mechanism("spatial_symmetric", circumradius=1.0, preload=1.0, stiffness=0.0, min_tension=0.0)
    assert mech.in_workspace([0, 0, 0], f_ext_box=0.5 - 1e-9)
    assert not mech.in_workspace([0, 0, 0], f_ext_box=0.5 + 1e-6)
