"""Chapter 4: workspace of the spatial spring-loaded mechanism (Figs. 4.4-4.13)."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import closed_forms as cf
from ..analysis import boundary_along, plane_grid
from ..analysis.cables import cable_boundary_along
from ..analysis.radial import radial_boundary, sphere_grid, star_volume, workspace_predicate
from .ch3 import stiffness_case
from .core import (analysis, catch, describe, draw_octahedron, draw_section, fmt, MechSpec, new_figure, Option, Result,
                   suptitle)
from .maps import workspace_panel
from .progress import Progress

AXES = {"x": 0, "y": 1, "z": 2}
PLANE = Option("plane", "x", "normal of the section plane", "str", choices=("x", "y", "z"))
OFFSET = Option("offset", 0.0, "position of the section plane along its normal, m")
GRID = Option("grid", 121, "grid points per side of the section", "int", minimum=5)


def qs_case(base: Any, qs: float) -> dict[str, float]:
    """q_s = k/f_o (at a = 1: ka/f_o); inf means f_o = 0 (the stiffness-only case of Fig. 4.6)."""
    return stiffness_case(base, qs)


def qs_label(qs: float) -> str:
    return "f_o = 0 (stiffness only)" if math.isinf(qs) else f"q_s = k a/f_o = {fmt(qs)}"


@analysis("spatial_sections", "Figs. 4.5, 4.6", 4,
          "plane section of the spatial workspace with the boundaries det(A_i) = 0, det(B_i) = 0 (f_ai, f_bi = 0): "
          "preload only and stiffness only", ["spatial_symmetric"],
          options=[Option("qs", "0,inf", "q_s = ka/f_o of the panels (inf: f_o = 0)", "floats", allow_inf=True),
                   PLANE, OFFSET, GRID],
          quick={"grid": 15})
def spatial_sections(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    base = spec.load()
    axis = AXES[opts["plane"]]
    qss = opts["qs"]
    fig, axes = new_figure(len(qss), 1)
    progress.total = len(qss)
    data: dict[str, Any] = {"plane": opts["plane"], "offset": opts["offset"], "cases": []}
    rows, summary = [], {}
    for ax, qs in zip(axes, qss):
        mech = spec.load(**qs_case(base, qs))
        grid = plane_grid(mech, axis, opts["offset"], opts["grid"])
        draw_section(ax, mech, axis, opts["offset"])
        panel = workspace_panel(ax, mech, grid)
        ax.set_title(f"{qs_label(qs)}, plane {opts['plane']} = {fmt(opts['offset'])} m\n{describe(mech)}", fontsize=9)
        data["cases"].append({"qs": qs, "fraction": panel["fraction"], "workspace": panel["workspace"],
                              "tensions": panel["tensions"], "boundaries": panel["boundaries"]})
        summary[f"section fraction ({qs_label(qs)})"] = round(panel["fraction"], 4)
        rows.append([qs, opts["plane"], opts["offset"], panel["fraction"], " ".join(panel["boundaries"])])
        progress.update()
    data["u"], data["v"] = grid.axes
    suptitle(fig, f"Spatial workspace section (Figs. 4.5, 4.6), {base.name}, f_e = 0")
    return Result("spatial_sections", "Figs. 4.5, 4.6", "Spatial workspace sections", fig, data,
                  {"sections": (["qs", "plane", "offset_m", "fraction", "bounding_cables"], rows)}, summary)


@analysis("spatial_sections_force", "Fig. 4.11", 4,
          "xy section of the spatial workspace under a force box |f_e,j| <= q_f f_o (q_f = 0 dashed)",
          ["spatial_symmetric"],
          options=[Option("qf", "0.1,0.2", "force ratios q_f of the panels", "floats", minimum=0.0),
                   Option("qs", 0.0, "q_s = ka/f_o"), Option("plane", "z", "normal of the section plane", "str",
                                                             choices=("x", "y", "z")), OFFSET, GRID],
          quick={"grid": 15, "qf": "0.1"})
def spatial_sections_force(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    base = spec.load()
    axis = AXES[opts["plane"]]
    fo = float(base.config["preload"])
    fig, axes = new_figure(len(opts["qf"]), 1)
    progress.total = len(opts["qf"])
    data: dict[str, Any] = {"plane": opts["plane"], "qs": opts["qs"], "cases": []}
    rows, summary = [], {}
    mech = spec.load(**qs_case(base, opts["qs"]))
    for ax, qf in zip(axes, opts["qf"]):
        grid = plane_grid(mech, axis, opts["offset"], opts["grid"])
        draw_section(ax, mech, axis, opts["offset"])
        workspace_panel(ax, mech, grid, shade_it=False, linestyle="--", lw=0.8, legend=False)
        panel = workspace_panel(ax, mech, grid, f_ext_box=qf * fo)
        x_lim = -boundary_along(mech, [-1.0, 0.0, 0.0], f_ext_box=qf * fo)
        ax.set_title(f"q_f = {fmt(qf)} (|f_e,j| <= {fmt(qf * fo)} N), {qs_label(opts['qs'])}\n{describe(mech)}; "
                     "dashed: q_f = 0", fontsize=8)
        data["cases"].append({"qf": qf, "fraction": panel["fraction"], "workspace": panel["workspace"],
                              "tensions": panel["tensions"], "x_lim": x_lim})
        summary[f"x_lim at q_f = {fmt(qf)} (m)"] = round(x_lim, 6)
        rows.append([qf, panel["fraction"], x_lim])
        progress.update()
    data["u"], data["v"] = grid.axes
    suptitle(fig, f"Spatial workspace under an external-force box (Fig. 4.11), {base.name}")
    return Result("spatial_sections_force", "Fig. 4.11", "Spatial sections with a force box", fig, data,
                  {"sections": (["qf", "fraction", "x_lim_m"], rows)}, summary)


@analysis("spatial_workspace_3d", "Figs. 4.4, 4.8, 4.13", 4,
          "3-D workspace boundary by radial bisection, with its volume: (q_s, q_f) = (0, 0), (-2, 0), (-2, 0.1)",
          ["spatial_symmetric"],
          options=[Option("qs", "0,-2,-2", "q_s = ka/f_o of each panel", "floats"),
                   Option("qf", "0,0,0.1", "q_f of each panel (paired with --qs)", "floats", minimum=0.0),
                   Option("n_theta", 36, "polar-angle rays", "int", minimum=2),
                   Option("n_phi", 72, "azimuth rays", "int", minimum=3)],
          quick={"n_theta": 6, "n_phi": 8, "qs": "0,-2", "qf": "0,0.1"})
def spatial_workspace_3d(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    from ..errors import InputError
    if len(opts["qs"]) != len(opts["qf"]):
        raise InputError(f"--qs and --qf must have the same length, got {len(opts['qs'])} and {len(opts['qf'])}")
    base = spec.load()
    fo, a = float(base.config["preload"]), float(base.circumradius)
    sg = sphere_grid(opts["n_theta"], opts["n_phi"])
    n = len(opts["qs"])
    fig, axes = new_figure(n, 1, size=(4.6, 4.6), projection="3d")
    progress.total = n
    data: dict[str, Any] = {"theta": sg.theta, "phi": sg.phi, "cases": []}
    rows, summary = [], {}
    oct_volume = 4.0 / 3.0 * a**3
    for ax, qs, qf in zip(axes, opts["qs"], opts["qf"]):
        mech = spec.load(**qs_case(base, qs))
        box = qf * fo if qf > 0 else None
        radii = radial_boundary(mech, sg.directions, workspace_predicate(mech, box))
        vol = star_volume(radii, sg.weights)
        R = radii.reshape(sg.shape)
        pts = (radii[:, None] * sg.directions).reshape(sg.shape + (3,))
        pts = np.concatenate([pts, pts[:, :1]], axis=1)  # close the azimuth seam
        Rc = np.concatenate([R, R[:, :1]], axis=1)
        from matplotlib import cm
        colors = cm.viridis(Rc / max(a, 1e-12))
        ax.plot_surface(pts[..., 0], pts[..., 1], pts[..., 2], facecolors=colors, linewidth=0.2, edgecolor="0.3",
                        alpha=0.85, shade=False)
        draw_octahedron(ax, mech)
        ax.set_title(f"{qs_label(qs)}, q_f = {fmt(qf)}\nvolume {vol:.4g} m^3 = {vol / oct_volume:.1%} of the octahedron",
                     fontsize=9)
        data["cases"].append({"qs": qs, "qf": qf, "radii": R, "volume": vol, "fraction": vol / oct_volume})
        summary[f"volume fraction (q_s = {fmt(qs)}, q_f = {fmt(qf)})"] = round(vol / oct_volume, 4)
        rows += [[qs, qf, t, p, R[i, j]] for i, t in enumerate(sg.theta) for j, p in enumerate(sg.phi)]
        progress.update()
    suptitle(fig, f"3-D workspace boundary (Figs. 4.4, 4.8, 4.13), {describe(base, ('preload',))}, "
                 f"{sg.directions.shape[0]} rays; colour = distance from the centre / a")
    return Result("spatial_workspace_3d", "Figs. 4.4, 4.8, 4.13", "3-D workspace boundary", fig, data,
                  {"radii": (["qs", "qf", "theta_rad", "phi_rad", "radius_m"], rows)}, summary)


def _axis_points(spec: MechSpec, base: Any, values: np.ndarray, case: Any, box: Any) -> np.ndarray:
    out = []
    for v in values:
        mech = spec.load(**case(v))
        out.append(-boundary_along(mech, [-1.0, 0.0, 0.0], f_ext_box=box(v)))
    return np.array(out)


@analysis("xlim_qs", "Fig. 4.7", 4,
          "boundary x_lim on the negative x semi-axis against q_s = k/f_o (Eq. 4.32, corrected numerator), with the model",
          ["spatial_symmetric"],
          options=[Option("points", 12, "model points", "int", minimum=2)], quick={"points": 3})
def xlim_qs(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    base = spec.load()
    a, fo = float(base.circumradius), float(base.config["preload"])
    xs = np.linspace(-0.999, -0.58, 400)
    qs = np.array([cf.eq4_32_qs(x) for x in xs])
    q_min = float(qs.min())
    q_pts = np.linspace(-2.5, 3.0, opts["points"])
    progress.total = 1
    x_pts = _axis_points(spec, base, q_pts, lambda q: {"stiffness": q * fo / a}, lambda q: None) / a
    progress.update()
    fig, axes = new_figure(1, 1, size=(6.0, 4.4))
    ax = axes[0]
    ax.plot(qs, xs, "-", color="C0", label="Eq. 4.32 (numerator read sqrt(x^2+1) + 2x)")
    ax.plot(q_pts, x_pts, "o", color="C0", mfc="none", label="model (boundary_along)")
    ax.plot([0.0], [cf.eq4_23_x_lim(1.0)], "o", color="red", label="q_s = 0: x_lim = -a/sqrt3")
    ax.axvline(q_min, color="0.5", ls=":", label=f"whole axis for q_s < {q_min:.6f}")
    ax.set_xlabel("q_s = k a/f_o")
    ax.set_ylabel("x_lim / a")
    ax.set_xlim(-3, 3.2)
    ax.legend(fontsize=7)
    ax.set_title(f"a = {fmt(a)} m, f_o = {fmt(fo)} N, f_e = 0", fontsize=9)
    suptitle(fig, "Boundary on the negative x semi-axis against q_s (Fig. 4.7)")
    return Result("xlim_qs", "Fig. 4.7", "x_lim against q_s", fig,
                  {"x_lim": xs, "qs": qs, "qs_points": q_pts, "model_x_lim": x_pts, "qs_threshold": q_min},
                  {"points": (["qs", "x_lim_over_a_model"], [[q, x] for q, x in zip(q_pts, x_pts)])},
                  {"q_s threshold (whole axis)": round(q_min, 6), "x_lim at q_s = 0": round(cf.eq4_23_x_lim(1.0), 6)})


@analysis("xlim_qf", "Figs. 4.9, 4.10", 4,
          "axis boundaries against the force ratio q_f, k = 0: x axis (Eq. 4.39) and the f_b1 boundary on the z axis (4.41)",
          ["spatial_symmetric"],
          options=[Option("points", 12, "model points", "int", minimum=2)], quick={"points": 3})
def xlim_qf(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    base = spec.load(stiffness=0.0)
    a, fo = float(base.circumradius), float(base.config["preload"])
    qf = np.linspace(0.0, 0.49, 300)
    x_cf = np.array([cf.eq4_39_x_lim(q, a) for q in qf])
    q_pts = np.linspace(0.0, 0.45, opts["points"])
    progress.total = 2
    x_pts = np.array([-boundary_along(base, [-1.0, 0.0, 0.0], f_ext_box=q * fo) for q in q_pts])
    progress.update()
    q_z = np.linspace(0.36, 0.49, opts["points"])
    z_pts = np.array([catch(lambda: cable_boundary_along(base, [0.0, 0.0, 1.0], "b1", f_ext_box=q * fo)) for q in q_z])
    progress.update()
    fig, axes = new_figure(2, 1, size=(4.8, 4.0))
    ax = axes[0]
    ax.plot(qf, x_cf / a, "-", label="Eq. 4.39")
    ax.plot(q_pts, x_pts / a, "o", mfc="none", color="C0", label="model (boundary_along)")
    ax.set_xlabel("q_f (|f_e,j| <= q_f f_o)")
    ax.set_ylabel("x_lim / a")
    ax.set_title(f"(a) negative x semi-axis, Fig. 4.9; a = {fmt(a)} m, f_o = {fmt(fo)} N", fontsize=8)
    ax.legend(fontsize=7)
    ax = axes[1]
    ax.plot(q_z, z_pts / a, "o-", color="C1", mfc="none", label="model: f_b1 = 0 on the z axis")
    ax.axvline(1 / (2 * math.sqrt(2)), color="0.5", ls=":", label="q_f = 1/(2 sqrt2): z_lim = a")
    ax.set_xlabel("q_f")
    ax.set_ylabel("z_lim / a (f_b1 boundary)")
    ax.set_xlim(0.3, 0.5)
    ax.set_title("(b) z axis, Fig. 4.10: inside the octahedron only for q_f > 1/(2 sqrt2)", fontsize=8)
    ax.legend(fontsize=7)
    suptitle(fig, "Axis boundaries against the external-force ratio q_f, k = 0 (Figs. 4.9, 4.10)")
    return Result("xlim_qf", "Figs. 4.9, 4.10", "Axis boundaries against q_f", fig,
                  {"qf": qf, "eq4_39_x_lim": x_cf, "qf_points": q_pts, "model_x_lim": x_pts, "qf_z": q_z,
                   "model_z_lim_b1": z_pts},
                  {"x_axis": (["qf", "x_lim_model_m", "x_lim_eq4_39_m"],
                              [[q, x, cf.eq4_39_x_lim(q, a)] for q, x in zip(q_pts, x_pts)]),
                   "z_axis": (["qf", "z_lim_b1_model_m"], [[q, z] for q, z in zip(q_z, z_pts)])}, {})


@analysis("xlim_qs_qf", "Fig. 4.12", 4,
          "boundary on the negative x semi-axis against q_s for q_f = 0, 0.1, 0.2 (Eq. 4.45 corrected), with the model",
          ["spatial_symmetric"],
          options=[Option("qf", "0,0.1,0.2", "force ratios q_f", "floats", minimum=0.0),
                   Option("points", 8, "model points per curve", "int", minimum=2)],
          quick={"qf": "0.1", "points": 3})
def xlim_qs_qf(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    base = spec.load()
    a, fo = float(base.circumradius), float(base.config["preload"])
    xs = np.linspace(-0.999, -0.02, 400)
    fig, axes = new_figure(1, 1, size=(6.0, 4.4))
    ax = axes[0]
    data: dict[str, Any] = {"curves": []}
    rows = []
    progress.total = len(opts["qf"])
    for i, qf in enumerate(opts["qf"]):
        qs = np.array([cf.eq4_45_qs(x, qf) for x in xs])
        ok = np.abs(qs) < 8
        ax.plot(np.where(ok, qs, np.nan), xs, "-", color=f"C{i}", label=f"Eq. 4.45, q_f = {fmt(qf)}")
        q_pts = np.linspace(-2.5, 2.5, opts["points"])
        x_pts = _axis_points(spec, base, q_pts, lambda q: {"stiffness": q * fo / a},
                             lambda q: qf * fo if qf > 0 else None) / a
        ax.plot(q_pts, x_pts, "o", color=f"C{i}", mfc="none")
        data["curves"].append({"qf": qf, "x_lim": xs, "qs": qs, "qs_points": q_pts, "model_x_lim": x_pts})
        rows += [[qf, q, x] for q, x in zip(q_pts, x_pts)]
        progress.update()
    ax.plot([], [], "ko", mfc="none", label="model (boundary_along)")
    ax.set_xlabel("q_s = k a/f_o")
    ax.set_ylabel("x_lim / a")
    ax.set_xlim(-3, 3)
    ax.set_ylim(-1.02, 0.02)
    ax.legend(fontsize=7)
    ax.set_title(f"a = {fmt(a)} m, f_o = {fmt(fo)} N, force box |f_e,j| <= q_f f_o", fontsize=9)
    suptitle(fig, "Boundary on the negative x semi-axis against q_s and q_f (Fig. 4.12)")
    return Result("xlim_qs_qf", "Fig. 4.12", "x_lim against q_s and q_f", fig, data,
                  {"points": (["qf", "qs", "x_lim_over_a_model"], rows)}, {})
