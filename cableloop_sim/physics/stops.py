"""The frame is solid (issue 9, issue 10): hard stops that keep the simulated robot inside its
physical frame, from the same config the feasibility rule reads.

* The end-effector: one *frame* stop per face of the footprint (the pulleys' convex hull), a fixed
  tendon ``frame<k>`` of length n_k . p over the end-effector joints, limited to n_k . p <= d_k -
  ``FRAME_INSET``: a half-space constraint, so any convex footprint (the square, the three-loop's
  hexagon, the octahedron) is exact. The inset (0.1 % of the footprint's size) stands for the
  end-effector's own radius: it keeps P a hair inside the footprint even when a stop is loaded.
* Sliders: joint limits at their configured ``travel``; spring carriages at their ``stroke``
  (``Mechanism.limits``; defaults, the range the footprint needs, never bind before the frame).

The stops are stiff (time constant ``STOP_TIMECONST`` steps, impedance ``STOP_IMPEDANCE``): under
the 1000 N test push on a 0.5 kg end-effector a stop gives way by about 0.1 mm. Their reaction is
read through ``tendonlimitfrc`` sensors ``stop_frame<k>`` (:meth:`Simulator.frame_reaction`) and
``jointlimitfrc`` sensors ``stop_<joint>``.
"""
from __future__ import annotations

from typing import Any

import numpy as np

#: How far inside the footprint the frame stops sit, as a fraction of the footprint's size.
FRAME_INSET = 1e-3
#: Stop stiffness: time constant in time steps (MuJoCo advises >= 2) and constant impedance.
STOP_TIMECONST = 2.0
STOP_IMPEDANCE = 0.99


def _stiff(obj: Any, timestep: float) -> None:
    obj.solref_limit = [STOP_TIMECONST * timestep, 1.0]
    obj.solimp_limit = [STOP_IMPEDANCE, STOP_IMPEDANCE, 0.001, 0.5, 2.0]


def limit_joint(builder: Any, joint: Any, low: float, high: float) -> None:
    """A hard stop at [low, high] on a guide's slide joint (its coordinate q)."""
    mj = builder.mj
    joint.limited = mj.mjtLimited.mjLIMITED_TRUE
    joint.range = [float(low), float(high)]
    _stiff(joint, builder.timestep)
    builder.stop_joints.append(joint.name)


def frame(builder: Any) -> list[str]:
    """The end-effector's frame stops (module docstring); returns the tendon names."""
    mj = builder.mj
    fp = builder.mech.footprint
    inset = FRAME_INSET * fp.scale
    big = 1e6 * fp.scale
    names = []
    for k, (n, c) in enumerate(zip(fp.normals, fp.offsets)):
        t = builder.spec.add_tendon(name=f"frame{k}")
        for joint, coef in zip(builder.ee_joints, n):
            if coef != 0.0:
                t.wrap_joint(joint, float(coef))
        t.limited = mj.mjtLimited.mjLIMITED_TRUE
        t.range = [-big, float(-c - inset)]  # n . p + c <= -inset
        _stiff(t, builder.timestep)
        names.append(t.name)
    builder.frame_tendons = names
    return names


def sensors(builder: Any) -> None:
    """Reaction sensors of every stop."""
    S, O = builder.mj.mjtSensor, builder.mj.mjtObj
    for name in builder.frame_tendons:
        builder.spec.add_sensor(name=f"stop_{name}", type=S.mjSENS_TENDONLIMITFRC, objtype=O.mjOBJ_TENDON, objname=name)
    for name in builder.stop_joints:
        builder.spec.add_sensor(name=f"stop_{name}", type=S.mjSENS_JOINTLIMITFRC, objtype=O.mjOBJ_JOINT, objname=name)


def guide_stops(mech: Any, kind: str, index: int) -> tuple[float, float] | None:
    """The configured [low, high] of actuator (``kind='travel'``) or spring (``'stroke'``) ``index``."""
    ranges = getattr(mech.limits, kind)
    return None if ranges is None else (float(ranges[index, 0]), float(ranges[index, 1]))


def reach(stops: tuple[float, float] | None, travel: float, home: float = 0.0) -> float:
    """The largest |q - home| a guide's routing must allow: its footprint travel, or its stops."""
    if stops is None:
        return float(travel)
    return float(max(travel, abs(stops[0] - home), abs(stops[1] - home)))


def frame_normals(builder: Any) -> np.ndarray:
    return np.asarray(builder.mech.footprint.normals, dtype=float)
