"""Conversions between the library's numpy arrays and the contract's messages, validated.

Every error is a :class:`~msgs_py.errors.MessageError` naming the field. Planar (``dim=2``)
messages must lie in the plane: a point, force or linear velocity with a non-zero ``z`` is
rejected rather than silently projected, since it means the sender has the wrong mechanism.
The angular part of a twist and the torque of a wrench are not used (the end-effector is a
point); they must still be finite.
"""
from __future__ import annotations

import array
from functools import lru_cache
from typing import Iterable, NamedTuple, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import (Point, PointStamped, Pose, PoseStamped, PoseWithCovariance, PoseWithCovarianceStamped,
                               Twist, TwistStamped, Vector3, Wrench, WrenchStamped)
from nav_msgs.msg import Path
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from .errors import MessageError

NS_PER_S = 1_000_000_000
_INT32 = 2**31
Stamp = Time | int


# --- time -------------------------------------------------------------------------------------

def time_msg(ns: int) -> Time:
    """builtin_interfaces/Time of an integer time in nanoseconds."""
    if isinstance(ns, (bool, float)) or not isinstance(ns, (int, np.integer)):
        raise MessageError(f"stamp must be integer nanoseconds, got {ns!r}")
    sec, nanosec = divmod(int(ns), NS_PER_S)
    if not -_INT32 <= sec < _INT32:
        raise MessageError(f"stamp {ns} ns does not fit builtin_interfaces/Time (int32 sec)")
    return Time(sec=sec, nanosec=nanosec)


def time_ns(stamp: Time) -> int:
    """Integer nanoseconds of a builtin_interfaces/Time."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def header(stamp: Stamp = 0, frame_id: str = "") -> Header:
    """std_msgs/Header from a Time or integer nanoseconds."""
    return Header(stamp=stamp if isinstance(stamp, Time) else time_msg(stamp), frame_id=frame_id)


# --- validation helpers -----------------------------------------------------------------------

def finite_vector(field: str, values: object, length: int | None = None) -> np.ndarray:
    """A 1-D float array of finite values (of ``length`` if given); errors name ``field``."""
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise MessageError(f"{field}: not a numeric array: {values!r}") from None
    if array.ndim != 1:
        raise MessageError(f"{field}: expected a 1-D array, got shape {array.shape}")
    if length is not None and array.shape[0] != length:
        raise MessageError(f"{field}: expected {length} values, got {array.shape[0]}")
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise MessageError(f"{field}[{bad[0]}] is {array[bad[0]]} (must be finite)")
    return array


def _dim(dim: int) -> int:
    if dim not in (2, 3):
        raise MessageError(f"dim must be 2 or 3, got {dim!r}")
    return dim


def _xyz(field: str, vec: object, dim: int) -> np.ndarray:
    """x, y[, z] of a Point/Vector3 message, checked finite and planar when dim == 2."""
    xyz = finite_vector(field, [vec.x, vec.y, vec.z])
    if _dim(dim) == 2 and xyz[2] != 0.0:
        raise MessageError(f"{field}.z is {xyz[2]} but the mechanism is planar (z must be 0)")
    return xyz[:dim]


def _from_array(field: str, values: object, cls: type) -> object:
    array = finite_vector(field, values)
    if array.shape[0] not in (2, 3):
        raise MessageError(f"{field}: expected 2 or 3 values, got {array.shape[0]}")
    x, y, z = (*array, 0.0)[:3]
    return cls(x=float(x), y=float(y), z=float(z))


# --- JointState -------------------------------------------------------------------------------

class JointArrays(NamedTuple):
    """Fields of a JointState ordered by the requested names; None where the message has none."""

    position: np.ndarray | None
    velocity: np.ndarray | None
    effort: np.ndarray | None


def joint_state(names: Sequence[str], position: object = None, velocity: object = None,
                effort: object = None, stamp: Stamp = 0, frame_id: str = "") -> JointState:
    """sensor_msgs/JointState; each given array must have one finite value per name."""
    try:
        names = _joint_names(tuple(names))
    except TypeError:  # an unhashable entry: certainly not a name
        raise MessageError(f"name: every joint name must be a non-empty string, got {names!r}") from None
    msg = JointState(header=header(stamp, frame_id), name=list(names))
    for field, values in (("position", position), ("velocity", velocity), ("effort", effort)):
        if values is not None:
            setattr(msg, field, _float64s(field, values, len(names)))
    return msg


@lru_cache(maxsize=256)
def _joint_names(names: tuple) -> tuple:
    """Checked once per set of names: the nodes publish the same few sets every cycle."""
    if not all(isinstance(n, str) and n for n in names):
        raise MessageError(f"name: every joint name must be a non-empty string, got {list(names)!r}")
    if len(set(names)) != len(names):
        raise MessageError(f"name: duplicate joint names in {list(names)!r}")
    return names


def _float64s(field: str, values: object, length: int) -> array.array:
    """A float64[] field, checked finite and of ``length``. An ``array('d')`` is taken by the
    message as it is, where a list is checked element by element in Python."""
    try:
        a = np.asarray(values, dtype=float) if isinstance(values, np.ndarray) else None
    except (TypeError, ValueError):
        a = None
    if a is None or a.ndim != 1 or a.shape[0] != length or not np.isfinite(a).all():
        a = finite_vector(field, values, length)  # the slow path names what is wrong
    return array.array("d", np.ascontiguousarray(a).tobytes())


def joint_state_arrays(msg: JointState, names: Iterable[str]) -> JointArrays:
    """Arrays ordered by ``names``, looked up by name in any order; a missing name is an error."""
    names = list(names)
    index = {}
    for i, name in enumerate(msg.name):
        if name in index:
            raise MessageError(f"name: joint {name!r} appears twice in the message")
        index[name] = i
    missing = [n for n in names if n not in index]
    if missing:
        raise MessageError(f"name: joint(s) {missing} missing from the message "
                           f"(has {list(msg.name)})")
    order = [index[n] for n in names]
    out = []
    for field in JointArrays._fields:
        values = getattr(msg, field)
        if len(values) == 0:
            out.append(None)
            continue
        out.append(finite_vector(field, values, len(msg.name))[order])
    return JointArrays(*out)


# --- geometry ---------------------------------------------------------------------------------

def point_stamped(p: object, frame_id: str = "world", stamp: Stamp = 0) -> PointStamped:
    """geometry_msgs/PointStamped of a 2-D (z = 0) or 3-D position."""
    return PointStamped(header=header(stamp, frame_id), point=_from_array("point", p, Point))


def point_array(msg: PointStamped, dim: int, frame_ids: Iterable[str] | None = ("world", "")
                ) -> np.ndarray:
    """Position of shape (dim,); ``frame_ids`` lists the accepted frames (None: any)."""
    if frame_ids is not None and msg.header.frame_id not in tuple(frame_ids):
        raise MessageError(f"header.frame_id is {msg.header.frame_id!r}; accepted: "
                           f"{tuple(frame_ids)}")
    return _xyz("point", msg.point, dim)


def pose_with_covariance_stamped(p: object, covariance: object, frame_id: str = "world",
                                 stamp: Stamp = 0) -> PoseWithCovarianceStamped:
    """geometry_msgs/PoseWithCovarianceStamped of a 2-D (z = 0) or 3-D position with its (dim, dim)
    position covariance (m^2) in the x, y[, z] block of the 6x6 row-major covariance. The
    orientation is the identity and its covariance zero: the end-effector is a point that does
    not rotate in the model (a planar z likewise)."""
    position = _from_array("pose.position", p, Point)
    cov = np.asarray(covariance, dtype=float)
    dim = finite_vector("pose.position", p).shape[0]
    if cov.shape != (dim, dim) or not np.all(np.isfinite(cov)):
        raise MessageError(f"covariance: expected a finite ({dim}, {dim}) matrix, got shape {cov.shape}")
    full = np.zeros((6, 6))
    full[:dim, :dim] = cov
    pose = Pose(position=position)
    return PoseWithCovarianceStamped(header=header(stamp, frame_id),
                                     pose=PoseWithCovariance(pose=pose, covariance=full.reshape(-1).tolist()))


def pose_with_covariance_arrays(msg: PoseWithCovarianceStamped, dim: int,
                                frame_ids: Iterable[str] | None = ("world", "")) -> tuple[np.ndarray, np.ndarray]:
    """(position (dim,), position covariance (dim, dim)) of a PoseWithCovarianceStamped."""
    if frame_ids is not None and msg.header.frame_id not in tuple(frame_ids):
        raise MessageError(f"header.frame_id is {msg.header.frame_id!r}; accepted: {tuple(frame_ids)}")
    p = _xyz("pose.pose.position", msg.pose.pose.position, dim)
    cov = finite_vector("pose.covariance", msg.pose.covariance, 36).reshape(6, 6)[:dim, :dim]
    return p, cov


def wrench_stamped(f: object, frame_id: str = "world", stamp: Stamp = 0) -> WrenchStamped:
    """geometry_msgs/WrenchStamped of a 2-D (z = 0) or 3-D force, zero torque."""
    return WrenchStamped(header=header(stamp, frame_id),
                         wrench=Wrench(force=_from_array("wrench.force", f, Vector3)))


def force_array(msg: WrenchStamped, dim: int) -> np.ndarray:
    """Force of shape (dim,); the torque is checked finite and not used."""
    return _linear_part("wrench.force", msg.wrench.force, "wrench.torque", msg.wrench.torque, dim)


def _linear_part(field: str, vec: object, unused_field: str, unused: object, dim: int) -> np.ndarray:
    """x, y[, z] of ``vec`` (see :func:`_xyz`); the part the end-effector point cannot use
    (a torque, an angular velocity) must still be finite."""
    finite_vector(unused_field, [unused.x, unused.y, unused.z])
    return _xyz(field, vec, dim)


def twist_stamped(v: object, frame_id: str = "world", stamp: Stamp = 0) -> TwistStamped:
    """geometry_msgs/TwistStamped of a 2-D (z = 0) or 3-D linear velocity."""
    return TwistStamped(header=header(stamp, frame_id),
                        twist=Twist(linear=_from_array("twist.linear", v, Vector3)))


def twist_linear(msg: TwistStamped | Twist, dim: int) -> np.ndarray:
    """Linear velocity of shape (dim,) of a TwistStamped or a bare Twist (``cmd_vel``, as
    teleop_twist_keyboard/joy send it); the angular part is checked finite and not used."""
    twist, where = (msg.twist, "twist.") if hasattr(msg, "twist") else (msg, "")
    return _linear_part(f"{where}linear", twist.linear, f"{where}angular", twist.angular, dim)


#: Most poses accepted in one nav_msgs/Path (each is planned and checked with the model).
MAX_PATH_POSES = 1000


def path_msg(points: object, stamps: Iterable[Stamp] | None = None, frame_id: str = "world",
             stamp: Stamp = 0) -> Path:
    """nav_msgs/Path through ``points`` (n, 2 or 3), each pose stamped with ``stamps`` (ns or
    Time; None: unstamped, i.e. as fast as allowed), identity orientations."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2:
        raise MessageError(f"points: expected an (n, 2|3) array, got shape {pts.shape}")
    stamps = [0] * len(pts) if stamps is None else list(stamps)
    if len(stamps) != len(pts):
        raise MessageError(f"stamps: {len(stamps)} for {len(pts)} points")
    poses = []
    for p, t in zip(pts, stamps):
        pose = PoseStamped(header=header(t, frame_id))
        pose.pose.position = _from_array("point", p, Point)
        pose.pose.orientation.w = 1.0
        poses.append(pose)
    return Path(header=header(stamp, frame_id), poses=poses)


def path_arrays(msg: Path, dim: int, frame_ids: Iterable[str] = ("world", "")) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints (n, dim) and their stamps (n,) in ns (0: not set) of a nav_msgs/Path. The path's
    frame and every pose's must be among ``frame_ids``; orientations are checked finite and not
    used (the end-effector is a point). Errors name the pose (``poses[k]``)."""
    frames = tuple(frame_ids)
    if msg.header.frame_id not in frames:
        raise MessageError(f"header.frame_id is {msg.header.frame_id!r}; accepted: {frames}")
    n = len(msg.poses)
    if n == 0:
        raise MessageError("poses: the path is empty")
    if n > MAX_PATH_POSES:
        raise MessageError(f"poses: {n} poses, more than the {MAX_PATH_POSES} accepted in one path")
    points, stamps = np.empty((n, _dim(dim))), np.empty(n, dtype=np.int64)
    for k, pose in enumerate(msg.poses):
        if pose.header.frame_id not in frames:
            raise MessageError(f"poses[{k}].header.frame_id is {pose.header.frame_id!r}; accepted: {frames}")
        o = pose.pose.orientation
        finite_vector(f"poses[{k}].pose.orientation", [o.x, o.y, o.z, o.w])
        points[k] = _xyz(f"poses[{k}].pose.position", pose.pose.position, dim)
        stamps[k] = time_ns(pose.header.stamp)
    return points, stamps
