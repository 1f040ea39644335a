"""Batch analyses over a mechanism's footprint: workspace maps and boundaries, force
capability (r_f) maps and averages. Each function takes a mechanism and returns arrays."""
from .cables import box_corners, cable_boundary_along, cable_maps, safe_in_workspace, worst_case
from .force import disk_average_rf, disk_samples, force_feasible_fraction, rf_map
from .grids import Grid, footprint_grid, plane_grid
from .radial import radial_boundary, rf_predicate, sphere_grid, star_volume, workspace_predicate
from .workspace import LimitMap, boundary_along, limit_map, workspace_fraction, workspace_map

__all__ = ["Grid", "footprint_grid", "plane_grid", "workspace_map", "workspace_fraction",
           "boundary_along", "rf_map", "force_feasible_fraction", "disk_average_rf", "disk_samples",
           "box_corners", "cable_boundary_along", "cable_maps", "safe_in_workspace", "worst_case",
           "radial_boundary", "rf_predicate", "sphere_grid", "star_volume", "workspace_predicate",
           "LimitMap", "limit_map"]
