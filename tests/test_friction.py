"""Pulley friction in the loops (issue 13), the analytic quasi-static model: the capstan closed
form over one wrapped pulley, virtual work = the friction's dissipation, the mu -> 0 limit,
direction reversal against the mirror symmetry, the rule's lowest tension along every loop, and
zero friction reproducing every existing number."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim.errors import ConfigError
from cableloop_sim.registry import load_mechanism
from cableloop_sim.shipped import available_mechanisms
from cableloop_sim.trajectory import Limits, Move, Rejection, plan_move
from tests.helpers import random_poses

#: the shipped mechanisms with frame pulleys (the config key exists for them)
FRAMED = [n for n in available_mechanisms()
          if "pulley_friction" in {k for s in load_mechanism(n).full_schema().values() for k in s}]


def _fd(fun, P, V, h=1e-6):
    """d fun(P + s V)/ds at s = 0 by central differences."""
    return (fun(P + h * V) - fun(P - h * V)) / (2 * h)


# ----------------------------------------------------------------------------- zero friction
@pytest.mark.parametrize("name", FRAMED)
def test_zero_friction_reproduces_every_result_exactly(name, rng):
    """pulley_friction 0 written out is the default: the same statics, dynamics and rule."""
    base = load_mechanism(name)
    zero = load_mechanism(name, pulley_friction=0.0, friction_kind="bearing")
    P = random_poses(base, 40, rng)
    V = rng.normal(size=P.shape)
    A = rng.normal(size=P.shape)
    for a, b in ((base.statics(P), zero.statics(P)), (base.dynamics(P, V, A), zero.dynamics(P, V, A))):
        assert np.array_equal(a.tensions, b.tensions) and np.array_equal(a.actuator_forces, b.actuator_forces)
        assert np.array_equal(a.feasible, b.feasible) and b.loop_tensions is None
    assert np.array_equal(base.in_workspace(P, f_ext_box=2.0), zero.in_workspace(P, f_ext_box=2.0))


@pytest.mark.parametrize("name,kind", [("planar_symmetric", "capstan"), ("planar_nonsymmetric", "capstan"),
                                       ("spatial_symmetric", "bearing")])
def test_vanishing_friction_goes_through_the_friction_path_to_the_same_numbers(name, kind, rng):
    """mu = 1e-15 takes the friction code path (slip, ratios, loop tensions) and lands within
    1e-12 of the frictionless model: the two paths are one model."""
    base = load_mechanism(name)
    tiny = load_mechanism(name, pulley_friction=1e-15, friction_kind=kind)
    assert tiny.frictional and not base.frictional
    P = random_poses(base, 40, rng)
    V, A = rng.normal(size=P.shape), rng.normal(size=P.shape)
    a, b = base.dynamics(P, V, A), tiny.dynamics(P, V, A)
    scale = 1.0 + np.abs(a.tensions).max()
    assert np.abs(a.tensions - b.tensions).max() < 1e-12 * scale
    assert np.abs(a.actuator_forces - b.actuator_forces).max() < 1e-12 * scale
    assert np.abs(b.loop_tensions[..., 0] - a.tensions).max() < 1e-12 * scale
    s = tiny.statics(P, motion=V)
    assert np.abs(s.tensions - base.statics(P).tensions).max() < 1e-12 * scale


# ----------------------------------------------------------------------------- capstan closed form
@pytest.mark.parametrize("radius", [0.0, 0.01])
@pytest.mark.parametrize("mu", [0.05, 0.2, 0.5])
def test_capstan_ratio_over_one_wrapped_pulley(radius, mu, rng):
    """Friction on A1 alone: the tension beyond it over the span's is exp(-mu theta) while the
    span lengthens (the cable leaves towards P, P's side pulls) and exp(mu theta) while it
    shortens, theta the wrap computed here from the drawing: the turn from the span direction
    to the exit (straight down) for a point pulley, the arc (L - sqrt(D^2 - r^2))/r on a round one."""
    mech = load_mechanism("planar_symmetric", pulley_frictions={"A1": mu}, pulley_radius=radius)
    c = mech.layout.centres[0]
    P = random_poses(mech, 20, rng, shrink=0.8)
    if radius == 0:
        s = (c - P) / np.linalg.norm(c - P, axis=1)[:, None]
        theta = np.arccos(-s[:, 1])  # exit (0, -1)
    else:
        D = np.linalg.norm(P - c, axis=1)
        L = mech.inverse_kinematics(P).cable_lengths[:, 0]
        theta = (L - np.sqrt(D * D - radius * radius)) / radius
    out = c - P  # moving away from A1 lengthens its span
    grow = mech.statics(P, motion=-out)
    shrink = mech.statics(P, motion=out)
    assert np.allclose(grow.loop_tensions[:, 0, 0] / grow.tensions[:, 0], np.exp(-mu * theta), rtol=1e-12)
    assert np.allclose(shrink.loop_tensions[:, 0, 0] / shrink.tensions[:, 0], np.exp(mu * theta), rtol=1e-12)
    # the other pulleys are frictionless: their spans' tension is their loop's
    assert np.array_equal(grow.loop_tensions[:, 1:, 0], grow.tensions[:, 1:])


def test_bearing_loses_its_fraction_whatever_the_wrap(rng):
    mech = load_mechanism("spatial_symmetric", friction_kind="bearing", pulley_friction=0.03)
    P = random_poses(mech, 10, rng)
    V = rng.normal(size=P.shape)
    f = mech.statics(P, motion=V)
    ratio = f.loop_tensions[..., 0] / f.tensions
    rates = _fd(lambda X: mech.inverse_kinematics(X).cable_lengths, P, V)
    assert np.allclose(ratio[rates > 0], 0.97, rtol=1e-12)
    assert np.allclose(ratio[rates < 0], 1 / 0.97, rtol=1e-12)


# ----------------------------------------------------------------------------- energy
@pytest.mark.parametrize("name,law", [("planar_symmetric", {"pulley_friction": 0.15}),
                                      ("planar_nonsymmetric", {"pulley_friction": 0.3, "pulley_radius": 0.01}),
                                      ("planar_simple_spool", {"pulley_friction": 0.1}),
                                      ("spatial_symmetric", {"friction_kind": "bearing", "pulley_friction": 0.05})])
def test_virtual_work_loses_exactly_the_friction_work(name, law, rng):
    """Quasi-static motion at velocity v: the work rate of the actuators, the springs and the
    external force, f_m . q_dot - f_s . delta_dot + f_ext . v (rates by finite differences of the
    inverse kinematics), equals the friction's (T_high - T_low) |L_dot| summed over the pulleys,
    and is > 0; without friction it is 0 (poses where every cable pulls: a model's negative
    tension is no cable's)."""
    mech = load_mechanism(name, **law)
    base = load_mechanism(name, **{k: v for k, v in law.items() if "friction" not in k})
    P = random_poses(mech, 30, rng, shrink=0.8)
    V = rng.normal(size=P.shape)
    F = rng.normal(size=P.shape)
    q_dot = _fd(lambda X: mech.inverse_kinematics(X).actuators, P, V)
    d_dot = _fd(lambda X: mech.inverse_kinematics(X).springs, P, V)
    L_dot = _fd(lambda X: mech.inverse_kinematics(X).cable_lengths, P, V)
    for m, lost in ((mech, True), (base, False)):
        f = m.statics(P, f_ext=F, motion=V)
        power = (np.einsum("na,na->n", f.actuator_forces, q_dot) - np.einsum("na,na->n", f.spring_forces, d_dot)
                 + np.einsum("nd,nd->n", F, V))
        if lost:
            pulls = f.lowest_tensions.min(axis=1) > 0
            assert pulls.sum() >= 10
            beyond = f.loop_tensions[..., 0]
            friction = (np.abs(beyond - f.tensions) * np.abs(L_dot)).sum(axis=1)
            assert np.all(friction[pulls] > 0)
            assert np.allclose(power[pulls], friction[pulls], rtol=1e-6, atol=1e-8)
        else:
            assert np.abs(power).max() < 1e-6


# ----------------------------------------------------------------------------- limits, symmetry
def test_the_friction_effect_vanishes_linearly_with_mu(rng):
    base = load_mechanism("planar_symmetric")
    P = random_poses(base, 20, rng)
    V = rng.normal(size=P.shape)
    t0 = base.statics(P).tensions
    d = [load_mechanism("planar_symmetric", pulley_friction=mu).statics(P, motion=V).tensions - t0
         for mu in (1e-4, 5e-5)]
    assert np.abs(d[0]).max() > 1e-5
    assert np.allclose(d[0], 2 * d[1], rtol=1e-2, atol=1e-9)  # O(mu^2) left


@pytest.mark.parametrize("name", ["planar_symmetric", "planar_nonsymmetric"])
def test_direction_reversal_is_the_mirror_image(name, rng):
    """The rectangle is its own mirror image in x -> -x with A1 <-> A2, B1 <-> B2 (exits kept):
    at a pose on the y axis, moving +x gives loop 1 the tensions loop 2 has moving -x, and the
    sliders' forces swap (with the sign of l_m, mirrored). Friction makes the two differ."""
    mech = load_mechanism(name, pulley_friction=0.2)
    y = rng.uniform(-0.15, 0.15, size=5)
    P = np.stack([np.zeros_like(y), y], axis=1)
    right, left = mech.statics(P, motion=[1.0, 0.0]), mech.statics(P, motion=[-1.0, 0.0])
    swap = [2, 3, 0, 1]
    assert np.allclose(right.tensions, left.tensions[:, swap], rtol=1e-12)
    assert np.allclose(right.loop_tensions, left.loop_tensions[:, swap], rtol=1e-12)
    fm_right, fm_left = right.actuator_forces, left.actuator_forces
    assert np.allclose(np.abs(fm_right), np.abs(fm_left[:, ::-1]), rtol=1e-12)
    assert np.abs(right.tensions - left.tensions).max() > 0.1  # the hysteresis is there
    bounds = mech.tension_bounds(P, motion=[1.0, 0.0])
    lowest = np.minimum(right.lowest_tensions, left.lowest_tensions)
    assert np.allclose(bounds.low, lowest, rtol=1e-12)
    rest = mech.tension_bounds(P)
    assert np.all(rest.low <= bounds.low + 1e-12) and np.all(rest.high >= bounds.high - 1e-12)


# ----------------------------------------------------------------------------- the rule
def test_the_rule_keeps_the_lowest_tension_anywhere_along_the_loop(rng):
    """A floor between the lowest loop tension and the lowest span tension: the spans alone
    would pass, the rule names the cable whose tension beyond its pulley is below it."""
    mech = load_mechanism("planar_symmetric", pulley_friction=0.3)
    p, v = np.array([0.1, -0.05]), np.array([0.3, 1.0])
    f = mech.statics(p, motion=v, f_min=0.0)
    lowest = f.lowest_tensions
    assert lowest.min() < f.tensions.min()
    floor = 0.5 * (lowest.min() + f.tensions.min())
    judged = mech.statics(p, motion=v, f_min=floor)
    assert not judged.feasible
    cable = mech.cable_names[int(np.argmin(lowest))]
    assert f"cable {cable} would go slack" in judged.reason()
    assert judged.slack[int(np.argmin(lowest))]
    assert load_mechanism("planar_symmetric").statics(p, f_min=floor).feasible


def test_friction_shrinks_the_workspace_at_rest(rng):
    """At rest the rule judges every way the pulleys may last have slipped: the workspace with
    friction lies inside the frictionless one and shrinks as mu grows."""
    P = random_poses(load_mechanism("planar_symmetric"), 3000, rng, shrink=1.0)
    sizes = []
    prev = None
    for mu in (0.0, 0.05, 0.15, 0.3):
        inside = load_mechanism("planar_symmetric", pulley_friction=mu).in_workspace(P)
        if prev is not None:
            assert not np.any(inside & ~prev)
        prev = inside
        sizes.append(inside.mean())
    assert sizes[0] > sizes[1] > sizes[2] > sizes[3]


def test_the_planner_rejects_a_goal_only_friction_makes_slack(rng):
    """A goal inside the frictionless workspace but outside the frictional one: the frictionless
    planner plans it, the friction-aware one rejects it naming a slack cable."""
    base = load_mechanism("planar_symmetric")
    mech = load_mechanism("planar_symmetric", pulley_friction=0.3)
    P = random_poses(base, 4000, rng, shrink=1.0)
    only = P[base.in_workspace(P) & ~mech.in_workspace(P)]
    goal = only[np.argmin(np.linalg.norm(only, axis=1))]
    limits = Limits(f_min=float(base.config["min_tension"]))
    z = np.zeros(2)
    assert isinstance(plan_move(base, z, z, z, goal, limits), Move)
    rejected = plan_move(mech, z, z, z, goal, limits)
    assert isinstance(rejected, Rejection)


def test_actuator_forces_include_the_friction_to_overcome():
    """Pulling the slider one way then the other at the same pose: the difference of its force
    is the friction, with friction-free mid-point within the band."""
    mech = load_mechanism("planar_symmetric", pulley_friction=0.1)
    base = load_mechanism("planar_symmetric")
    p = np.array([0.03, 0.04])
    J = base.jacobian(p)
    v = np.linalg.solve(J, [1.0, 0.0])  # slider 1 out, slider 2 held
    a, b = mech.statics(p, motion=v).actuator_forces[0], mech.statics(p, motion=-v).actuator_forces[0]
    f0 = base.statics(p).actuator_forces[0]
    assert a - b > 0.05  # the slider pushes harder moving out than coming back
    assert b < f0 < a


# ----------------------------------------------------------------------------- config
@pytest.mark.parametrize("overrides,message", [
    ({"pulley_friction": 0.1}, "no direction in which its cables leave"),
    ({"friction_kind": "bearing", "pulley_friction": 1.0}, "must be below 1"),
    ({"pulley_frictions": {"C9": 0.1}}, "does not have"),
    ({"friction_kinds": {"A1": "rolling"}}, "capstan or bearing"),
])
def test_bad_friction_config_is_one_clear_error(overrides, message):
    with pytest.raises(ConfigError, match=message):
        load_mechanism("spatial_symmetric", **overrides)


def test_friction_where_it_is_not_modelled_is_refused():
    with pytest.raises(ConfigError, match="not modelled"):
        load_mechanism("planar_three_loop", pulley_friction=0.1)


# ----------------------------------------------------------------------------- analyses
def test_friction_workspace_analysis_is_the_library_workspace():
    """``cableloop analyze friction_workspace``: its fractions are in_workspace's on its grid, and
    its loop profile is the statics moving each way."""
    from cableloop_sim.analysis.grids import footprint_grid
    from cableloop_sim.report.catalog import run_analysis
    res = run_analysis("friction_workspace", quick=True)
    mus = res.data["mu"]
    assert mus == [0.0, 0.2]
    grid = footprint_grid(load_mechanism("planar_symmetric"), 15)
    for mu, frac in zip(mus, res.data["fractions"]):
        ok = load_mechanism("planar_symmetric", pulley_friction=mu).in_workspace(grid.points[grid.inside])
        assert frac == pytest.approx(ok.mean(), abs=1e-12)
    assert res.data["fractions"][1] < res.data["fractions"][0]
    mech = load_mechanism("planar_symmetric", pulley_friction=0.2)
    moving = mech.statics(res.data["pose"], motion=[1.0, 0.0])
    profile = res.data["profile"]["mu 0.2, moving +x"]["tension"]
    assert np.allclose(profile, [moving.loop_tensions[0, 0], moving.tensions[0], moving.tensions[1],
                                 moving.loop_tensions[1, 0]])
    res.figure.clear()


def test_design_for_a_given_friction_honours_the_lowest_loop_tension(rng):
    """``cableloop design --set pulley_friction=...``: the usable workspace of the friction
    design keeps every cable above min_tension all along its loop and every actuator within its
    force whichever way the pulleys last slipped, and is smaller than the frictionless design's."""
    from cableloop_sim.design import DesignProblem, design
    fast = dict(grid=17, final_grid=25, maxiter=5, popsize=5)
    free = design(DesignProblem("planar_symmetric", (3.0, 3.0), 40.0, **fast))
    problem = DesignProblem("planar_symmetric", (3.0, 3.0), 40.0, overrides={"pulley_friction": 0.1}, **fast)
    rough = design(problem)
    m = rough.best.mechanism
    assert m.frictional
    pts = rough.best.grid.points[rough.best.workspace.ravel()]
    f_min = float(m.config["min_tension"])
    for corner in m.box_corners(problem.payload):
        b = m.tension_bounds(pts, corner)
        assert np.all(b.low >= f_min - 1e-9)
        assert np.all(b.actuator_force <= 40.0 + 1e-9)
    assert rough.best.measure < free.best.measure
    assert rough.best.max_actuator_force <= 40.0 + 1e-9


def test_a_pose_given_zero_motion_is_judged_at_rest():
    """motion = 0 is no direction: the rule judges the pose at rest (every slip corner), as
    without ``motion``; a pose the stuck-at-ratio-1 tensions pass but a slip corner fails."""
    mech = load_mechanism("planar_symmetric", pulley_friction=0.3)
    base = load_mechanism("planar_symmetric")
    P = random_poses(base, 400, np.random.default_rng(3), shrink=1.0)
    stuck = mech.statics(P, motion=np.zeros(2))
    assert np.array_equal(stuck.feasible, mech.statics(P).feasible)
    assert np.any(base.statics(P).feasible & ~stuck.feasible)
