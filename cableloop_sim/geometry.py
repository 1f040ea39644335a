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
    #: |P - T_j|, the straight part (equal to ``length`` for point pulleys); the direction s_j
    #: turns about the tangent point T_j, so its rate has this lever arm
    free_length: np.ndarray | None = None
    #: T_j, where each span leaves its pulley (N, n, d); the pulley point itself for point pulleys
    tangent: np.ndarray | None = None
    #: theta_j, the arc each span's cable wraps on its round pulley up to the exit (N, n), rad
    wrap: np.ndarray | None = None

    @classmethod
    def from_points(cls, anchors: np.ndarray, p: np.ndarray) -> "Spans":
        vec = anchors[None, :, :] - p[:, None, :]
        length = np.sqrt(np.einsum("nkd,nkd->nk", vec, vec))
        return cls(vec / length[..., None], length)

    @classmethod
    def around_planar_pulleys(cls, centres: np.ndarray, radii: np.ndarray, exits: np.ndarray,
                              senses: np.ndarray, p: np.ndarray) -> "Spans":
        """Spans from P (N, 2) around round pulleys in the plane (axes normal to it): pulley j,
        centre c_j, radius r_j, is wrapped counter-clockwise (``senses`` +1) or clockwise (-1)
        and the cable leaves it along the fixed unit direction ``exits[j]``.

        The span leaves P along s_j = (T_j - P)/|T_j - P| to the tangent point T_j, with
        |T_j - c_j| = r_j and (T_j - P).(T_j - c_j) = 0, and wraps the arc r_j theta_j up to the
        exit point E_j (fixed, where the cable leaves along ``exits[j]``), so that

            length_j = sqrt(|P - c_j|^2 - r_j^2) + r_j theta_j

        measured up to E_j. Its gradient is exactly -s_j (the arc takes up what the tangent
        point's motion would add), so the Jacobians and statics keep their point-pulley form
        with s_j; ``free_length`` is the lever of the direction's rate. r = 0 gives
        :meth:`from_points` (E_j = c_j)."""
        c = np.asarray(centres, dtype=float)[None]
        r = np.asarray(radii, dtype=float)[None, :]
        sigma = np.asarray(senses, dtype=float)[None, :]
        rel = p[:, None, :] - c  # c -> P
        D = np.sqrt(np.einsum("nkd,nkd->nk", rel, rel))
        if np.any(D <= r):
            raise WorkspaceError("a pose lies on or inside a pulley (no tangent from it)")
        w = rel / D[..., None]
        beta = sigma * np.arccos(np.clip(r / D, -1.0, 1.0))
        cb, sb = np.cos(beta), np.sin(beta)
        normal = np.stack([cb * w[..., 0] - sb * w[..., 1], sb * w[..., 0] + cb * w[..., 1]], axis=-1)  # R(beta) w
        tangent = c + r[..., None] * normal
        free = np.sqrt(np.maximum(D * D - r * r, 0.0))
        unit = (tangent - p[:, None, :]) / np.where(free > 0, free, 1.0)[..., None]
        exits = np.asarray(exits, dtype=float)[None]
        # radial directions at T (from the travel direction s) and at E (from the exit direction),
        # n = R(-sigma 90 deg) travel; theta = the angle swept from T to E in the wrap sense
        def radial(travel: np.ndarray) -> np.ndarray:
            return np.stack([sigma * travel[..., 1], -sigma * travel[..., 0]], axis=-1)
        n_t, n_e = radial(unit), radial(np.broadcast_to(exits, unit.shape))
        ang = np.arctan2(n_t[..., 0] * n_e[..., 1] - n_t[..., 1] * n_e[..., 0], np.einsum("nkd,nkd->nk", n_t, n_e))
        theta = np.mod(sigma * ang, 2 * np.pi)
        return cls(unit, free + r * theta, free, tangent, theta)

    def rate(self, v: np.ndarray) -> np.ndarray:
        """ds_j/dt for end-effector velocity v (N, d): -(I - s s^T) v / |P - T_j|."""
        sv = np.einsum("nkd,nd->nk", self.unit, v)
        return -(v[:, None, :] - self.unit * sv[..., None]) / self._lever[..., None]

    def length_acceleration(self, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """d^2 length_j/dt^2 = (|v|^2 - (s.v)^2)/|P - T_j| - s.a (6.9/6.10 for one span)."""
        sv = np.einsum("nkd,nd->nk", self.unit, v)
        sa = np.einsum("nkd,nd->nk", self.unit, a)
        return (np.einsum("nd,nd->n", v, v)[:, None] - sv**2) / self._lever - sa

    @property
    def _lever(self) -> np.ndarray:
        return self.length if self.free_length is None else self.free_length

    def stiffness(self, tension: np.ndarray) -> np.ndarray:
        """Geometric stiffness G = d(sum_j f_j s_j)/dp with the f_j frozen (Sec. 6.5), (N, d, d)."""
        d = self.unit.shape[-1]
        w = tension / self._lever
        outer = np.einsum("nk,nki,nkj->nij", w, self.unit, self.unit)
        return outer - w.sum(axis=1)[:, None, None] * np.eye(d)[None]


class Footprint:
    """The convex polytope spanned by the fixed pulleys (the mechanism's footprint).

    Poses on its boundary are allowed; poses outside it, or on a pulley, are not.
    """

    def __init__(self, vertices: np.ndarray, tol: float = 1e-9, radii: np.ndarray | None = None):
        vertices = np.asarray(vertices, dtype=float)
        #: round pulleys: poses within a pulley's radius of its centre are not poses of the robot
        self.radii = np.zeros(len(vertices)) if radii is None else np.asarray(radii, dtype=float)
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
        near = np.any(np.linalg.norm(p[:, None, :] - self.pulleys[None], axis=2) <= self.pulley_tol + self.radii, axis=1)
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
