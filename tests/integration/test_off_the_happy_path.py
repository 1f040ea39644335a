"""Issue 9, sections 1 and 4: the driver never dies from the robot's own state, and the statuses
say what happened, once per change, and clear when the cause does.

The truth the statuses are checked against is independent of the monitor: the measured
tensions and positions the probe recorded, the footprint, and the slack rule re-applied to the
raw samples with numpy. Poses outside the footprint are produced both by a push (as the issue
reproduced it) and by placing the simulated robot there or feeding the monitor such poses, so
the tests hold whether or not the simulated frame stops the end-effector."""
from __future__ import annotations

import re
import time

import numpy as np
import pytest
from geometry_msgs.msg import PointStamped, WrenchStamped
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from helpers import all_finite, stamp_ns

from msgs_py import topics
from msgs_py.convert import joint_state, point_stamped
from msgs_py.diagnostics import level_name

PUBLISHED = (topics.TARGET, topics.SLIDER_SETPOINTS, topics.TENSION_ESTIMATES, topics.SPRING_ESTIMATES,
             topics.JOINT_STATES, topics.CABLE_TENSIONS, topics.EE_POSITION, topics.MARKERS, topics.DIAGNOSTICS)
NUMBER = r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?"
DEEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def monitor_levels(h) -> dict[str, str]:
    return {n.split(": ", 1)[1]: s[0] for n, s in h.statuses().items() if n.startswith("cableloop_monitor: ")}


def slack_now(h, debounce: float) -> set[str]:
    """Cables whose measured tension has been below the monitor's threshold for the last
    ``debounce`` seconds of samples: the slack rule's onset, recomputed from the raw samples."""
    mon = h.suite["monitor"]
    msgs = h.probe.messages(topics.CABLE_TENSIONS.name)
    t = np.array([stamp_ns(m) for m in msgs]) * 1e-9
    T = np.array([[dict(zip(m.name, m.effort))[c] for c in h.mech.cable_names] for m in msgs])
    recent = t >= t[-1] - debounce - 1e-9
    below = (T[recent] < mon.slack.threshold).all(axis=0)
    return {c for c, b in zip(h.mech.cable_names, below) if b}


def test_the_issue_push_keeps_the_driver_running_and_the_statuses_follow_the_measurements(cableloop_suite_factory):
    """``publish_disturbance([60, 0]); advance(1.0)`` raised WorkspaceError from the driver's
    markers on main."""
    h = cableloop_suite_factory(mechanism="planar_symmetric")
    h.advance(0.2)
    h.publish_disturbance([60.0, 0.0])
    h.advance(1.0)
    for t in PUBLISHED:
        msgs = h.probe.messages(t.name)
        assert msgs and all(all_finite(m) for m in msgs), t.name
    ee = h.ee_position()
    level, message = h.status("workspace")
    if not h.mech.footprint.contains(ee[None])[0]:
        assert level == "ERROR" and message.startswith("end-effector outside the footprint at (")
        x, y = map(float, re.findall(NUMBER, message.split(" at ", 1)[1])[:2])
        assert not h.mech.footprint.contains(np.array([[x, y]]))[0]
    debounce = h.suite["monitor"].slack.rule.debounce
    slack = slack_now(h, debounce)
    level, message = h.status("cable slack")
    if slack:  # every cable below the threshold for the whole debounce is named
        assert level == "ERROR" and all(c in message for c in slack), (slack, message)
    # markers are drawn where the robot is, each cable span from the measured end-effector
    by_stamp = {stamp_ns(m): m.point for m in h.probe.messages(topics.EE_POSITION.name)}
    markers = h.probe.messages(topics.MARKERS.name)
    late = [m for m in markers if stamp_ns(m.markers[-1]) > 0.5e9]
    assert len(late) >= 10
    for array in late:
        cable = array.markers[-1]
        p = by_stamp[stamp_ns(cable)]
        assert all(abs(q.x - p.x) < 1e-12 and abs(q.y - p.y) < 1e-12 for q in cable.points[0::2])
    h.publish_disturbance([0.0, 0.0])
    h.wait_until(lambda: np.linalg.norm(h.ee_position() - h.mech.home) < 2e-3 and
                 set(monitor_levels(h).values()) == {"OK"}, 10.0, "the robot back home, every status OK")
    assert all(s[0] == "OK" for s in h.statuses().values()), h.statuses()


def test_a_robot_far_off_its_footprint_is_drawn_and_simulated(cableloop_suite_factory):
    """Whatever stops the real frame has, the driver must cope with any state its simulator is
    in: the end-effector is placed 0.7 m out (beyond the pulleys), and the driver publishes and
    steps on."""
    h = cableloop_suite_factory(mechanism="planar_symmetric")
    h.advance(0.1)
    drv = h.suite["driver"]
    out = np.array([0.7, -0.3])
    assert not h.mech.footprint.contains(out[None])[0]
    drv.sim.data.qpos[drv.sim._q_ee] = out  # the simulated robot's state, as a push could leave it
    drv.sim.forward()
    for _ in range(drv.marker_every):  # markers come with every marker_every-th state
        drv.publish_state()  # WorkspaceError from span_points on main
    h.suite.drain(0.05)
    cable = h.latest(topics.MARKERS.name).markers[-1]
    assert all(abs(q.x - out[0]) < 1e-9 and abs(q.y - out[1]) < 1e-9 for q in cable.points[0::2])
    h.advance(0.5)
    for t in PUBLISHED:
        assert all(all_finite(m) for m in h.probe.messages(t.name)), t.name
    assert not drv.internal_errors


def test_the_monitor_names_what_it_measures_and_clears_with_it(cableloop_suite_factory):
    """The monitor alone, fed positions and tensions a robot off its frame would give: the
    workspace ERROR says where, the slack ERROR names the cable; both clear when the
    measurements do (slack after its release level and debounce)."""
    h = cableloop_suite_factory(mechanism="planar_symmetric", nodes=("monitor",), mode="realtime")
    threshold, release = h.suite["monitor"].slack.threshold, h.mech.config["min_tension"]  # the documented defaults
    feed = h.probe.create_publisher(topics.CABLE_TENSIONS.msg_class, topics.CABLE_TENSIONS.name, DEEP)
    pos = h.probe.create_publisher(topics.EE_POSITION.msg_class, topics.EE_POSITION.name, DEEP)
    names = h.mech.cable_names
    h.wait_until(lambda: feed.get_subscription_count() > 0 and pos.get_subscription_count() > 0, 10.0, "the monitor")

    def sample(k: int, p, tensions) -> None:
        stamp = k * 4_000_000
        pos.publish(point_stamped(p, "world", stamp))
        feed.publish(joint_state(names, [0.5] * len(names), None, tensions, stamp))

    k = 0
    for _ in range(10):  # b2 at 0 N at a pose 0.4 m out, for 40 ms
        k += 1
        sample(k, [0.4, 0.1], [20.0, 20.0, 20.0, 0.0])
    h.wait_until(lambda: (h.status("cable slack") or ("",))[0] == "ERROR" and h.status("workspace")[0] == "ERROR", 5.0)
    assert "cable b2 (0 N) slack" in h.status("cable slack")[1]
    assert h.status("workspace")[1].startswith("end-effector outside the footprint at (0.4, 0.1)")
    for _ in range(2):  # back above the threshold, but under the release level: still slack
        k += 1
        sample(k, [0.0, 0.0], [20.0, 20.0, 20.0, 0.5 * (threshold + release)])
    h.wait_until(lambda: h.status("workspace")[0] == "OK", 5.0)
    assert h.status("cable slack")[0] == "ERROR"
    for _ in range(5):  # above the release level for more than the debounce: taut again
        k += 1
        sample(k, [0.0, 0.0], [20.0, 20.0, 20.0, release + 1.0])
    h.wait_until(lambda: h.status("cable slack")[0] == "OK", 5.0)


def test_a_tension_hovering_at_the_threshold_neither_flaps_nor_claims_taut(cableloop_suite_factory):
    """On main the slack status flapped OK/ERROR with every crossing and said "all cables taut
    (lowest a1: 0 N)" while a1 was at 0 N. One rule with hysteresis: one slack episode, and an
    OK message never calls a cable below the threshold taut."""
    h = cableloop_suite_factory(mechanism="planar_symmetric", nodes=("monitor",), mode="realtime")
    threshold = h.suite["monitor"].slack.threshold
    feed = h.probe.create_publisher(topics.CABLE_TENSIONS.msg_class, topics.CABLE_TENSIONS.name, DEEP)
    h.wait_until(lambda: feed.get_subscription_count() > 0, 10.0, "the monitor")
    names = h.mech.cable_names
    rng = np.random.default_rng(9)
    start = len(h.probe.status_log)
    n = 500  # 2 s at 250 Hz: a1 short dips to 0 N, then hovering +-0.2 N around the threshold
    for k in range(n):
        if k < 100:
            a1 = 0.0 if k % 3 == 0 else 20.0  # 4 ms at 0 N, 8 ms at 20 N: shorter than the debounce
        else:
            a1 = threshold + rng.uniform(-0.2, 0.2)
        stamp = (k + 1) * 4_000_000
        feed.publish(joint_state(names, [0.5] * 4, None, [a1, 20.0, 20.0, 20.0], stamp))
        if k % 5 == 4:  # in batches the monitor's history (10) holds: none is dropped
            h.wait_until(lambda: h.suite["monitor"].last_state_ns >= stamp, 10.0, "the samples")
    h.idle(0.3)
    log = [e for e in h.probe.status_log[start:] if e[1] == "cableloop_monitor: cable slack"]
    levels = [e[2] for e in log]
    changes = sum(1 for a, b in zip(levels, levels[1:]) if a != b)
    assert changes <= 1, levels  # OK -> ERROR once, and never back while hovering
    assert levels[-1] == "ERROR"
    for stamp, name, level, message in log:
        if level == "OK" and "taut" in message:  # then the lowest tension it names is above the threshold
            lowest = float(re.search(rf"lowest \w+: ({NUMBER}) N", message).group(1))
            assert lowest >= threshold, message
    tracker = h.suite["monitor"].slack.tracker
    assert len(tracker.events) == 1 and tracker.events[0].cable == "a1"


def test_a_malformed_wrench_or_goal_is_its_own_status_and_clears(cableloop_suite_factory):
    """On main the driver's ``input: ERROR`` stayed after valid wrenches followed, and a NaN goal
    turned the monitor's *workspace* status to WARN."""
    h = cableloop_suite_factory(mechanism="planar_symmetric")
    h.advance(0.1)
    bad = WrenchStamped()
    bad.header.frame_id = "world"
    bad.wrench.force.x = float("nan")
    h.publish_raw(topics.DISTURBANCE_WRENCH.name, bad)
    h.advance(0.02)
    level, message = h.status("cableloop_driver: disturbance")
    assert level == "ERROR" and "nan" in message
    h.publish_disturbance([1.0, 0.0])
    h.advance(0.02)
    assert h.status("cableloop_driver: disturbance")[0] == "OK"
    goal = PointStamped()
    goal.header.frame_id = "world"
    goal.point.x = float("nan")
    h.publish_raw(topics.GOAL.name, goal)
    h.advance(0.1)
    assert h.status("cableloop_kinematics: goal")[0] == "ERROR"
    workspace = [e for e in h.probe.status_log if e[1] == "cableloop_monitor: workspace"]
    assert all("nan" not in e[3] for e in workspace) and h.status("workspace")[0] == "OK"
    h.publish_goal([0.05, 0.0])
    h.advance(0.05)
    assert h.status("cableloop_kinematics: goal")[0] == "OK"
    assert all(s[0] == "OK" for n, s in h.statuses().items() if n.startswith("cableloop_driver")), h.statuses()


def test_over_tension_is_a_warning_naming_the_cable_and_its_value(cableloop_suite_factory):
    """A push that loads the cables beyond ``max_tension`` (246 N against 100 N went unreported
    on main): ``cable tension`` WARN naming the cable at its measured value; OK again after."""
    h = cableloop_suite_factory(mechanism="planar_symmetric", overrides={"max_tension": 40.0})
    h.advance(0.1)
    h.publish_disturbance([0.0, -40.0])  # b1 and b2 hold most of it: well above 40 N
    level, message = h.wait_for_status("cable tension", "WARN", timeout=0.5)
    over = re.findall(rf"(\w+) at ({NUMBER}) N \(peak", message)
    assert over and "above max_tension 40 N" in message
    latest = h.probe.messages(topics.CABLE_TENSIONS.name)
    measured = {}
    for m in latest[-5:]:
        for name, value in zip(m.name, m.effort):
            measured.setdefault(name, []).append(value)
    for name, value in over:
        assert name in h.mech.cable_names
        assert max(measured[name]) > 40.0 and float(value) > 40.0
    h.publish_disturbance([0.0, 0.0])
    h.wait_for_status("cable tension", "OK", timeout=3.0)


def test_in_real_time_statuses_are_published_per_change_not_per_tick(cableloop_suite_factory):
    """On main a push made the real-time driver publish ``input: ERROR`` ~250 times a second and
    keep it after the robot recovered."""
    # at half real time, so that a 2-core host keeps the pace and every status can end OK (at 1x
    # the in-process suite runs at 0.7-0.9x there, and the monitor's driver status rightly WARNs)
    h = cableloop_suite_factory(mechanism="planar_symmetric", mode="realtime",
                                parameters={"driver": {"real_time_factor": 0.5}})
    h.wait_until(lambda: h.status("driver") is not None and h.status("driver")[0] == "OK", 10.0)
    counts = {"driver": 0, "monitor": 0}
    changes = {"monitor": 0}
    last: dict[str, str] = {}

    def count(name, msg) -> None:
        if name != topics.DIAGNOSTICS.name:
            return
        for who in counts:
            if any(s.name.startswith(f"cableloop_{who}: ") for s in msg.status):
                counts[who] += 1
        for s in msg.status:
            if s.name.startswith("cableloop_monitor: "):
                if last.get(s.name) not in (None, level_name(s.level)):
                    changes["monitor"] += 1
                last[s.name] = level_name(s.level)
    h.probe.listen(count)
    start = time.monotonic()
    h.publish_disturbance([60.0, 0.0])
    time.sleep(1.5)
    h.publish_disturbance([0.0, 0.0])
    h.wait_until(lambda: set(monitor_levels(h).values()) == {"OK"}, 15.0, "the monitor back to OK")
    wall = time.monotonic() - start
    assert counts["driver"] <= 4 + 2 * wall, counts  # a few changes plus the 1 Hz republication
    # the monitor: its 10 Hz rate plus one message per change of level
    assert counts["monitor"] <= 10 * wall + changes["monitor"] + 5, (counts, changes, wall)
    assert all(s[0] == "OK" for s in h.statuses().values()), h.statuses()


@pytest.mark.parametrize("mechanism", ["planar_symmetric", "spatial_symmetric"])
def test_the_driver_survives_a_diverging_simulation(cableloop_suite_factory, mechanism):
    """A push beyond what the physics can take is refused as an input error (max_disturbance);
    one within it that still makes MuJoCo diverge puts the robot back at home, the clock running
    on: the suite never stops."""
    h = cableloop_suite_factory(mechanism=mechanism, parameters={"driver": {"max_disturbance": 1e9}})
    h.advance(0.05)
    t0 = h.now()
    # The frame stops now hold even a 1e8 N push (the frame is solid), so the physics is made to
    # diverge directly: the state a numerical blow-up leaves (MuJoCo resets and warns).
    drv = h.suite["driver"]
    drv.sim.data.qvel[:] = 1e30
    h.publish_disturbance([1e8] + [0.0] * (h.mech.dof - 1))
    h.advance(0.2)
    assert h.now() > t0 + 0.15
    level, message = h.status("cableloop_driver: simulation")
    assert level == "ERROR" and "diverged" in message and "home" in message
    for t in PUBLISHED:
        assert all(all_finite(m) for m in h.probe.messages(t.name)), t.name
    h.advance(1.2)
    assert h.status("cableloop_driver: simulation")[0] == "OK"
    assert np.linalg.norm(h.ee_position() - h.mech.home) < 2e-3


def test_a_pause_of_a_lock_step_suite_is_not_a_dead_driver(cableloop_suite_factory):
    """In lock-step the suite's pace, not the driver, decides when states come: a loaded host
    pausing the loop for a second made ``cableloop run --fast`` report the driver STALE (and
    ``--fail-on error`` fail). The wall-clock timeout is 5 s there unless one is given."""
    h = cableloop_suite_factory(mechanism="planar_symmetric")
    h.advance(0.1)
    h.idle(1.2)  # the loop stalls for 1.2 s of wall time
    h.advance(0.02)
    levels = [e[2] for e in h.probe.status_log if e[1] == "cableloop_monitor: driver"]
    assert "OK" in levels and "STALE" not in levels[levels.index("OK"):], levels  # STALE at start-up only
    assert h.status("driver")[0] == "OK" and h.suite["monitor"].params["driver_timeout"] == 5.0
    given = cableloop_suite_factory(mechanism="planar_symmetric", parameters={"monitor": {"driver_timeout": 0.3}})
    assert given.suite["monitor"].params["driver_timeout"] == 0.3
