"""Regular grids over a mechanism's footprint (planar) or plane sections of it (spatial)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._arrays import finite_scalar
from ..errors import InputError
from ..mechanism import Mechanism


@dataclass(frozen=True)
class Grid:
    """Points of a regular grid: ``axes`` (1-D coordinates), ``points`` (M, dof) in row-major
    order of ``shape``, and ``inside`` (M,) whether each point lies in the footprint."""

    axes: tuple[np.ndarray, ...]
    points: np.ndarray
    inside: np.ndarray
    shape: tuple[int, ...]

    def reshape(self, values: np.ndarray) -> np.ndarray:
        return np.asarray(values).reshape(self.shape)


def footprint_grid(mech: Mechanism, n: int = 101, margin: float = 0.0) -> Grid:
    """An n x n (x n) grid over the footprint's bounding box, shrunk by ``margin`` (a fraction)."""
    if int(n) < 2:
        raise InputError(f"grid size n must be >= 2, got {n}")
    margin = finite_scalar(margin, "margin", minimum=0.0)
    lo, hi = mech.footprint.lower, mech.footprint.upper
    pad = margin * (hi - lo) / 2
    axes = tuple(np.linspace(l + p, h - p, int(n)) for l, h, p in zip(lo, hi, pad))
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, mech.dof)
    return Grid(axes, pts, mech.footprint.contains(pts), tuple(len(a) for a in axes))


def plane_grid(mech: Mechanism, normal_axis: int = 2, offset: float = 0.0, n: int = 101) -> Grid:
    """A spatial mechanism's section {p[normal_axis] = offset} on an n x n grid (Figs. 4.4-4.13)."""
    if mech.dof != 3:
        raise InputError(f"plane sections need a spatial mechanism, {mech.name} is planar")
    if normal_axis not in (0, 1, 2):
        raise InputError(f"normal_axis must be 0, 1 or 2, got {normal_axis}")
    offset = finite_scalar(offset, "offset")
    keep = [i for i in range(3) if i != normal_axis]
    lo, hi = mech.footprint.lower, mech.footprint.upper
    axes = tuple(np.linspace(lo[i], hi[i], int(n)) for i in keep)
    u, v = np.meshgrid(*axes, indexing="ij")
    pts = np.zeros((u.size, 3))
    pts[:, keep[0]], pts[:, keep[1]], pts[:, normal_axis] = u.ravel(), v.ravel(), offset
    return Grid(axes, pts, mech.footprint.contains(pts), (int(n), int(n)))
