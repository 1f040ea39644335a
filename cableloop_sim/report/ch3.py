"""Chapter 3: workspaces of the planar spring-loaded mechanisms (Figs. 3.2, 3.8-3.10, 3.14-3.19)."""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.optimize import brentq

from .. import closed_forms as cf
from ..analysis import boundary_along, footprint_grid
from ..mechanism import Mechanism
from .core import SQRT2, analysis, catch, describe, draw_footprint, fmt, MechSpec, new_figure, Option, Result, suptitle
from .maps import workspace_panel
from .progress import Progress

GRID = Option("grid", 101, "grid points per side of the footprint", "int", minimum=5)


def stiffness_case(base: Mechanism, d: float) -> dict[str, float]:
    """Overrides for kr/f_o = d at the base mechanism's f_o and r; d = inf means f_o = 0 (k = 1 N/m
    per unit of the base f_o/r)."""
    fo = float(base.config["preload"])
    r = float(base.size)
    if math.isinf(d):
        return {"preload": 0.0, "stiffness": (fo if fo > 0 else 1.0) / r * (1 if d > 0 else -1)}
    return {"stiffness": d * fo / r}


def case_label(d: float) -> str:
    return "f_o = 0" if math.isinf(d) else f"kr/f_o = {fmt(d)}"


def _workspace_cases(spec: MechSpec, opts: dict[str, Any], progress: Progress, name: str, ref: str,
                     cables: list[str] | None, what: str, marks: Any = None) -> Result:
    base = spec.load()
    ratios = opts["kr_fo"]
    n = len(ratios)
    ncols = 2 if n == 4 else min(n, 3)
    nrows = int(math.ceil(n / ncols))
    fig, axes = new_figure(ncols, nrows)
    progress.total = n
    data: dict[str, Any] = {"kr_fo": ratios, "cases": []}
    rows = []
    summary = {}
    for i, d in enumerate(ratios):
        mech = spec.load(**stiffness_case(base, d))
        grid = footprint_grid(mech, opts["grid"])
        ax = axes[i]
        draw_footprint(ax, mech)
        panel = workspace_panel(ax, mech, grid, cables=cables)
        if marks is not None:
            marks(ax, mech, d)
        ax.set_title(f"{case_label(d)}\n{describe(mech)}", fontsize=9)
        data["cases"].append({"kr_fo": d, "preload": float(mech.config["preload"]),
                              "stiffness": float(mech.config["stiffness"]), "fraction": panel["fraction"],
                              "workspace": panel["workspace"], "tensions": panel["tensions"],
                              "removed_fraction": panel["removed_fraction"]})
        summary[f"workspace fraction ({case_label(d)})"] = round(panel["fraction"], 4)
        X, Y = np.meshgrid(*grid.axes, indexing="ij")
        binding = panel["binding"].ravel()
        for j in range(X.size):
            if grid.inside[j]:
                rows.append([d, X.ravel()[j], Y.ravel()[j], bool(panel["workspace"].ravel()[j]), binding[j]]
                            + [panel["tensions"][c].ravel()[j] for c in (cables or mech.cable_names)])
        progress.update()
    for ax in axes[n:]:
        ax.set_visible(False)
    data["x"], data["y"] = grid.axes
    suptitle(fig, f"{what} ({ref}), {base.name}, f_ext = 0, grid {opts['grid']}x{opts['grid']}")
    header = ["kr_fo", "x_m", "y_m", "in_workspace", "limit"] + [f"tension_{c}_N" for c in (cables or base.cable_names)]
    return Result(name, ref, what, fig, data, {"maps": (header, rows)}, summary)


@analysis("workspace_simple_spool", "Fig. 3.2", 3,
          "static workspace of the simple two-spool, two-spring concept of Fig. 3.1(a) for several kr/f_o",
          ["planar_simple_spool"], options=[
              Option("kr_fo", "0,1,-0.5", "kr/f_o of the panels (inf: f_o = 0)", "floats", allow_inf=True), GRID],
          quick={"grid": 15, "kr_fo": "0,1"})
def workspace_simple_spool(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    return _workspace_cases(spec, opts, progress, "workspace_simple_spool", "Fig. 3.2", None,
                            "Workspace of the simple spool + spring concept, spools on A_i, springs on B_i")


def _mark_eq3_20(ax: Any, mech: Mechanism, d: float) -> None:
    x = cf.eq3_20_boundary_x(mech.half_width, mech.half_height)
    ax.plot([x], [0.0], "kx", ms=7, label=f"Eq. 3.20: x = {x:.4f}")


@analysis("workspace_nonsymmetric", "Figs. 3.8-3.10", 3,
          "boundaries f_a1 = 0, f_a2 = 0 of the non-symmetric mechanism for k = 0, f_o = 0 and several kr/f_o",
          ["planar_nonsymmetric"], options=[
              Option("kr_fo", "0,inf,0.5,1,-0.5", "kr/f_o of the panels (inf: f_o = 0)", "floats", allow_inf=True),
              GRID],
          quick={"grid": 15, "kr_fo": "0,-0.5"})
def workspace_nonsymmetric(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    res = _workspace_cases(spec, opts, progress, "workspace_nonsymmetric", "Figs. 3.8-3.10", ["a1", "a2"],
                           "Workspace boundaries defined by f_a1 and f_a2, non-symmetric compliance",
                           marks=_mark_eq3_20)
    base = spec.load()
    res.summary["Eq. 3.20 boundary on y = 0 (m)"] = round(cf.eq3_20_boundary_x(base.half_width, base.half_height), 6)
    return res


@analysis("workspace_symmetric", "Figs. 3.14, 3.15", 3,
          "workspace and the four cable boundaries of the symmetric mechanism for f_o = 0 and kr/f_o = sqrt2, 2, 10",
          ["planar_symmetric"], options=[
              Option("kr_fo", "inf,sqrt2,2,10", "kr/f_o of the panels (inf: f_o = 0, Fig. 3.14)", "floats",
                     allow_inf=True), GRID],
          quick={"grid": 15, "kr_fo": "inf,2"})
def workspace_symmetric(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    return _workspace_cases(spec, opts, progress, "workspace_symmetric", "Figs. 3.14, 3.15", None,
                            "Workspace of the symmetric mechanism")


@analysis("workspace_force_box", "Fig. 3.19", 3,
          "workspace under an external-force box |f_ex|, |f_ey| <= rho f_o at kr/f_o = sqrt2, k = 0 dashed",
          ["planar_symmetric"], options=[
              Option("kr_fo", "sqrt2", "kr/f_o", "float"),
              Option("rho", "0.1,0.2", "force ratios rho of the panels", "floats", minimum=0.0), GRID],
          quick={"grid": 15, "rho": "0.1"})
def workspace_force_box(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    base = spec.load()
    fo, r = float(base.config["preload"]), float(base.size)
    d = opts["kr_fo"]
    rhos = opts["rho"]
    fig, axes = new_figure(len(rhos), 1)
    progress.total = len(rhos)
    data: dict[str, Any] = {"kr_fo": d, "rho": rhos, "cases": []}
    rows, summary = [], {}
    for ax, rho in zip(axes, rhos):
        mech = spec.load(**stiffness_case(base, d))
        ref = spec.load(stiffness=0.0)
        box = rho * fo
        grid = footprint_grid(mech, opts["grid"])
        draw_footprint(ax, mech)
        workspace_panel(ax, ref, grid, f_ext_box=box, shade_it=False, linestyle="--", lw=0.8, legend=False)
        panel = workspace_panel(ax, mech, grid, f_ext_box=box)
        # the boundary on the diagonal y = x (f_a2 with f_e = rho f_o (1, 1)), numerical and closed form
        f_ext = -rho * fo * np.array([1.0, 1.0])
        t = boundary_along(mech, [1.0, 1.0], f_ext_box=np.stack([f_ext, f_ext]))
        x_num = t / SQRT2
        x_cf = catch(lambda: r * brentq(lambda x: cf.eq3_74_q(x * r, rho, r) * r - d, 1e-6, 1 - 1e-9))
        ax.plot([x_num], [x_num], "ko", ms=5, label=f"diagonal boundary {x_num / r:.6f} r")
        if math.isfinite(x_cf):
            ax.plot([x_cf], [x_cf], "k+", ms=10, label=f"Eq. 3.74 (corrected) {x_cf / r:.6f} r")
        ax.set_title(f"rho = {fmt(rho)}: |f_ex|, |f_ey| <= {fmt(box)} N\n{describe(mech)}; dashed: k = 0", fontsize=9)
        data["cases"].append({"rho": rho, "box_N": box, "fraction": panel["fraction"], "workspace": panel["workspace"],
                              "tensions": panel["tensions"], "diagonal_x_lim": x_num, "eq3_74_x_lim": x_cf})
        summary[f"diagonal x_lim/r at rho = {fmt(rho)}"] = round(x_num / r, 6)
        rows.append([rho, box, panel["fraction"], x_num / r, x_cf / r])
        progress.update()
    data["x"], data["y"] = grid.axes
    suptitle(fig, f"Workspace under an external-force box (Fig. 3.19), {base.name}, kr/f_o = {fmt(d)}")
    return Result("workspace_force_box", "Fig. 3.19", "Workspace with an external-force box", fig, data,
                  {"diagonal": (["rho", "box_N", "workspace_fraction", "x_lim_over_r_numerical",
                                 "x_lim_over_r_eq3_74"], rows)}, summary)


def _diagonal_x_lim(mech: Mechanism, gamma: float, f_dir: np.ndarray, rho: float) -> float:
    """x coordinate of the workspace boundary on y = -gamma x under f_e = rho f_o f_dir."""
    fo = float(mech.config["preload"])
    f_ext = -rho * fo * f_dir
    t = boundary_along(mech, [1.0, -gamma], f_ext_box=np.stack([f_ext, f_ext]))
    return t / math.hypot(1.0, gamma)


@analysis("xlim_rho", "Figs. 3.16, 3.17", 3,
          "diagonal workspace boundary x_lim against the force ratio rho, k = 0: square (3.70) and rectangles (3.71, 3.72)",
          ["planar_symmetric"], options=[
              Option("gamma", "0.5,0.75,1,1.5,2", "rectangle aspect ratios y_b2/x_b2", "floats", minimum=1e-3),
              Option("points", 15, "numerical points per curve", "int", minimum=2)],
          quick={"gamma": "0.5,1", "points": 3})
def xlim_rho(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    base = spec.load()
    r = float(base.half_width)
    fig, axes = new_figure(3, 1, size=(4.4, 3.8))
    gammas = opts["gamma"]
    progress.total = 1 + 2 * len(gammas)
    rho_line = np.linspace(1e-3, SQRT2 / 4, 200)
    x_line = np.array([catch(lambda: cf.eq3_70_x_lim(p)) for p in rho_line])
    rho_pts = np.linspace(0.0, SQRT2 / 4 * 0.98, opts["points"])
    sq = spec.load(stiffness=0.0, half_width=r, half_height=r)
    x_pts = np.array([_diagonal_x_lim(sq, 1.0, np.array([1.0, -1.0]), p) / r for p in rho_pts])
    progress.update()
    ax = axes[0]
    ax.plot(rho_line, np.clip(x_line, None, 1.0), "-", color="C0", label="Eq. 3.70 (x_lim clipped at r)")
    ax.plot(rho_pts, x_pts, "o", color="C0", mfc="none", label="model (boundary_along)")
    ax.axvline((SQRT2 - 1) / 4, color="0.6", ls=":", label="(sqrt2 - 1)/4")
    ax.axvline(SQRT2 / 4, color="0.6", ls="--", label="sqrt2/4")
    ax.set_xlabel("rho = |f_e|/f_o per component (f_e = rho f_o (1, -1))")
    ax.set_ylabel("x_lim / r on y = -x")
    ax.set_title(f"(a) square, k = 0, Fig. 3.16; r = {fmt(r)} m, f_o = {fmt(float(base.config['preload']))} N",
                 fontsize=9)
    ax.legend(fontsize=7)
    data: dict[str, Any] = {"square": {"rho": rho_line, "eq3_70_x_lim": x_line, "rho_points": rho_pts,
                                       "model_x_lim": x_pts}, "rectangles": []}
    rows = [["square", 1.0, "rho(1,-1)", p, x] for p, x in zip(rho_pts, x_pts)]
    rho_r = np.linspace(0.0, 0.45, opts["points"])
    for panel, (label, fdir) in enumerate((("rho f_o (1, -1), Eq. 3.71", lambda g: np.array([1.0, -1.0])),
                                           ("rho f_o (1, -gamma), Eq. 3.72", lambda g: np.array([1.0, -g]))), 1):
        ax = axes[panel]
        for i, g in enumerate(gammas):
            mech = spec.load(stiffness=0.0, half_width=r, half_height=g * r)
            xs = np.array([_diagonal_x_lim(mech, g, fdir(g), p) / r for p in rho_r])
            ax.plot(rho_r, xs, "o-", color=f"C{i}", ms=3, label=f"gamma = {fmt(g)}")
            data["rectangles"].append({"force": label, "gamma": g, "rho": rho_r, "x_lim": xs})
            rows += [["rectangle", g, label, p, x] for p, x in zip(rho_r, xs)]
            progress.update()
        ax.set_xlabel("rho")
        ax.set_ylabel("x_lim / x_b2 on y = -gamma x")
        ax.set_title(f"({'bc'[panel - 1]}) rectangle x_b2 = {fmt(r)} m, y_b2 = gamma x_b2\nf_e = {label}",
                     fontsize=8)
        ax.legend(fontsize=7)
    suptitle(fig, "Diagonal workspace boundary against the external force, k = 0 (Figs. 3.16, 3.17)")
    return Result("xlim_rho", "Figs. 3.16, 3.17", "x_lim against rho", fig, data,
                  {"x_lim": (["layout", "gamma", "force", "rho", "x_lim_over_r"], rows)},
                  {"rho_max (x_lim = 0)": round(cf.eq3_70_rho(0.0), 6),
                   "diagonal starts to shrink at rho": round((SQRT2 - 1) / 4, 6)})


@analysis("xlim_rho_q", "Fig. 3.18", 3,
          "diagonal boundary x_lim against q = k/f_o for several rho, Eq. 3.74 corrected, with the model",
          ["planar_symmetric"], options=[
              Option("rho", "0,0.05,0.1,0.15,0.2,0.25", "force ratios rho", "floats", minimum=0.0),
              Option("q", "-3,-2,-1,0,1,1.414214", "q = k/f_o values for the model points", "floats"),
          ], quick={"rho": "0.1,0.2", "q": "0,1.414214"})
def xlim_rho_q(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    base = spec.load()
    r, fo = float(base.half_width), float(base.config["preload"])
    fig, axes = new_figure(1, 1, size=(6.2, 4.6))
    ax = axes[0]
    xs = np.linspace(0.02, 0.999, 300) * r
    data: dict[str, Any] = {"rho": opts["rho"], "curves": [], "points": []}
    rows = []
    progress.total = len(opts["rho"])
    for i, rho in enumerate(opts["rho"]):
        q = np.array([cf.eq3_74_q(x, rho, r) for x in xs])
        qr = q * r
        ok = np.abs(qr) < 6
        ax.plot(np.where(ok, qr, np.nan), xs / r, "-", color=f"C{i}", label=f"rho = {fmt(rho)}")
        data["curves"].append({"rho": rho, "x_lim": xs, "q_r": qr})
        f_ext = -rho * fo * np.array([1.0, -1.0])
        for qv in opts["q"]:
            mech = spec.load(stiffness=qv * fo / r)
            t = boundary_along(mech, [1.0, -1.0], f_ext_box=np.stack([f_ext, f_ext]))
            x = t / SQRT2 / r
            ax.plot([qv], [x], "o", color=f"C{i}", mfc="none", ms=5)
            data["points"].append({"rho": rho, "kr_fo": qv, "x_lim_over_r": x})
            rows.append([rho, qv, x])
        progress.update()
    ax.plot([], [], "ko", mfc="none", label="model (boundary_along)")
    ax.axvline(SQRT2, color="0.6", ls=":", label="kr/f_o = sqrt2 (Eq. 3.46)")
    ax.set_xlabel("q r = kr/f_o")
    ax.set_ylabel("x_lim / r on y = -x (f_e = rho f_o (1, -1))")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=7)
    ax.set_title(f"Eq. 3.74 corrected (curves) and the model (circles); r = {fmt(r)} m, f_o = {fmt(fo)} N", fontsize=9)
    suptitle(fig, "Diagonal boundary against rho and q = k/f_o (Fig. 3.18)")
    return Result("xlim_rho_q", "Fig. 3.18", "x_lim against rho and q", fig, data,
                  {"points": (["rho", "kr_fo", "x_lim_over_r"], rows)}, {})
