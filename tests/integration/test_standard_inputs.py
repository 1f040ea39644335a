"""Issue 14, section 2: the standard inputs and services, in lock-step suites.

* ``/cableloop/cmd_vel`` driven with Twist messages exactly as teleop_twist_keyboard sends them;
  the truth: the same twists on ``/cableloop/goal_twist`` in a second suite give the same
  set-points (one code path), the key's direction, the speed limit, the timeout;
* ``/cableloop/path``: the reference passes the waypoints in order, within the limits (finite
  differences of the published targets), at the stamps when set; a path with an infeasible
  waypoint is rejected whole, the waypoint named;
* ``/cableloop/stop``, ``/cableloop/home``, ``/cableloop/enable`` called from a separate client
  node: the reference brakes to rest (its published velocity), goes home, the actuator forces
  measured by the driver vanish when released and come back when enabled.
"""
from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import Twist
from helpers import stamp_ns
from std_srvs.srv import SetBool

from msgs_py import topics

# teleop_twist_keyboard (ros2/teleop_twist_keyboard, teleop_twist_keyboard.py): its
# ``moveBindings`` (key -> x, y, z, th) and default ``speed = 0.5``, ``turn = 1.0``; each key
# press publishes Twist(linear = (x, y, z) * speed, angular.z = th * turn), any other key
# publishes a zero Twist. Transcribed here (the keys used below), not imported.
MOVE_BINDINGS = {
    "i": (1, 0, 0, 0), "o": (1, 0, 0, -1), "j": (0, 0, 0, 1), "l": (0, 0, 0, -1),
    "u": (1, 0, 0, 1), ",": (-1, 0, 0, 0), ".": (-1, 0, 0, 1), "m": (-1, 0, 0, -1),
    "O": (1, -1, 0, 0), "I": (1, 0, 0, 0), "J": (0, 1, 0, 0), "L": (0, -1, 0, 0),
    "U": (1, 1, 0, 0), "<": (-1, 0, 0, 0), ">": (-1, -1, 0, 0), "M": (-1, 1, 0, 0),
    "t": (0, 0, 1, 0), "b": (0, 0, -1, 0),
}
SPEED, TURN = 0.5, 1.0
KEY_REPEAT = 0.04  # s between the repeats of a held key (a typical 25 Hz auto-repeat)
MAX_VELOCITY = 0.2  # the kinematics node's default max_velocity


def keyboard_twist(key: str) -> Twist:
    """The Twist teleop_twist_keyboard publishes for ``key``."""
    x, y, z, th = MOVE_BINDINGS.get(key, (0, 0, 0, 0))
    msg = Twist()
    msg.linear.x, msg.linear.y, msg.linear.z = x * SPEED, y * SPEED, z * SPEED
    msg.angular.z = th * TURN
    return msg


def stamped(msg: Twist):
    from geometry_msgs.msg import TwistStamped
    out = TwistStamped()
    out.header.frame_id = "world"
    out.twist = msg
    return out


def type_keys(h, keys: str, repeats: int, topic: str) -> None:
    """Each key held for ``repeats`` auto-repeats, then released ('k': any other key, a zero twist)."""
    for key in keys:
        for _ in range(repeats):
            msg = keyboard_twist(key)
            h.publish_raw(topic, msg if topic == topics.CMD_VEL.name else stamped(msg))
            h.advance(KEY_REPEAT)


def targets(h) -> dict[int, np.ndarray]:
    return {stamp_ns(m): np.array([m.point.x, m.point.y, m.point.z]) for m in h.probe.messages(topics.TARGET.name)}


def test_teleop_twist_keyboard_on_cmd_vel_drives_as_goal_twist_does(cableloop_suite_factory):
    keys = "IJ,k"
    runs = {}
    for topic in (topics.CMD_VEL.name, topics.GOAL_TWIST.name):
        h = cableloop_suite_factory(mechanism="planar_symmetric")
        start = h.now()
        type_keys(h, keys, 10, topic)
        h.advance(0.5)
        runs[topic] = (h, start, targets(h))
    (h, start, by_cmd_vel), (_, _, by_twist) = runs.values()
    common = sorted(set(by_cmd_vel) & set(by_twist))
    assert len(common) > 100
    # one code path: the same set-points from either topic
    assert max(np.abs(by_cmd_vel[t] - by_twist[t]).max() for t in common) == 0.0
    ts = np.array(common) * 1e-9
    P = np.array([by_cmd_vel[t] for t in common])[:, :2]
    V = np.gradient(P, ts, axis=0)
    speed = np.linalg.norm(V, axis=1)
    assert speed.max() <= MAX_VELOCITY * 1.01  # 0.5 m/s asked, max_velocity given
    assert speed.max() >= MAX_VELOCITY * 0.95
    hold = 10 * KEY_REPEAT
    for k, key in enumerate(keys[:3]):  # each key's direction, once up to speed
        t_mid = start + (k + 0.9) * hold
        i = int(np.argmin(np.abs(ts - t_mid)))
        want = np.array(MOVE_BINDINGS[key][:2], float)
        assert V[i] @ want / np.linalg.norm(want) > 0.9 * np.linalg.norm(V[i]) > 0, (key, V[i])
    assert speed[-20:].max() < 1e-9  # released: braked to rest
    # the record: every cmd_vel applied, stamped with its cycle, in frame world
    record = h.probe.messages(topics.APPLIED_CMD_VEL.name)
    assert len(record) == 10 * len(keys)
    assert [m.twist.linear.x for m in record[:10]] == [SPEED] * 10 and record[0].header.frame_id == "world"


def test_a_z_key_on_a_planar_robot_is_rejected_and_the_node_keeps_going(cableloop_suite):
    h = cableloop_suite
    h.publish_raw(topics.CMD_VEL.name, keyboard_twist("t"))
    level, text = h.wait_for_status("cableloop_kinematics: teleop", "ERROR", timeout=0.2)
    assert "linear.z" in text and "planar" in text and "\n" not in text
    type_keys(h, "I", 5, topics.CMD_VEL.name)
    h.wait_for_status("cableloop_kinematics: teleop", "OK", timeout=0.2)
    assert h.target()[0] > h.mech.home[0]


def path_of(h, xy) -> np.ndarray:
    W = np.tile(h.mech.home, (len(xy), 1))
    W[:, :2] += np.asarray(xy, float)
    return W


ZIGZAG = [(0.05, 0.0), (0.05, 0.05), (0.0, 0.06), (-0.04, 0.01), (0.0, 0.0)]


@pytest.mark.cableloop(mechanism="spatial_symmetric")
def test_a_path_is_followed_in_order_within_the_limits(cableloop_suite):
    h = cableloop_suite
    W = path_of(h, ZIGZAG)
    t0 = h.now()
    h.publish_path(W)
    level, text = h.wait_for_status("cableloop_kinematics: path", "OK", timeout=0.1)
    assert "following a path of 5 waypoints as fast as allowed" in text
    status = h.probe.statuses["cableloop_kinematics: path"]
    arrivals = [float(x) for x in dict((v.key, v.value) for v in status.values)["arrivals"].strip("[]").split(",")]
    h.advance(arrivals[-1] - t0 + 0.2)
    by_stamp = {t: p for t, p in targets(h).items() if t >= t0 * 1e9}
    ts = np.array(sorted(by_stamp)) * 1e-9
    P = np.array([by_stamp[t] for t in sorted(by_stamp)])
    dt = float(np.median(np.diff(ts)))
    V = np.gradient(P, dt, axis=0)
    A = np.gradient(V, dt, axis=0)
    assert np.linalg.norm(V, axis=1).max() <= 0.2 * 1.01
    assert np.linalg.norm(A, axis=1)[2:-2].max() <= 1.0 * 1.05
    # each waypoint reached, in order, at the announced arrival
    hits, k0 = [], 0
    for w in W:  # the closest approach to each waypoint after the one before
        k0 += int(np.argmin(np.linalg.norm(P[k0:] - w, axis=1)))
        hits.append(k0)
    assert len(set(hits)) == len(W)
    for w, k, t_arr in zip(W, hits, arrivals):
        assert np.linalg.norm(P[k] - w) < 1e-3 and abs(ts[k] - t_arr) <= 2 * dt
    np.testing.assert_allclose(P[-1], W[-1], atol=1e-12)
    # the driver's robot followed (the measured end-effector ends at the last waypoint)
    assert np.linalg.norm(h.ee_position() - W[-1]) < 5e-3
    assert len(h.probe.messages(topics.APPLIED_PATH.name)) == 1


def test_path_stamps_are_honoured_and_a_bad_path_is_rejected_whole(cableloop_suite):
    h = cableloop_suite
    W = path_of(h, ZIGZAG[:3])
    t0 = h.now()
    stamps = [t0 + 1.0, t0 + 2.0, t0 + 3.5]
    h.publish_path(W, stamps)
    h.wait_for_status("cableloop_kinematics: path", "OK", timeout=0.1)
    h.advance(3.8)
    by_stamp = targets(h)
    for w, t in zip(W, stamps):
        k = min(by_stamp, key=lambda s: abs(s - t * 1e9))
        assert abs(k - t * 1e9) < 5e6
        np.testing.assert_allclose(by_stamp[k][:2], w, atol=0.2 * 0.004)  # within a cycle's travel
    # an infeasible waypoint (outside the footprint) rejects the whole path, naming it
    here = h.target().copy()
    bad = path_of(h, [(0.02, 0.0), (3.0, 0.0), (0.0, 0.02)])
    h.publish_path(bad)
    level, text = h.wait_for_status("cableloop_kinematics: path", "WARN", timeout=0.1)
    assert text.startswith("path rejected: poses[1] (3, 0) of 3 cannot be reached") and "footprint" in text
    h.advance(0.3)
    np.testing.assert_array_equal(h.target(), here)  # nothing of it was followed
    # a mixed stamping is malformed: ERROR, one line
    mixed = [t0 + 5.0, 0.0, t0 + 6.0]
    h.publish_path(path_of(h, ZIGZAG[:3]), mixed)
    level, text = h.wait_for_status("cableloop_kinematics: path", "ERROR", timeout=0.1)
    assert "poses[1] is unstamped" in text and "\n" not in text
    h.publish_path(path_of(h, ZIGZAG[:2]))
    h.wait_for_status("cableloop_kinematics: path", "OK", timeout=0.1)  # and it keeps working


def test_stop_home_and_enable_from_a_separate_client(cableloop_suite):
    h = cableloop_suite
    mech = h.mech
    W = path_of(h, [(0.08, 0.0), (0.08, 0.08)])
    h.publish_path(W)
    h.advance(0.25)
    res = h.call("/cableloop/stop")
    assert res.success and res.message.startswith("stop: braking from") and "holding" in res.message
    h.advance(1.0)
    P = np.array([m for _, m in sorted(targets(h).items())][-50:])
    assert np.ptp(P, axis=0).max() == 0.0  # at rest, holding
    # stopped on the first leg, where the answer said, and never turned towards the second waypoint
    said = np.array([float(x) for x in res.message.split("rest at (")[1].split(")")[0].split(",")])
    np.testing.assert_allclose(P[-1][:2], said, atol=5e-5)
    assert P[-1][1] == 0.0 and P[-1][0] < W[0][0]
    assert h.call("/cableloop/stop").message.startswith("stop: already at rest")
    n_act = len(mech.actuator_names)
    forces = lambda: np.array(h.latest(topics.JOINT_STATES.name).effort[:n_act])  # noqa: E731
    held = forces()
    assert np.abs(held).max() > 0.5  # off home the servos carry a load
    res = h.call("/cableloop/enable", SetBool.Request(data=False))
    assert res.success and res.message.startswith("actuators released")
    h.advance(0.1)
    np.testing.assert_allclose(forces(), 0.0, atol=1e-9)
    assert h.call("/cableloop/enable", SetBool.Request(data=False)).message.startswith("actuators already released")
    res = h.call("/cableloop/enable", SetBool.Request(data=True))
    assert res.success and res.message.startswith("actuators enabled")
    h.advance(2.0)
    recent = np.array([m.effort[:n_act] for m in h.probe.messages(topics.JOINT_STATES.name)[-100:]])
    np.testing.assert_allclose(recent.mean(axis=0), held, atol=1.0)  # holding the same load again
    assert np.linalg.norm(h.ee_position() - said) < 2e-3  # back where it was held
    assert h.status("cableloop_driver: actuators")[1].startswith("actuators enabled")
    res = h.call("/cableloop/home")
    assert res.success and res.message.startswith("home: following goal")
    h.advance(2.0)
    np.testing.assert_allclose(h.target(), mech.home, atol=1e-12)
    assert h.probe.messages(topics.APPLIED_GOAL.name)  # home is recorded as the goal it is
