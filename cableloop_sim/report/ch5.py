"""Chapter 5: force capabilities, loop against spool (Figs. 5.2, 5.4-5.10, Sec. 5.3.1)."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..analysis import disk_average_rf, footprint_grid, rf_map
from ..analysis.radial import radial_boundary, rf_predicate, sphere_grid, star_volume
from ..mechanism import Mechanism
from .core import (analysis, describe, draw_footprint, draw_octahedron, fmt, legend_proxy, level_contour, long_table,
                   MechSpec, new_figure, Option, Result, suptitle)
from .progress import Progress

#: Sec. 5.2 parameters: r = a = 1, f_o = 2 f_m,max = 2, k = 0, f_min = 0, f_max = f_s/2 - f_min (= 1 at k = 0).
LOOP = {"preload": 2.0, "stiffness": 0.0}
SPOOL = {"max_tension": 1.0}
SPOOL_OF = {"planar_symmetric": "planar_four_spool", "spatial_symmetric": "spatial_six_spool"}

#: The table of Sec. 5.3.1 as printed: mean r_f over the disk of radius rho r, f_min = 0.1, f_m,max = 1.
SEC5_3_1 = {("spool", 0.9): 0.6660, ("spool", 0.8): 0.7144, ("spring-loaded", 0.9): 0.4749,
            ("spring-loaded", 0.8): 0.5168}
#: The sampling that reproduces it: an unweighted polar grid of 10 radii (0 to rho r) x 36 angles.
SEC5_3_1_SCHEME = dict(scheme="unweighted_polar", n=10, angles=36)
#: The largest residual of that reproduction (N): 1.8 % of the printed 0.4749.
SEC5_3_1_TOL = 0.01


def _spool(spec: MechSpec, **case: Any) -> Mechanism:
    return spec.companion(SPOOL_OF[spec.name], SPOOL, **case)


def _poly(v: np.ndarray) -> np.ndarray:
    return np.vstack([v, v[:1]]) if len(v) else v


def _circle(r: float) -> tuple[np.ndarray, np.ndarray]:
    th = np.linspace(0, 2 * np.pi, 200)
    return r * np.cos(th), r * np.sin(th)


@analysis("force_sets_planar", "Figs. 5.2, 5.4", 5,
          "available force sets (zonotopes) of the planar loop and 4-spool mechanisms at a few poses, with r_f",
          ["planar_symmetric"], thesis=LOOP,
          options=[Option("poses", "0,0;0.4,0.3;-0.6,0.5;0.7,-0.7", "poses 'x,y;x,y' (m)", "points"),
                   Option("f_min", 0.0, "minimum cable force f_min, N", minimum=0.0),
                   Option("f_max_spool", 1.0, "spool cable force ceiling f_max, N", minimum=0.0)],
          quick={"poses": "0,0;0.4,0.3"})
def force_sets_planar(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    loop, spool = spec.load(), _spool(spec)
    poses = np.array(opts["poses"], dtype=float)
    f_min, f_top = opts["f_min"], opts["f_max_spool"]
    n = len(poses)
    fig, axes = new_figure(min(n + 1, 3), int(math.ceil((n + 1) / 3)), size=(4.2, 4.0))
    ax = axes[0]
    draw_footprint(ax, loop)
    for i, p in enumerate(poses):
        ax.plot(*p, "k.", ms=8)
        ax.annotate(f"{i + 1}", p + 0.04 * loop.footprint.scale, fontsize=9)
    ax.set_title("poses", fontsize=9)
    progress.total = n
    data: dict[str, Any] = {"poses": poses, "loop": [], "spool": []}
    rows = []
    for i, p in enumerate(poses):
        ax = axes[i + 1]
        vl = loop.available_force_set(p, f_min)
        vs = spool.available_force_set(p, f_min, f_top)
        rl = loop.max_isotropic_force(p, f_min)
        rs = spool.max_isotropic_force(p, f_min, f_top)
        ax.fill(*_poly(vs).T, color="C1", alpha=0.15)
        ax.plot(*_poly(vs).T, "-", color="C1", lw=1.4, label=f"4-spool, r_f = {rs:.3f} N")
        ax.plot(*_poly(vl).T, "--", color="C0", lw=1.6, label=f"loop, r_f = {rl:.3f} N")
        ax.plot(*_circle(rl), ":", color="C0", lw=1.0)
        ax.plot(*_circle(rs), ":", color="C1", lw=1.0)
        ax.plot([0], [0], "k+")
        ax.set_aspect("equal")
        ax.set_xlabel("f_x (N)")
        ax.set_ylabel("f_y (N)")
        ax.set_title(f"pose {i + 1}: p = ({fmt(p[0])}, {fmt(p[1])}) m", fontsize=9)
        ax.legend(fontsize=7, loc="lower left")
        data["loop"].append({"vertices": vl, "r_f": rl})
        data["spool"].append({"vertices": vs, "r_f": rs})
        rows += [[i + 1, p[0], p[1], "loop", j, v[0], v[1], rl] for j, v in enumerate(vl)]
        rows += [[i + 1, p[0], p[1], "spool", j, v[0], v[1], rs] for j, v in enumerate(vs)]
        progress.update()
    for ax in axes[n + 1:]:
        ax.set_visible(False)
    suptitle(fig, f"Available force sets (Figs. 5.2, 5.4): loop {describe(loop)}, f_min = {fmt(f_min)} N, "
                 f"f_max = f_s/2 - f_min; spool [f_min, {fmt(f_top)}] N")
    return Result("force_sets_planar", "Figs. 5.2, 5.4", "Planar available force sets", fig, data,
                  {"vertices": (["pose", "x_m", "y_m", "mechanism", "vertex", "f_x_N", "f_y_N", "r_f_N"], rows)},
                  {"r_f at pose 1 (loop, spool)": (round(data["loop"][0]["r_f"], 6), round(data["spool"][0]["r_f"], 6))})


def _draw_polytope(ax: Any, V: np.ndarray, color: str) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    from scipy.spatial import ConvexHull
    if len(V) < 4:
        ax.scatter(*V.T, color=color)
        return
    hull = ConvexHull(V)
    faces = [V[s] for s in hull.simplices]
    ax.add_collection3d(Poly3DCollection(faces, facecolor=color, edgecolor="none", alpha=0.35))
    ax.scatter(*V.T, color=color, s=6)
    ax.view_init(elev=22, azim=35)
    m = float(np.abs(V).max()) * 1.15
    for setter in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
        setter(-m, m)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("f_x (N)")
    ax.set_ylabel("f_y (N)")
    ax.set_zlabel("f_z (N)")


@analysis("force_sets_spatial", "Figs. 5.5, 5.6", 5,
          "available force sets of the spatial loop (parallelepiped) and 6-spool mechanisms at a few poses, with r_f",
          ["spatial_symmetric"], thesis=LOOP,
          options=[Option("poses", "0,0,0;0.3,0.2,0.1;-0.3,0.25,-0.15", "poses 'x,y,z;...' (m)", "points"),
                   Option("f_min", 0.0, "minimum cable force f_min, N", minimum=0.0),
                   Option("f_max_spool", 1.0, "spool cable force ceiling f_max, N", minimum=0.0)],
          quick={"poses": "0,0,0;0.3,0.2,0.1"})
def force_sets_spatial(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    loop, spool = spec.load(), _spool(spec)
    poses = np.array(opts["poses"], dtype=float)
    f_min, f_top = opts["f_min"], opts["f_max_spool"]
    n = len(poses)
    fig, axes = new_figure(n, 2, size=(4.6, 4.8), projection="3d")
    progress.total = n
    data: dict[str, Any] = {"poses": poses, "loop": [], "spool": []}
    rows = []
    for i, p in enumerate(poses):
        vl = loop.available_force_set(p, f_min)
        vs = spool.available_force_set(p, f_min, f_top)
        rl, rs = loop.max_isotropic_force(p, f_min), spool.max_isotropic_force(p, f_min, f_top)
        _draw_polytope(axes[i], vl, "C0")
        axes[i].set_title(f"loop, p = ({', '.join(fmt(c) for c in p)}) m\n{len(vl)} vertices, r_f = {rl:.3f} N",
                          fontsize=9)
        _draw_polytope(axes[n + i], vs, "C1")
        axes[n + i].set_title(f"6-spool, p = ({', '.join(fmt(c) for c in p)}) m\n{len(vs)} vertices, r_f = {rs:.3f} N",
                              fontsize=9)
        data["loop"].append({"vertices": vl, "r_f": rl})
        data["spool"].append({"vertices": vs, "r_f": rs})
        rows += [[i + 1, *p, "loop", *v, rl] for v in vl] + [[i + 1, *p, "spool", *v, rs] for v in vs]
        progress.update()
    suptitle(fig, f"Spatial available force sets (Figs. 5.5, 5.6): loop {describe(loop)}, f_min = {fmt(f_min)} N; "
                 f"spool [f_min, {fmt(f_top)}] N")
    return Result("force_sets_spatial", "Figs. 5.5, 5.6", "Spatial available force sets", fig, data,
                  {"vertices": (["pose", "x_m", "y_m", "z_m", "mechanism", "f_x_N", "f_y_N", "f_z_N", "r_f_N"], rows)},
                  {"r_f at pose 1 (loop, spool)": (round(data["loop"][0]["r_f"], 6), round(data["spool"][0]["r_f"], 6))})


@analysis("rf_maps", "Sec. 5.2 (r_f maps)", 5,
          "maps of r_f, the largest force available in every direction, for the planar loop and 4-spool mechanisms",
          ["planar_symmetric"], thesis=LOOP,
          options=[Option("f_min", 0.0, "minimum cable force f_min, N", minimum=0.0),
                   Option("f_max_spool", 1.0, "spool cable force ceiling, N", minimum=0.0),
                   Option("level", 0.6, "r_f contour drawn, N", minimum=0.0),
                   Option("grid", 101, "grid points per side", "int", minimum=5)],
          quick={"grid": 15})
def rf_maps(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    loop, spool = spec.load(), _spool(spec)
    grid = footprint_grid(loop, opts["grid"])
    progress.total = 2
    rl = rf_map(loop, grid, opts["f_min"])
    progress.update()
    rs = rf_map(spool, grid, opts["f_min"], opts["f_max_spool"])
    progress.update()
    X, Y = np.meshgrid(*grid.axes, indexing="ij")
    fig, axes = new_figure(2, 1, size=(4.8, 4.2))
    vmax = float(max(np.nanmax(rl), np.nanmax(rs), 1e-12))
    summary = {}
    for ax, mech, R, label in ((axes[0], loop, rl, "loop"), (axes[1], spool, rs, "4-spool")):
        inside = grid.reshape(grid.inside)
        im = ax.pcolormesh(X, Y, np.ma.masked_where(~inside, R), shading="nearest", vmin=0, vmax=vmax, cmap="viridis")
        level_contour(ax, X, Y, np.where(inside, R, np.nan), opts["level"], colors=["w"], linewidths=1.2)
        draw_footprint(ax, mech)
        legend_proxy(ax, [(f"r_f = {fmt(opts['level'])} N", dict(color="w", lw=1.2))], loc="lower left")
        fig.colorbar(im, ax=ax, label="r_f (N)", shrink=0.8)
        frac = float(np.count_nonzero((R > opts["level"]) & inside) / max(np.count_nonzero(inside), 1))
        ax.set_title(f"{label}: mean r_f {np.mean(R[inside]):.3f} N, r_f > {fmt(opts['level'])} N on {frac:.1%}",
                     fontsize=9)
        summary[f"{label}: fraction with r_f > {fmt(opts['level'])} N"] = round(frac, 4)
    suptitle(fig, f"r_f maps: loop {describe(loop)}, f_min = {fmt(opts['f_min'])} N; spool "
                 f"[{fmt(opts['f_min'])}, {fmt(opts['f_max_spool'])}] N")
    return Result("rf_maps", "Sec. 5.2 (r_f maps)", "r_f maps", fig,
                  {"x": grid.axes[0], "y": grid.axes[1], "loop_rf": rl, "spool_rf": rs},
                  {"rf": long_table(grid.axes, ["x_m", "y_m"], loop_rf_N=rl, spool_rf_N=rs)}, summary)


@analysis("rf_contours", "Fig. 5.8", 5,
          "force-feasible workspace r_f > 0.6 of the loop (f_o = 2, k = -1) and spool mechanisms for several f_min",
          ["planar_symmetric"], thesis={"preload": 2.0, "stiffness": -1.0},
          options=[Option("f_min", "0,0.05,0.1", "minimum cable forces of the panels, N", "floats", minimum=0.0),
                   Option("f_max", 1.0, "cable force ceiling, N", minimum=0.0),
                   Option("level", 0.6, "r_f threshold f_p, N", minimum=0.0),
                   Option("grid", 101, "grid points per side", "int", minimum=5)],
          quick={"grid": 15, "f_min": "0.1"})
def rf_contours(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    loop, spool = spec.load(), _spool(spec)
    grid = footprint_grid(loop, opts["grid"])
    X, Y = np.meshgrid(*grid.axes, indexing="ij")
    inside = grid.reshape(grid.inside)
    fig, axes = new_figure(len(opts["f_min"]), 1)
    progress.total = len(opts["f_min"])
    data: dict[str, Any] = {"x": grid.axes[0], "y": grid.axes[1], "cases": []}
    rows, summary = [], {}
    for ax, f_min in zip(axes, opts["f_min"]):
        rl = rf_map(loop, grid, f_min, opts["f_max"])
        rs = rf_map(spool, grid, f_min, opts["f_max"])
        draw_footprint(ax, loop)
        level_contour(ax, X, Y, np.where(inside, rl, np.nan), opts["level"], colors=["C0"], linewidths=1.6)
        level_contour(ax, X, Y, np.where(inside, rs, np.nan), opts["level"], colors=["C1"], linewidths=1.6,
                      linestyles="--")
        fl = float(np.count_nonzero((rl > opts["level"]) & inside) / np.count_nonzero(inside))
        fs = float(np.count_nonzero((rs > opts["level"]) & inside) / np.count_nonzero(inside))
        legend_proxy(ax, [(f"loop r_f = {fmt(opts['level'])} N ({fl:.1%} inside)", dict(color="C0", lw=1.6)),
                          (f"spool r_f = {fmt(opts['level'])} N ({fs:.1%})", dict(color="C1", lw=1.6, ls="--"))],
                     loc="lower left")
        ax.set_title(f"f_min = {fmt(f_min)} N, f_max = {fmt(opts['f_max'])} N", fontsize=9)
        data["cases"].append({"f_min": f_min, "loop_rf": rl, "spool_rf": rs, "loop_fraction": fl, "spool_fraction": fs})
        summary[f"fraction r_f > {fmt(opts['level'])} (loop, spool) at f_min = {fmt(f_min)}"] = (round(fl, 4), round(fs, 4))
        rows.append([f_min, fl, fs])
        progress.update()
    suptitle(fig, f"Force-feasible workspace r_f > {fmt(opts['level'])} N (Fig. 5.8): loop {describe(loop)} (solid), "
                 "4-spool (dashed)")
    return Result("rf_contours", "Fig. 5.8", "Force-feasible workspaces", fig, data,
                  {"fractions": (["f_min_N", "loop_fraction", "spool_fraction"], rows)}, summary)


@analysis("rf_volumes", "Figs. 5.9, 5.10", 5,
          "3-D force-feasible workspace r_f > 0.4 of the spatial loop and 6-spool mechanisms, with volumes",
          ["spatial_symmetric"], thesis=LOOP,
          options=[Option("level", 0.4, "r_f threshold f_p, N", minimum=0.0),
                   Option("f_min", 0.0, "minimum cable force, N", minimum=0.0),
                   Option("f_max_spool", 1.0, "spool cable force ceiling, N", minimum=0.0),
                   Option("n_theta", 30, "polar-angle rays", "int", minimum=2),
                   Option("n_phi", 60, "azimuth rays", "int", minimum=3)],
          quick={"n_theta": 5, "n_phi": 8})
def rf_volumes(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    loop, spool = spec.load(), _spool(spec)
    sg = sphere_grid(opts["n_theta"], opts["n_phi"])
    a = float(loop.circumradius)
    fig, axes = new_figure(2, 1, size=(5.0, 5.0), projection="3d")
    progress.total = 2
    data: dict[str, Any] = {"theta": sg.theta, "phi": sg.phi}
    summary = {}
    rows = []
    from matplotlib import cm
    for ax, mech, f_max, label in ((axes[0], loop, None, "loop"), (axes[1], spool, opts["f_max_spool"], "6-spool")):
        radii = radial_boundary(mech, sg.directions, rf_predicate(mech, opts["level"], opts["f_min"], f_max))
        vol = star_volume(radii, sg.weights)
        R = radii.reshape(sg.shape)
        pts = (radii[:, None] * sg.directions).reshape(sg.shape + (3,))
        pts = np.concatenate([pts, pts[:, :1]], axis=1)
        Rc = np.concatenate([R, R[:, :1]], axis=1)
        ax.plot_surface(pts[..., 0], pts[..., 1], pts[..., 2], facecolors=cm.viridis(Rc / a), linewidth=0.2,
                        edgecolor="0.3", alpha=0.85, shade=False)
        draw_octahedron(ax, mech)
        ax.set_title(f"{label}: r_f > {fmt(opts['level'])} N, volume {vol:.4g} m^3 "
                     f"({vol / (4 / 3 * a**3):.1%} of the octahedron)", fontsize=9)
        data[label] = {"radii": R, "volume": vol}
        summary[f"{label} volume (m^3)"] = round(vol, 5)
        rows += [[label, t, p, R[i, j]] for i, t in enumerate(sg.theta) for j, p in enumerate(sg.phi)]
        progress.update()
    suptitle(fig, f"Force-feasible volumes (Figs. 5.9, 5.10): loop {describe(loop)}, f_max = f_s/2 - f_min; spool "
                 f"[{fmt(opts['f_min'])}, {fmt(opts['f_max_spool'])}] N")
    return Result("rf_volumes", "Figs. 5.9, 5.10", "Force-feasible volumes", fig, data,
                  {"radii": (["mechanism", "theta_rad", "phi_rad", "radius_m"], rows)}, summary)


@analysis("mean_rf", "Fig. 5.7", 5,
          "mean r_f over the disks of radius 0.9 r and 0.8 r against kr/f_o in [-sqrt2, sqrt2] (f_o = 2, f_min = 0)",
          ["planar_symmetric"], thesis=LOOP,
          options=[Option("rho", "0.9,0.8", "disk radii rho (x r)", "floats", minimum=0.0),
                   Option("points", 21, "kr/f_o samples", "int", minimum=2),
                   Option("f_min", 0.0, "minimum cable force, N", minimum=0.0),
                   Option("scheme", "polar", "disk sampling scheme (area-weighted, or the Sec. 5.3.1 table's "
                          "unweighted polar grid)", "str", choices=("polar", "grid", "random", "unweighted_polar")),
                   Option("n", 48, "disk sampling resolution", "int", minimum=1)],
          quick={"points": 3, "n": 8, "rho": "0.9"})
def mean_rf(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    base = spec.load()
    fo, r = float(base.config["preload"]), float(base.size)
    ds = np.linspace(-math.sqrt(2), math.sqrt(2), opts["points"])
    spool = _spool(spec)
    fig, axes = new_figure(1, 1, size=(6.0, 4.4))
    ax = axes[0]
    progress.total = len(opts["rho"])
    data: dict[str, Any] = {"kr_fo": ds, "curves": []}
    rows = []
    for i, rho in enumerate(opts["rho"]):
        vals = np.array([disk_average_rf(spec.load(stiffness=d * fo / r), rho * r, opts["f_min"], None,
                                         opts["scheme"], opts["n"]) for d in ds])
        ref = disk_average_rf(spool, rho * r, opts["f_min"], float(spool.config["max_tension"]), opts["scheme"], opts["n"])
        ax.plot(ds, vals, "o-", color=f"C{i}", ms=3, label=f"loop, disk rho = {fmt(rho)}")
        ax.axhline(ref, color=f"C{i}", ls="--", lw=0.8, label=f"4-spool, rho = {fmt(rho)}: {ref:.4f} N")
        data["curves"].append({"rho": rho, "mean_rf": vals, "spool_mean_rf": ref})
        rows += [[rho, d, v, ref] for d, v in zip(ds, vals)]
        progress.update()
    ax.set_xlabel("kr/f_o")
    ax.set_ylabel("mean r_f over the disk (N)")
    ax.legend(fontsize=7)
    ax.set_title(f"{describe(base, ('preload',))}, f_min = {fmt(opts['f_min'])} N, f_max = f_s/2 - f_min, "
                 f"{opts['scheme']} sampling n = {opts['n']}", fontsize=8)
    suptitle(fig, "Mean r_f against the spring parameter kr/f_o (Fig. 5.7)")
    return Result("mean_rf", "Fig. 5.7", "Mean r_f against kr/f_o", fig, data,
                  {"mean_rf": (["rho", "kr_fo", "loop_mean_rf_N", "spool_mean_rf_N"], rows)},
                  {f"best kr/f_o (rho = {fmt(c['rho'])})": round(float(ds[int(np.argmax(c['mean_rf']))]), 4)
                   for c in data["curves"]})


def sec5_3_1_values(spec: MechSpec | None = None, scheme: str = "polar", n: int = 64, f_min: float = 0.1,
                    angles: int = 36) -> dict:
    """The project's values for the table of Sec. 5.3.1: r = 1, f_min = 0.1; spool cables in
    [f_min, 1]; spring-loaded f_o = 2 f_m,max = 2, k = 0, f_max = f_s/2 - f_min. With
    ``SEC5_3_1_SCHEME`` (unweighted polar grid) they reproduce the print within 0.4-1.8 %; the
    area-weighted schemes give the physically meaningful means, 9-21 % lower."""
    from .core import THESIS_UNIT
    spec = spec or MechSpec("planar_symmetric", {**THESIS_UNIT["planar_symmetric"], **LOOP})
    loop, spool = spec.load(), _spool(spec)
    r = float(loop.size)
    out = {}
    for rho in (0.9, 0.8):
        out[("spool", rho)] = disk_average_rf(spool, rho * r, f_min, float(spool.config["max_tension"]), scheme, n,
                                              angles=angles)
        out[("spring-loaded", rho)] = disk_average_rf(loop, rho * r, f_min, None, scheme, n, angles=angles)
    return out


@analysis("rf_table", "Sec. 5.3.1 (table)", 5,
          "mean r_f over the disks rho = 0.9, 0.8 for the spool and spring-loaded mechanisms (f_min = 0.1): the printed "
          "table reproduced by an unweighted polar grid, beside the area-weighted means", ["planar_symmetric"],
          thesis=LOOP,
          options=[Option("n", 64, "resolution of the area-weighted schemes", "int", minimum=1),
                   Option("radii", 10, "radii of the unweighted polar grid (0 to rho r)", "int", minimum=2),
                   Option("angles", 36, "angles of the unweighted polar grid", "int", minimum=1),
                   Option("f_min", 0.1, "minimum cable force, N", minimum=0.0)],
          quick={"n": 8})
def rf_table(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    schemes = ("unweighted_polar", "polar", "grid", "random")
    progress.total = len(schemes)
    values = {}
    for s in schemes:
        n = opts["radii"] if s == "unweighted_polar" else opts["n"]
        values[s] = sec5_3_1_values(spec, s, n, opts["f_min"], opts["angles"])
        progress.update()
    keys = list(SEC5_3_1)
    fig, axes = new_figure(1, 1, size=(7.4, 4.4))
    ax = axes[0]
    x = np.arange(len(keys))
    w = 0.16
    ax.bar(x - 2 * w, [SEC5_3_1[k] for k in keys], w, color="0.6", label="thesis (Sec. 5.3.1)")
    label = {"unweighted_polar": f"unweighted polar grid {opts['radii']} x {opts['angles']} (reproduces the print)",
             "polar": "area-weighted, polar rings", "grid": "area-weighted, Cartesian grid",
             "random": "area-weighted, random"}
    for i, s in enumerate(schemes):
        ax.bar(x + (i - 1) * w, [values[s][k] for k in keys], w, color=f"C{i}", label=label[s])
    ax.set_xticks(x, [f"{m}\nrho = {fmt(rho)}" for m, rho in keys])
    ax.set_ylabel("mean r_f over the disk (N)")
    ax.legend(fontsize=7)
    loop = spec.load()
    import textwrap
    residual = {k: values["unweighted_polar"][k] - SEC5_3_1[k] for k in keys}
    worst = max(abs(v) / SEC5_3_1[k] for k, v in residual.items())
    ax.set_title("\n".join(textwrap.wrap(
        f"loop {describe(loop)}, f_min = {fmt(opts['f_min'])} N, f_max = f_s/2 - f_min; spool [{fmt(opts['f_min'])}, 1] "
        f"N. The print is an unweighted mean over a polar grid (residual at most {worst:.1%}); the area-weighted "
        "means are the physically meaningful ones.", 110)), fontsize=8)
    suptitle(fig, "Mean r_f over a disk (table of Sec. 5.3.1)")
    rows = [[m, rho, SEC5_3_1[(m, rho)]] + [values[s][(m, rho)] for s in schemes] + [residual[(m, rho)]]
            for m, rho in keys]
    return Result("rf_table", "Sec. 5.3.1 (table)", "Mean r_f table", fig,
                  {"thesis": {f"{m} {rho}": v for (m, rho), v in SEC5_3_1.items()},
                   "project": {s: {f"{m} {rho}": v for (m, rho), v in values[s].items()} for s in schemes}},
                  {"table": (["mechanism", "rho", "thesis"] + [f"project_{s}" for s in schemes]
                             + ["residual_unweighted_polar"], rows)},
                  {f"{m} rho = {fmt(rho)} (thesis, unweighted polar, area-weighted polar)":
                   (SEC5_3_1[(m, rho)], round(values["unweighted_polar"][(m, rho)], 4),
                    round(values["polar"][(m, rho)], 4)) for m, rho in keys},
                  [f"The printed table is reproduced by an unweighted polar grid ({opts['radii']} radii from 0 to "
                   f"rho r x {opts['angles']} angles), within {worst:.1%}; it over-weights the centre, where r_f is "
                   "largest. The area-weighted means (polar rings, grid, random) agree with each other and are "
                   "9-21 % lower."])
