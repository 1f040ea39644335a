"""The monitor's judgements without ROS (issue 9, section 4): one slack rule with hysteresis,
shared by the monitor and the run summary; over-tension; tracking without flapping; the cycle
grid of the kinematics node; the identity of a mechanism; drawing a robot off its footprint."""
from __future__ import annotations

import numpy as np
import pytest
from helpers import SHIPPED

from cableloop_sim import InputError, load_mechanism
from cableloop_sim.cycles import CycleClock
from cableloop_sim.identity import mechanism_identity
from cableloop_sim.supervision import (Latch, LatchState, MechanismCheck, SlackCheck, SlackRule, TensionCheck,
                                       TrackingCheck, slack_events)

NAMES = ["a1", "b1", "a2", "b2"]


def series(values, dt=0.004):
    t = np.arange(len(values)) * dt
    T = np.full((len(values), 4), 20.0)
    T[:, 0] = values
    return t, T


def test_slack_needs_the_debounce_below_the_threshold_and_release_above_the_release_level():
    rule = SlackRule(threshold=0.5, debounce=0.01, release=1.0)
    # 0 N for 8 ms (3 samples: 0, 4, 8 ms) is a dip, not slack; 0 N for 12 ms is slack from its onset
    t, T = series([20, 0, 0, 0, 20] + [20] * 5 + [0] * 4 + [0.8] * 10 + [1.2] * 4 + [20] * 3)
    tracker = slack_events(t, T, NAMES, rule)
    assert [(e.cable, round(e.start, 3)) for e in tracker.events] == [("a1", 0.04)]
    ev = tracker.events[0]
    # 0.8 N is above the threshold but below the release level: still slack; taut again once
    # above 1 N for the debounce (samples at 1.2 N from t = 0.096 s: taut at 0.108 s)
    assert ev.lowest == 0.0 and ev.end == pytest.approx(0.108)
    assert tracker.longest_short_dip == pytest.approx(0.012)
    assert tracker.slack() == []


def test_a_tension_hovering_at_the_threshold_is_one_slack_episode_not_many():
    rng = np.random.default_rng(3)
    rule = SlackRule.for_mechanism(load_mechanism("planar_symmetric"))
    assert (rule.threshold, rule.release_level, rule.debounce) == (0.5, 1.0, 0.01)
    values = 0.5 + rng.uniform(-0.3, 0.3, 2000)
    crossings = np.count_nonzero(np.diff(values < 0.5))
    assert crossings > 500  # a rule without hysteresis would flap hundreds of times
    tracker = slack_events(*series(values), NAMES, rule)
    assert len(tracker.events) == 1 and tracker.events[0].end is None


def test_the_monitor_status_and_the_summary_use_the_same_rule():
    rule = SlackRule(0.5, 0.01, 1.0)
    rng = np.random.default_rng(5)
    values = np.where(rng.uniform(size=3000) < 0.05, 0.0, 20.0)  # random dips of one or more samples
    values[1000:1010] = 0.0
    t, T = series(values)
    check = SlackCheck(NAMES, rule)
    onsets = []
    for k in range(len(t)):
        before = check.status().level
        after = check.update(t[k], dict(zip(NAMES, T[k]))).level
        if before != "ERROR" and after == "ERROR":
            onsets.append(t[k])
    tracker = slack_events(t, T, NAMES, rule)
    assert len(onsets) == len(tracker.events) >= 1
    # each onset is reported once the tension has been below for the debounce
    for at, ev in zip(onsets, tracker.events):
        assert at - ev.start == pytest.approx(rule.debounce, abs=0.0041)


def test_the_ok_message_never_calls_a_cable_below_the_threshold_taut():
    check = SlackCheck(NAMES, SlackRule(0.5, 0.01))
    status = check.update(0.0, dict(zip(NAMES, [0.0, 20.0, 20.0, 20.0])))
    assert status.level == "OK" and "taut" not in status.message
    assert "a1 at 0 N is below the 0.5 N threshold" in status.message
    status = check.update(0.004, dict(zip(NAMES, [3.0, 20.0, 20.0, 20.0])))
    assert status.message == "all cables taut (lowest a1: 3 N, threshold 0.5 N)"


@pytest.mark.parametrize("bad", [dict(threshold=-1.0), dict(threshold=1.0, release=0.5),
                                 dict(threshold=0.5, debounce=float("nan"))])
def test_slack_rule_refuses_nonsense(bad):
    with pytest.raises(InputError):
        SlackRule(**{"debounce": 0.01, **bad})


def test_latch_keeps_its_state_between_its_two_levels():
    state = LatchState(Latch(level=10.0, release=8.0, hold=0.1, above=True))
    assert state.step(0.0, 11.0) and state.active
    assert not state.step(0.05, 9.0) and state.active  # between the levels: still set
    assert not state.step(0.06, 7.0)
    assert not state.step(0.1, 7.0) and state.active  # 40 ms below the release: not yet
    assert state.step(0.17, 7.5) and not state.active


def test_over_tension_warns_naming_the_cable_and_clears_after_the_hold():
    check = TensionCheck(NAMES, 100.0, hold=0.1)
    assert check.update(0.0, dict(zip(NAMES, [20, 20, 20, 20]))).level == "OK"
    status = check.update(0.004, dict(zip(NAMES, [20, 246.0, 20, 20])))
    assert status.level == "WARN" and "cable b1 at 246 N (peak 246 N) above max_tension 100 N" in status.message
    assert check.update(0.008, dict(zip(NAMES, [20, 99.0, 20, 20]))).level == "WARN"  # above 95 %
    assert check.update(0.012, dict(zip(NAMES, [20, 90.0, 20, 20]))).level == "WARN"
    assert check.update(0.2, dict(zip(NAMES, [20, 90.0, 20, 20]))).level == "OK"


def test_tracking_error_at_a_limit_does_not_flap():
    check = TrackingCheck(0.005, 0.02, hold=0.1)
    rng = np.random.default_rng(1)
    levels = [check.update(target=[0.0, 0.0], measured=[0.001, 0.0], t=0.0).level]
    for k in range(1, 1000):
        err = 0.005 + rng.uniform(-5e-4, 5e-4)
        levels.append(check.update(target=[0.0, 0.0], measured=[err, 0.0], t=k * 0.004).level)
    assert levels.count("WARN") > 900 and sum(a != b for a, b in zip(levels, levels[1:])) == 1
    for k in range(1000, 1040):
        levels.append(check.update(measured=[0.001, 0.0], t=k * 0.004).level)
    assert levels[-1] == "OK"


def test_mechanism_check_names_the_node_that_runs_another_robot():
    planar, spatial = load_mechanism("planar_symmetric"), load_mechanism("spatial_symmetric")
    check = MechanismCheck("cableloop_monitor", planar.name, mechanism_identity(planar), timeout=5.0)
    check.heard("cableloop_driver", planar.name, mechanism_identity(planar), 0.0)
    assert check.status(1.0).level == "OK"
    check.heard("cableloop_kinematics", spatial.name, mechanism_identity(spatial), 1.0)
    status = check.status(2.0)
    assert status.level == "ERROR" and "cableloop_kinematics runs spatial_symmetric" in status.message
    assert check.status(7.0).level == "OK"  # not heard from for 5 s: forgotten


def test_the_identity_is_the_resolved_config():
    a = load_mechanism("planar_symmetric")
    assert mechanism_identity(a) == mechanism_identity(load_mechanism("planar_symmetric"))
    preload = a.config["preload"]
    assert mechanism_identity(a) == mechanism_identity(load_mechanism("planar_symmetric", preload=int(preload)))  # same value
    assert mechanism_identity(a) != mechanism_identity(load_mechanism("planar_symmetric", preload=preload + 0.5))
    assert mechanism_identity(a) != mechanism_identity(load_mechanism("planar_symmetric", servo_kp=a.config["servo_kp"] * 2))
    assert len({mechanism_identity(load_mechanism(n)) for n in SHIPPED}) == len(SHIPPED)


def test_the_cycle_clock_stays_on_its_grid_and_never_goes_back():
    clock = CycleClock(4_000_000)
    assert clock.due(1_000_000) == 0  # first state: the boundary at or before it
    assert clock.due(3_000_000) is None
    assert clock.due(4_000_000) == 4_000_000
    assert clock.due(17_000_000) == 16_000_000  # late: one cycle, at the latest boundary reached
    assert clock.due(19_000_000) is None and clock.due(20_000_000) == 20_000_000
    assert clock.stamp(20_000_000) == 20_000_000 and clock.stamp(12_000_000) == 20_000_000
    clock.set_period(10_000_000)
    assert clock.due(21_000_000) == 20_000_000 and clock.due(30_000_000) == 30_000_000
    with pytest.raises(InputError):
        CycleClock(0)


@pytest.mark.parametrize("name", SHIPPED)
def test_span_points_are_defined_for_a_pose_off_the_footprint(name):
    """The driver draws the cables wherever the robot is: a pose pushed far out has spans from
    the pose itself, to the same anchors the model uses at home (for fixed pulleys)."""
    mech = load_mechanism(name)
    far = mech.home + 2.0 * (mech.footprint.upper - mech.home)
    assert not mech.footprint.contains(far[None])[0]
    starts, ends, cables = mech.span_points(far)
    np.testing.assert_allclose(starts, np.broadcast_to(far, starts.shape))
    assert np.all(np.isfinite(ends)) and len(cables) == len(ends)
    home_starts, home_ends, home_cables = mech.span_points(mech.home)
    assert list(cables) == list(home_cables)
    if name != "planar_decoupled":  # its span ends are sliders that follow P
        np.testing.assert_allclose(ends, home_ends)


def test_tracking_pairs_each_measurement_with_the_target_of_its_own_time():
    """A robot exactly on a moving target, whose targets reach the monitor 50 ms late (a loaded
    host): the error is 0, not speed x lag (the monitor paired the latest of each and said 5 mm
    where the summary measured 0.8 mm). The monitor's check and the run summary agree sample by
    sample, and a timeless target still holds until the next."""
    from cableloop_ros.summary import RunStats  # the summary's pairing, independently fed

    mech = load_mechanism("planar_symmetric")
    check = TrackingCheck(0.005, 0.02, hold=0.1)
    stats = RunStats(mech, SlackRule(0.5, 0.01, 1.0))
    v, lag = np.array([0.1, 0.0]), 0.05  # m/s, s: speed x lag = 5 mm, at the WARN limit
    path = lambda t: v * t + np.array([0.0, 0.02]) + 0.001 * np.sin(40 * t)  # noqa: E731
    levels, lagged = [], 0.002  # measured 2 mm behind: a real error, which must survive alignment
    for k in range(500):
        t = k * 0.004
        levels.append(check.update(measured=path(t) - [lagged, 0], t=t).level)
        stats.on_measured(t, path(t) - [lagged, 0])
        tt = t - lag
        if tt >= 0:
            levels.append(check.update(target=path(tt), target_t=tt).level)
            stats.on_target(tt, path(tt))
    for k in range(500 - round(lag / 0.004), 500):  # the late targets catch up at the end
        stats.on_target(k * 0.004, path(k * 0.004))
    assert set(levels) <= {"OK", "STALE"} and levels[-1] == "OK"
    assert check.error_m == pytest.approx(lagged, abs=1e-4)
    summary = stats.summary()
    assert summary.tracking_max == pytest.approx(lagged, abs=1e-4)
    # the same robot 8 mm off its target is a WARN however late the targets come
    for k in range(500, 600):
        t = k * 0.004
        check.update(measured=path(t) - [0.008, 0], t=t)
        check.update(target=path(t - lag), target_t=t - lag)
    assert check.status().level == "WARN" and check.error_m == pytest.approx(0.008, abs=1e-4)
    # a target without a time holds until the next: judged against each measurement at once
    assert check.update(target=[0.0, 0.0]).level == "ERROR"  # the robot is 0.2 m from it
    for k in range(600, 700):
        check.update(measured=[0.001, 0.0], t=k * 0.004)
    assert check.status().level == "OK" and check.error_m == pytest.approx(0.001)
