"""Force capabilities over the footprint (ch. 5): r_f maps, force-feasible workspace, averages."""
from __future__ import annotations

import numpy as np

from .._arrays import finite_scalar
from ..errors import InputError
from ..mechanism import Mechanism
from .grids import Grid, footprint_grid


def rf_map(mech: Mechanism, grid: Grid | None = None, f_min: float = 0.0, f_max: float | None = None) -> np.ndarray:
    """r_f at every grid point (0 outside the footprint), shaped like the grid (Figs. 5.8-5.10)."""
    grid = footprint_grid(mech) if grid is None else grid
    out = np.zeros(grid.points.shape[0])
    if np.any(grid.inside):
        out[grid.inside] = mech.max_isotropic_force(grid.points[grid.inside], f_min, f_max)
    return grid.reshape(out)


def force_feasible_fraction(mech: Mechanism, f_p: float, n: int = 101, f_min: float = 0.0,
                            f_max: float | None = None) -> float:
    """Fraction of the footprint where r_f > f_p (the force-feasible workspace of Sec. 5.2)."""
    grid = footprint_grid(mech, n)
    rf = rf_map(mech, grid, f_min, f_max).ravel()
    return float(np.count_nonzero((rf > f_p) & grid.inside) / max(np.count_nonzero(grid.inside), 1))


SCHEMES = ("polar", "grid", "random", "unweighted_polar")


def disk_samples(radius: float, dof: int = 2, scheme: str = "polar", n: int = 64,
                 seed: int = 0, angles: int = 36) -> tuple[np.ndarray, np.ndarray]:
    """Points of the disk (ball) |p| <= radius and their weights, summing to 1.

    Area- (volume-) weighted schemes: ``polar`` (planar: n equal-area rings, ring i at radius
    R sqrt((i + 1/2)/n) with round(4 pi (i + 1/2)) points, so cells are roughly square), ``grid``
    (a Cartesian n-grid clipped to the disk/ball, equal weights), ``random`` (n^dof seeded uniform
    points). ``unweighted_polar`` (planar) is *not* an area mean: n radii from 0 to R in equal
    steps, each with ``angles`` points at equal angle steps from 0, every point the same weight,
    so the centre counts ``angles`` times and the rims less than their area; it is the scheme that
    reproduces the table of Sec. 5.3.1 (10 radii x 36 angles).
    """
    radius = finite_scalar(radius, "radius", minimum=0.0)
    n = int(n)
    if n < 1:
        raise InputError(f"n must be >= 1, got {n}")
    if scheme == "polar":
        if dof != 2:
            raise InputError("the polar scheme is planar; use 'grid' or 'random' for a ball")
        pts, weights = [], []
        for i in range(n):
            rho = radius * np.sqrt((i + 0.5) / n)
            k = max(1, int(round(4 * np.pi * (i + 0.5))))
            th = 2 * np.pi * (np.arange(k) + 0.5 * (i % 2)) / k
            pts.append(np.column_stack([rho * np.cos(th), rho * np.sin(th)]))
            weights.append(np.full(k, 1.0 / (n * k)))
        return np.concatenate(pts), np.concatenate(weights)
    if scheme == "unweighted_polar":
        if dof != 2:
            raise InputError("the unweighted polar scheme is planar")
        if n < 2 or int(angles) < 1:
            raise InputError(f"the unweighted polar scheme needs n >= 2 radii and angles >= 1, got {n}, {angles}")
        r = np.linspace(0.0, radius, n)
        th = 2 * np.pi * np.arange(int(angles)) / int(angles)
        pts = (r[:, None, None] * np.stack([np.cos(th), np.sin(th)], axis=-1)[None]).reshape(-1, 2)
        return pts, np.full(len(pts), 1.0 / len(pts))
    if scheme == "grid":
        ax = np.linspace(-radius, radius, n)
        pts = np.stack(np.meshgrid(*([ax] * dof), indexing="ij"), axis=-1).reshape(-1, dof)
        pts = pts[np.linalg.norm(pts, axis=1) <= radius * (1 + 1e-12)]
        return pts, np.full(len(pts), 1.0 / len(pts))
    if scheme == "random":
        rng = np.random.default_rng(seed)
        m = n**dof
        v = rng.normal(size=(m, dof))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        pts = v * radius * rng.random(m)[:, None] ** (1.0 / dof)
        return pts, np.full(m, 1.0 / m)
    raise InputError(f"unknown sampling scheme {scheme!r} ({', '.join(SCHEMES)})")


def disk_average_rf(mech: Mechanism, radius: float, f_min: float = 0.0, f_max: float | None = None,
                    scheme: str = "polar", n: int = 64, seed: int = 0, angles: int = 36) -> float:
    """Mean of r_f over the disk (ball) of ``radius`` about the home pose, area- (volume-)
    weighted except for the ``unweighted_polar`` scheme (see :func:`disk_samples`; the table of
    Sec. 5.3.1 uses radius rho r with rho = 0.9, 0.8)."""
    pts, w = disk_samples(radius, mech.dof, scheme, n, seed, angles)
    rf = mech.max_isotropic_force(mech.home + pts, f_min, f_max)
    return float(np.sum(w * rf) / np.sum(w))
