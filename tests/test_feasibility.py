"""The one feasibility rule (issue 10): every limit (tension window, actuator force, spring stroke,
slider travel) decided by ``cableloop_sim.feasibility`` and used by statics, the workspace, the
planner, clamping, teleop and the monitor. The independent truth here is the model's own outputs
(statics, inverse kinematics) compared with the config's numbers by plain numpy in the test."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import ConfigError, load_mechanism
from cableloop_sim.analysis import boundary_along, footprint_grid
from cableloop_sim.reference import ReferenceGenerator
from cableloop_sim.supervision import WorkspaceCheck
from cableloop_sim.trajectory import Limits, Rejection, VelocityTeleop, plan_move
from helpers import SHIPPED, random_poses

LIMITS = Limits(max_velocity=0.2, max_acceleration=1.0, f_min=1.0)


@pytest.fixture(scope="module")
def nonsym():
    return load_mechanism("planar_nonsymmetric")  # max_tension 100 N, max_actuator_force 60 N


# ----------------------------------------------------------------------------- the goals
@pytest.mark.parametrize("goal, cable, slider", [((0.0, -0.24), 446, 426), ((0.0, -0.22), 148, 128)])
def test_goals_the_robot_cannot_hold_are_infeasible_and_explained(nonsym, goal, cable, slider):
    """(0, -0.24) needs 446 N in a1 and 426 N at slider 1 (the limits are 100 N, 60 N): the library
    no longer calls it part of the workspace, and every message says which limit binds, and where."""
    st = nonsym.statics(goal)
    assert st.tensions.max() == pytest.approx(cable, abs=0.5)
    assert np.abs(st.actuator_forces).max() == pytest.approx(slider, abs=0.5)
    assert not nonsym.in_workspace(goal)
    assert not st.feasible
    assert f"cable a1 would need {cable} N (max 100 N)" in st.reason()
    assert f"slider 1 would need {slider} N (max 60 N)" in st.reason()
    plan = plan_move(nonsym, [0, 0], [0, 0], [0, 0], goal, LIMITS)
    assert isinstance(plan, Rejection) and plan.limit == "max_tension"
    assert f"cable a1 would need {cable} N (max 100 N)" in plan.message and f"({goal[0]:g}, {goal[1]:g})" in plan.message
    assert [v.kind for v in plan.violations] == ["max_tension", "actuator_force"]
    assert plan.violations[0].names == ("a1", "a2") and plan.violations[1].names == ("slider1", "slider2")


def test_a_moving_path_is_judged_by_its_dynamics_and_explained_while_moving():
    from cableloop_sim.feasibility import KINDS
    """The dynamic check (ch. 6) uses the same rule: with fast limits, the inertia asks more of the
    actuators than the statics do, and the rejection says so, at a pose of the path."""
    mech = load_mechanism("planar_nonsymmetric", max_actuator_force=25.0)
    fast = Limits(max_velocity=5.0, max_acceleration=200.0, f_min=1.0)
    goal = np.array([0.0, -0.1])
    assert mech.in_workspace(goal, f_min=1.0)
    from cableloop_sim import trajectory as tr
    T = tr._lower_bound(np.zeros(2), np.zeros(2), np.zeros(2), goal, fast)
    bad = tr._first_bad(mech, np.zeros(2), np.zeros(2), np.zeros(2), goal, T, np.linspace(0, 1, 32), None, fast)
    assert bad is not None
    p, why = bad
    assert "(while moving)" in why.message and why.limit in KINDS
    # the statics of that pose are fine: only the motion breaks the limit
    assert mech.statics(p).feasible


# ----------------------------------------------------------------------------- the rule, brute force
def tight(name: str, P: np.ndarray, F: np.ndarray):
    """The shipped mechanism with limits that each bind somewhere among the poses P under the loads
    F: the cable rating, the actuator force, travel and stroke set to quantiles of what the shipped
    robot's statics and inverse kinematics need there (the ranges keep the home pose inside)."""
    base = load_mechanism(name)
    st, ik = base.statics(P, F), base.inverse_kinematics(P)
    kw: dict = {"max_tension": float(np.quantile(st.tensions.max(axis=1), 0.9)),
                "max_actuator_force": float(np.quantile(np.abs(st.actuator_forces).max(axis=1), 0.85))}
    for key, x, home in (("travel", ik.actuators, base._ik(base.home[None])[0][0]),
                         ("stroke", ik.spring_deformations, None if not base.spring_names else base._ik(base.home[None])[1][0])):
        if getattr(base.limits, key) is None:
            continue
        lo, hi = np.quantile(x, 0.03, axis=0), np.quantile(x, 0.97, axis=0)
        kw[key] = np.stack([np.minimum(lo, home - 1e-6), np.maximum(hi, home + 1e-6)], axis=1).tolist()
    return load_mechanism(name, **kw)


@pytest.mark.parametrize("name", SHIPPED + ["planar_simple_spool"])
def test_brute_force_every_feasible_pose_satisfies_every_limit(name, rng):
    """10^4 random poses (and a random payload per pose): the rule's feasible ones have every
    tension in [min, max], every |actuator force| <= max, every delta in its stroke and q in its
    travel by statics and inverse kinematics; every infeasible one breaks at least one, and the
    verdict names a limit it breaks. Each limit of the family binds somewhere (for the redundant
    ones, whose distribution keeps the tensions inside the window wherever it can, a failed
    distribution shows as the bound its fallback tensions break)."""
    base = load_mechanism(name)
    P = random_poses(base, 10_000, rng, shrink=0.98)
    if hasattr(base, "reachable"):
        P = P[base.reachable(P)]
    F = rng.normal(scale=(0.4 if name == "planar_decoupled" else 0.03) * base.limits.max_tension, size=P.shape)
    mech = tight(name, P, F)
    st = mech.statics(P, F)
    ik = mech.inverse_kinematics(P)
    b = mech.limits
    t, fm = st.tensions, st.actuator_forces
    ok = {"min_tension": np.all(t >= b.min_tension - 1e-9, axis=1),
          "max_tension": np.all(t <= b.max_tension + 1e-9, axis=1),
          "actuator_force": np.all(np.abs(fm) <= b.max_actuator_force + 1e-9, axis=1)}
    if b.travel is not None:
        ok["travel"] = np.all((ik.actuators >= b.travel[:, 0] - 1e-12) & (ik.actuators <= b.travel[:, 1] + 1e-12), axis=1)
    if b.stroke is not None:
        d = ik.springs
        ok["stroke"] = np.all((d >= b.stroke[:, 0] - 1e-12) & (d <= b.stroke[:, 1] + 1e-12), axis=1)
    every = np.logical_and.reduce(list(ok.values()))
    assert np.array_equal(st.feasible, every)
    v = st.verdict
    redundant = hasattr(mech, "tension_distribution")
    for kind, good in ok.items():
        assert np.array_equal(v.violated(kind), ~good), kind  # the verdict names exactly the broken ones
        if not (redundant and kind in ("min_tension", "max_tension")):
            assert (~good).sum() > 0, f"{kind} never binds for {name}: the test would not see it"
    if redundant:
        assert (~(ok["min_tension"] & ok["max_tension"])).sum() > 0
        # "no distribution" is named only where no bound explains the failure
        assert np.all(~v.violated("distribution") | every)
    assert 0.05 < st.feasible.mean() < 0.97
    assert all(v.reason(i) for i in np.nonzero(~st.feasible)[0][:50])


def test_the_fast_check_agrees_with_the_verdict(rng):
    """``feasible`` (the planner's hot path) and ``judge`` decide alike, also exactly at a bound."""
    from cableloop_sim.feasibility import Bounds, Loads, feasible, judge
    b = Bounds(1.0, 20.0, 40.0, np.array([[-0.3, 0.3], [-0.2, 0.25]]), np.array([[0.0, 0.05], [0.0, 0.05]]),
               ("a1", "b1", "a2", "b2"), ("slider1", "slider2"), ("spring1", "spring2"))
    N = 5000
    pick = lambda *vals: rng.choice(np.array(vals), size=(N, 2))  # noqa: E731
    t = rng.choice(np.array([1.0, 1.0 - 1e-13, 10.0, 20.0, 20.0 + 1e-11, 7.0, 0.5, 1.0 - 1e-9, 25.0]), size=(N, 4),
                   p=[0.2, 0.1, 0.3, 0.2, 0.1, 0.09, 0.003, 0.004, 0.003])
    loads = Loads(t, pick(-40.0, 40.0, 0.0, 40.0 + 1e-6), pick(0.0, 5.0, 3.0, -1e-3),
                  pick(-0.2, 0.25, 0.0, 0.25 + 1e-9), pick(0.0, 0.05, 0.02, -1e-9), rng.random(N) > 0.01)
    v = judge(loads, b)
    fast = feasible(loads, b)
    assert np.array_equal(v.feasible, fast)
    assert 0.01 < fast.mean() < 0.99
    at_bound = np.all(np.isin(t, [1.0, 20.0, 10.0]), axis=1)
    assert not np.any(v.violated("min_tension") & at_bound) and not np.any(v.violated("max_tension") & at_bound)


@pytest.mark.parametrize("name", SHIPPED + ["planar_simple_spool", "planar_three_loop_thesis"])
def test_default_travel_and_stroke_remove_no_pose_of_the_footprint(name):
    """The defaults are the range the geometry needs over the whole footprint (exact at the pulleys
    for the spring-loaded routings, sampled and widened 2 % otherwise): on a fine grid and along the
    edges no pose breaks them, and they are tight (the extreme poses come within 2.5 % of them)."""
    mech = load_mechanism(name)
    b = mech.limits
    if b.travel is None and b.stroke is None:
        assert "spool" in name
        return
    g = footprint_grid(mech, 161 if mech.dof == 2 else 31)
    V = mech.footprint.vertices
    s = np.linspace(0.0, 1.0, 801)[:, None]
    edges = [V[i] + (V[j] - V[i]) * s for i in range(len(V)) for j in range(i + 1, len(V))]
    P = np.concatenate([g.points[g.inside]] + edges)
    P = P[mech.footprint.contains(P)]
    if hasattr(mech, "reachable"):
        P = P[mech.reachable(P)]
    q, delta, _ = mech._ik(P)
    for x, r in ((q, b.travel), (delta, b.stroke)):
        if r is None:
            continue
        assert np.all(x >= r[:, 0] - 1e-12) and np.all(x <= r[:, 1] + 1e-12)
        span = r[:, 1] - r[:, 0]
        assert np.all(x.min(axis=0) - r[:, 0] <= 0.025 * span) and np.all(r[:, 1] - x.max(axis=0) <= 0.025 * span)


def test_a_floor_given_per_call_is_the_floor_used_whatever_came_before():
    """f_min=0 and the config's 1 N judge the same pose differently, in either order (the rule's
    bounds are cached per floor)."""
    mech = load_mechanism("planar_symmetric", stiffness=0.0, preload=10.0)
    p = np.array([0.24, 0.0])
    t = mech.statics(p, f_min=0.0).tensions
    assert 0.0 < t.min() < 1.0  # between the two floors
    for _ in range(2):
        assert not mech.in_workspace(p) and mech.in_workspace(p, f_min=0.0)
        assert mech.in_workspace(p, f_min=0.0) and not mech.in_workspace(p)


# ----------------------------------------------------------------------------- config keys
def test_travel_and_stroke_are_config_keys_with_clear_errors(tmp_path):
    m = load_mechanism("planar_symmetric", travel=[-0.1, 0.2], stroke=[[0.0, 0.03], [0.0, 0.04]])
    np.testing.assert_allclose(m.limits.travel, [[-0.1, 0.2], [-0.1, 0.2]])
    np.testing.assert_allclose(m.limits.stroke, [[0.0, 0.03], [0.0, 0.04]])
    assert not m.in_workspace([0.2, 0.0]) and m.statics([0.2, 0.0]).verdict.violated("travel")[0]
    for kw, words in ((dict(travel=[0.2, -0.1]), "low < high"), (dict(travel=[0.05, 0.2]), "does not contain"),
                      (dict(stroke=[[0.0, 0.03]] * 3), "one \\[low, high\\] range or 2"),
                      (dict(travel="wide"), "expected a list")):
        with pytest.raises(ConfigError, match=words):
            load_mechanism("planar_symmetric", **kw)
    with pytest.raises(ConfigError, match="'travel' does not apply"):
        load_mechanism("planar_four_spool", travel=[-0.1, 0.1])  # winches: no slider travel
    with pytest.raises(ConfigError, match="'stroke' does not apply"):
        load_mechanism("planar_three_loop", stroke=[0.0, 0.1])
    from cableloop_sim.config import parse_overrides
    assert load_mechanism("planar_symmetric", **parse_overrides(["travel=[-0.2, 0.2]"])).limits.travel[0, 1] == 0.2


# ----------------------------------------------------------------------------- its users
def test_clamping_stops_at_the_nearest_feasible_point_and_names_the_limit(nonsym):
    gen = ReferenceGenerator(nonsym, LIMITS, out_of_workspace="clamp")
    res = gen.set_goal([0.0, -0.24], 0.0)
    assert res.accepted and res.clamped
    assert "nearest feasible point" in res.message and "cable a1 would need 446 N (max 100 N)" in res.message
    edge = boundary_along(nonsym, [0.0, -1.0], f_min=LIMITS.f_min)
    np.testing.assert_allclose(res.goal, [0.0, -edge], atol=1e-6)
    assert nonsym.in_workspace(res.goal, f_min=1.0) and not nonsym.in_workspace(res.goal - [0.0, 2e-4], f_min=1.0)
    assert nonsym.feasibility(res.goal - [0.0, 2e-4]).violated("actuator_force")[0]  # what binds there
    assert res.rejection.limit == "max_tension"


def test_teleop_brakes_at_the_same_boundary(nonsym):
    """Driven straight at -y, the teleop reference stops inside the rule's workspace, short of the
    place where the actuator force would exceed its limit (the lower tension alone would let it go
    on to the footprint's edge)."""
    tel = VelocityTeleop(nonsym, LIMITS, timeout=0.1)
    for i in range(3000):
        tel.set_command([0.0, -0.2], i * 0.004)
        tel.step(i * 0.004, 0.004)
    edge = boundary_along(nonsym, [0.0, -1.0], f_min=LIMITS.f_min)
    assert tel.stopped_at_boundary and np.linalg.norm(tel.v) < 1e-9
    assert nonsym.in_workspace(tel.p, f_min=1.0)
    assert -edge * (1 - 1e-9) <= tel.p[1] < -edge + 0.01  # at the rule's boundary, on the inside
    lower_only = load_mechanism("planar_nonsymmetric", max_tension=1e6, max_actuator_force=1e6)
    assert boundary_along(lower_only, [0.0, -1.0], f_min=1.0) > edge + 0.04


def test_the_monitor_workspace_status_names_the_limit(nonsym):
    wc = WorkspaceCheck(nonsym, 0.0)
    assert wc.update([0.0, 0.0]).level == "OK"
    s = wc.update([0.0, -0.24])
    assert s.level == "ERROR" and "cable a1 would need 446 N (max 100 N)" in s.message
    assert s.values["limit"] == "max_tension" and s.values["limit_items"] == "a1 a2"
    s = wc.update([0.3, 0.0])
    assert s.level == "ERROR" and s.message.startswith("end-effector outside the footprint at (0.3, 0)")
    assert s.values["limit"] == "footprint"
    wc.goal_status("WARN", "goal (0, -0.24) rejected: at (0, -0.24) cable a1 would need 446 N (max 100 N)")
    s = wc.update([0.0, 0.0])
    assert s.level == "WARN" and "would need 446 N" in s.message
    wc.goal_status("OK", "following")
    assert wc.status().level == "OK"


def test_the_maps_show_the_region_each_limit_removes(nonsym):
    """At its config, planar_nonsymmetric loses poses to the lower tension bound (the thesis's
    boundary), the upper bound and the actuator force: three distinct regions, and the workspace
    is exactly what in_workspace says."""
    from cableloop_sim.analysis import limit_map
    g = footprint_grid(nonsym, 41)
    lm = limit_map(nonsym, g)
    assert {"min_tension", "max_tension", "actuator_force"} <= set(lm.removed)
    inside = g.reshape(g.inside)
    np.testing.assert_array_equal(lm.feasible[inside], nonsym.in_workspace(g.points[g.inside]))
    for kind in ("min_tension", "max_tension", "actuator_force"):
        assert np.any(lm.binding == kind)
    frac = lm.fraction(g.inside)
    assert frac["workspace"] + sum(np.count_nonzero((lm.binding == k) & inside) for k in lm.removed) / inside.sum() \
        == pytest.approx(1.0)
    from cableloop_sim.report import run_analysis
    res = run_analysis("workspace_limits", quick=True)
    assert res.summary["removed by max_tension"] > 0 and res.summary["removed by actuator_force"] > 0
    res.figure.clear()
