"""The run summary (issue 9, section 4), without ROS: computed as the run goes, with the
monitor's slack rule, the worst level of each status and when, and ``--fail-on``."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from cableloop_sim.supervision import SlackRule, slack_events
from cableloop_ros.summary import RunStats, Series

MECH = load_mechanism("planar_symmetric")
RULE = SlackRule(0.5, 0.01, 1.0)


def test_tracking_error_is_against_the_target_at_the_measured_time():
    """A target moving at 0.1 m/s and a measurement 1 mm to the side, sampled between the
    targets: rms = max = 1 mm exactly (linear interpolation of the target)."""
    stats = RunStats(MECH, RULE)
    for k in range(500):
        t = k * 0.004
        stats.on_target(t, np.array([0.1 * t, 0.0]))
        stats.on_measured(t + 0.002, np.array([0.1 * (t + 0.002), 0.001]))  # ahead of the next target
    stats.on_target(2.0, np.array([0.2, 0.0]))
    s = stats.summary()
    assert s.tracking_rms == pytest.approx(0.001, rel=1e-9) and s.tracking_max == pytest.approx(0.001, rel=1e-9)


def test_slack_events_in_the_summary_are_the_monitor_rule_applied_to_the_samples():
    rng = np.random.default_rng(4)
    t = np.arange(5000) * 0.004
    T = np.full((len(t), 4), 20.0)
    T[:, 2] = np.where(rng.uniform(size=len(t)) < 0.1, 0.0, 20.0)
    T[2000:2010, 2] = 0.0
    stats = RunStats(MECH, RULE)
    for k in range(len(t)):
        stats.on_tensions(t[k], T[k])
    s = stats.summary()
    expected = slack_events(t, T, MECH.cable_names, RULE).events
    assert [(e.cable, e.start, e.end) for e in s.slack_events] == [(e.cable, e.start, e.end) for e in expected]
    assert s.slack_events and s.min_tension == 0.0
    assert f"slack events        {len(expected)}: t=8.000 s a2 slack" in s.text()


def test_a_dip_shorter_than_the_debounce_is_explained_not_contradicted():
    """On main: "lowest tension 0.27 N (threshold 0.5 N)" beside "slack events 0"."""
    stats = RunStats(MECH, RULE)
    for k in range(100):
        stats.on_tensions(k * 0.004, np.array([20.0, 20.0, 0.27 if k in (50, 51) else 20.0, 20.0]))
    text = stats.summary().text()
    assert "lowest tension      0.27 N (cable a2; slack below 0.5 N for 10 ms, taut again at 1 N)" in text
    assert "slack events        0 (the lowest tension stayed below 0.5 N for at most 8 ms, shorter than the 10 ms " \
           "debounce)" in text


def test_each_status_reports_its_worst_level_when_and_how_often():
    """On main a run with 13 tracking ERRORs ended with "tracking: OK" and nothing else."""
    stats = RunStats(MECH, RULE)
    name = "cableloop_monitor: tracking"
    levels = ["STALE", "OK"] + ["OK", "ERROR", "ERROR", "WARN"] * 13 + ["OK"]
    for k, level in enumerate(levels):
        stats.on_status(0.1 * k, name, level, f"{level} {k}")
    stats.on_status(0.0, "cableloop_monitor: driver", "STALE", "no state yet")
    stats.on_status(0.0, "cableloop_monitor: cable slack", "STALE", "no tensions yet")
    stats.on_status(0.5, "cableloop_monitor: cable slack", "OK", "taut")
    s = stats.summary()
    line = s.statuses[name].text()
    assert line == "cableloop_monitor: tracking: worst ERROR at t=0.300 s (13 times): ERROR 3, final OK"
    assert s.statuses["cableloop_monitor: cable slack"].text() == "cableloop_monitor: cable slack: OK"
    assert "STALE all along" in s.statuses["cableloop_monitor: driver"].text()
    assert [h.name for h in s.fails("error")] == [name] and [h.name for h in s.fails("warn")] == [name]
    assert s.fails(None) == []


def test_a_status_that_goes_stale_mid_run_fails_the_run():
    stats = RunStats(MECH, RULE)
    for k, level in enumerate(["STALE", "OK", "STALE", "OK"]):
        stats.on_status(float(k), "cableloop_monitor: driver", level, level)
    s = stats.summary()
    assert s.statuses["cableloop_monitor: driver"].worst == "STALE" and s.fails("error")


def test_the_figure_series_stays_bounded_and_evenly_thinned():
    series = Series(capacity=1000)
    for k in range(100_000):
        series.add(float(k), [k, 2 * k])
    t, v = series.arrays(2)
    assert len(t) <= 1000 and t[0] == 0.0 and len(set(np.diff(t))) == 1  # evenly spaced, from the start
    np.testing.assert_array_equal(v[:, 1], 2 * t)
