"""Pulley layouts shared by the spring-loaded and spool families: the rectangle of ch. 3/5 and
the octahedron of ch. 4/5. A layout sets dof, the fixed pulleys a_i, b_i and the footprint.

The drawn pulleys pass through :func:`cableloop_sim.pulleys.frame_pulleys` (config section
``pulleys``: per-pulley offsets of an as-built robot, radii, kinds), named A1 B1 A2 B2 ... in
cable order; the footprint is that of the resulting pulleys."""
from __future__ import annotations

import numpy as np

from ..config import positive
from ..geometry import Footprint, interleave, octahedron_pulleys, rectangle_pulleys
from ..pulleys import PULLEY_SCHEMA, frame_pulleys


def _place(mech, a: np.ndarray, b: np.ndarray, exits: np.ndarray | None = None) -> None:
    """Frame pulleys A_i, B_i (drawn) -> ``layout``, ``anchors`` (a1 b1 a2 b2 ...), ``pulleys_a``/``_b``."""
    n = a.shape[0]
    names = [f"{side}{i + 1}" for i in range(n) for side in "AB"]
    mech.layout = frame_pulleys(mech.config, names, interleave(a, b), exits, np.zeros(a.shape[1]),
                                friction=getattr(mech, "friction_modelled", False))
    mech.anchors = mech.layout.centres
    mech.pulleys_a, mech.pulleys_b = mech.anchors[0::2].copy(), mech.anchors[1::2].copy()
    mech.footprint = Footprint(mech.anchors, radii=mech.layout.radii)


class RectangleLayout:
    """Planar: A1 = (x_b2, -y_b2), A2 = (-x_b2, -y_b2), B1 = (-x_b2, y_b2), B2 = (x_b2, y_b2)."""

    dof = 2
    layout_schema = {"geometry": {
        "half_width": positive("x_b2, half width of the pulley rectangle A1A2B1B2, m"),
        "half_height": positive("y_b2, half height of the pulley rectangle, m"),
    }, **PULLEY_SCHEMA}

    def _layout(self) -> None:
        self.half_width = float(self.config["half_width"])
        self.half_height = float(self.config["half_height"])
        # drawn as in-plane pulleys (axes normal to the plane) whose cables leave along the
        # frame's sides, away from it: down at the bottom pulleys A_i, up at the top ones B_i
        exits = interleave(np.array([[0.0, -1.0], [0.0, -1.0]]), np.array([[0.0, 1.0], [0.0, 1.0]]))
        _place(self, *rectangle_pulleys(self.half_width, self.half_height), exits)
        self.size = min(self.half_width, self.half_height)  # r of the thesis for a square


class OctahedronLayout:
    """Spatial: a_i = -a e_i, b_i = +a e_i (regular octahedron of circumradius a, ch. 4)."""

    dof = 3
    layout_schema = {"geometry": {
        "circumradius": positive("a, circumradius of the pulley octahedron, m"),
    }, **PULLEY_SCHEMA}

    def _layout(self) -> None:
        self.circumradius = float(self.config["circumradius"])
        _place(self, *octahedron_pulleys(self.circumradius))
        self.size = self.circumradius


def loop_names(prefix: str, n: int) -> list[str]:
    return [f"{prefix}{i + 1}" for i in range(n)]


def cable_names(n: int) -> list[str]:
    return [f"{side}{i + 1}" for i in range(n) for side in "ab"]


def split(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Columns a1 b1 a2 b2 ... into (a, b) halves; the inverse of :func:`geometry.interleave`."""
    return x[..., 0::2], x[..., 1::2]
