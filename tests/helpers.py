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


def all_finite(msg) -> bool:
    """Every float in a message (recursively) is finite."""
    import math
    if isinstance(msg, float):
        return math.isfinite(msg)
    if isinstance(msg, (list, tuple)) or type(msg).__name__ == "array":
        return all(all_finite(x) for x in msg)
    if hasattr(msg, "get_fields_and_field_types"):
        return all(all_finite(getattr(msg, f)) for f in msg.get_fields_and_field_types())
    return True


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def unavailable(reason: str) -> None:
    """A test's prerequisite (a browser, a package index) is missing from this machine: a
    failure naming it, so that a test never passes by not running; a skip only when the user
    asked for one with CABLELOOP_ALLOW_SKIP=1."""
    import os

    import pytest

    if os.environ.get("CABLELOOP_ALLOW_SKIP") == "1":
        pytest.skip(reason)
    pytest.fail(f"{reason} (set CABLELOOP_ALLOW_SKIP=1 to skip this test instead)")
