"""Batch analyses over a mechanism's footprint: workspace maps and boundaries, force
capability (r_f) maps and averages. Each function takes a mechanism and returns arrays."""
from .force import disk_average_rf, disk_samples, force_feasible_fraction, rf_map
from .grids import Grid, footprint_grid, plane_grid
from .workspace import boundary_along, workspace_fraction, workspace_map

__all__ = ["Grid", "footprint_grid", "plane_grid", "workspace_map", "workspace_fraction",
           "boundary_along", "rf_map", "force_feasible_fraction", "disk_average_rf", "disk_samples"]
