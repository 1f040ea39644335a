"""``/cableloop/path`` (nav_msgs/Path) for the kinematics node: the message to waypoints and
stamps, the plan (:func:`cableloop_sim.path_timing.plan_path`, through the reference generator)
and the answer. The node only converts; the time-parametrisation is the library's."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from std_msgs.msg import Header

from cableloop_sim.path_timing import TimedPath
from msgs_py.convert import path_arrays, time_msg
from msgs_py.errors import MessageError


@dataclass(frozen=True)
class PathInput:
    points: np.ndarray  # (n, dof)
    stamps: np.ndarray | None  # arrival times (s), None: as fast as allowed
    msg: Any  # the message as received (recorded with the cycle's stamp)


def path_input(msg: Any, dof: int, frame: str) -> PathInput:
    """Validate a Path: frames, finite positions, planar z = 0, and either every pose stamped
    (arrival times on the node's clock) or none (as fast as the limits allow)."""
    points, stamps = path_arrays(msg, dof, frame_ids=(frame, ""))
    stamped = stamps != 0
    if stamped.any() and not stamped.all():
        k = int(np.argmin(stamped)) if stamped[0] else int(np.argmax(stamped))
        raise MessageError(f"poses[{k}] is {'un' if not stamped[k] else ''}stamped while poses[0] is "
                           f"{'' if stamped[0] else 'un'}stamped: stamp every pose (arrival times) or none")
    return PathInput(points, stamps * 1e-9 if stamped.all() else None, msg)


def apply_path(node: Any, value: PathInput, t: float, stamp: int) -> tuple:
    """Plan and start the path at cycle time t; record it on ``/cableloop/applied/path`` (the
    message as sent, its header stamped with the cycle); return the ``path`` status to report."""
    record = type(value.msg)(header=Header(stamp=time_msg(stamp), frame_id=value.msg.header.frame_id),
                             poses=value.msg.poses)
    node._pub_applied["path"].publish(record)
    res = node.generator.set_path(value.points, t, value.stamps)
    n = len(value.points)
    values = {"waypoints": n, "cycle_ns": stamp}
    if isinstance(res, TimedPath):
        timing = "at their stamps" if value.stamps is not None else "as fast as allowed"
        values["arrivals"] = [round(float(a), 6) for a in res.arrivals]
        return ("path", "OK", f"following a path of {n} waypoint{'s' * (n != 1)} {timing}, to "
                f"{_fmt(res.waypoints[-1])} at t = {res.end:.4g} s", values)
    values["index"] = res.index
    if res.limit:
        values["limit"] = res.limit
    now = "holding" if node.generator.mode == "hold" else "continuing the present motion"
    return ("path", "WARN", f"path rejected: {res.message}; {now}", values)


def _fmt(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in p) + ")"
