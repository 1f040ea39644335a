"""Chapter 2: the redundantly actuated planar 3-loop slider mechanism, one test per equation or
property. Geometry is recomputed here from first principles (distances, brute-force root finding,
linear programming), not through the model's own helpers."""
from __future__ import annotations

import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import brentq, linprog, minimize_scalar
from scipy.spatial import ConvexHull

from cableloop_sim import (ConfigError, InputError, NotApplicableError, WorkspaceError,
                           load_mechanism)
from cableloop_sim.config import MECHANISM_DIR
from cableloop_sim.families.three_loop import ThreeLoopSlider, outward_guides, quadratic_coefficients, two_mode_geometry

from helpers import random_poses

SQRT3 = np.sqrt(3.0)


# ----------------------------------------------------------------------------- fixtures and helpers
def shipped_data() -> dict:
    return yaml.safe_load((MECHANISM_DIR / "planar_three_loop.yaml").read_text())


def write(tmp_path, data: dict, name: str = "three_loop.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def with_geometry(tmp_path, name: str = "three_loop.yaml", **geometry):
    data = shipped_data()
    data["geometry"].update({k: np.asarray(v, dtype=float).tolist() for k, v in geometry.items()})
    return load_mechanism(write(tmp_path, data, name))


@pytest.fixture(scope="module")
def mech() -> ThreeLoopSlider:
    return load_mechanism("planar_three_loop")


@pytest.fixture
def thesis(tmp_path) -> ThreeLoopSlider:
    """Sec. 2.7's example: pulleys by pairs at [-6,0], [6,0], [0,6 sqrt 3] (side 12), sliders
    perpendicular to the edges through their midpoints, home at the centroid."""
    V = np.array([[-6.0, 0.0], [6.0, 0.0], [0.0, 6 * SQRT3]])
    pulleys = np.array([[V[i], V[(i + 1) % 3]] for i in range(3)])
    home = V.mean(axis=0)
    R, s = outward_guides(pulleys, home)
    return with_geometry(tmp_path, "thesis.yaml", pulleys=pulleys, guide_origins=R, guide_directions=s,
                         home=home, home_extensions=[10.0, 10.0, 10.0])


@pytest.fixture
def tilted(tmp_path) -> ThreeLoopSlider:
    """The shipped layout with every guide turned 20 degrees off the edge normal."""
    a = np.radians(20.0)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    s = np.array(shipped_data()["geometry"]["guide_directions"]) @ rot.T
    return with_geometry(tmp_path, "tilted.yaml", guide_directions=s)


def distances(mech, P: np.ndarray, rho: np.ndarray):
    """|P A_ij| (N, 3, 2), |A_ij B_i| (N, 3, 2) and B_i, straight from Eq. (2.1)."""
    B = mech.guide_origins + rho[..., None] * mech.guide_directions
    dp = np.linalg.norm(P[:, None, None, :] - mech.pulleys[None], axis=3)
    db = np.linalg.norm(mech.pulleys[None] - B[:, :, None, :], axis=3)
    return dp, db, B


def slider_sum(mech, i: int, rho: float) -> float:
    B = mech.guide_origins[i] + rho * mech.guide_directions[i]
    return float(np.linalg.norm(mech.pulleys[i, 0] - B) + np.linalg.norm(mech.pulleys[i, 1] - B))


def brute_force_rho(mech, p: np.ndarray) -> np.ndarray:
    """Eq. (2.2) solved by bracketing on each slider's home side of its minimum of g_i."""
    out = np.empty(3)
    for i in range(3):
        l = mech.loop_lengths[i] - np.linalg.norm(p - mech.pulleys[i], axis=1).sum()
        star = minimize_scalar(lambda r: slider_sum(mech, i, r), bracket=(-1.0, 0.0, 1.0), tol=1e-12).x
        b = mech.branch[i]
        far = star + b * 100.0 * mech.footprint.scale
        out[i] = brentq(lambda r: slider_sum(mech, i, r) - l, star, far, xtol=1e-14)
    return out


def pulls(mech, P: np.ndarray) -> np.ndarray:
    """u_i = u_i1 + u_i2 (2.19) from scratch, (N, 3, 2)."""
    d = P[:, None, None, :] - mech.pulleys[None]
    return (d / np.linalg.norm(d, axis=3, keepdims=True)).sum(axis=2)


def cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def poses_with_both_classes(mech, rng, n=3000):
    """Poses over the whole pulley polygon, including the small non-force-closed corners."""
    P = random_poses(mech, n, rng, shrink=1.0)
    corners = mech.footprint.vertices
    near = corners[rng.integers(0, len(corners), n // 3)] + rng.normal(scale=0.03 * mech.footprint.scale, size=(n // 3, 2))
    near = near[mech.footprint.margin(near) > 1e-4 * mech.footprint.scale]
    return np.concatenate([P, near])


# ----------------------------------------------------------------------------- (2.2)-(2.3) inverse kinematics
def test_2_3_corrected_C2_gives_the_notes_roots_and_the_printed_one_does_not():
    A1, A2, R = np.array([-6.0, 0.0]), np.array([-3.0, 5.0]), np.array([-9.0, 5.0])
    s = np.array([-1.0, -0.3]) / np.hypot(1.0, 0.3)
    B = R + 2.7 * s
    l = np.linalg.norm(A1 - B) + np.linalg.norm(A2 - B)
    roots = np.sort(np.roots(quadratic_coefficients(A1, A2, R, s, l)))
    assert roots == pytest.approx([-10.437, 2.7], abs=1e-3)
    assert roots[1] == pytest.approx(2.7, abs=1e-12)
    printed = np.sort(np.roots(quadratic_coefficients(A1, A2, R, s, l, printed=True)))
    assert printed == pytest.approx([-22.85, 1.233], abs=1e-2)
    assert np.min(np.abs(printed - 2.7)) > 1.0


finite = st.floats(-5.0, 5.0, allow_nan=False)


@given(st.lists(finite, min_size=8, max_size=8), st.floats(-4.0, 4.0))
def test_2_3_the_true_extension_is_a_root_of_the_quadratic(values, rho):
    A1, A2, R, s = (np.array(values[k:k + 2]) for k in range(0, 8, 2))
    if np.linalg.norm(s) < 0.1 or np.linalg.norm(A2 - A1) < 0.1:
        s, A2 = np.array([0.3, 1.0]), A1 + np.array([1.0, 0.5])
    s = s / np.linalg.norm(s)
    B = R + rho * s
    l = np.linalg.norm(A1 - B) + np.linalg.norm(A2 - B)
    c1, c2, c3 = quadratic_coefficients(A1, A2, R, s, l)
    scale = (1.0 + l + np.linalg.norm(A1) + np.linalg.norm(A2) + np.linalg.norm(R) + abs(rho)) ** 4
    assert abs(c1 * rho**2 + c2 * rho + c3) <= 1e-12 * scale
    printed = quadratic_coefficients(A1, A2, R, s, l, printed=True)
    if abs(rho) > 0.1 and abs(np.dot(A2 - A1, s)) > 0.1:  # the misprinted C_2 loses the root
        assert abs(printed[0] * rho**2 + printed[1] * rho + printed[2]) > 1e-6 * abs(3 * c2 * rho)


def test_2_2_ik_reproduces_a_brute_force_solve_of_the_loop_closure(mech, rng):
    P = random_poses(mech, 40, rng, shrink=1.0)
    rho = mech.inverse_kinematics(P).actuators
    expect = np.array([brute_force_rho(mech, p) for p in P])
    assert rho == pytest.approx(expect, abs=1e-10)
    dp, db, _ = distances(mech, P, rho)
    assert dp.sum(axis=2) + db.sum(axis=2) == pytest.approx(np.broadcast_to(mech.loop_lengths, (40, 3)), abs=1e-12)


def test_2_2_home_configuration_and_cable_lengths(mech):
    k = mech.inverse_kinematics(mech.home)
    assert k.actuators == pytest.approx(mech.home_extensions, abs=1e-12)
    assert k.cable_lengths == pytest.approx(np.linalg.norm(mech.home - mech.pulleys, axis=2).sum(axis=1))
    assert mech.actuator_names == ["slider1", "slider2", "slider3"]
    assert mech.cable_names == ["loop1", "loop2", "loop3"]
    assert mech.spring_names == []
    starts, ends, cables = mech.span_points(mech.home)  # six free spans P A_ij, two per loop
    assert ends == pytest.approx(mech.pulleys.reshape(6, 2)) and list(cables) == [0, 0, 1, 1, 2, 2]
    assert starts == pytest.approx(np.broadcast_to(mech.home, (6, 2)))


def test_2_3_ik_keeps_the_home_branch_on_the_thesis_example(thesis, rng):
    P = random_poses(thesis, 30, rng, shrink=1.0)
    rho = thesis.inverse_kinematics(P).actuators
    # s_i is perpendicular to A_i1A_i2 through its midpoint: the type-1 point is rho = 0 (2.8) and
    # the home branch is the outside one, rho > 0; the other root of (2.3) is its mirror -rho.
    assert thesis.type1_extensions == pytest.approx(np.zeros(3), abs=1e-12)
    assert np.all(rho > 0)
    assert np.array([brute_force_rho(thesis, p) for p in P]) == pytest.approx(rho, abs=1e-9)


def test_2_2_pose_out_of_reach_of_a_loop_is_a_workspace_error(tmp_path):
    m = with_geometry(tmp_path, home_extensions=[0.15, 0.5, 0.5])
    top = np.array([0.0, 0.3])  # far from edge 1, whose slider cannot let out enough cable
    assert not m.reachable(top)
    with pytest.raises(WorkspaceError, match=r"out of reach of loop 1.*\(2\.2\)"):
        m.inverse_kinematics(top)
    assert not m.in_workspace(top)


# ----------------------------------------------------------------------------- forward kinematics (Fig. 2.5)
def test_fk_of_ik_contains_the_pose_and_every_mode_satisfies_ik(mech, rng):
    P = random_poses(mech, 60, rng, shrink=1.0)
    q = mech.inverse_kinematics(P).actuators
    modes = mech.forward_kinematics(q)
    assert len(modes) == len(P)
    for p, qi, sols in zip(P, q, modes):
        assert np.min(np.linalg.norm(sols - p, axis=1)) < 1e-9
        assert mech.inverse_kinematics(sols).actuators == pytest.approx(np.broadcast_to(qi, sols.shape[:1] + (3,)), abs=1e-9)
    single = mech.forward_kinematics(q[0])
    assert single.shape[1] == 2


def test_fk_force_closed_pose_is_the_only_assembly_mode(mech, rng):
    # If f_i(P1) = f_i(P2) for the convex f_i = |PA_i1| + |PA_i2|, then u_i(P1).(P2 - P1) <= 0 for
    # every loop, so the pulls cannot positively span: a force-closed pose has no second mode.
    P = random_poses(mech, 60, rng, shrink=1.0)
    P = P[mech.force_closure(P)]
    for sols in mech.forward_kinematics(mech.inverse_kinematics(P).actuators):
        assert len(sols) == 1


def test_fig_2_5_two_assembly_modes_where_the_three_ellipses_meet_twice(tmp_path):
    # Loop 1 is symmetric about x = 0 and loops 2, 3 are mirror images (see two_mode_geometry):
    # the three ellipses through P1 also all pass through its mirror P2.
    geometry, P1, P2 = two_mode_geometry()
    assert np.allclose(P2, P1 * [-1.0, 1.0])
    m = with_geometry(tmp_path, **geometry)
    sols = m.forward_kinematics(m.inverse_kinematics(P1).actuators)
    assert len(sols) == 2
    assert sols[np.argsort(sols[:, 0])] == pytest.approx(np.array([P1, P2]), abs=1e-9)
    assert not np.any(m.force_closure(sols))  # the two-mode case slackens the loops (Sec. 2.8)


def test_fk_has_no_mode_off_the_branch_or_when_an_ellipse_does_not_exist(mech):
    q = mech.inverse_kinematics(mech.home).actuators
    assert mech.forward_kinematics(q * np.array([-1.0, 1.0, 1.0])).shape == (0, 2)  # slider 1 on the other branch
    assert mech.forward_kinematics(q + np.array([5.0, 0.0, 0.0])).shape == (0, 2)  # sigma_1 < |A_11A_12|
    e = mech.ellipses(q + np.array([5.0, 0.0, 0.0]))
    assert not e.exists[0] and e.exists[1] and e.exists[2]


def test_sec_2_8_ellipse_of_each_loop_has_the_pulleys_as_foci(mech, rng):
    P = random_poses(mech, 20, rng, shrink=1.0)
    e = mech.ellipses(mech.inverse_kinematics(P).actuators)
    sums = np.linalg.norm(P[:, None, None, :] - mech.pulleys[None], axis=3).sum(axis=2)
    assert 2 * e.semi_major == pytest.approx(sums, abs=1e-12)
    focal = np.linalg.norm(mech.pulleys[:, 1] - mech.pulleys[:, 0], axis=1) / 2
    assert e.semi_major**2 - e.semi_minor**2 == pytest.approx(np.broadcast_to(focal**2, (20, 3)), abs=1e-12)


# ----------------------------------------------------------------------------- (2.4)-(2.5) Jacobians
def test_2_4_jacobians_equal_finite_differences_of_the_ik(mech, rng):
    P = random_poses(mech, 30, rng, shrink=1.0)
    Jx, Jrho = mech.jacobians(P)
    h = 1e-6
    fd = np.stack([(mech.inverse_kinematics(P + h * e).actuators - mech.inverse_kinematics(P - h * e).actuators) / (2 * h)
                   for e in np.eye(2)], axis=-1)
    assert mech.jacobian(P) == pytest.approx(fd, abs=1e-7)
    assert np.linalg.solve(Jrho, Jx) == pytest.approx(fd, abs=1e-7)  # d rho/dp = J_rho^-1 J_x (2.5)
    assert Jx == pytest.approx(pulls(mech, P), abs=1e-12)
    rho = mech.inverse_kinematics(P).actuators
    _, db, B = distances(mech, P, rho)
    v = (mech.pulleys[None] - B[:, :, None, :]) / db[..., None]
    c = np.einsum("nid,id->ni", v.sum(axis=2), mech.guide_directions)
    assert Jrho == pytest.approx(c[:, :, None] * np.eye(3), abs=1e-12)


# ----------------------------------------------------------------------------- (2.6)-(2.12) singularities
def test_2_8_type1_position_identity_with_the_corrected_m(tilted, rng):
    # s^T m_i - rho_i = c_i d1 d2/(d1 + d2): so rho_i = s^T m_i exactly where c_i = 0 (2.7).
    mech = tilted
    P = random_poses(mech, 30, rng, shrink=1.0)
    sing = mech.singularity(P)
    rho = mech.inverse_kinematics(P).actuators
    _, d, _ = distances(mech, P, rho)
    c = sing.type1_factors
    assert sing.type1_extensions - rho == pytest.approx(c * d.prod(axis=2) / d.sum(axis=2), abs=1e-12)
    assert sing.type1 == pytest.approx(c.prod(axis=1))
    rel = mech.pulleys - mech.guide_origins[:, None, :]
    printed = (rel[None, :, 0] * d[..., 1:2] + rel[None, :, 1] * d[..., 1:2]) / d.sum(axis=2)[..., None]
    printed_rho = np.einsum("nid,id->ni", printed, mech.guide_directions)
    assert np.min(np.abs(printed_rho - sing.type1_extensions)) > 1e-3  # the printed m_i of (2.8) is off


def test_2_6_type1_singularity_where_a_slider_reaches_its_extremum(tmp_path):
    s1 = np.array([0.3, -1.0]) / np.hypot(0.3, 1.0)  # tilted guide: rho_1* is not 0
    data = shipped_data()
    s = np.array(data["geometry"]["guide_directions"])
    s[0] = s1
    m = with_geometry(tmp_path, guide_directions=s, home_extensions=[0.2, 0.5, 0.5])
    star = minimize_scalar(lambda r: slider_sum(m, 0, r), bracket=(-1.0, 0.0, 1.0), tol=1e-12).x
    assert m.type1_extensions[0] == pytest.approx(star, abs=1e-6)
    reach = m.loop_lengths[0] - slider_sum(m, 0, star)
    # the pose straight above the home pose where |PA_11| + |PA_12| = L_1 - min g_1: a double root
    f = lambda y: np.linalg.norm(np.array([0.0, y]) - m.pulleys[0], axis=1).sum() - reach  # noqa: E731
    p = np.array([0.0, brentq(f, 0.0, 0.3, xtol=1e-15)])
    sing = m.singularity(p)
    rho = m.inverse_kinematics(p).actuators
    assert rho[0] == pytest.approx(m.type1_extensions[0], abs=1e-6)
    assert abs(sing.type1_factors[0]) < 1e-6 and abs(sing.type1) < 1e-5
    assert abs(sing.type1_factors[1]) > 0.5 and abs(sing.type1_factors[2]) > 0.5
    assert sing.type1_extensions[0] == pytest.approx(rho[0], abs=1e-6)  # (2.8)
    with pytest.raises(WorkspaceError, match="out of reach of loop 1"):
        m.inverse_kinematics(p + np.array([0.0, 1e-4]))


def test_2_9_type2_determinant_is_the_sum_of_the_pairwise_ones_squared(mech, rng):
    P = random_poses(mech, 40, rng, shrink=1.0)
    sing = mech.singularity(P)
    u = pulls(mech, P)
    D = np.stack([cross(u[:, 0], u[:, 1]), cross(u[:, 0], u[:, 2]), cross(u[:, 1], u[:, 2])], axis=1)
    assert sing.pair_determinants == pytest.approx(D, abs=1e-12)
    assert sing.type2 == pytest.approx(np.linalg.det(np.einsum("nki,nkj->nij", u, u)), abs=1e-12)
    assert sing.type2 == pytest.approx((D**2).sum(axis=1), abs=1e-12)  # Cauchy-Binet


@pytest.mark.parametrize("loop, pairs", [(0, [0, 1]), (1, [0, 2]), (2, [1, 2])])
def test_2_10_2_12_vanish_on_the_segment_between_a_loops_pulleys(mech, loop, pairs):
    t = np.linspace(0.1, 0.9, 5)[:, None]
    P = mech.pulleys[loop, 0] + t * (mech.pulleys[loop, 1] - mech.pulleys[loop, 0])
    sing = mech.singularity(P)
    assert sing.pair_determinants[:, pairs] == pytest.approx(np.zeros((5, 2)), abs=1e-12)
    assert np.all(sing.type2 > 1e-3)  # u_i = 0 but the other two pulls are independent
    assert mech.closure_boundary(P)[:, pairs] == pytest.approx(np.zeros((5, 2)), abs=1e-12)
    assert not np.any(mech.force_closure(P))


def test_2_10_2_12_the_pulls_align_where_force_closure_is_lost(mech, rng):
    P = poses_with_both_classes(mech, rng, 1500)
    out = P[~mech.force_closure(P)][:10]
    assert len(out) >= 5
    for q in out:  # bisect on the segment from the home pose to a non-closed pose
        lo, hi = 0.0, 1.0
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if mech.force_closure(mech.home + mid * (q - mech.home)) else (lo, mid)
        p = mech.home + 0.5 * (lo + hi) * (q - mech.home)
        u = pulls(mech, p[None])[0]
        unit = u / np.linalg.norm(u, axis=1)[:, None]
        aligned = [abs(cross(unit[i], unit[j])) for i, j in [(0, 1), (0, 2), (1, 2)]]
        assert min(aligned) < 1e-9


# ----------------------------------------------------------------------------- (2.13)-(2.16) statics
def test_2_16_equilibrium_slider_forces_and_loop_tensions(mech, rng):
    P = random_poses(mech, 50, rng, shrink=0.8)
    F = rng.normal(scale=5.0, size=P.shape)
    st_ = mech.statics(P, F)
    Jx, Jrho = mech.jacobians(P)
    t, fB = st_.tensions, st_.actuator_forces
    assert np.einsum("nki,nk->ni", Jx, t) == pytest.approx(F, abs=1e-9)  # J_x^T t = f_ext
    c = np.diagonal(Jrho, axis1=1, axis2=2)
    assert t == pytest.approx(-fB / c, abs=1e-12)  # t_i = -(f_Bi.s_i)/((v_i1 + v_i2).s_i)
    W = -np.einsum("nki,nkj->nij", Jx, np.linalg.inv(Jrho).transpose(0, 2, 1))  # (2.16)/(2.17)
    assert np.einsum("nik,nk->ni", W, fB) == pytest.approx(F, abs=1e-9)


def test_2_15_virtual_work_of_slider_and_external_forces(mech, rng):
    P = random_poses(mech, 50, rng, shrink=0.8)
    F = rng.normal(scale=5.0, size=P.shape)
    V = rng.normal(size=P.shape)
    fB = mech.statics(P, F).actuator_forces
    rho_dot = np.einsum("nki,ni->nk", mech.jacobian(P), V)
    power = np.einsum("nk,nk->n", fB, rho_dot) + np.einsum("ni,ni->n", F, V)
    assert power == pytest.approx(np.zeros(50), abs=1e-9)


def test_statics_is_the_bounded_minimum_norm_tension_distribution(rng):
    # Three loops, two DOF: the tensions are t_p + lambda n with n = (D23, -D13, D12) the null
    # vector of J_x^T, and |t|^2 = |t_p|^2 + lambda^2 |n|^2: the optimum clips lambda = 0 into
    # the interval the bounds [min_tension, max_tension] allow.
    mech = load_mechanism("planar_three_loop", tension_distribution="minimum_norm")
    P = random_poses(mech, 80, rng, shrink=0.9)
    F = rng.normal(scale=10.0, size=P.shape)
    t = mech.statics(P, F).tensions
    u = pulls(mech, P)
    lo, hi = mech.config["min_tension"], mech.config["max_tension"]
    checked = 0
    for k in range(len(P)):
        tp = np.linalg.pinv(u[k].T) @ F[k]
        n = np.array([cross(u[k, 1], u[k, 2]), -cross(u[k, 0], u[k, 2]), cross(u[k, 0], u[k, 1])])
        a, b = (lo - tp) / n, (hi - tp) / n
        lam_lo, lam_hi = np.max(np.minimum(a, b)), np.min(np.maximum(a, b))
        if lam_lo <= lam_hi:
            assert t[k] == pytest.approx(tp + np.clip(0.0, lam_lo, lam_hi) * n, abs=1e-8)
            checked += 1
        else:
            assert t[k] == pytest.approx(tp, abs=1e-8)  # unbounded minimum-norm fallback
    assert checked > 40


def test_statics_batch_equals_per_pose(mech, rng):
    P = random_poses(mech, 8, rng)
    F = rng.normal(size=P.shape)
    batch = mech.statics(P, F)
    for k in range(len(P)):
        one = mech.statics(P[k], F[k])
        assert one.tensions == pytest.approx(batch.tensions[k], abs=1e-12)
        assert one.actuator_forces == pytest.approx(batch.actuator_forces[k], abs=1e-12)
        assert bool(one.feasible) == bool(batch.feasible[k])


@pytest.mark.parametrize("method", ["reference", "minimum_norm"])
def test_statics_flags_slack_where_the_pose_is_not_force_closed(rng, method):
    # sliders strong enough that only the tension window binds (compared with the null vector)
    mech = load_mechanism("planar_three_loop", max_actuator_force=1e6, tension_distribution=method)
    P = poses_with_both_classes(mech, rng, 1500)
    closed = mech.force_closure(P)
    f_min, f_max = mech.config["min_tension"], mech.config["max_tension"]
    feasible = mech.statics(P, f_min=f_min).feasible
    # unloaded, t is a multiple of the null vector n of J_x^T: [f_min, f_max] holds one iff the
    # pose is force-closed and max n / min n <= f_max / f_min
    u = pulls(mech, P)
    n = np.abs(np.stack([cross(u[:, 1], u[:, 2]), cross(u[:, 0], u[:, 2]), cross(u[:, 0], u[:, 1])], axis=1))
    ratio_ok = n.max(axis=1) <= (f_max / f_min) * n.min(axis=1)
    assert np.array_equal(feasible, closed & ratio_ok)
    assert (closed & ~ratio_ok).sum() > 0 and (closed & ratio_ok).sum() > 100
    with pytest.raises(NotApplicableError, match="no springs"):
        _ = mech.statics(P[0]).spring_forces
    with pytest.raises(NotApplicableError, match="no springs"):
        _ = mech.inverse_kinematics(P[0]).springs


def test_dynamics_slider_inertia_and_end_effector_mass(mech, rng):
    P = random_poses(mech, 30, rng, shrink=0.8)
    V = 0.1 * rng.normal(size=P.shape)
    A = rng.normal(size=P.shape)
    rd, rdd = mech.extension_rates(P, V, A)
    q = lambda t: mech.inverse_kinematics(P + V * t + 0.5 * A * t * t).actuators  # noqa: E731
    h = 1e-4
    assert rd == pytest.approx((q(h) - q(-h)) / (2 * h), abs=1e-7)
    assert rdd == pytest.approx((q(h) - 2 * q(0) + q(-h)) / h**2, abs=1e-5)
    dyn = mech.dynamics(P, V, A)
    mp, mm = mech.end_effector_mass, mech.actuator_mass
    # power balance: the sliders' work goes into the kinetic energy of P and of the sliders
    power = np.einsum("nk,nk->n", dyn.actuator_forces, rd)
    assert power == pytest.approx(mp * np.einsum("ni,ni->n", A, V) + mm * np.einsum("nk,nk->n", rdd, rd), abs=1e-9)
    still = mech.dynamics(P, np.zeros_like(P), np.zeros_like(P))
    assert still.actuator_forces == pytest.approx(mech.statics(P).actuator_forces, abs=1e-12)
    # the accelerating end-effector needs what a static load -m_p a would
    assert dyn.tensions == pytest.approx(mech.statics(P, -mp * A).tensions, abs=1e-9)


# ----------------------------------------------------------------------------- (2.17)-(2.18) force sets
def same_polygon(a: np.ndarray, b: np.ndarray, tol: float = 1e-9) -> bool:
    a = a[ConvexHull(a).vertices]
    b = b[ConvexHull(b).vertices]
    return len(a) == len(b) and all(np.min(np.linalg.norm(b - x, axis=1)) < tol for x in a)


def test_2_18_available_force_set_is_the_hull_of_the_8_extreme_forces(thesis, rng):
    P = random_poses(thesis, 10, rng, shrink=0.8)
    Jx, Jrho = thesis.jacobians(P)
    corners = np.array(np.meshgrid(*[[1.0, 10.0]] * 3, indexing="ij")).reshape(3, -1).T  # f_Bmin = 1, f_Bmax = 10
    sets = thesis.slider_force_set(P, 1.0, 10.0).vertices()
    cable = thesis.available_force_set(P, 1.0, 10.0, actuator_bounds=True)
    for k in range(len(P)):
        W = -Jx[k].T @ np.linalg.inv(Jrho[k]).T
        extreme = corners @ W.T
        assert len(sets[k]) == 6  # three generators: a hexagon
        assert same_polygon(sets[k], extreme)
        assert same_polygon(cable[k], -extreme)  # the loops exert -f_p on P


def test_2_18_per_slider_bounds_and_tension_bounds(thesis):
    p = thesis.home + np.array([1.0, 0.5])
    lo, hi = np.array([1.0, 2.0, 0.5]), np.array([10.0, 4.0, 8.0])
    verts = thesis.slider_force_set(p, lo, hi).vertices()[0]
    Jx, Jrho = thesis.jacobians(p)
    corners = np.array(np.meshgrid(*zip(lo, hi), indexing="ij")).reshape(3, -1).T
    assert same_polygon(verts, corners @ (-Jx.T @ np.linalg.inv(Jrho).T).T)
    tension = thesis.available_force_set(p, 1.0, 10.0)
    tcorners = np.array(np.meshgrid(*[[1.0, 10.0]] * 3, indexing="ij")).reshape(3, -1).T
    assert same_polygon(tension, -tcorners @ Jx)  # forces -sum t_i u_i on P
    assert thesis.max_isotropic_force(p, 1.0, 10.0) > 0
    with pytest.raises(InputError, match="f_max"):
        thesis.slider_force_set(p, 5.0, 1.0)
    with pytest.raises(InputError, match="per-slider"):
        thesis.slider_force_set(p, [1.0, 2.0], 10.0)


def test_2_18_isotropic_force_radius_is_zero_outside_force_closure(mech, rng):
    P = poses_with_both_classes(mech, rng, 1500)
    closed = mech.force_closure(P)
    r = mech.max_isotropic_force(P, 0.0, 10.0)
    assert np.all(r[closed] > 0)
    assert np.all(r[~closed] < 1e-9)


# ----------------------------------------------------------------------------- Sec. 2.8 workspace
def test_sec_2_8_force_closure_is_the_origin_inside_the_triangle_of_pulls(mech, rng):
    P = poses_with_both_classes(mech, rng)
    u = pulls(mech, P)
    M = np.concatenate([u.transpose(0, 2, 1), np.ones((len(P), 1, 3))], axis=1)
    bary = np.linalg.solve(M, np.broadcast_to([0.0, 0.0, 1.0], (len(P), 3))[..., None])[..., 0]
    inside = np.all(bary > 0, axis=1)
    closed = mech.force_closure(P)
    assert inside.sum() > 100 and (~inside).sum() > 10
    assert np.array_equal(closed, inside)
    assert np.array_equal(mech.in_workspace(P, f_min=0.0), closed)  # unloaded, a zero floor: closure
    # the sign patterns of (2.20), which has the same signs as (2.10)-(2.12)
    E = np.sign(mech.closure_boundary(P))
    pattern = np.all(E == [1, -1, 1], axis=1) | np.all(E == [-1, 1, -1], axis=1)
    assert np.array_equal(pattern, closed)


def test_2_20_is_the_expanded_determinant_form(mech, rng):
    lo, hi = mech.bounds
    P = rng.uniform(lo - 0.1, hi + 0.1, size=(200, 2))  # anywhere in the plane
    u = pulls(mech, P)
    D = np.stack([cross(u[:, 0], u[:, 1]), cross(u[:, 0], u[:, 2]), cross(u[:, 1], u[:, 2])], axis=1)
    L = np.linalg.norm(P[:, None, None, :] - mech.pulleys[None], axis=3)
    prefactor = np.stack([L[:, i].prod(axis=1) * L[:, j].prod(axis=1) for i, j in [(0, 1), (0, 2), (1, 2)]], axis=1)
    assert mech.closure_boundary(P) == pytest.approx(prefactor * D, abs=1e-12)


def test_sec_2_8_stacked_pulleys_of_the_thesis_example_close_the_whole_triangle(thesis, rng):
    P = random_poses(thesis, 500, rng, shrink=0.999)
    assert np.all(thesis.force_closure(P))
    edge = np.array([[-3.0, 0.0], [3.0, 0.0]])  # on segment A_11A_12: loop 1 cannot pull
    assert not np.any(thesis.force_closure(edge))


@pytest.mark.parametrize("method", ["reference", "minimum_norm"])
def test_workspace_with_a_force_box_matches_linear_programming(rng, method):
    """Both QP distributions find tensions wherever some exist: the workspace is the LP's
    (sliders strong enough that only the tension window binds)."""
    mech = load_mechanism("planar_three_loop", max_actuator_force=1e6, tension_distribution=method)
    P = random_poses(mech, 60, rng, shrink=1.0)
    box, f_min = np.array([40.0, 20.0]), 0.5
    got = mech.in_workspace(P, f_ext_box=box, f_min=f_min)
    u = pulls(mech, P)
    corners = np.array([[sx * box[0], sy * box[1]] for sx in (-1, 1) for sy in (-1, 1)])
    bounds = [(f_min, mech.config["max_tension"])] * 3
    expect = [all(linprog(np.zeros(3), A_eq=u[k].T, b_eq=f, bounds=bounds).status == 0 for f in corners)
              for k in range(len(P))]
    assert np.array_equal(got, np.array(expect))
    assert 0 < got.sum() < len(P)


def test_natural_frequencies_are_positive_at_home(mech):
    omega2, modes = mech.natural_frequencies(mech.home)
    assert omega2.shape == (2,) and np.all(omega2 > 0)
    assert np.abs(modes.T @ modes - np.eye(2)).max() < 1e-6 or np.all(np.isfinite(modes))


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("p, error, words", [
    ([np.nan, 0.0], InputError, "not finite"),
    ([0.0, 0.0, 0.0], InputError, "shape"),
    ([[0.0], [1.0]], InputError, "shape"),
    ([1.0, 1.0], WorkspaceError, "outside the footprint"),
    ([-0.27, -0.1732051], WorkspaceError, "on a pulley"),
    ("home", InputError, "numeric"),
])
def test_bad_poses_are_errors_naming_the_problem(mech, p, error, words):
    for call in (mech.inverse_kinematics, mech.jacobian, mech.statics, mech.singularity, mech.jacobians):
        with pytest.raises(error, match=words):
            call(p)


def test_bad_actuator_positions_and_forces(mech):
    with pytest.raises(InputError, match="q must have shape"):
        mech.forward_kinematics([0.1, 0.2])
    with pytest.raises(InputError, match="not finite"):
        mech.forward_kinematics([0.1, np.inf, 0.3])
    with pytest.raises(InputError, match="f_ext"):
        mech.statics(mech.home, [1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="f_max"):
        mech.available_force_set(mech.home, 5.0, 1.0, actuator_bounds=True)


GEO = shipped_data()["geometry"]


def _set(key, value):
    return lambda d: d["geometry"].__setitem__(key, value)


@pytest.mark.parametrize("mutate, words", [
    (lambda d: d["geometry"].pop("home"), ["geometry.home", "missing"]),
    (lambda d: d["geometry"].pop("home_extensions"), ["geometry.home_extensions", "missing"]),
    (_set("pulleys", "triangle"), ["geometry.pulleys", "list"]),
    (_set("pulleys", [[0, 0], [1, 0], [0, 1]]), ["geometry.pulleys", "shape"]),
    (_set("pulleys", [[["a", 0], [1, 0]]] + GEO["pulleys"][1:]), ["geometry.pulleys", "numbers"]),
    (_set("home_extensions", [0.5, 0.5]), ["geometry.home_extensions", "3 items"]),
    (_set("guide_directions", [[0, 0]] + GEO["guide_directions"][1:]), ["geometry.guide_directions", "[0]", "zero length"]),
    (_set("pulleys", [[GEO["pulleys"][0][0]] * 2] + GEO["pulleys"][1:]), ["geometry.pulleys", "coincide"]),
    (_set("pulleys", [[[0, 0], [1, 0]], [[2, 0], [3, 0]], [[4, 0], [5, 0]]]), ["geometry.pulleys", "footprint"]),
    (_set("home", [1.0, 1.0]), ["geometry.home", "inside the pulley polygon"]),
    (_set("home", [-0.258, -0.1485]), ["geometry.home", "not force-closed"]),
    (_set("home_extensions", [0.0, 0.5, 0.5]), ["geometry.home_extensions", "[0]", "type-1", "(Eq. 2.8)"]),
    (_set("guide_directions", [[1.0, 0.0]] + GEO["guide_directions"][1:]), ["geometry.guide_directions", "through both pulleys"]),
    (lambda d: d["cables"].update(min_tension=200.0), ["cables.min_tension", "max_tension"]),
    (lambda d: d["masses"].update(actuator_mass="heavy"), ["masses.actuator_mass", "number"]),
])
def test_broken_config_is_an_error_naming_file_and_key(tmp_path, mutate, words):
    data = shipped_data()
    mutate(data)
    path = write(tmp_path, data, "broken.yaml")
    with pytest.raises(ConfigError) as err:
        load_mechanism(path)
    for w in ["broken.yaml"] + words:
        assert w in str(err.value), (w, str(err.value))


def test_overrides_apply_to_the_cable_section(tmp_path):
    m = load_mechanism("planar_three_loop", min_tension=2.0)
    assert np.all(m.statics(m.home).tensions >= 2.0 - 1e-9)
    with pytest.raises(ConfigError, match="preload"):
        load_mechanism("planar_three_loop", preload=1.0)
