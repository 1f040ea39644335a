"""Analyses of the robots as configured (issue 10): the region each limit of the feasibility rule
removes from the footprint, and the largest unexpected push each robot takes (the fair version of
the ch. 5 comparison of loops and spools, with the spool robots' tension distributions)."""
from __future__ import annotations

from typing import Any

import numpy as np

from ..analysis.disturbance import margin_map, push_margin
from ..analysis.grids import Grid, footprint_grid, plane_grid
from ..analysis.workspace import limit_map
from ..feasibility import KINDS
from ..mechanism import Mechanism
from ..registry import load_mechanism
from ..tension import METHODS
from .core import (analysis, describe, draw_footprint, draw_section, fmt, long_table, MechSpec, new_figure, Option,
                   Result, suptitle)
from .maps import shade_limits
from .progress import Progress

ALL = ("planar_nonsymmetric", "planar_symmetric", "spatial_symmetric", "planar_four_spool", "spatial_six_spool",
       "planar_three_loop", "planar_decoupled", "planar_simple_spool")
REDUNDANT = ("planar_four_spool", "planar_three_loop", "spatial_six_spool")
#: The spring-loaded robots each redundant one is compared with (at their configured preload).
SPRING_LOADED = {"planar_four_spool": ("planar_symmetric", "planar_nonsymmetric"),
                 "planar_three_loop": ("planar_symmetric", "planar_nonsymmetric"),
                 "spatial_six_spool": ("spatial_symmetric",)}
GRID = Option("grid", 101, "grid points per side", "int", minimum=5)


def _grid(mech: Mechanism, n: int) -> Grid:
    """The footprint (planar) or its z = 0 section (spatial)."""
    return footprint_grid(mech, n) if mech.dof == 2 else plane_grid(mech, 2, 0.0, n)


def _frame(ax: Any, mech: Mechanism) -> None:
    if mech.dof == 2:
        draw_footprint(ax, mech)
    else:
        draw_section(ax, mech, 2, 0.0)


def _payload(mech: Mechanism, values: list[float]) -> np.ndarray | None:
    if not any(values):
        return None
    v = np.zeros(mech.dof)
    v[: len(values)] = values[: mech.dof]
    return np.abs(v)


@analysis("workspace_limits", "project (issue 10)", 3,
          "the configured robot's workspace by the feasibility rule, and the region each limit removes (lower and "
          "upper tension, actuator force, spring stroke, slider travel) in its own colour", ALL, as_configured=True,
          options=[Option("payload", "0", "half-widths of the payload force box |f_ext_j| <= payload_j, N", "floats",
                          minimum=0.0), GRID],
          quick={"grid": 15})
def workspace_limits(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    mech = spec.load()
    grid = _grid(mech, opts["grid"])
    box = _payload(mech, opts["payload"])
    progress.total = 1
    lm = limit_map(mech, grid, box)
    progress.update()
    fig, axes = new_figure(1, 1, size=(6.2, 5.6))
    ax = axes[0]
    X, Y = np.meshgrid(grid.axes[0], grid.axes[1], indexing="ij")
    patches = shade_limits(ax, X, Y, lm)
    _frame(ax, mech)
    ax.legend(handles=patches, loc="upper right", fontsize=7)
    frac = lm.fraction(grid.inside)
    b = mech.limits
    parts = [f"tension [{b.min_tension:g}, {b.max_tension:g}] N", f"|f_m| <= {b.max_actuator_force:g} N"]
    if b.stroke is not None:
        parts.append("stroke " + ", ".join(f"[{lo:.3g}, {hi:.3g}]" for lo, hi in b.stroke) + " m")
    if b.travel is not None:
        parts.append("travel " + ", ".join(f"[{lo:.3g}, {hi:.3g}]" for lo, hi in b.travel) + " m")
    where = "" if mech.dof == 2 else ", section z = 0"
    ax.set_title(f"{mech.name}{where}: workspace {frac['workspace']:.1%} of the footprint\n" + "; ".join(parts),
                 fontsize=8)
    suptitle(fig, f"Workspace by the feasibility rule, {describe(mech)}, payload box "
                  f"{'none' if box is None else np.array2string(box, precision=3)} N")
    summary = {"workspace fraction": round(frac["workspace"], 4)}
    summary.update({f"removed by {k}": round(v, 4) for k, v in frac.items() if k != "workspace"})
    binding = np.where(grid.reshape(grid.inside), lm.binding, "footprint")
    header, rows = long_table(grid.axes, ["x_m", "y_m"], feasible=lm.feasible, limit=binding)
    rows = [r for r, ok in zip(rows, grid.inside) if ok]
    return Result("workspace_limits", "project (issue 10)", "Workspace and the limits that bound it", fig,
                  {"x": grid.axes[0], "y": grid.axes[1], "feasible": lm.feasible,
                   "removed": lm.removed, "fractions": frac, "kinds": list(KINDS)},
                  {"map": (header, rows)}, summary,
                  ["Each removed pose is coloured by the first limit it breaks, in the order lower tension, upper "
                   "tension, actuator force, stroke, travel; the JSON holds every limit's own region."])


def _margin_panel(ax: Any, mech: Mechanism, grid: Grid, vmax: float) -> tuple[Any, np.ndarray]:
    values = grid.reshape(margin_map(mech, grid.points, grid.inside))
    X, Y = np.meshgrid(grid.axes[0], grid.axes[1], indexing="ij")
    im = ax.pcolormesh(X, Y, np.ma.masked_invalid(values), shading="nearest", vmin=0.0, vmax=vmax, cmap="magma")
    _frame(ax, mech)
    return im, values


@analysis("disturbance_margin", "project (issue 10), ch. 5", 5,
          "the largest unexpected push, in any direction, that keeps every cable in its window with the actuators "
          "held: each tension distribution of a redundant robot beside the spring-loaded robots at their preload",
          REDUNDANT, as_configured=True,
          options=[GRID, Option("distributions", ",".join(METHODS), "distributions of the redundant robot", "str")],
          quick={"grid": 11})
def disturbance_margin(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    methods = [m.strip() for m in str(opts["distributions"]).split(",") if m.strip()]
    from ..errors import InputError
    bad = [m for m in methods if m not in METHODS]
    if bad or not methods:
        raise InputError(f"--distributions: expected names from {', '.join(METHODS)}, got {opts['distributions']!r}")
    cases: list[tuple[str, Mechanism]] = [(f"{spec.name}, {m}", spec.load(tension_distribution=m)) for m in methods]
    user = {k: v for k, v in spec.user.items() if k not in ("tension_distribution", "tension_reference")}
    from .mechanisms import applicable
    for name in SPRING_LOADED[spec.name]:
        cases.append((f"{name}, preload {load_mechanism(name).config['preload']:g} N",
                      load_mechanism(name, **{k: v for k, v in user.items() if applicable(name, k)})))
    home = {label: push_margin(m, m.home[None]) for label, m in cases}
    vmax = max(1e-9, max(float(h.margin[0]) for h in home.values()) * 1.6)
    fig, axes = new_figure(min(len(cases), 3), int(np.ceil(len(cases) / 3)), size=(4.4, 4.2))
    progress.total = len(cases)
    data: dict[str, Any] = {"cases": []}
    summary: dict[str, Any] = {}
    rows: list[list[Any]] = []
    im = None
    for ax, (label, mech) in zip(axes, cases):
        grid = _grid(mech, opts["grid"])
        im, values = _margin_panel(ax, mech, grid, vmax)
        h = home[label]
        mean = float(np.nanmean(values[grid.reshape(grid.inside)])) if np.any(grid.inside) else float("nan")
        ax.set_title(f"{label}\nat home {h.margin[0]:.3g} N (cables {fmt(float(h.tensions[0].min()))}-"
                     f"{fmt(float(h.tensions[0].max()))} N), mean {mean:.3g} N", fontsize=8)
        summary[f"margin at home, {label} (N)"] = round(float(h.margin[0]), 4)
        data["cases"].append({"label": label, "mechanism": mech.name, "x": grid.axes[0], "y": grid.axes[1],
                              "margin": values, "home_margin": float(h.margin[0]),
                              "home_tensions": h.tensions[0], "mean_margin": mean})
        header, table = long_table(grid.axes, ["x_m", "y_m"], margin_N=values)
        rows += [[label] + r for r, ok in zip(table, grid.inside) if ok]
        progress.update()
    for ax in axes[len(cases):]:
        ax.set_visible(False)
    if im is not None:
        fig.colorbar(im, ax=list(axes[:len(cases)]), label="largest push in any direction (N)", shrink=0.7)
    suptitle(fig, "Disturbance margin with the actuators held (z = 0 section for spatial robots): the fair ch. 5 "
                  "comparison, spool robots by tension distribution beside the spring-loaded robots at their preload")
    return Result("disturbance_margin", "project (issue 10), ch. 5", "Disturbance margin", fig, data,
                  {"margin": (["case", "x_m", "y_m", "margin_N"], rows)}, summary,
                  ["margin = min_j min(f_max - t_j, t_j - f_min) / |dt_j/df| with the actuators held "
                   "(cableloop_sim.analysis.disturbance)."])
