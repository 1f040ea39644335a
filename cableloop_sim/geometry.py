"""Geometry shared by every mechanism: pulley layouts, cable spans, footprint polytopes.

A *span* is the straight piece of cable between the end-effector P and the first pulley it meets
(the segment PA_i or PB_i of the thesis). Its unit vector s = (a - p)/|a - p| (Eq. 3.7) points from
P to the pulley, so a span of tension f pulls P with force f s, and its derivative is
ds/dp = -(I - s s^T)/|a - p| (used by the Jacobians' rates and the geometric stiffness, Sec. 6.5).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

from .errors import ConfigError, WorkspaceError


def rectangle_pulleys(half_width: float, half_height: float) -> tuple[np.ndarray, np.ndarray]:
    """Fixed pulleys A_i, B_i of the planar mechanisms (thesis layout, ch. 3 and 5).

    A1 = (x_b2, -y_b2), A2 = (-x_b2, -y_b2), B1 = (-x_b2, y_b2), B2 = (x_b2, y_b2): loop i runs
    along the diagonal A_i B_i.
    """
    w, h = half_width, half_height
    a = np.array([[w, -h], [-w, -h]])
    b = np.array([[-w, h], [w, h]])
    return a, b


def octahedron_pulleys(circumradius: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices of the regular octahedron of ch. 4: a_i = -a e_i, b_i = +a e_i."""
    eye = np.eye(3) * circumradius
    return -eye, eye.copy()


def interleave(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rows a1, b1, a2, b2, ... (the order of ``cable_names``)."""
    out = np.empty((a.shape[0] * 2, a.shape[1]))
    out[0::2] = a
    out[1::2] = b
    return out


@dataclass(frozen=True)
class Spans:
    """Span vectors from P to fixed points, for a batch of poses.

    ``unit`` (N, n, d), ``length`` (N, n); ``unit[..., j, :]`` is s_j of Eq. (3.7).
    """

    unit: np.ndarray
    length: np.ndarray

    @classmethod
    def from_points(cls, anchors: np.ndarray, p: np.ndarray) -> "Spans":
        vec = anchors[None, :, :] - p[:, None, :]
        length = np.sqrt(np.einsum("nkd,nkd->nk", vec, vec))
        return cls(vec / length[..., None], length)

    def rate(self, v: np.ndarray) -> np.ndarray:
        """ds_j/dt for end-effector velocity v (N, d): -(I - s s^T) v / L."""
        sv = np.einsum("nkd,nd->nk", self.unit, v)
        return -(v[:, None, :] - self.unit * sv[..., None]) / self.length[..., None]

    def stiffness(self, tension: np.ndarray) -> np.ndarray:
        """Geometric stiffness G = d(sum_j f_j s_j)/dp with the f_j frozen (Sec. 6.5), (N, d, d)."""
        d = self.unit.shape[-1]
        w = tension / self.length
        outer = np.einsum("nk,nki,nkj->nij", w, self.unit, self.unit)
        return outer - w.sum(axis=1)[:, None, None] * np.eye(d)[None]


class Footprint:
    """The convex polytope spanned by the fixed pulleys (the mechanism's footprint).

    Poses on its boundary are allowed; poses outside it, or on a pulley, are not.
    """

    def __init__(self, vertices: np.ndarray, tol: float = 1e-9):
        vertices = np.asarray(vertices, dtype=float)
        try:
            hull = ConvexHull(vertices)
        except Exception as exc:  # qhull raises its own error type
            raise ConfigError(f"the pulleys do not span a {vertices.shape[1]}-D footprint ({exc})") from exc
        self.vertices = vertices[hull.vertices]
        self.pulleys = vertices
        self.normals = hull.equations[:, :-1]
        self.offsets = hull.equations[:, -1]
        self.scale = float(np.max(np.ptp(vertices, axis=0)))
        self.tol = tol * self.scale
        self.pulley_tol = 1e-12 * self.scale  # span unit vectors stay defined down to here
        self.lower = vertices.min(axis=0)
        self.upper = vertices.max(axis=0)

    def margin(self, p: np.ndarray) -> np.ndarray:
        """Signed distance to the boundary (positive inside), (N,)."""
        return -(p @ self.normals.T + self.offsets).max(axis=1)

    def contains(self, p: np.ndarray) -> np.ndarray:
        inside = self.margin(p) >= -self.tol
        near = np.linalg.norm(p[:, None, :] - self.pulleys[None], axis=2).min(axis=1) <= self.pulley_tol
        return inside & ~near

    def check(self, p: np.ndarray, mechanism: str) -> None:
        """Raise :class:`WorkspaceError` naming the first pose outside the footprint."""
        ok = self.contains(p)
        if not np.all(ok):
            i = int(np.argmin(ok))
            where = "on a pulley" if self.margin(p[i : i + 1])[0] >= -self.tol else "outside the footprint"
            raise WorkspaceError(
                f"pose {np.array2string(p[i], precision=6)} (row {i}) is {where} of {mechanism} "
                f"(bounds {np.array2string(self.lower, precision=4)} to {np.array2string(self.upper, precision=4)})")
