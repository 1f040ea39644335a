"""Issue 14, section 2: the time-parametrisation of a path of waypoints (``/cableloop/path``),
without ROS. The truth: a dense resampling (100x the planning samples) and finite differences
of the position for the speed and acceleration limits and the continuity of p, v, a; the
waypoints themselves for the order and the arrival times; the stamps as given; the
feasibility rule on the dense samples; and single-goal moves (:func:`plan_move`)."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from cableloop_sim.path_timing import PathRejection, TimedPath, plan_path, quintic_between
from cableloop_sim.reference import ReferenceGenerator
from cableloop_sim.trajectory import Limits, Move, plan_move

LIMITS = Limits(max_velocity=0.2, max_acceleration=1.0, f_min=1.0)


@pytest.fixture(scope="module", params=["planar_symmetric", "spatial_symmetric"])
def mech(request):
    return load_mechanism(request.param)


def offsets(mech, xy) -> np.ndarray:
    W = np.tile(mech.home, (len(xy), 1))
    W[:, :2] += np.asarray(xy, float)
    return W


def zigzag(mech) -> np.ndarray:
    s = 0.12 * float(mech.footprint.scale) if hasattr(mech.footprint, "scale") else 0.03
    return offsets(mech, [(s, 0.0), (s, s), (0.0, 1.3 * s), (-0.7 * s, 0.2 * s), (0.0, 0.0)])


def dense(path: TimedPath, t0: float, n: int = 20000):
    ts = np.linspace(t0, path.end + 0.05, n)
    return (ts, *path.sample(ts))


def check_limits_and_continuity(path: TimedPath, t0: float, limits: Limits = LIMITS) -> None:
    ts, P, V, A = dense(path, t0)
    dt = ts[1] - ts[0]
    speed, acc = np.linalg.norm(V, axis=1), np.linalg.norm(A, axis=1)
    # the limits hold between the planning samples too (the 0.5 % sampling margin covers the peaks)
    assert speed.max() <= limits.max_velocity * (1 + 1e-6), speed.max()
    assert acc.max() <= limits.max_acceleration * (1 + 1e-6), acc.max()
    # v and a are the derivatives of p (finite differences), so p is C1 and v is C1 throughout,
    # across the segment boundaries included
    np.testing.assert_allclose(np.gradient(P, dt, axis=0)[1:-1], V[1:-1], atol=2e-3 * limits.max_velocity)
    np.testing.assert_allclose(np.gradient(V, dt, axis=0)[2:-2], A[2:-2], atol=5e-2 * limits.max_acceleration)  # jerk jumps at joints
    # at each joint of two segments p, v and a agree from both sides (C2)
    eps = 1e-9
    before, after = path.sample(path.arrivals[:-1] - eps), path.sample(path.arrivals[:-1] + eps)
    for x, y, tol in zip(before, after, (1e-9, 1e-6, 1e-4)):
        np.testing.assert_allclose(x, y, atol=tol)


def test_quintic_between_meets_its_six_boundary_conditions(rng):
    p0, v0, a0, p1, v1, a1 = (rng.normal(size=3) for _ in range(6))
    T = 0.8
    move = Move(0.0, T, quintic_between(p0, v0, a0, p1, v1, a1, T), p1)
    c = move.coeffs
    at = lambda k, t: sum(np.prod(range(j - k + 1, j + 1)) * c[j] * t ** (j - k) for j in range(k, 6))  # noqa: E731
    for k, (x0, x1) in enumerate(((p0, p1), (v0, v1), (a0, a1))):
        np.testing.assert_allclose(at(k, 0.0), x0, atol=1e-12)
        np.testing.assert_allclose(at(k, T), x1, atol=1e-9)


def test_a_free_path_passes_every_waypoint_in_order_within_the_limits(mech):
    W = zigzag(mech)
    z = np.zeros(mech.dof)
    path = plan_path(mech, mech.home, z, z, W, LIMITS, t0=2.0)
    assert isinstance(path, TimedPath), getattr(path, "message", "")
    assert np.all(np.diff(np.concatenate([[2.0], path.arrivals])) > 0)  # in order
    P_at, V_at, _ = path.sample(path.arrivals)
    np.testing.assert_allclose(P_at, W, atol=1e-12)  # each waypoint reached at its arrival
    np.testing.assert_allclose(V_at[-1], z, atol=1e-12)  # at rest at the last
    check_limits_and_continuity(path, 2.0)
    # nowhere between the arrivals is a later waypoint passed first: the distance to each
    # waypoint is smallest at its own arrival
    ts, P, _, _ = dense(path, 2.0)
    for w, t_arr in zip(W, path.arrivals):
        k = int(np.argmin(np.linalg.norm(P - w, axis=1)))
        assert abs(ts[k] - t_arr) < 2 * (ts[1] - ts[0]) or np.linalg.norm(P[k] - w) < 1e-9
    # every dense sample feasible by the rule (dynamics, with the tension floor)
    ts, P, V, A = dense(path, 2.0, 600)
    assert np.all(mech.dynamics(P, V, A, None, f_min=LIMITS.f_min).feasible)


def test_a_single_waypoint_is_as_fast_as_a_goal(mech):
    z = np.zeros(mech.dof)
    W = zigzag(mech)[:1]
    path = plan_path(mech, mech.home, z, z, W, LIMITS)
    move = plan_move(mech, mech.home, z, z, W[0], LIMITS)
    assert path.end == pytest.approx(move.duration, rel=0.06)  # 12 candidates per octave


def test_a_dense_path_is_followed_without_stopping_at_each_waypoint(mech):
    """200 waypoints on a circle: rest at each (what single goals would do) takes several times
    longer than passing through them; the speed at the interior waypoints is well above zero."""
    r = 0.2 * float(np.min(mech.footprint.upper - mech.footprint.lower)) / 2
    th = np.linspace(0.0, 2 * np.pi, 200)
    W = offsets(mech, np.c_[r * (np.cos(th) - 1), r * np.sin(th)])
    z = np.zeros(mech.dof)
    path = plan_path(mech, mech.home, z, z, W, LIMITS)
    assert isinstance(path, TimedPath), getattr(path, "message", "")
    at_rest_each = sum(plan_move(mech, a, z, z, b, LIMITS).duration for a, b in zip(W[:-1], W[1:]))
    assert path.end < at_rest_each / 3
    assert path.end < 3 * (2 * np.pi * r) / LIMITS.max_velocity
    _, V, _ = path.sample(path.arrivals[5:-5])
    assert np.linalg.norm(V, axis=1).min() > 0.2 * np.sqrt(LIMITS.max_acceleration * r / 2)
    check_limits_and_continuity(path, 0.0)


def test_stamps_are_the_arrival_times(mech):
    W = zigzag(mech)
    z = np.zeros(mech.dof)
    free = plan_path(mech, mech.home, z, z, W, LIMITS, t0=1.0)
    stamps = 1.0 + 1.5 * (free.arrivals - 1.0)  # slower than the fastest: admissible
    path = plan_path(mech, mech.home, z, z, W, LIMITS, t0=1.0, stamps=stamps)
    assert isinstance(path, TimedPath), getattr(path, "message", "")
    np.testing.assert_array_equal(path.arrivals, stamps)
    np.testing.assert_allclose(path.sample(stamps)[0], W, atol=1e-12)
    check_limits_and_continuity(path, 1.0)


def test_a_stamp_sooner_than_the_limits_allow_rejects_the_path_naming_its_waypoint(mech):
    W = zigzag(mech)
    z = np.zeros(mech.dof)
    free = plan_path(mech, mech.home, z, z, W, LIMITS)
    stamps = 1.5 * free.arrivals  # admissible (test_stamps_are_the_arrival_times)...
    stamps[3:] -= 0.8 * (stamps[3] - stamps[2])  # ...but waypoint 3 is due far too soon
    res = plan_path(mech, mech.home, z, z, W, LIMITS, stamps=stamps)
    assert isinstance(res, PathRejection) and res.index == 3
    assert res.message.startswith("poses[3] ") and "by its stamp" in res.message
    assert "max_velocity" in res.message or "max_acceleration" in res.message
    bad = stamps.copy()
    bad[2] = bad[1]
    res = plan_path(mech, mech.home, z, z, W, LIMITS, stamps=bad)
    assert isinstance(res, PathRejection) and res.index == 2 and "not after poses[1]" in res.message


def test_an_infeasible_waypoint_rejects_the_whole_path_and_names_the_first(mech):
    W = zigzag(mech)
    W[2, 0] = mech.footprint.upper[0] * 3  # outside the footprint
    W[4, 0] = mech.footprint.upper[0] * 4
    z = np.zeros(mech.dof)
    res = plan_path(mech, mech.home, z, z, W, LIMITS)
    assert isinstance(res, PathRejection) and res.index == 2 and res.limit == "footprint"
    assert res.message.startswith("poses[2] (") and "\n" not in res.message


def test_the_generator_follows_the_path_cycle_by_cycle_and_a_rejected_one_changes_nothing(mech):
    gen = ReferenceGenerator(mech, LIMITS)
    W = zigzag(mech)
    path = gen.set_path(W, 0.0)
    assert isinstance(path, TimedPath)
    dt, t, P = 0.004, 0.0, []
    while t < path.end + 0.1:
        t += dt
        P.append(gen.update(t, dt).position)
    P = np.array(P)
    ts = dt * np.arange(1, len(P) + 1)
    np.testing.assert_allclose(P, path.sample(ts)[0], atol=1e-12)
    assert gen.mode == "hold" and np.allclose(gen.p, W[-1])
    before = (gen.mode, gen.p.copy())
    bad = W.copy()
    bad[1, 0] = 10.0
    assert isinstance(gen.set_path(bad, t), PathRejection)
    assert gen.mode == before[0] and np.array_equal(gen.p, before[1])


def test_stop_brakes_within_the_acceleration_limit_and_holds(mech):
    gen = ReferenceGenerator(mech, LIMITS)
    z = np.zeros(mech.dof)
    path = gen.set_path(zigzag(mech), 0.0)
    t = 0.5 * float(path.arrivals[0])
    gen.update(t, t)
    v0 = np.linalg.norm(gen.v)
    assert v0 > 0.05
    message = gen.stop(t)
    assert message.startswith("braking from")
    dt, V = 0.001, []
    for k in range(1, 1500):
        V.append(gen.update(t + k * dt, dt).velocity)
    V = np.array(V)
    assert np.linalg.norm(np.diff(V, axis=0), axis=1).max() / dt <= LIMITS.max_acceleration * (1 + 1e-3)
    np.testing.assert_allclose(V[-1], z, atol=1e-12)
    assert gen.mode == "hold"
    assert gen.stop(t + 2.0).startswith("already at rest")
