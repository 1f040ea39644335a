"""visualization_msgs builders: pulleys as spheres, cables as one LINE_LIST coloured by tension."""
from __future__ import annotations

from typing import Iterable

import numpy as np
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .convert import Stamp, finite_vector, header
from .errors import MessageError

PULLEY_COLOR = ColorRGBA(r=0.6, g=0.6, b=0.6, a=1.0)


def _points(field: str, values: object, middle: tuple[int, ...]) -> np.ndarray:
    """Finite points of shape (n, *middle, 2|3), returned with z (0 for planar input)."""
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise MessageError(f"{field}: not a numeric array") from None
    if array.ndim != 2 + len(middle) or array.shape[1:-1] != middle \
            or array.shape[-1] not in (2, 3):
        inner = "".join(f"{m}, " for m in middle)
        raise MessageError(f"{field}: expected shape (n, {inner}2|3), got {array.shape}")
    finite_vector(field, array.ravel())
    if array.shape[-1] == 2:
        array = np.concatenate([array, np.zeros(array.shape[:-1] + (1,))], axis=-1)
    return array


def tension_color(tension: float, slack_tension: float, taut_tension: float) -> ColorRGBA:
    """Red at or below ``slack_tension``, green at or above ``taut_tension``, blended between."""
    if not taut_tension > slack_tension:
        raise MessageError(f"taut_tension ({taut_tension}) must exceed slack_tension "
                           f"({slack_tension})")
    s = float(np.clip((tension - slack_tension) / (taut_tension - slack_tension), 0.0, 1.0))
    return ColorRGBA(r=1.0 - s, g=s, b=0.0, a=1.0)


def pulley_markers(positions: object, frame_id: str = "world", stamp: Stamp = 0,
                   diameter: float = 0.02, ns: str = "pulleys") -> list[Marker]:
    """One SPHERE marker per pulley (ids 0..n-1); positions of shape (n, 2|3)."""
    points = _points("pulleys", positions, ())
    return [Marker(header=header(stamp, frame_id), ns=ns, id=i, type=Marker.SPHERE,
                   action=Marker.ADD,
                   pose=Pose(position=Point(x=p[0], y=p[1], z=p[2]),
                             orientation=Quaternion(w=1.0)),
                   scale=Vector3(x=diameter, y=diameter, z=diameter), color=PULLEY_COLOR)
            for i, p in enumerate(points.tolist())]


def cable_marker(segments: object, tensions: object, slack_tension: float,
                 taut_tension: float, frame_id: str = "world", stamp: Stamp = 0,
                 width: float = 0.004, ns: str = "cables", marker_id: int = 0) -> Marker:
    """A LINE_LIST of cable segments of shape (m, 2, 2|3) (start, end), each coloured by its
    tension (``tensions`` of shape (m,)), see :func:`tension_color`."""
    ends = _points("segments", segments, (2,))
    forces = finite_vector("tensions", tensions, ends.shape[0])
    colors = [tension_color(t, slack_tension, taut_tension) for t in forces.tolist()]
    return Marker(header=header(stamp, frame_id), ns=ns, id=marker_id, type=Marker.LINE_LIST,
                  action=Marker.ADD, pose=Pose(orientation=Quaternion(w=1.0)),
                  scale=Vector3(x=width),
                  color=ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0),
                  points=[Point(x=e[0], y=e[1], z=e[2]) for seg in ends.tolist() for e in seg],
                  colors=[c for c in colors for _ in range(2)])


def marker_array(markers: Iterable[Marker]) -> MarkerArray:
    """The MarkerArray published on /cableloop/markers."""
    return MarkerArray(markers=list(markers))
