"""Helpers shared by the tests (importable as ``helpers``: pytest's pythonpath includes tests/)."""
from __future__ import annotations

import numpy as np

SHIPPED = ["planar_symmetric", "planar_nonsymmetric", "spatial_symmetric", "planar_four_spool",
           "spatial_six_spool", "planar_three_loop", "planar_decoupled"]


def random_poses(mech, n: int, rng: np.random.Generator, shrink: float = 0.9) -> np.ndarray:
    """Uniform poses in the footprint shrunk about the home pose by ``shrink``."""
    lo, hi = mech.footprint.lower, mech.footprint.upper
    out = np.empty((0, mech.dof))
    while len(out) < n:
        p = mech.home + shrink * (rng.uniform(lo, hi, size=(4 * n, mech.dof)) - mech.home)
        p = p[mech.footprint.margin(p) > 1e-3 * mech.footprint.scale]
        out = np.concatenate([out, p])
    return out[:n]
