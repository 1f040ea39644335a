"""Static workspace: maps on grids, area/volume fractions, boundary search along a ray."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._arrays import as_batch, finite_scalar
from ..errors import InputError
from ..mechanism import Mechanism
from .grids import Grid, footprint_grid


def workspace_map(mech: Mechanism, grid: Grid | None = None, f_ext_box: Any = None, f_min: float | None = None) -> np.ndarray:
    """Boolean map of the static workspace on ``grid`` (default: 101 points a side), shaped like it."""
    grid = footprint_grid(mech) if grid is None else grid
    return grid.reshape(mech.in_workspace(grid.points, f_ext_box, f_min))


def workspace_fraction(mech: Mechanism, n: int = 101, f_ext_box: Any = None, f_min: float | None = None) -> float:
    """Fraction of the footprint (area or volume) inside the static workspace, on an n-grid."""
    grid = footprint_grid(mech, n)
    ok = mech.in_workspace(grid.points, f_ext_box, f_min)
    return float(np.count_nonzero(ok & grid.inside) / max(np.count_nonzero(grid.inside), 1))


def _exit_distance(mech: Mechanism, origin: np.ndarray, d: np.ndarray) -> float:
    """Distance from ``origin`` along unit ``d`` to the footprint's boundary."""
    nd = mech.footprint.normals @ d
    room = -(mech.footprint.normals @ origin + mech.footprint.offsets)
    with np.errstate(divide="ignore"):
        t = np.where(nd > 1e-15, room / nd, np.inf)
    return float(t.min())


def boundary_along(mech: Mechanism, direction: Any, origin: Any = None, f_ext_box: Any = None,
                   f_min: float | None = None, samples: int = 400, tol: float = 1e-12) -> float:
    """Distance from ``origin`` (default home) along ``direction`` to the first workspace boundary.

    The ray is sampled to find the first pose that leaves the workspace, then bisected to ``tol``
    (relative to the footprint). Returns the footprint's own boundary if the whole ray is inside.
    """
    d, _ = as_batch(direction, mech.dof, "direction")
    d = d[0] / np.linalg.norm(d[0]) if np.linalg.norm(d[0]) > 0 else None
    if d is None:
        raise InputError("direction must be non-zero")
    c = mech.home if origin is None else as_batch(origin, mech.dof, "origin")[0][0]
    f_min = None if f_min is None else finite_scalar(f_min, "f_min")
    if not mech.in_workspace(c, f_ext_box, f_min):
        return 0.0
    t_end = _exit_distance(mech, c, d)
    ts = np.linspace(0.0, t_end, int(samples) + 1)
    ts[-1] = t_end * (1 - 1e-12)  # the boundary itself may be a pulley
    ok = mech.in_workspace(c + ts[:, None] * d, f_ext_box, f_min)
    bad = np.nonzero(~ok)[0]
    if bad.size == 0:
        return float(t_end)
    lo, hi = ts[bad[0] - 1], ts[bad[0]]
    while hi - lo > tol * mech.footprint.scale:
        mid = 0.5 * (lo + hi)
        if mech.in_workspace(c + mid * d, f_ext_box, f_min):
            lo = mid
        else:
            hi = mid
    return float(0.5 * (lo + hi))


@dataclass(frozen=True)
class LimitMap:
    """Which limit of the feasibility rule removes each pose of a grid (``limit_map``).

    ``feasible`` (grid shape) the workspace; ``removed[kind]`` (grid shape) the poses where limit
    ``kind`` is broken (a pose may be removed by several); ``binding`` (grid shape, str) the first
    broken limit in ``feasibility.KINDS`` order ('' inside the workspace, 'footprint' outside it,
    'singular' where the model has no finite answer, 'reach' out of reach of a loop of ch. 2)."""

    feasible: np.ndarray
    removed: dict[str, np.ndarray]
    binding: np.ndarray

    def fraction(self, inside: np.ndarray) -> dict[str, float]:
        """Fraction of the footprint (``grid.inside``) in the workspace and removed by each limit."""
        n = max(int(np.count_nonzero(inside)), 1)
        out = {"workspace": float(np.count_nonzero(self.feasible.ravel() & inside) / n)}
        for kind, mask in self.removed.items():
            out[kind] = float(np.count_nonzero(mask.ravel() & inside) / n)
        return out


def limit_map(mech: Mechanism, grid: Grid | None = None, f_ext_box: Any = None, f_min: float | None = None,
              chunk: int = 20000) -> LimitMap:
    """The feasibility rule on every grid point (over the corners of the force box): the workspace
    and the region each limit removes. Poses where the model fails (a singular pose, out of reach)
    are isolated by halving the chunk and marked in ``binding``."""
    from ..errors import CableloopError, WorkspaceError
    from ..feasibility import KINDS
    grid = footprint_grid(mech) if grid is None else grid
    P = grid.points
    M = P.shape[0]
    feasible = np.zeros(M, dtype=bool)
    removed = {k: np.zeros(M, dtype=bool) for k in KINDS}
    binding = np.full(M, "footprint", dtype=object)
    inside = np.nonzero(grid.inside)[0]

    def fill(idx: np.ndarray) -> None:
        try:
            with np.errstate(all="ignore"):
                v = mech.feasibility(P[idx], f_ext_box, f_min)
        except CableloopError as exc:
            if idx.size == 1:
                binding[idx] = "reach" if isinstance(exc, WorkspaceError) else "singular"
                return
            h = idx.size // 2
            fill(idx[:h])
            fill(idx[h:])
            return
        feasible[idx] = v.feasible
        for k in v.kinds:
            removed[k][idx] = v.violated(k)
        b = v.binding()
        binding[idx] = np.where(v.feasible, "", b)

    for s in range(0, inside.size, chunk):
        fill(inside[s:s + chunk])
    used = {k: grid.reshape(m) for k, m in removed.items() if np.any(m)}
    return LimitMap(grid.reshape(feasible), used, grid.reshape(binding))
