"""The reference generator of the kinematics node, without ROS: quintic paths within the limits,
replanning while moving, rejection with its reason, teleop, clamping."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from cableloop_sim.reference import ReferenceGenerator
from cableloop_sim.trajectory import Limits, Move, Rejection, VelocityTeleop, clamp_goal, plan_move, quintic

LIMITS = Limits(max_velocity=0.2, max_acceleration=1.0, f_min=1.0)


@pytest.fixture(scope="module")
def mech():
    return load_mechanism("planar_symmetric")


def run(gen: ReferenceGenerator, t: float, until: float, dt: float = 0.004):
    out = []
    while t < until - 1e-12:
        t += dt
        out.append(gen.update(t, dt))
    return t, out


def test_quintic_meets_its_boundary_conditions(rng):
    p0, v0, a0, g = (rng.normal(size=3) for _ in range(4))
    T = 1.7
    move = Move(0.0, T, quintic(p0, v0, a0, g, T), g)
    p, v, a = move.sample(np.array([0.0, T - 1e-12]))
    np.testing.assert_allclose([p[0], v[0], a[0]], [p0, v0, a0], atol=1e-9)
    np.testing.assert_allclose([p[1], v[1], a[1]], [g, 0 * g, 0 * g], atol=1e-8)


def test_a_move_from_rest_is_fast_and_within_the_limits(mech):
    gen = ReferenceGenerator(mech, LIMITS)
    res = gen.set_goal([0.15, 0.1], 0.0)
    assert res.accepted
    _, sps = run(gen, 0.0, 3.0)
    v = np.array([np.linalg.norm(s.velocity) for s in sps])
    a = np.array([np.linalg.norm(s.acceleration) for s in sps])
    assert v.max() <= LIMITS.max_velocity and a.max() <= LIMITS.max_acceleration
    assert v.max() > 0.9 * LIMITS.max_velocity  # and close to time-optimal for a quintic
    np.testing.assert_allclose(sps[-1].position, [0.15, 0.1], atol=1e-12)
    assert all(s.feasible for s in sps)


@pytest.mark.parametrize("k", range(0, 48, 3))
def test_a_goal_sent_while_moving_is_followed_within_the_limits(mech, k):
    gen = ReferenceGenerator(mech, LIMITS)
    gen.set_goal([0.249, 0.249], 0.0)
    t, _ = run(gen, 0.0, 0.05 + 0.05 * k)
    res = gen.set_goal([0.2, -0.2], t)
    assert res.accepted, res.message
    _, sps = run(gen, t, t + 6.0)
    np.testing.assert_allclose(sps[-1].position, [0.2, -0.2], atol=1e-12)
    assert max(np.linalg.norm(s.velocity) for s in sps) <= LIMITS.max_velocity
    assert max(np.linalg.norm(s.acceleration) for s in sps) <= LIMITS.max_acceleration
    steps = np.diff([s.position for s in sps], axis=0)
    assert np.linalg.norm(steps, axis=1).max() <= LIMITS.max_velocity * 0.004 * 1.001  # no jump


def test_rejection_names_the_slack_cable_and_a_real_pose(mech):
    stiff = load_mechanism("planar_symmetric", stiffness=1000.0)
    gen = ReferenceGenerator(stiff, LIMITS)
    res = gen.set_goal([0.24, 0.24], 0.0)
    assert not res.accepted and res.rejection.slack_cables
    predicted = [n for n, s in zip(stiff.cable_names, stiff.statics([0.24, 0.24], f_min=1.0).slack) if s]
    assert list(res.rejection.slack_cables) == predicted
    assert "holding" in res.message
    # a goal whose straight path leaves the workspace: the pose reported lies inside the footprint
    plan = plan_move(stiff, [0.2, -0.2], [0, 0], [0, 0], [0.2, 0.2], LIMITS)
    if isinstance(plan, Rejection) and plan.where is not None:
        assert stiff.footprint.contains(plan.where[None])[0]


def test_goal_outside_the_footprint_is_explained(mech):
    res = ReferenceGenerator(mech, LIMITS).set_goal([0.4, 0.0], 0.0)
    assert not res.accepted and "outside the footprint" in res.message


def test_clamp_goes_to_the_workspace_boundary(mech):
    gen = ReferenceGenerator(mech, LIMITS, out_of_workspace="clamp")
    res = gen.set_goal([0.4, 0.0], 0.0)
    assert res.accepted and res.clamped
    edge = clamp_goal(mech, [0, 0], [0.4, 0.0], None, LIMITS.f_min)
    np.testing.assert_allclose(res.goal, edge)
    assert mech.in_workspace(edge, f_min=LIMITS.f_min)
    assert not mech.in_workspace(edge + [2e-4, 0.0], f_min=LIMITS.f_min)


def test_teleop_integrates_stops_after_the_timeout_and_brakes_at_the_boundary(mech):
    tel = VelocityTeleop(mech, LIMITS, timeout=0.1)
    for i in range(50):  # 0.2 s of +x commands
        tel.set_command([0.1, 0.0], i * 0.004)
        tel.step(i * 0.004, 0.004)
    assert tel.v[0] == pytest.approx(0.1) and tel.p[0] > 0.01
    t = 50 * 0.004
    for i in range(100):
        tel.step(t + i * 0.004, 0.004)
    assert np.all(tel.v == 0)
    x_stopped = tel.p[0]
    for i in range(20):
        tel.step(t + 0.4 + i * 0.004, 0.004)
    assert tel.p[0] == x_stopped
    # commanded straight at the edge: the reference brakes and stops inside the workspace
    for i in range(2000):
        tel.set_command([0.2, 0.0], 1.0 + i * 0.004)
        tel.step(1.0 + i * 0.004, 0.004)
    assert tel.stopped_at_boundary
    assert mech.in_workspace(tel.p, f_min=LIMITS.f_min) and np.linalg.norm(tel.v) < 1e-9


def test_from_rest_the_duration_is_the_closed_form_minimum(mech):
    """Rest to rest, the quintic's peaks are 15/8 d/T (tau = 1/2) and 10/sqrt(3) d/T^2
    (tau = 1/2 -+ sqrt(3)/6); far from the boundary only they bind, so T is their closed form
    (with the 0.5 % margin kept for the sampled check), and a dense sampling stays within."""
    start, goal = np.array([0.01, 0.0]), np.array([0.09, 0.05])
    d = float(np.linalg.norm(goal - start))
    move = plan_move(mech, start, np.zeros(2), np.zeros(2), goal, LIMITS)
    assert isinstance(move, Move)
    expected = max(15 / 8 * d / (0.995 * LIMITS.max_velocity),
                   np.sqrt(10 / np.sqrt(3) * d / (0.995 * LIMITS.max_acceleration)))
    assert move.duration == pytest.approx(expected, rel=1e-4)
    _, v, a = move.sample(np.linspace(0.0, move.duration, 20001))
    assert np.linalg.norm(v, axis=1).max() == pytest.approx(0.995 * LIMITS.max_velocity, rel=1e-3) or \
        np.linalg.norm(a, axis=1).max() == pytest.approx(0.995 * LIMITS.max_acceleration, rel=1e-3)
    assert np.linalg.norm(v, axis=1).max() <= LIMITS.max_velocity
    assert np.linalg.norm(a, axis=1).max() <= LIMITS.max_acceleration


def test_one_time_and_many_times_sample_the_same_chained_move(rng):
    first = Move(0.0, 0.7, quintic(rng.normal(size=2), rng.normal(size=2), rng.normal(size=2),
                                   np.array([0.1, 0.2]), 0.7), np.array([0.3, -0.1]),
                 then=Move(0.7, 0.5, quintic(np.array([0.1, 0.2]), np.zeros(2), np.zeros(2),
                                             np.array([0.3, -0.1]), 0.5), np.array([0.3, -0.1])))
    ts = np.concatenate([[-0.1, 0.0, 0.7, 1.2], rng.uniform(-0.2, 1.5, 40)])
    P, V, A = first.sample(ts)
    for i, t in enumerate(ts):
        p, v, a = first.sample(float(t))
        np.testing.assert_allclose(np.stack([p, v, a]), np.stack([P[i], V[i], A[i]]), rtol=1e-12, atol=1e-12)


FAST = Limits(max_velocity=2.0, max_acceleration=50.0, f_min=1.0)  # the inertia makes cables slacken


@pytest.mark.parametrize("limits, k, goal", [(LIMITS, 2, (0.2, -0.2)), (LIMITS, 9, (0.2, -0.2)),
                                             (LIMITS, 20, (0.2, -0.2)), (FAST, 0, (-0.1, -0.1)),
                                             (FAST, 0, (-0.05, 0.1)), (FAST, 1, (-0.1, -0.1))])
def test_the_planned_duration_is_the_first_admissible_one_of_the_grid(mech, limits, k, goal):
    """The planner checks the model on the shortest candidate within the limits first; checking
    every candidate of the same grid on its own, with the public dynamics, finds the same one.
    With FAST limits the shortest kinematic candidate asks a cable to push, so the model decides."""
    from cableloop_sim import trajectory as tr
    gen = ReferenceGenerator(mech, limits)
    if k:
        gen.set_goal([0.1, 0.1], 0.0)
        run(gen, 0.0, 0.02 * k)
    p0, v0, a0, goal = gen.p, gen.v, gen.a, np.array(goal)
    T = tr._fastest(mech, p0, v0, a0, goal, limits, None)
    T_lo = tr._lower_bound(p0, v0, a0, goal, limits)
    grid = [T_lo] + [T_lo * f * g for f in (1.0, 2.0, 4.0, 8.0, 16.0, 32.0) for g in np.geomspace(1.0, 2.0, 13)[:-1]]
    tau = np.linspace(0.0, 1.0, limits.samples)

    def path(Tc: float):
        return Move(0.0, Tc, quintic(p0, v0, a0, goal, Tc), goal).sample(tau * Tc)

    def kinematic(Tc: float, V=None, A=None) -> bool:
        if V is None:
            _, V, A = path(Tc)
        return bool(np.linalg.norm(V, axis=1).max() <= 0.995 * limits.max_velocity and
                    np.linalg.norm(A, axis=1).max() <= 0.995 * limits.max_acceleration)

    def admissible(Tc: float) -> bool:
        P, V, A = path(Tc)
        if not kinematic(Tc, V, A) or not mech.footprint.contains(P).all():
            return False
        d = mech.dynamics(P, V, A)
        return bool(np.all(d.tensions >= limits.f_min) and np.all(d.spring_forces >= 0))
    expected = next((Tc for Tc in grid if admissible(Tc)), None)
    assert T == pytest.approx(expected, rel=1e-12)
    if limits is FAST:  # the case the shortcut must not get wrong
        assert next(Tc for Tc in grid if kinematic(Tc)) < expected


def test_a_held_reference_follows_a_new_payload_at_once(mech):
    """Holding, every cycle has the same state and reuses its evaluation: a new payload must
    still change the tensions at the next cycle, to those of the statics with that payload."""
    gen = ReferenceGenerator(mech, LIMITS)
    before = gen.update(0.004, 0.004)
    assert gen.update(0.008, 0.004).time == 0.008
    gen.set_payload([0.0, -5.0])
    after = gen.update(0.012, 0.004)
    st = mech.statics(gen.p, np.array([0.0, -5.0]))
    np.testing.assert_allclose(after.tensions, st.tensions, rtol=1e-12)
    assert not np.allclose(after.tensions, before.tensions)
