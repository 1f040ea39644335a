"""Available force sets as zonotopes (Eqs. 2.18, 5.2, 5.12, 5.13, 5.16), vectorised over poses.

Every mechanism writes the force its cables can exert on the end-effector as
``f = c + G lam`` with ``lo <= lam <= hi`` (one free tension per generator). With the
midpoint/half-width form ``f = c' + G' u``, ``|u| <= 1``, the set is a zonotope: its facets are
normal to each generator (planar) or to each pair of generators (spatial), and its support
value in a unit direction n is ``h(n) = n.c' + sum_j |n.g'_j|``. The radius of the largest
force disk/ball centred at the origin (r_f, Eq. 5.11/5.15) is then ``min_n h(n)`` over the facet
normals, clipped at zero: the thesis's intercept construction, done robustly.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

_E = np.array([[0.0, -1.0], [1.0, 0.0]])  # the thesis's E: rotation by +90 degrees


@dataclass(frozen=True)
class Zonotopes:
    """A batch of zonotopes ``c + G u``, ``|u|_inf <= 1``; ``empty`` where lo > hi."""

    center: np.ndarray  # (N, d)
    generators: np.ndarray  # (N, d, m), already scaled by the half-widths
    empty: np.ndarray  # (N,) bool

    @classmethod
    def from_box(cls, c: np.ndarray, G: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> "Zonotopes":
        empty = np.any(lo > hi + 1e-12 * (1.0 + np.abs(hi)), axis=1)
        mid = 0.5 * (lo + hi)
        half = np.clip(0.5 * (hi - lo), 0.0, None)
        center = c + np.einsum("ndm,nm->nd", G, mid)
        return cls(center, G * half[:, None, :], empty)

    @property
    def dim(self) -> int:
        return self.center.shape[1]

    def facet_normals(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit facet normals (N, k, d), one per generator (2-D) or generator pair (3-D),
        and a mask of the ones that are defined (non-degenerate generators)."""
        G = self.generators
        scale = np.linalg.norm(G, axis=1).max(axis=1, keepdims=True) + 1e-300  # (N, 1)
        if self.dim == 2:
            raw = np.einsum("ij,njm->nmi", _E, G)
        elif self.dim == 3:
            pairs = list(combinations(range(G.shape[2]), 2))
            i, j = np.array(pairs).T
            raw = np.cross(G[:, :, i].transpose(0, 2, 1), G[:, :, j].transpose(0, 2, 1))
            scale = scale**2
        else:
            raise ValueError("zonotopes are planar or spatial")
        norm = np.linalg.norm(raw, axis=2)
        ok = norm > 1e-10 * scale
        unit = raw / np.where(ok, norm, 1.0)[..., None]
        return unit, ok

    def support(self, n: np.ndarray) -> np.ndarray:
        """h(n) for directions n (N, k, d): the largest n.f over the set."""
        return np.einsum("nkd,nd->nk", n, self.center) + np.abs(np.einsum("nkd,ndm->nkm", n, self.generators)).sum(axis=2)

    def _halfspaces(self) -> tuple[np.ndarray, np.ndarray]:
        n, ok = self.facet_normals()
        n = np.concatenate([n, -n], axis=1)
        ok = np.concatenate([ok, ok], axis=1)
        if self.dim == 3:
            # A flat (rank-deficient) set has no pair normal across its plane; add the plane normal.
            extra = _flat_normals(self.generators)
            n = np.concatenate([n, extra, -extra], axis=1)
            flat = np.linalg.norm(extra, axis=2) > 0.5
            ok = np.concatenate([ok, flat, flat], axis=1)
        return n, ok

    def inradius(self) -> np.ndarray:
        """r_f: radius of the largest origin-centred disk/ball inside the set, 0 if none (N,)."""
        n, ok = self._halfspaces()
        h = np.where(ok, self.support(n), np.inf)
        r = np.min(h, axis=1)
        r = np.where(np.isfinite(r), r, 0.0)  # no facet at all: a point or a segment
        return np.where(self.empty, 0.0, np.clip(r, 0.0, None))

    def contains(self, f: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
        """Whether forces f (N, d) or (N, K, d) lie in the set (boundary included)."""
        single = f.ndim == 2
        if single:
            f = f[:, None, :]
        n, ok = self._halfspaces()
        h = self.support(n)  # (N, k)
        proj = np.einsum("nkd,ncd->nck", n, f)
        tol = rtol * (1.0 + np.abs(self.generators).sum(axis=(1, 2)) + np.abs(self.center).sum(axis=1))
        inside = np.all((proj <= h[:, None, :] + tol[:, None, None]) | ~ok[:, None, :], axis=2)
        if self.dim == 2:
            inside &= ~_flat_miss_2d(self.generators, self.center, f, tol)
        inside &= ~self.empty[:, None]
        return inside[:, 0] if single else inside

    def vertices(self) -> list[np.ndarray]:
        """Vertices of each zonotope: counter-clockwise (planar) or unordered (spatial)."""
        if self.dim == 2:
            return [_drop_collinear(v) for v in self._vertices_2d()]
        return self._vertices_3d()

    def _vertices_2d(self) -> np.ndarray:
        G = self.generators
        # Orient each generator into the upper half-plane, sort by angle, then walk round.
        flip = (G[:, 1, :] < 0) | ((G[:, 1, :] == 0) & (G[:, 0, :] < 0))
        G = np.where(flip[:, None, :], -G, G)
        order = np.argsort(np.arctan2(G[:, 1, :], G[:, 0, :]), axis=1)
        G = np.take_along_axis(G, order[:, None, :], axis=2)
        start = self.center + G.sum(axis=2)  # all u_j = +1; subtracting 2g_j in angle order walks CCW
        steps = np.concatenate([-2 * G, 2 * G], axis=2)  # (N, 2, 2m)
        path = start[:, :, None] + np.concatenate([np.zeros_like(start)[:, :, None], np.cumsum(steps, axis=2)[:, :, :-1]], axis=2)
        return path.transpose(0, 2, 1)

    def _vertices_3d(self) -> list[np.ndarray]:
        G = self.generators
        N, _, m = G.shape
        patterns = np.array(np.meshgrid(*([[-1.0, 1.0]] * m), indexing="ij")).reshape(m, -1).T  # (2^m, m)
        n, ok = self.facet_normals()
        n = np.concatenate([n, -n], axis=1)
        ok = np.concatenate([ok, ok], axis=1)
        dots = np.einsum("nkd,ndm->nkm", n, G)
        tol = 1e-9 * (np.abs(G).max(axis=(1, 2)) + 1e-300)
        out = []
        for row in range(N):  # only the unique-set bookkeeping is per pose; the maths above is batched
            signs = np.sign(np.where(np.abs(dots[row]) <= tol[row], 0.0, dots[row]))[ok[row]]
            keep = np.zeros(len(patterns), dtype=bool)
            for s in signs:  # a pattern is a vertex if it agrees with some facet normal off that facet
                keep |= np.all((patterns == s) | (s == 0), axis=1)
            pts = self.center[row] + patterns[keep] @ G[row].T
            out.append(np.unique(np.round(pts, 12), axis=0))
        return out


def _drop_collinear(v: np.ndarray) -> np.ndarray:
    """Remove repeated and collinear points of a closed polygon (parallel generators make them)."""
    scale = np.abs(v).max() + 1e-300
    prev, nxt = np.roll(v, 1, axis=0), np.roll(v, -1, axis=0)
    a, b = v - prev, nxt - v
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    keep = np.abs(cross) > 1e-12 * scale**2
    return v[keep] if keep.any() else v[:1]


def _flat_normals(G: np.ndarray) -> np.ndarray:
    """For 3-D generator sets of rank 2, the unit normal of their plane (else zeros), (N, 1, 3)."""
    u, s, vt = np.linalg.svd(G.transpose(0, 2, 1) if G.shape[2] >= 3 else np.concatenate(
        [G.transpose(0, 2, 1), np.zeros((G.shape[0], 3 - G.shape[2], 3))], axis=1))
    rank2 = (s[:, 2] <= 1e-10 * (s[:, 0] + 1e-300)) & (s[:, 1] > 1e-10 * (s[:, 0] + 1e-300))
    normal = vt[:, 2, :] * rank2[:, None]
    return normal[:, None, :]


def _flat_miss_2d(G: np.ndarray, c: np.ndarray, f: np.ndarray, tol: np.ndarray) -> np.ndarray:
    """Planar sets whose generators are all parallel are segments: points off the line miss."""
    norms = np.linalg.norm(G, axis=1)  # (N, m)
    lead = np.take_along_axis(G, np.argmax(norms, axis=1)[:, None, None].repeat(2, axis=1), axis=2)[:, :, 0]
    lead_n = np.linalg.norm(lead, axis=1)
    perp = np.einsum("ij,nj->ni", _E, lead) / np.where(lead_n > 0, lead_n, 1.0)[:, None]
    width = np.abs(np.einsum("nd,ndm->nm", perp, G)).sum(axis=1)
    degenerate = width <= 1e-10 * (norms.sum(axis=1) + 1e-300)
    off = np.abs(np.einsum("nd,ncd->nc", perp, f - c[:, None, :])) > tol[:, None] + width[:, None]
    point = lead_n <= 1e-300
    off_point = np.linalg.norm(f - c[:, None, :], axis=2) > tol[:, None]
    return np.where(point[:, None], off_point, degenerate[:, None] & off)
