"""Pulley friction (issue 13): how the minimum-tension workspace of a configured robot shrinks as
its frame pulleys' friction grows, and the tension along one loop with and without friction.

At rest a pose is judged at every way its pulleys may last have slipped (the quasi-static
hysteresis band, :meth:`Mechanism.tension_bounds`): the workspace with friction is the set of
poses where the lowest tension anywhere along every loop stays above ``min_tension`` (and every
other limit of the feasibility rule holds) whichever way the robot arrived."""
from __future__ import annotations

from typing import Any

import numpy as np

from ..analysis.grids import footprint_grid, plane_grid
from ..errors import InputError
from ..friction import FRICTION_KINDS
from ..mechanism import Mechanism
from .core import MechSpec, Option, Result, analysis, describe, draw_footprint, draw_section, new_figure, suptitle
from .progress import Progress

MECHANISMS = ("planar_symmetric", "planar_nonsymmetric", "planar_simple_spool", "spatial_symmetric")


def _grid(mech: Mechanism, n: int):
    return footprint_grid(mech, n) if mech.dof == 2 else plane_grid(mech, 2, 0.0, n)


def loop_profile(mech: Mechanism, p: np.ndarray, motion: np.ndarray | None, loop: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Tension along loop ``loop`` of a spring-loaded robot at pose p moving along ``motion``
    (None: without friction's slip): (s, T) for a step plot over the cable coordinate s, from
    piece a's transmission (s < 0) over A_i, its span to P (s = 0), piece b's span, over B_i to
    its transmission. The transmission beyond a frame pulley is drawn one span length long."""
    f = mech.statics(p) if motion is None else mech.statics(p, motion=motion)
    t = f.tensions
    beyond = t if f.loop_tensions is None else f.loop_tensions[:, 0]
    a, b = 2 * loop, 2 * loop + 1
    La, Lb = mech.inverse_kinematics(p).cable_lengths[[a, b]]
    s = np.array([-2 * La, -La, 0.0, Lb, 2 * Lb])
    T = np.array([beyond[a], t[a], t[b], beyond[b]])
    return s, T


@analysis("friction_workspace", "project (issue 13)", 3,
          "pulley friction: the minimum-tension workspace (lowest tension anywhere along every loop, whichever way "
          "the pulleys last slipped) as the frame pulleys' friction coefficient grows, and the tension along a loop "
          "moving each way", MECHANISMS, as_configured=True,
          options=[Option("mu", "0,0.05,0.1,0.2,0.3", "friction coefficients of every frame pulley (capstan: per "
                          "radian; bearing: loss fraction)", "floats", minimum=0.0),
                   Option("kind", "capstan", "friction law of the frame pulleys", "str", choices=FRICTION_KINDS),
                   Option("grid", 81, "grid points per side", "int", minimum=5),
                   Option("pose", "0.08,0.05", "pose of the loop-tension panel (x,y[,z])", "floats")],
          quick={"grid": 15, "mu": "0,0.2"})
def friction_workspace(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    mus = sorted(set(float(m) for m in opts["mu"]))
    if not mus:
        raise InputError("--mu: give at least one friction coefficient")
    kind = str(opts["kind"])
    mechs = [spec.load(friction_kind=kind, pulley_friction=mu) for mu in mus]
    base = mechs[0]
    grid = _grid(base, opts["grid"])
    progress.total = len(mus) + 1
    inside = grid.inside
    maps, fractions = [], []
    for mech in mechs:
        ok = np.zeros(grid.points.shape[0], dtype=bool)
        ok[inside] = mech.in_workspace(grid.points[inside])
        maps.append(grid.reshape(ok))
        fractions.append(float(np.count_nonzero(ok) / max(np.count_nonzero(inside), 1)))
        progress.update()
    fig, axes = new_figure(3, 1, size=(4.6, 4.3))
    ax = axes[0]
    X, Y = np.meshgrid(grid.axes[0], grid.axes[1], indexing="ij")
    count = np.sum(maps, axis=0).astype(float)
    count[~grid.reshape(inside)] = np.nan
    im = ax.pcolormesh(X, Y, np.ma.masked_invalid(count), shading="nearest", cmap="viridis", vmin=0, vmax=len(mus))
    if base.dof == 2:
        draw_footprint(ax, base)
    else:
        draw_section(ax, base, 2, 0.0)
    ax.set_aspect("equal")
    ax.set_title(f"poses feasible for how many of mu = {', '.join(f'{m:g}' for m in mus)}", fontsize=8)
    fig.colorbar(im, ax=ax, shrink=0.7, label="feasible up to the n-th mu")
    ax = axes[1]
    ax.plot(mus, fractions, "o-")
    ax.set_xlabel(f"{kind} coefficient of every frame pulley")
    ax.set_ylabel("workspace fraction of the footprint")
    ax.set_ylim(0, 1.05 * max(fractions + [1e-9]))
    ax.grid(alpha=0.3)
    ax.set_title(f"min_tension {base.limits.min_tension:g} N along every loop", fontsize=8)
    ax = axes[2]
    profile: dict[str, Any] = {}
    pose = np.zeros(base.dof)
    given = list(opts["pose"])[: base.dof]
    pose[: len(given)] = given
    if not base.footprint.contains(pose[None])[0]:
        raise InputError(f"--pose {opts['pose']} lies outside {base.name}'s footprint")
    if base.spring_names:
        motion = np.zeros(base.dof)
        motion[0] = 1.0
        strong = mechs[-1]
        cases = [(f"mu {mus[-1]:g}, moving +x", strong, motion, "C3", "-"),
                 (f"mu {mus[-1]:g}, moving -x", strong, -motion, "C0", "--")]
        if mus[0] == 0:
            cases.insert(0, ("no friction", base, None, "k", "-"))
        for label, mech, v, colour, line in cases:
            s, T = loop_profile(mech, pose, v)
            ax.step(s, np.append(T, T[-1]), where="post", label=label, color=colour, linestyle=line)
            profile[label] = {"s": s, "tension": T}
        ax.axvline(0.0, color="0.5", lw=0.8)
        ax.set_xlabel("along loop 1 (m): beyond A1 | span a1 | P | span b1 | beyond B1", fontsize=8)
        ax.set_ylabel("tension (N)")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        ax.set_title(f"tension along loop 1 at p = {np.array2string(pose, precision=3)}", fontsize=8)
    else:
        ax.set_visible(False)
    progress.update()
    suptitle(fig, f"Pulley friction and the workspace, {describe(base)}, {kind} frame pulleys")
    summary = {f"workspace fraction, mu {m:g}": round(f, 4) for m, f in zip(mus, fractions)}
    rows = [[m, f] for m, f in zip(mus, fractions)]
    return Result("friction_workspace", "project (issue 13)", "Pulley friction and the workspace", fig,
                  {"mu": mus, "kind": kind, "fractions": fractions, "x": grid.axes[0], "y": grid.axes[1],
                   "feasible": maps, "pose": pose, "profile": profile},
                  {"fractions": (["mu", "workspace_fraction"], rows)}, summary,
                  ["At rest a pose is judged at every corner of its stuck pulleys' ratio box (each pulley having "
                   "last slipped one way or the other); friction beyond the frame pulleys (guides, carriage "
                   "pulleys) is not in the analytic model."])
