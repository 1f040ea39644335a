"""Chapter 2: the redundantly actuated planar 3-loop mechanism (Figs. 2.2, 2.4, 2.5, 2.7)."""
from __future__ import annotations

from typing import Any

import numpy as np

from ..analysis import footprint_grid
from ..errors import CableloopError
from ..families.three_loop import two_mode_geometry
from ..mechanism import Mechanism
from .core import (analysis, draw_footprint, fmt, legend_proxy, long_table, MechSpec, new_figure, Option, Result,
                   suptitle, zero_contour)
from .maps import shade
from .progress import Progress

THREE_LOOP = ["planar_three_loop", "planar_three_loop_thesis"]
PAIR_EQ = ("2.10", "2.11", "2.12")
PAIRS = ((1, 2), (1, 3), (2, 3))


def _robust(fn: Any, P: np.ndarray, width: int) -> np.ndarray:
    """fn over a batch; poses where the library refuses (out of reach, singular) give NaN rows."""
    out = np.full((P.shape[0], width), np.nan)

    def fill(s: int, Q: np.ndarray) -> None:
        try:
            out[s:s + Q.shape[0]] = np.asarray(fn(Q)).reshape(Q.shape[0], width)
        except CableloopError:
            if Q.shape[0] > 1:
                h = Q.shape[0] // 2
                fill(s, Q[:h])
                fill(s + h, Q[h:])

    if P.shape[0]:
        fill(0, P)
    return out


def draw_guides(ax: Any, mech: Mechanism) -> None:
    """Slider guides: R_i and the direction s_i."""
    scale = 0.12 * mech.footprint.scale
    for i, (R, s) in enumerate(zip(mech.guide_origins, mech.guide_directions)):
        ax.annotate("", R + scale * s, R, arrowprops=dict(arrowstyle="->", color="0.4"))
        ax.plot(*R, "s", color="0.4", ms=3)
        ax.annotate(f"s{i + 1}", R + 1.2 * scale * s, fontsize=7, color="0.3")


@analysis("singularity_loci", "Fig. 2.2", 2,
          "loci of the pairwise determinants (2.10)-(2.12) of J_x, i.e. where two loop pulls u_i, u_j align, and "
          "det(J_x^T J_x) (2.9)", THREE_LOOP,
          options=[Option("grid", 121, "grid points per side", "int", minimum=5)], quick={"grid": 15})
def singularity_loci(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    mech = spec.load()
    grid = footprint_grid(mech, opts["grid"])
    P = grid.points[grid.inside]
    progress.total = 1
    D = _robust(lambda Q: mech.singularity(Q).pair_determinants, P, 3)
    T2 = _robust(lambda Q: mech.singularity(Q).type2, P, 1)[:, 0]
    T1 = _robust(lambda Q: mech.singularity(Q).type1, P, 1)[:, 0]
    progress.update()

    def field(v: np.ndarray) -> np.ndarray:
        full = np.full(grid.points.shape[0], np.nan)
        full[grid.inside] = v
        return grid.reshape(full)

    X, Y = np.meshgrid(*grid.axes, indexing="ij")
    fig, axes = new_figure(2, 2, size=(4.6, 4.2))
    data: dict[str, Any] = {"x": grid.axes[0], "y": grid.axes[1]}
    summary = {}
    for k in range(3):
        ax = axes[k]
        F = field(D[:, k])
        m = float(np.nanmax(np.abs(F))) or 1.0
        im = ax.pcolormesh(X, Y, np.ma.masked_invalid(F), shading="nearest", cmap="RdBu_r", vmin=-m, vmax=m)
        fig.colorbar(im, ax=ax, shrink=0.8, label=f"det[u_{PAIRS[k][0]}; u_{PAIRS[k][1]}]")
        zero_contour(ax, X, Y, F, colors=["k"], linewidths=1.6)
        draw_footprint(ax, mech)
        legend_proxy(ax, [(f"Eq. {PAIR_EQ[k]} = 0", dict(color="k", lw=1.6))], loc="lower left")
        ax.set_title(f"({'abc'[k]}) Eq. ({PAIR_EQ[k]}): rows {PAIRS[k][0]} and {PAIRS[k][1]} of J_x", fontsize=9)
        data[f"eq{PAIR_EQ[k]}"] = F
        summary[f"Eq. {PAIR_EQ[k]}: share of the footprint where it is negative"] = round(
            float(np.nanmean(F < 0)), 4)
    ax = axes[3]
    T = field(T2)
    im = ax.pcolormesh(X, Y, np.ma.masked_invalid(T), shading="nearest", cmap="viridis")
    fig.colorbar(im, ax=ax, shrink=0.8, label="det(J_x^T J_x)")
    for k in range(3):
        zero_contour(ax, X, Y, field(D[:, k]), colors=[f"C{k}"], linewidths=1.2)
    draw_footprint(ax, mech)
    legend_proxy(ax, [(f"Eq. {PAIR_EQ[k]}", dict(color=f"C{k}", lw=1.2)) for k in range(3)], loc="lower left")
    ax.set_title(f"(d) type 2 (2.9): min det(J_x^T J_x) = {np.nanmin(T):.3g}; type 1 (2.6): min |det J_rho| = "
                 f"{np.nanmin(np.abs(T1)):.3g}", fontsize=8)
    data["type2"] = T
    data["type1"] = field(T1)
    summary["min det(J_x^T J_x)"] = float(np.nanmin(T))
    summary["min |det J_rho|"] = float(np.nanmin(np.abs(T1)))
    suptitle(fig, f"Singularity loci of the 3-loop mechanism (Fig. 2.2), {mech.name}")
    return Result("singularity_loci", "Fig. 2.2", "Singularity loci", fig, data,
                  {"determinants": long_table(grid.axes, ["x_m", "y_m"], eq2_10=data["eq2.10"], eq2_11=data["eq2.11"],
                                              eq2_12=data["eq2.12"], type2=T, type1=data["type1"])}, summary)


@analysis("force_sets_three_loop", "Fig. 2.4", 2,
          "available force set A of Eq. (2.18) for slider forces in [1, 10] N at two poses (pulleys by pairs at "
          "[-6, 0], [6, 0], [0, 6 sqrt3])", ["planar_three_loop_thesis", "planar_three_loop"],
          options=[Option("poses", "", "poses 'x,y;x,y' (m); default: the home pose and one off it", "str"),
                   Option("f_b_min", 1.0, "slider force lower bound f_Bmin, N"),
                   Option("f_b_max", 10.0, "slider force upper bound f_Bmax, N")], quick={})
def force_sets_three_loop(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    from .core import Option as _O, coerce_option
    mech = spec.load()
    if opts["poses"]:
        poses = np.array(coerce_option(_O("poses", "", "", "points"), opts["poses"]), dtype=float)
    else:
        poses = np.array([mech.home, mech.home + 0.12 * mech.footprint.scale * np.array([1.0, 0.8])])
    fig, axes = new_figure(len(poses) + 1, 1, size=(4.4, 4.2))
    ax = axes[0]
    draw_footprint(ax, mech)
    draw_guides(ax, mech)
    for i, p in enumerate(poses):
        ax.plot(*p, "k.", ms=8)
        ax.annotate(f"{i + 1}", p + 0.02 * mech.footprint.scale, fontsize=9)
    ax.set_title("geometry, poses and slider guides", fontsize=9)
    progress.total = len(poses)
    data: dict[str, Any] = {"poses": poses, "sets": []}
    rows = []
    lo, hi = opts["f_b_min"], opts["f_b_max"]
    for i, p in enumerate(poses):
        ax = axes[i + 1]
        Z = mech.slider_force_set(p, lo, hi)
        V = Z.vertices()[0]
        loop = np.vstack([V, V[:1]])
        ax.fill(loop[:, 0], loop[:, 1], color="C0", alpha=0.2)
        ax.plot(loop[:, 0], loop[:, 1], "-", color="C0", lw=1.5, label=f"A (2.18), {len(V)} vertices")
        ax.plot(V[:, 0], V[:, 1], "o", color="C0", ms=3)
        ax.plot([0], [0], "k+")
        ax.set_aspect("equal")
        ax.set_xlabel("f_px (N)")
        ax.set_ylabel("f_py (N)")
        ax.legend(fontsize=7)
        ax.set_title(f"pose {i + 1}: p = ({fmt(p[0])}, {fmt(p[1])}) m", fontsize=9)
        data["sets"].append({"pose": p, "vertices": V})
        rows += [[i + 1, p[0], p[1], j, v[0], v[1]] for j, v in enumerate(V)]
        progress.update()
    suptitle(fig, f"Available force set of the 3-loop mechanism (Fig. 2.4): f_B in [{fmt(lo)}, {fmt(hi)}] N, {mech.name}")
    return Result("force_sets_three_loop", "Fig. 2.4", "Available force set A", fig, data,
                  {"vertices": (["pose", "x_m", "y_m", "vertex", "f_px_N", "f_py_N"], rows)},
                  {"vertices per set": [len(s["vertices"]) for s in data["sets"]]})


def _ellipse_points(e: Any, i: int, n: int = 400) -> np.ndarray:
    th = np.linspace(0, 2 * np.pi, n)
    c, ax_, a, b = e.center[i], e.axis[i], e.semi_major[i], e.semi_minor[i]
    perp = np.array([-ax_[1], ax_[0]])
    return c + np.outer(a * np.cos(th), ax_) + np.outer(b * np.sin(th), perp)


def _closure_edge(mech: Mechanism) -> np.ndarray:
    """A pose on the force-closure boundary (two loop pulls aligned: two ellipses tangent), found by
    bisection from the home pose towards the footprint vertex where closure is lost."""
    for v in mech.footprint.vertices:
        d = v - mech.home
        ts = np.linspace(0.0, 1.0, 201)[1:-1]
        fc = mech.force_closure(mech.home + ts[:, None] * d)
        bad = np.nonzero(~fc)[0]
        if bad.size:
            lo, hi = (ts[bad[0] - 1] if bad[0] else 0.0), ts[bad[0]]
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                if mech.force_closure(mech.home + mid * d):
                    lo = mid
                else:
                    hi = mid
            return mech.home + lo * d
    return mech.home.copy()


@analysis("assembly_modes", "Fig. 2.5", 2,
          "the three loop ellipses at fixed slider positions and the assembly modes (forward kinematics): tangent "
          "(a), one mode (b), two modes where the loops slacken (c)", THREE_LOOP,
          options=[Option("pose", "", "pose 'x,y' of panel (b), m (default: off the home pose)", "str")], quick={})
def assembly_modes(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    from .core import Option as _O, coerce_option
    from .mechanisms import load_any
    mech = spec.load()
    pose_b = (np.array(coerce_option(_O("pose", "", "", "points"), opts["pose"])[0], dtype=float) if opts["pose"]
              else mech.home + 0.1 * mech.footprint.scale * np.array([0.6, -0.4]))
    geo, pose_c, _ = two_mode_geometry()
    mech_c = load_any("planar_three_loop", **geo) if spec.name == "planar_three_loop" else None
    cases = [("(a) on the force-closure boundary: two ellipses tangent", mech, _closure_edge(mech)),
             ("(b) force-closed pose: one assembly mode", mech, pose_b)]
    if mech_c is not None:
        cases.append(("(c) modified pulleys: two modes, loops can slacken", mech_c, pose_c))
    fig, axes = new_figure(len(cases), 1, size=(4.6, 4.4))
    progress.total = len(cases)
    data: dict[str, Any] = {"cases": []}
    rows = []
    for ax, (title, m, p) in zip(axes, cases):
        q = m.inverse_kinematics(p).actuators
        e = m.ellipses(q)
        modes = m.forward_kinematics(q)
        draw_footprint(ax, m)
        for i in range(3):
            if e.exists[i]:
                E = _ellipse_points(e, i)
                ax.plot(E[:, 0], E[:, 1], "-", color=f"C{i}", lw=1.2, label=f"loop {i + 1} ellipse")
        ax.plot(modes[:, 0], modes[:, 1], "k*", ms=11, label=f"{len(modes)} assembly mode(s)")
        closed = m.force_closure(modes) if len(modes) else np.zeros(0, bool)
        ax.set_title(f"{title}\nq = ({', '.join(f'{v:.4f}' for v in q)}) m; force-closed: "
                     f"{', '.join('yes' if c else 'no' for c in closed) or '-'}", fontsize=8)
        ax.legend(fontsize=7, loc="lower left")
        lo, hi = m.footprint.lower, m.footprint.upper
        pad = 0.35 * (hi - lo)
        ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
        ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
        data["cases"].append({"title": title, "pose": p, "q": q, "modes": modes, "force_closed": closed,
                              "semi_major": e.semi_major, "semi_minor": e.semi_minor, "center": e.center})
        rows += [[title, *p, *q, *mode, bool(c)] for mode, c in zip(modes, closed)]
        progress.update()
    suptitle(fig, f"Loop ellipses and assembly modes (Fig. 2.5), {mech.name}")
    return Result("assembly_modes", "Fig. 2.5", "Loop ellipses and assembly modes", fig, data,
                  {"modes": (["case", "x_m", "y_m", "q1_m", "q2_m", "q3_m", "mode_x_m", "mode_y_m", "force_closed"], rows)},
                  {"assembly modes per case": [len(c["modes"]) for c in data["cases"]]})


@analysis("force_closure", "Fig. 2.7", 2,
          "force-closed region of the 3-loop mechanism and its boundary, the curves (2.20) and the segments A_i1A_i2",
          THREE_LOOP, options=[Option("grid", 161, "grid points per side", "int", minimum=5)], quick={"grid": 15})
def force_closure(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    mech = spec.load()
    lo, hi = mech.footprint.lower, mech.footprint.upper
    pad = 0.1 * (hi - lo)
    n = opts["grid"]
    axes_ = (np.linspace(lo[0] - pad[0], hi[0] + pad[0], n), np.linspace(lo[1] - pad[1], hi[1] + pad[1], n))
    X, Y = np.meshgrid(*axes_, indexing="ij")
    P = np.column_stack([X.ravel(), Y.ravel()])
    progress.total = 1
    closed = np.asarray(mech.force_closure(P)).reshape(X.shape)
    B = mech.closure_boundary(P).reshape(X.shape + (3,))
    progress.update()
    fig, axes = new_figure(1, 1, size=(6.4, 5.6))
    ax = axes[0]
    shade(ax, X, Y, closed)
    handles = []
    for k in range(3):
        if zero_contour(ax, X, Y, B[..., k], colors=[f"C{k}"], linewidths=1.3):
            handles.append((f"Eq. (2.20), loops {PAIRS[k][0]}, {PAIRS[k][1]}", dict(color=f"C{k}", lw=1.3)))
    for i, (a1, a2) in enumerate(mech.pulleys):
        ax.plot([a1[0], a2[0]], [a1[1], a2[1]], "-", color="k", lw=2.5, alpha=0.6)
    handles.append(("segments A_i1A_i2 (u_i = 0)", dict(color="k", lw=2.5, alpha=0.6)))
    draw_footprint(ax, mech)
    ax.set_xlim(*axes_[0][[0, -1]])
    ax.set_ylim(*axes_[1][[0, -1]])
    from matplotlib.patches import Patch
    ax.add_artist(ax.legend(handles=[Patch(color="#9ecae1", alpha=0.7, label="force-closed")], loc="upper right",
                            fontsize=7))
    legend_proxy(ax, handles, loc="lower left")
    inside = mech.footprint.contains(P).reshape(X.shape)
    frac = float(np.count_nonzero(closed & inside) / max(np.count_nonzero(inside), 1))
    ax.set_title(f"force-closed on {frac:.1%} of the pulley polygon; curves: zero set of (2.20) over the plane",
                 fontsize=9)
    suptitle(fig, f"Boundary of the force-closed region (Fig. 2.7), {mech.name}")
    return Result("force_closure", "Fig. 2.7", "Force-closure boundary", fig,
                  {"x": axes_[0], "y": axes_[1], "closed": closed, "eq2_20": B, "fraction": frac},
                  {"closure": long_table(axes_, ["x_m", "y_m"], force_closed=closed, eq2_20_12=B[..., 0],
                                         eq2_20_13=B[..., 1], eq2_20_23=B[..., 2])},
                  {"force-closed fraction of the polygon": round(frac, 4)})
