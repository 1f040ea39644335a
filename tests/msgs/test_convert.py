"""numpy <-> message conversions, their validation, diagnostics and markers."""
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PointStamped, TwistStamped, WrenchStamped
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker

from cableloop_sim.errors import InputError
from msgs_py import MessageError
from msgs_py import convert as C
from msgs_py import diagnostics as D
from msgs_py import markers as M
from msgs_py.topics import monitor_status_name

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


# --- time -------------------------------------------------------------------------------------

@given(st.integers(min_value=-(2**31) * 10**9, max_value=(2**31 - 1) * 10**9))
def test_time_round_trip(ns):
    stamp = C.time_msg(ns)
    assert 0 <= stamp.nanosec < 10**9
    assert C.time_ns(stamp) == ns


def test_time_rejects_non_integers_and_overflow():
    with pytest.raises(MessageError, match="integer"):
        C.time_msg(1.5)
    with pytest.raises(MessageError, match="int32"):
        C.time_msg(2**31 * 10**9)


def test_header_accepts_time_or_nanoseconds():
    assert C.header(Time(sec=3, nanosec=4), "world").stamp == Time(sec=3, nanosec=4)
    assert C.header(3_000_000_004).stamp == Time(sec=3, nanosec=4)


# --- JointState -------------------------------------------------------------------------------

def test_joint_state_by_name_in_any_order():
    msg = C.joint_state(["a1", "b1", "a2"], position=[1, 2, 3], effort=[10, 20, 30],
                        stamp=5_000_000_001)
    assert isinstance(msg, JointState) and list(msg.name) == ["a1", "b1", "a2"]
    assert msg.header.stamp == Time(sec=5, nanosec=1) and list(msg.velocity) == []
    arrays = C.joint_state_arrays(msg, ["a2", "a1"])
    np.testing.assert_array_equal(arrays.position, [3, 1])
    np.testing.assert_array_equal(arrays.effort, [30, 10])
    assert arrays.velocity is None


@given(st.lists(finite, min_size=1, max_size=8))
def test_joint_state_round_trip(values):
    names = [f"j{i}" for i in range(len(values))]
    arrays = C.joint_state_arrays(C.joint_state(names, velocity=values), names[::-1])
    np.testing.assert_array_equal(arrays.velocity, values[::-1])


def test_joint_state_missing_name_is_named():
    msg = C.joint_state(["a1", "b1"], position=[1, 2])
    with pytest.raises(MessageError, match="'a2'") as err:
        C.joint_state_arrays(msg, ["a1", "a2"])
    assert isinstance(err.value, InputError)


@pytest.mark.parametrize("field", ["position", "velocity", "effort"])
def test_joint_state_nan_and_length_are_named(field):
    with pytest.raises(MessageError, match=rf"{field}\[1\] is nan"):
        C.joint_state(["a", "b"], **{field: [0.0, math.nan]})
    with pytest.raises(MessageError, match=rf"{field}\[0\] is inf"):
        C.joint_state(["a"], **{field: [math.inf]})
    with pytest.raises(MessageError, match=f"{field}: expected 2 values, got 3"):
        C.joint_state(["a", "b"], **{field: [1, 2, 3]})
    msg = JointState(name=["a", "b"])
    setattr(msg, field, [1.0])
    with pytest.raises(MessageError, match=f"{field}: expected 2 values"):
        C.joint_state_arrays(msg, ["a"])
    setattr(msg, field, [1.0, math.nan])
    with pytest.raises(MessageError, match=field):
        C.joint_state_arrays(msg, ["a"])
    # numpy arrays take a fast path; what is wrong is named all the same
    for bad, words in ((np.array(["x", "y"]), "not a numeric array"), (np.array([1.0, np.inf]), r"\[1\] is inf"),
                       (np.zeros(3), "expected 2 values"), (np.zeros((2, 1)), "1-D")):
        with pytest.raises(MessageError, match=f"{field}.*{words}"):
            C.joint_state(["a", "b"], **{field: bad})
    out = C.joint_state(["a", "b"], **{field: np.array([1, 2], dtype=np.int32)})
    assert list(getattr(out, field)) == [1.0, 2.0]


def test_joint_state_names_must_be_unique_strings():
    with pytest.raises(MessageError, match="duplicate"):
        C.joint_state(["a", "a"])
    with pytest.raises(MessageError, match="name"):
        C.joint_state(["a", ""])
    with pytest.raises(MessageError, match="twice"):
        C.joint_state_arrays(JointState(name=["a", "a"]), ["a"])


# --- geometry ---------------------------------------------------------------------------------

@given(st.lists(finite, min_size=3, max_size=3))
def test_point_round_trip_3d(p):
    msg = C.point_stamped(p, "world", stamp=7)
    assert isinstance(msg, PointStamped) and msg.header.frame_id == "world"
    np.testing.assert_array_equal(C.point_array(msg, 3), p)


def test_planar_point_has_zero_z_and_rejects_nonzero_z():
    msg = C.point_stamped([0.1, -0.2])
    assert msg.point.z == 0.0
    np.testing.assert_array_equal(C.point_array(msg, 2), [0.1, -0.2])
    msg.point.z = 1e-3
    with pytest.raises(MessageError, match=r"point\.z .*planar"):
        C.point_array(msg, 2)
    np.testing.assert_array_equal(C.point_array(msg, 3), [0.1, -0.2, 1e-3])


def test_point_validation():
    with pytest.raises(MessageError, match=r"point\[1\] is nan"):
        C.point_stamped([0.0, math.nan])
    with pytest.raises(MessageError, match="2 or 3 values"):
        C.point_stamped([1.0])
    msg = C.point_stamped([1, 2], frame_id="base")
    with pytest.raises(MessageError, match="frame_id is 'base'"):
        C.point_array(msg, 2)
    np.testing.assert_array_equal(C.point_array(msg, 2, frame_ids=None), [1, 2])
    np.testing.assert_array_equal(C.point_array(C.point_stamped([1, 2], ""), 2), [1, 2])
    with pytest.raises(MessageError, match="dim"):
        C.point_array(msg, 4, frame_ids=None)


def test_wrench_force_and_torque():
    msg = C.wrench_stamped([1.0, -2.0])
    assert isinstance(msg, WrenchStamped)
    np.testing.assert_array_equal(C.force_array(msg, 2), [1.0, -2.0])
    msg.wrench.torque.z = 5.0  # not used, accepted
    np.testing.assert_array_equal(C.force_array(msg, 2), [1.0, -2.0])
    msg.wrench.torque.x = math.nan
    with pytest.raises(MessageError, match=r"wrench\.torque\[0\] is nan"):
        C.force_array(msg, 2)
    msg = C.wrench_stamped([1.0, 2.0, 3.0])
    with pytest.raises(MessageError, match=r"wrench\.force\.z"):
        C.force_array(msg, 2)


def test_twist_linear_part_only():
    msg = C.twist_stamped([0.1, 0.2, 0.3])
    assert isinstance(msg, TwistStamped)
    msg.twist.angular.z = 1.0
    np.testing.assert_array_equal(C.twist_linear(msg, 3), [0.1, 0.2, 0.3])
    with pytest.raises(MessageError, match=r"twist\.linear\.z"):
        C.twist_linear(msg, 2)
    msg.twist.linear.x = math.inf
    with pytest.raises(MessageError, match=r"twist\.linear\[0\] is inf"):
        C.twist_linear(msg, 3)


# --- diagnostics ------------------------------------------------------------------------------

@pytest.mark.parametrize("name,byte", [("OK", b"\x00"), ("WARN", b"\x01"), ("ERROR", b"\x02"),
                                       ("STALE", b"\x03")])
def test_levels_are_diagnostic_msgs_bytes(name, byte):
    assert D.level_byte(name) == byte == getattr(DiagnosticStatus, name)
    assert D.level_byte(name.lower()) == byte and D.level_byte(byte[0]) == byte
    assert D.level_name(byte) == name


def test_diagnostic_status_and_array():
    status = D.diagnostic_status(monitor_status_name("cable slack"), "WARN",
                                 "cable a1 slack", {"cable": "a1", "tension": 0.25,
                                                    "threshold": 1, "slack": True})
    assert status.level == DiagnosticStatus.WARN
    assert status.name == "cableloop_monitor: cable slack"
    assert D.status_values(status) == {"cable": "a1", "tension": "0.25", "threshold": "1",
                                       "slack": "True"}
    array = D.diagnostic_array([status], stamp=2_000_000_000)
    assert array.status == [status] and array.header.stamp == Time(sec=2, nanosec=0)


def test_bad_levels_and_names():
    for bad in ("FINE", 4, b"\x07", True):
        with pytest.raises(MessageError, match="level"):
            D.level_byte(bad)
    with pytest.raises(MessageError, match="name"):
        D.diagnostic_status("", "OK", "")


# --- markers ----------------------------------------------------------------------------------

def test_tension_colour_from_red_slack_to_green_taut():
    red, green = M.tension_color(0.0, 1.0, 5.0), M.tension_color(9.0, 1.0, 5.0)
    assert (red.r, red.g, red.b, red.a) == (1.0, 0.0, 0.0, 1.0)
    assert (green.r, green.g, green.b) == (0.0, 1.0, 0.0)
    mid = M.tension_color(3.0, 1.0, 5.0)
    assert mid.r == pytest.approx(0.5) and mid.g == pytest.approx(0.5)
    with pytest.raises(MessageError, match="taut_tension"):
        M.tension_color(1.0, 5.0, 5.0)


def test_pulleys_are_spheres_at_their_positions():
    markers = M.pulley_markers([[0.1, -0.1], [-0.1, 0.1]], stamp=3, diameter=0.05)
    assert [m.type for m in markers] == [Marker.SPHERE] * 2 and [m.id for m in markers] == [0, 1]
    assert (markers[1].pose.position.x, markers[1].pose.position.y,
            markers[1].pose.position.z) == (-0.1, 0.1, 0.0)
    assert markers[0].scale.x == 0.05 and markers[0].header.frame_id == "world"


def test_cables_are_one_line_list_coloured_per_segment():
    segments = [[[0, 0, 0], [1, 0, 0]], [[0, 0, 0], [0, 1, 0]]]
    marker = M.cable_marker(segments, [0.0, 10.0], slack_tension=0.5, taut_tension=5.0)
    assert marker.type == Marker.LINE_LIST and len(marker.points) == 4
    assert len(marker.colors) == len(marker.points)
    assert [(c.r, c.g) for c in marker.colors] == [(1.0, 0.0)] * 2 + [(0.0, 1.0)] * 2
    assert (marker.points[3].x, marker.points[3].y) == (0.0, 1.0)
    array = M.marker_array(M.pulley_markers([[0, 0]]) + [marker])
    assert len(array.markers) == 2


def test_marker_input_validation():
    with pytest.raises(MessageError, match=r"segments: expected shape \(n, 2, 2\|3\)"):
        M.cable_marker([[0, 0], [1, 1]], [1.0], 0.0, 1.0)
    with pytest.raises(MessageError, match="tensions: expected 1 values"):
        M.cable_marker([[[0, 0], [1, 1]]], [1.0, 2.0], 0.0, 1.0)
    with pytest.raises(MessageError, match="pulleys"):
        M.pulley_markers([[0, math.nan]])


# -- issue 14, section 2: cmd_vel (bare Twist) and nav_msgs/Path ------------------------------

def test_twist_linear_takes_a_bare_twist_as_teleop_twist_keyboard_sends_it():
    from geometry_msgs.msg import Twist

    from msgs_py.convert import twist_linear
    msg = Twist()
    msg.linear.x, msg.angular.z = 0.5, 1.0  # its 'u' key
    assert twist_linear(msg, 2).tolist() == [0.5, 0.0]
    msg.linear.z = 0.5  # its 't' key, on a planar robot
    with pytest.raises(MessageError, match=r"^linear\.z is 0.5 but the mechanism is planar"):
        twist_linear(msg, 2)
    msg.linear.z, msg.angular.x = 0.0, float("nan")
    with pytest.raises(MessageError, match=r"^angular\[0\] is nan"):
        twist_linear(msg, 2)


def test_path_round_trip_and_its_errors_name_the_pose():
    import numpy as np

    from msgs_py.convert import MAX_PATH_POSES, path_arrays, path_msg
    pts = np.array([[0.1, 0.0, 0.02], [0.0, 0.1, 0.0]])
    points, stamps = path_arrays(path_msg(pts, [1_500_000_000, 2_000_000_000]), 3)
    assert points.tolist() == pts.tolist() and stamps.tolist() == [1_500_000_000, 2_000_000_000]
    msg = path_msg(pts)
    assert path_arrays(msg, 3)[1].tolist() == [0, 0]
    with pytest.raises(MessageError, match=r"^poses\[0\]\.pose\.position\.z is 0.02 but the mechanism is planar"):
        path_arrays(msg, 2)
    msg.poses[1].header.frame_id = "map"
    with pytest.raises(MessageError, match=r"^poses\[1\]\.header\.frame_id is 'map'"):
        path_arrays(msg, 3)
    msg = path_msg(pts)
    msg.poses[1].pose.orientation.w = float("inf")
    with pytest.raises(MessageError, match=r"^poses\[1\]\.pose\.orientation\[3\] is inf"):
        path_arrays(msg, 3)
    with pytest.raises(MessageError, match="empty"):
        path_arrays(path_msg(np.zeros((0, 3))), 3)
    with pytest.raises(MessageError, match=f"more than the {MAX_PATH_POSES}"):
        path_arrays(path_msg(np.zeros((MAX_PATH_POSES + 1, 2))), 2)


def test_the_service_table_names_std_srvs_types():
    from msgs_py.services import ALL_SERVICES, service_class
    assert [(s.name, s.type) for s in ALL_SERVICES] == [
        ("/cableloop/stop", "std_srvs/srv/Trigger"), ("/cableloop/home", "std_srvs/srv/Trigger"),
        ("/cableloop/enable", "std_srvs/srv/SetBool")]
    assert all(s.srv_class.__name__ == s.type.rsplit("/", 1)[1] for s in ALL_SERVICES)
    with pytest.raises(MessageError, match="not installed"):
        service_class("no_such_srvs/srv/Thing")
