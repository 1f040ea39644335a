"""Chapter 6: mechanical bandwidth and natural frequencies (Figs. 6.1-6.9)."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import closed_forms as cf
from ..analysis import footprint_grid, plane_grid
from ..analysis.cables import safe_in_workspace
from ..errors import CableloopError
from ..mechanism import Mechanism
from . import printed
from .core import (analysis, describe, draw_footprint, draw_section, fmt, long_table, MechSpec, new_figure, Option,
                   Result, suptitle)
from .progress import Progress

C_EDGE = 1 + math.sqrt(5) - 2 * math.sqrt(2)  # the constant of Eqs. (6.25)-(6.28)


def numeric_omega(mech: Mechanism, direction: Any, amplitude: float) -> float:
    """The slack search ``max_trajectory_frequency`` (NaN where the trajectory leaves the footprint)."""
    try:
        return mech.max_trajectory_frequency(direction, amplitude)
    except CableloopError:
        return math.nan


@analysis("bandwidth_edge", "Figs. 6.1, 6.2", 6,
          "maximum frequency of p = r sin(wt) e_x before a cable slackens: against f_o for several m_p r (6.22) and "
          "against d = kr/f_o for several m_p (6.26 corrected), with the slack search", ["planar_symmetric"],
          options=[Option("mpr", "0.5,1,2,4", "m_p r values of panel (a), kg m", "floats", minimum=1e-6),
                   Option("mass", "0.5,1,2", "m_p values of panel (b), kg (f_o/r = 1)", "floats", minimum=1e-6),
                   Option("points", 5, "slack-search points per curve", "int", minimum=1)],
          quick={"mpr": "1", "mass": "1", "points": 2})
def bandwidth_edge(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    base = spec.load()
    r = float(base.size)
    fig, axes = new_figure(2, 1, size=(5.0, 4.2))
    progress.total = len(opts["mpr"]) + len(opts["mass"])
    data: dict[str, Any] = {"vs_preload": [], "vs_d": []}
    rows = []
    fo_line = np.linspace(0.05, 5.0, 200)
    fo_pts = np.linspace(0.5, 5.0, opts["points"])
    ax = axes[0]
    for i, mpr in enumerate(opts["mpr"]):
        mp = mpr / r
        w = np.array([cf.eq6_22_omega_max(f, mp, r) for f in fo_line])
        wn = np.array([numeric_omega(spec.load(preload=f, stiffness=0.0, end_effector_mass=mp), [1.0, 0.0], r)
                       for f in fo_pts])
        ax.plot(fo_line, w, "-", color=f"C{i}", label=f"Eq. 6.22, m_p r = {fmt(mpr)} kg m")
        ax.plot(fo_pts, wn, "o", color=f"C{i}", mfc="none")
        data["vs_preload"].append({"mpr": mpr, "f_o": fo_line, "eq6_22": w, "f_o_points": fo_pts, "slack_search": wn})
        rows += [["6.22", mpr, f, 0.0, x, cf.eq6_22_omega_max(f, mp, r)] for f, x in zip(fo_pts, wn)]
        progress.update()
    ax.plot([], [], "ko", mfc="none", label="slack search")
    ax.set_xlabel("f_o (N)")
    ax.set_ylabel("omega_max (rad/s)")
    ax.set_title(f"(a) k = 0, amplitude r = {fmt(r)} m (Fig. 6.1)", fontsize=9)
    ax.legend(fontsize=7)
    ax = axes[1]
    d_line = np.linspace(-3.0, 3.0, 200)
    d_pts = np.linspace(-2.5, 2.5, opts["points"])
    fo = r  # f_o/r = 1
    for i, mp in enumerate(opts["mass"]):
        w = np.array([cf.eq6_26_omega_max(fo, mp, r, d * fo / r) for d in d_line])
        wn = np.array([numeric_omega(spec.load(preload=fo, stiffness=d * fo / r, end_effector_mass=mp), [1.0, 0.0], r)
                       for d in d_pts])
        ax.plot(d_line, w, "-", color=f"C{i}", label=f"Eq. 6.26 corrected, m_p = {fmt(mp)} kg")
        ax.plot(d_pts, wn, "o", color=f"C{i}", mfc="none")
        data["vs_d"].append({"m_p": mp, "d": d_line, "eq6_26": w, "d_points": d_pts, "slack_search": wn})
        rows += [["6.26", mp * r, fo, d, x, cf.eq6_26_omega_max(fo, mp, r, d * fo / r)] for d, x in zip(d_pts, wn)]
        progress.update()
    w_pr = np.array([printed.eq6_26_omega_max(fo, 1.0, r, d * fo / r) for d in d_line])
    ax.plot(d_line, w_pr, ":", color="0.4", label="Eq. 6.26 as printed (4 sqrt5), m_p = 1")
    ax.plot([], [], "ko", mfc="none", label="slack search")
    ax.set_xlabel("d = kr/f_o")
    ax.set_ylabel("omega_max (rad/s)")
    ax.set_title(f"(b) f_o/r = 1 N/m, r = {fmt(r)} m (Fig. 6.2)", fontsize=9)
    ax.legend(fontsize=7)
    suptitle(fig, "Bandwidth along the x axis, orthogonal to an edge (Figs. 6.1, 6.2)")
    return Result("bandwidth_edge", "Figs. 6.1, 6.2", "Bandwidth orthogonal to an edge", fig, data,
                  {"points": (["equation", "m_p_r", "f_o_N", "d", "omega_slack_search", "omega_closed_form"], rows)}, {})


@analysis("bandwidth_diagonal", "Fig. 6.4", 6,
          "maximum frequency along the diagonal, p = (sqrt2/2) r sin(wt)(1, 1), against d for several m_p (Eq. 6.36)",
          ["planar_symmetric"],
          options=[Option("mass", "0.5,1,2", "m_p values, kg (f_o/r = 1)", "floats", minimum=1e-6),
                   Option("points", 5, "slack-search points per curve", "int", minimum=1)],
          quick={"mass": "1", "points": 2})
def bandwidth_diagonal(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    base = spec.load()
    r = float(base.size)
    fo = r
    fig, axes = new_figure(1, 1, size=(6.0, 4.4))
    ax = axes[0]
    progress.total = len(opts["mass"])
    d_line = np.linspace(-3.0, 3.0, 200)
    d_pts = np.linspace(-2.5, 2.5, opts["points"])
    data: dict[str, Any] = {"curves": []}
    rows = []
    for i, mp in enumerate(opts["mass"]):
        w = np.array([cf.eq6_36_omega_max(fo, mp, r, d * fo / r) for d in d_line])
        wn = np.array([numeric_omega(spec.load(preload=fo, stiffness=d * fo / r, end_effector_mass=mp), [1.0, 1.0], r)
                       for d in d_pts])
        ax.plot(d_line, w, "-", color=f"C{i}", label=f"Eq. 6.36, m_p = {fmt(mp)} kg")
        ax.plot(d_pts, wn, "o", color=f"C{i}", mfc="none")
        data["curves"].append({"m_p": mp, "d": d_line, "eq6_36": w, "d_points": d_pts, "slack_search": wn})
        rows += [[mp, d, x, cf.eq6_36_omega_max(fo, mp, r, d * fo / r)] for d, x in zip(d_pts, wn)]
        progress.update()
    ax.plot([], [], "ko", mfc="none", label="slack search")
    ax.set_xlabel("d = kr/f_o")
    ax.set_ylabel("omega_max (rad/s)")
    ax.legend(fontsize=7)
    ax.set_title(f"f_o/r = 1 N/m, r = {fmt(r)} m, amplitude r along the diagonal", fontsize=9)
    suptitle(fig, "Bandwidth along the diagonal (Fig. 6.4)")
    return Result("bandwidth_diagonal", "Fig. 6.4", "Bandwidth along the diagonal", fig, data,
                  {"points": (["m_p", "d", "omega_slack_search", "omega_eq6_36"], rows)}, {})


@analysis("bandwidth_spatial", "Fig. 6.6", 6,
          "spatial bandwidth: against the amplitude lambda towards a vertex for several rho = ka/f_o (Eq. 6.54), and "
          "along the face normal against rho (6.43 corrected)", ["spatial_symmetric"],
          options=[Option("rho", "0,-1,-2,-5", "rho = ka/f_o of the curves", "floats"),
                   Option("points", 5, "slack-search points per curve", "int", minimum=1)],
          quick={"rho": "0", "points": 2})
def bandwidth_spatial(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    base = spec.load()
    a, fo, mp = float(base.circumradius), float(base.config["preload"]), base.end_effector_mass
    fig, axes = new_figure(2, 1, size=(5.0, 4.2))
    progress.total = len(opts["rho"]) + 1
    lam = np.linspace(0.02, 1 / math.sqrt(3) - 1e-3, 200)
    lam_pts = np.linspace(0.1, 0.55, opts["points"])
    data: dict[str, Any] = {"vs_lambda": [], "face_normal": {}}
    rows = []
    ax = axes[0]
    for i, rho in enumerate(opts["rho"]):
        k = rho * fo / a
        w = np.array([cf.eq6_54_omega_max(fo, mp, a, l, k) for l in lam])
        mech = spec.load(stiffness=k)
        wn = np.array([numeric_omega(mech, [1.0, 0.0, 0.0], l * a) for l in lam_pts])
        ax.plot(w, lam, "-", color=f"C{i}", label=f"Eq. 6.54, rho = {fmt(rho)}")
        ax.plot(wn, lam_pts, "o", color=f"C{i}", mfc="none")
        data["vs_lambda"].append({"rho": rho, "lambda": lam, "eq6_54": w, "lambda_points": lam_pts, "slack_search": wn})
        rows += [["6.54", rho, l, x, cf.eq6_54_omega_max(fo, mp, a, l, k)] for l, x in zip(lam_pts, wn)]
        progress.update()
    ax.plot([], [], "ko", mfc="none", label="slack search")
    ax.set_xlabel("omega_max (rad/s)")
    ax.set_ylabel("lambda (amplitude / a towards the vertex b1)")
    ax.set_title(f"(a) p = lambda a sin(wt) e_x; a = {fmt(a)} m, f_o = {fmt(fo)} N, m_p = {fmt(mp)} kg", fontsize=8)
    ax.legend(fontsize=7)
    ax = axes[1]
    rho_line = np.linspace(-3.0, 3.0, 200)
    w = np.array([cf.eq6_43_omega_max(fo, mp, a, q * fo / a) for q in rho_line])
    w_pr = np.array([printed.eq6_43_omega_max(fo, mp, a, q * fo / a) for q in rho_line])
    rho_pts = np.linspace(-2.5, 2.5, opts["points"])
    wn = np.array([numeric_omega(spec.load(stiffness=q * fo / a), [1.0, 1.0, 1.0], a / math.sqrt(3)) for q in rho_pts])
    progress.update()
    ax.plot(rho_line, w, "-", color="C0", label="Eq. 6.43 corrected (bracket inside the root)")
    ax.plot(rho_line, w_pr, ":", color="0.4", label="Eq. 6.43 as printed")
    ax.plot(rho_pts, wn, "o", color="C0", mfc="none", label="slack search")
    ax.set_xlabel("rho = ka/f_o")
    ax.set_ylabel("omega_max (rad/s)")
    ax.set_title("(b) face normal, p = (a/3) sin(wt)(1, 1, 1)", fontsize=8)
    ax.legend(fontsize=7)
    data["face_normal"] = {"rho": rho_line, "eq6_43": w, "eq6_43_printed": w_pr, "rho_points": rho_pts, "slack_search": wn}
    rows += [["6.43", q, 1 / math.sqrt(3), x, cf.eq6_43_omega_max(fo, mp, a, q * fo / a)] for q, x in zip(rho_pts, wn)]
    suptitle(fig, "Bandwidth of the spatial mechanism (Fig. 6.6, Eq. 6.43)")
    return Result("bandwidth_spatial", "Fig. 6.6", "Spatial bandwidth", fig, data,
                  {"points": (["equation", "rho", "lambda", "omega_slack_search", "omega_closed_form"], rows)}, {})


def _trajectory(mech: Mechanism, direction: np.ndarray, amplitude: float, omega: float, n: int = 400):
    th = np.linspace(0.0, 2 * np.pi, n)
    d = direction / np.linalg.norm(direction)
    P = amplitude * np.sin(th)[:, None] * d
    V = amplitude * omega * np.cos(th)[:, None] * d
    A = -amplitude * omega**2 * np.sin(th)[:, None] * d
    dyn = mech.dynamics(P, V, A)
    return th, dyn


@analysis("trajectory_forces", "Figs. 6.3, 6.5", 6,
          "cable forces along the sinusoidal trajectories at omega_max: edge normal for d = 0, 1, -1 (f_o = q m_p r w^2) "
          "and diagonal for k = 0, -1.5", ["planar_symmetric"],
          options=[Option("d", "0,1,-1", "d = kr/f_o of the edge-normal panels", "floats"),
                   Option("k_diagonal", "0,-1.5", "k of the diagonal panels (f_o = m_p = r = 1)", "floats"),
                   Option("omega_scale", 1.0, "trajectory frequency / omega_max", minimum=0.0),
                   Option("samples", 400, "samples per period", "int", minimum=8)],
          quick={"d": "0", "k_diagonal": "-1.5", "samples": 40})
def trajectory_forces(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    base = spec.load()
    r, mp = float(base.size), base.end_effector_mass
    cases = [("edge", d) for d in opts["d"]] + [("diagonal", k) for k in opts["k_diagonal"]]
    fig, axes = new_figure(min(len(cases), 3), int(math.ceil(len(cases) / 3)), size=(4.6, 3.6))
    progress.total = len(cases)
    data: dict[str, Any] = {"cases": []}
    rows = []
    for ax, (kind, v) in zip(axes, cases):
        if kind == "edge":
            q = math.sqrt(5) / (2 + v / 2 * C_EDGE)  # (6.25): f_o = q m_p r w^2 with w = 1
            fo = q * mp * r
            mech = spec.load(preload=fo, stiffness=v * fo / r)
            w_max = cf.eq6_26_omega_max(fo, mp, r, v * fo / r)
            direction, amp, title = np.array([1.0, 0.0]), r, f"edge normal, d = {fmt(v)}, f_o = q = {fo:.4f} N"
        else:
            fo = float(base.config["preload"])
            mech = spec.load(stiffness=v)
            w_max = cf.eq6_36_omega_max(fo, mp, r, v)
            direction, amp, title = np.array([1.0, 1.0]), r, f"diagonal, k = {fmt(v)} N/m, f_o = {fmt(fo)} N"
        w = opts["omega_scale"] * w_max
        th, dyn = _trajectory(mech, direction, amp, w, opts["samples"])
        for j, name in enumerate(mech.cable_names):
            ax.plot(th, dyn.tensions[:, j], label=f"f_{name}")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("omega t (rad)")
        ax.set_ylabel("cable force (N)")
        ax.set_title(f"{title}\nomega = {w:.4f} rad/s, min force {dyn.tensions.min():.2e} N", fontsize=8)
        ax.legend(fontsize=7, ncol=2)
        data["cases"].append({"kind": kind, "value": v, "preload": fo, "omega": w, "theta": th,
                              "tensions": dyn.tensions, "actuator_forces": dyn.actuator_forces})
        rows += [[kind, v, fo, w, t] + list(dyn.tensions[i]) for i, t in enumerate(th)]
        progress.update()
    for ax in axes[len(cases):]:
        ax.set_visible(False)
    suptitle(fig, f"Cable forces along the trajectories at omega_max (Figs. 6.3, 6.5), r = {fmt(r)} m, m_p = {fmt(mp)} kg")
    return Result("trajectory_forces", "Figs. 6.3, 6.5", "Cable forces along trajectories", fig, data,
                  {"forces": (["trajectory", "d_or_k", "f_o_N", "omega_rad_s", "omega_t_rad"]
                              + [f"f_{c}_N" for c in base.cable_names], rows)},
                  {f"min cable force ({c['kind']} {fmt(c['value'])})": float(np.min(c["tensions"])) for c in data["cases"]})


def _modes_on(mech: Mechanism, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """omega^2 and modes (Sec. 6.5, m_p only) where P is in the static workspace; NaN elsewhere."""
    ok = safe_in_workspace(mech, P)
    w2 = np.full((P.shape[0], mech.dof), np.nan)
    modes = np.full((P.shape[0], mech.dof, mech.dof), np.nan)
    if np.any(ok):
        om = mech.natural_frequencies(P[ok], include_inertia=False)
        w2[ok], modes[ok] = om.omega2, om.modes
    return w2, modes, ok


@analysis("natural_frequencies_planar", "Figs. 6.7, 6.8", 6,
          "s = omega^2 of the frozen-tension small oscillations (Sec. 6.5) over the footprint, and the mode "
          "directions (ratios of amplitudes)", ["planar_symmetric"],
          options=[Option("grid", 61, "grid points per side", "int", minimum=5),
                   Option("arrows", 13, "mode segments per side", "int", minimum=2)],
          quick={"grid": 11, "arrows": 4})
def natural_frequencies_planar(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    mech = spec.load()
    grid = footprint_grid(mech, opts["grid"], margin=1e-3)
    progress.total = 2
    w2, modes, ok = _modes_on(mech, grid.points)
    progress.update()
    coarse = footprint_grid(mech, opts["arrows"], margin=0.08)
    cw2, cmodes, cok = _modes_on(mech, coarse.points)
    progress.update()
    X, Y = np.meshgrid(*grid.axes, indexing="ij")
    fig, axes = new_figure(2, 1, size=(5.0, 4.4))
    L = 0.35 * (mech.footprint.upper[0] - mech.footprint.lower[0]) / opts["arrows"]
    for i, ax in enumerate(axes):
        S = grid.reshape(w2[:, i])
        top = float(np.nanpercentile(S, 95))  # s grows without bound next to a pulley
        im = ax.pcolormesh(X, Y, np.ma.masked_invalid(S), shading="nearest", cmap="viridis", vmin=0.0, vmax=top)
        fig.colorbar(im, ax=ax, label=f"s_{i + 1} = omega_{i + 1}^2 (1/s^2), clipped at the 95th percentile",
                     shrink=0.8)
        draw_footprint(ax, mech)
        P, U = coarse.points[cok], cmodes[cok][:, :, i]
        for p, u in zip(P, U):
            ax.plot([p[0] - L * u[0], p[0] + L * u[0]], [p[1] - L * u[1], p[1] + L * u[1]], "w-", lw=1.2)
        ax.plot(P[:, 0], P[:, 1], "k.", ms=3)
        ax.set_title(f"s_{i + 1}: {np.nanmin(S):.4f} to {np.nanmax(S):.4f} 1/s^2; segments: mode {i + 1}", fontsize=9)
    centre = mech.natural_frequencies(mech.home, include_inertia=False).omega2
    suptitle(fig, f"Natural frequencies, frozen tensions (Figs. 6.7, 6.8)\n{describe(mech)}, m_p = "
                 f"{fmt(mech.end_effector_mass)} kg; centre s = {centre[0]:.6f} (Eq. 6.58: "
                 f"{cf.eq6_58_omega2(float(mech.config['preload']), mech.end_effector_mass, mech.size):.6f})")
    return Result("natural_frequencies_planar", "Figs. 6.7, 6.8", "Planar natural frequencies", fig,
                  {"x": grid.axes[0], "y": grid.axes[1], "s1": grid.reshape(w2[:, 0]), "s2": grid.reshape(w2[:, 1]),
                   "mode_points": coarse.points[cok], "mode1": cmodes[cok][:, :, 0], "mode2": cmodes[cok][:, :, 1]},
                  {"s": long_table(grid.axes, ["x_m", "y_m"], s1=grid.reshape(w2[:, 0]), s2=grid.reshape(w2[:, 1]))},
                  {"s at the centre (1/s^2)": round(float(centre[0]), 6)})


@analysis("natural_frequencies_spatial", "Fig. 6.9", 6,
          "the three s = omega^2 of the spatial mechanism on the planes z = 0, +-0.2, +-0.4 (frozen tensions)",
          ["spatial_symmetric"],
          options=[Option("z", "-0.4,-0.2,0,0.2,0.4", "plane heights z (m)", "floats"),
                   Option("grid", 41, "grid points per side", "int", minimum=5)],
          quick={"z": "0,0.2", "grid": 9})
def natural_frequencies_spatial(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    mech = spec.load()
    zs = opts["z"]
    fig, axes = new_figure(len(zs), 3, size=(3.4, 3.2), squeeze=True)
    progress.total = len(zs)
    data: dict[str, Any] = {"z": zs, "planes": []}
    rows = []
    vmax = None
    results = []
    for z in zs:
        grid = plane_grid(mech, 2, z, opts["grid"])
        P = grid.points.copy()
        keep = grid.inside & (mech.footprint.margin(P) > 1e-3 * mech.footprint.scale)
        w2 = np.full((P.shape[0], 3), np.nan)
        if np.any(keep):
            w2k, _, _ = _modes_on(mech, P[keep])
            w2[keep] = w2k
        results.append((grid, w2))
        progress.update()
    finite = np.concatenate([w[np.isfinite(w)] for _, w in results]) if results else np.array([1.0])
    vmax = float(np.max(finite)) if finite.size else 1.0
    for j, (z, (grid, w2)) in enumerate(zip(zs, results)):
        X, Y = np.meshgrid(*grid.axes, indexing="ij")
        for i in range(3):
            ax = axes[i, j]
            S = grid.reshape(w2[:, i])
            im = ax.pcolormesh(X, Y, np.ma.masked_invalid(S), shading="nearest", cmap="viridis", vmin=0, vmax=vmax)
            draw_section(ax, mech, 2, z)
            ax.set_title(f"s_{i + 1}, z = {fmt(z)} m", fontsize=8)
        data["planes"].append({"z": z, "x": grid.axes[0], "y": grid.axes[1],
                               "s": [grid.reshape(w2[:, i]) for i in range(3)]})
        rows += [[z, p[0], p[1], *w] for p, w in zip(grid.points, w2) if np.all(np.isfinite(w))]
    fig.colorbar(im, ax=list(axes.ravel()), label="s = omega^2 (1/s^2)", shrink=0.6)
    centre = mech.natural_frequencies(mech.home, include_inertia=False).omega2
    a, fo = float(mech.circumradius), float(mech.config["preload"])
    suptitle(fig, f"Natural frequencies of the spatial mechanism (Fig. 6.9): {describe(mech)}, m_p = "
                 f"{fmt(mech.end_effector_mass)} kg; centre s = {centre[0]:.6f} = f_o/(a m_p) = "
                 f"{cf.eq6_spatial_centre_omega2(fo, mech.end_effector_mass, a):.6f}")
    return Result("natural_frequencies_spatial", "Fig. 6.9", "Spatial natural frequencies", fig, data,
                  {"s": (["z_m", "x_m", "y_m", "s1", "s2", "s3"], rows)}, {"s at the centre (1/s^2)": round(float(centre[0]), 6)})
