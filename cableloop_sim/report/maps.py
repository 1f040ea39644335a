"""Workspace panels shared by chapters 3 and 4: the shaded static workspace, the region each limit
of the feasibility rule removes in its own colour (lower and upper tension, actuator force, spring
stroke, slider travel), and, for every cable, the curve where its worst-case tension over the force
box reaches the floor."""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from matplotlib.colors import ListedColormap

from ..analysis.cables import cable_maps
from ..analysis.grids import Grid
from ..analysis.workspace import LimitMap, limit_map
from ..feasibility import KINDS, LABELS
from ..mechanism import Mechanism
from .core import cable_color, legend_proxy, zero_contour

WORKSPACE_COLOR = "#9ecae1"
#: The region each limit removes (the first broken one, in ``feasibility.KINDS`` order).
LIMIT_COLORS = {"min_tension": "#fdd9b5", "max_tension": "#f28e8e", "actuator_force": "#b7a3e0",
                "stroke": "#9fd8a8", "travel": "#f3dc7a", "spring_force": "#c8c8c8", "distribution": "#a9a9a9",
                "singular": "#7f7f7f", "reach": "#d9b38c"}
LIMIT_LABELS = {**LABELS, "singular": "model singular", "reach": "out of a loop's reach"}


def shade_limits(ax: Any, X: np.ndarray, Y: np.ndarray, lm: LimitMap, alpha: float = 0.7,
                 workspace: bool = True) -> list[Any]:
    """Shade the workspace and, in its colour, the region each limit removes first; returns legend
    patches for what was drawn."""
    from matplotlib.patches import Patch
    patches = []
    if workspace and np.any(lm.feasible):
        shade(ax, X, Y, lm.feasible, WORKSPACE_COLOR, alpha)
        patches.append(Patch(color=WORKSPACE_COLOR, alpha=alpha, label="workspace"))
    for kind in KINDS + ("reach", "singular"):
        mask = lm.binding == kind
        if np.any(mask):
            shade(ax, X, Y, mask, LIMIT_COLORS[kind], alpha)
            patches.append(Patch(color=LIMIT_COLORS[kind], alpha=alpha, label=f"removed: {LIMIT_LABELS[kind]}"))
    return patches


def shade(ax: Any, X: np.ndarray, Y: np.ndarray, mask: np.ndarray, color: str = WORKSPACE_COLOR,
          alpha: float = 0.7) -> None:
    """Fill the cells where ``mask`` holds (pcolormesh of a masked array: no contour warnings)."""
    ax.pcolormesh(X, Y, np.ma.masked_where(~mask, np.ones(mask.shape)), cmap=ListedColormap([color]),
                  shading="nearest", alpha=alpha, vmin=0.0, vmax=1.0, rasterized=True)


def workspace_panel(ax: Any, mech: Mechanism, grid: Grid, f_ext_box: Any = None, f_min: float | None = None,
                    cables: Sequence[str] | None = None, linestyle: str = "-", shade_it: bool = True,
                    xy: tuple[int, int] = (0, 1), lw: float = 1.6, legend: bool = True,
                    label_suffix: str = "") -> dict[str, Any]:
    """Draw one workspace panel on ``grid`` (planar footprint or a plane section) and return the
    numbers: the workspace mask (the feasibility rule), the region each limit removes, each cable's
    worst-case tension field and the fraction inside. ``f_min`` defaults to the config's
    ``min_tension``."""
    floor = mech.limits.min_tension if f_min is None else float(f_min)
    maps = cable_maps(mech, grid, f_ext_box)
    lm = limit_map(mech, grid, f_ext_box, floor)
    ws = lm.feasible
    X, Y = np.meshgrid(grid.axes[0], grid.axes[1], indexing="ij")
    patches = shade_limits(ax, X, Y, lm) if shade_it else []
    handles = []
    cables = list(mech.cable_names if cables is None else cables)
    drawn = []
    for i, name in enumerate(cables):
        color = cable_color(name, i)
        if zero_contour(ax, X, Y, maps[name] - floor, colors=[color], linewidths=lw, linestyles=linestyle):
            drawn.append(name)
            handles.append((f"f_{name} = {floor:g}{label_suffix}" if floor else f"f_{name} = 0{label_suffix}",
                            dict(color=color, lw=lw, ls=linestyle)))
    if "spring_min" in maps and zero_contour(ax, X, Y, maps["spring_min"], colors=["k"], linewidths=1.0,
                                            linestyles=":"):
        handles.append(("spring force = 0", dict(color="k", lw=1.0, ls=":")))
    if legend:
        if patches:
            ax.add_artist(ax.legend(handles=patches, loc="upper right", fontsize=6))
        legend_proxy(ax, handles, loc="lower left")
    inside = grid.inside
    frac = float(np.count_nonzero(ws.ravel() & inside) / max(np.count_nonzero(inside), 1))
    return {"workspace": ws, "tensions": {k: maps[k] for k in cables}, "fraction": frac, "boundaries": drawn,
            "spring_min": maps.get("spring_min"), "actuator_max": maps.get("actuator_max"),
            "removed": lm.removed, "binding": lm.binding, "removed_fraction": lm.fraction(inside)}
