"""Helpers of the physics tests (importable as ``physics_helpers``)."""
from __future__ import annotations

SPRING_LOADED = ["planar_symmetric", "planar_nonsymmetric", "spatial_symmetric", "planar_simple_spool"]
ALL_MECHANISMS = SPRING_LOADED + ["planar_four_spool", "spatial_six_spool", "planar_three_loop", "planar_decoupled"]
