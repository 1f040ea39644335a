"""Workspace panels shared by chapters 3 and 4: the shaded static workspace and, for every cable,
the curve where its worst-case tension over the force box vanishes."""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from matplotlib.colors import ListedColormap

from ..analysis.cables import cable_maps, safe_in_workspace
from ..analysis.grids import Grid
from ..mechanism import Mechanism
from .core import cable_color, legend_proxy, zero_contour

WORKSPACE_COLOR = "#9ecae1"


def shade(ax: Any, X: np.ndarray, Y: np.ndarray, mask: np.ndarray, color: str = WORKSPACE_COLOR,
          alpha: float = 0.7) -> None:
    """Fill the cells where ``mask`` holds (pcolormesh of a masked array: no contour warnings)."""
    ax.pcolormesh(X, Y, np.ma.masked_where(~mask, np.ones(mask.shape)), cmap=ListedColormap([color]),
                  shading="nearest", alpha=alpha, vmin=0.0, vmax=1.0, rasterized=True)


def workspace_panel(ax: Any, mech: Mechanism, grid: Grid, f_ext_box: Any = None, f_min: float = 0.0,
                    cables: Sequence[str] | None = None, linestyle: str = "-", shade_it: bool = True,
                    xy: tuple[int, int] = (0, 1), lw: float = 1.6, legend: bool = True,
                    label_suffix: str = "") -> dict[str, Any]:
    """Draw one workspace panel on ``grid`` (planar footprint or a plane section) and return the
    numbers: the workspace mask, each cable's worst-case tension field and the fraction inside."""
    maps = cable_maps(mech, grid, f_ext_box)
    ws = grid.reshape(safe_in_workspace(mech, grid.points, f_ext_box, f_min))
    X, Y = np.meshgrid(grid.axes[0], grid.axes[1], indexing="ij")
    if shade_it:
        shade(ax, X, Y, ws)
    handles = []
    cables = list(mech.cable_names if cables is None else cables)
    drawn = []
    for i, name in enumerate(cables):
        color = cable_color(name, i)
        if zero_contour(ax, X, Y, maps[name] - f_min, colors=[color], linewidths=lw, linestyles=linestyle):
            drawn.append(name)
            handles.append((f"f_{name} = {f_min:g}{label_suffix}" if f_min else f"f_{name} = 0{label_suffix}",
                            dict(color=color, lw=lw, ls=linestyle)))
    if "spring_min" in maps and zero_contour(ax, X, Y, maps["spring_min"], colors=["k"], linewidths=1.0,
                                            linestyles=":"):
        handles.append(("spring force = 0", dict(color="k", lw=1.0, ls=":")))
    if legend:
        from matplotlib.patches import Patch
        ax.add_artist(ax.legend(handles=[Patch(color=WORKSPACE_COLOR, alpha=0.7, label="workspace")],
                                loc="upper right", fontsize=7))
        legend_proxy(ax, handles, loc="lower left")
    inside = grid.inside
    frac = float(np.count_nonzero(ws.ravel() & inside) / max(np.count_nonzero(inside), 1))
    return {"workspace": ws, "tensions": {k: maps[k] for k in cables}, "fraction": frac, "boundaries": drawn,
            "spring_min": maps.get("spring_min"), "actuator_max": maps.get("actuator_max")}
