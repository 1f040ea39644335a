"""A campaign's figures (PNG) and its short HTML page (``index.html``), from :class:`Results`:
the probability of feasibility with the workspace feasible with probability >= p and the nominal
workspace's boundary, the probability each limit binds, the r_f quantile maps, and per trajectory
the histogram of the tracking error and the probability of slack. Spatial mechanisms are shown
in the section z = 0 (the grid's middle plane)."""
from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..report.core import draw_footprint, draw_section, level_contour, new_figure, suptitle
from .results import Results, versions


def _plane(res: Results, values: np.ndarray, fill: float = np.nan) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """(X, Y, Z, note) of grid values on the plane shown."""
    g, inside = res.plan.grid, res.plan.grid.inside
    full = np.full(inside.shape[0], fill, dtype=float)
    full[inside] = values
    Z = g.reshape(full)
    if res.plan.nominal.dof == 3:
        k = int(np.argmin(np.abs(g.axes[2])))
        X, Y = np.meshgrid(g.axes[0], g.axes[1], indexing="ij")
        return X, Y, Z[:, :, k], f", section z = {g.axes[2][k]:.3g} m"
    X, Y = np.meshgrid(*g.axes, indexing="ij")
    return X, Y, Z, ""


def _outline(ax: Any, res: Results) -> None:
    m = res.plan.nominal
    if m.dof == 2:
        draw_footprint(ax, m, labels=False)
    else:
        draw_section(ax, m, 2, float(res.plan.grid.axes[2][int(np.argmin(np.abs(res.plan.grid.axes[2])))]))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def figures(res: Results, out: Path) -> list[Path]:
    paths: list[Path] = []
    name = res.plan.nominal.name
    n = res.plan.spec.samples
    if res.maps is not None:
        m = res.maps
        fig, axes = new_figure(2, 1, size=(5.0, 4.4))
        X, Y, P, note = _plane(res, m.probability)
        mesh = axes[0].pcolormesh(X, Y, P, vmin=0, vmax=1, cmap="viridis", shading="nearest")
        fig.colorbar(mesh, ax=axes[0], label="probability of feasibility")
        level_contour(axes[0], X, Y, P, m.threshold, colors="w", linewidths=1.2)
        _, _, N, _ = _plane(res, m.nominal_feasible.astype(float))
        level_contour(axes[0], X, Y, N, 0.5, colors="r", linewidths=0.8, linestyles="--")
        _outline(axes[0], res)
        axes[0].set_title(f"P(feasible){note}\nwhite: P >= {m.threshold:g}; red dashed: nominal", fontsize=8)
        binding = {k: v for k, v in m.limits.items() if np.any(v > 0)}
        if binding:
            k = max(binding, key=lambda k: float(binding[k].sum()))
            _, _, L, _ = _plane(res, binding[k])
            mesh = axes[1].pcolormesh(X, Y, L, vmin=0, vmax=1, cmap="magma", shading="nearest")
            fig.colorbar(mesh, ax=axes[1], label=f"P({k} broken)")
            axes[1].set_title(f"the most often binding limit: {k}\n(all limits in maps.parquet)", fontsize=8)
        else:
            axes[1].set_title("no limit is ever broken on the grid", fontsize=8)
        _outline(axes[1], res)
        suptitle(fig, f"{name}: feasibility over {n} sampled robots as built")
        paths.append(out / "probability.png")
        fig.savefig(paths[-1], dpi=110)
        qs = list(m.rf_quantiles)
        fig, axes = new_figure(len(qs) + 1, 1, size=(4.2, 4.0))
        vmax = float(np.nanmax([np.nanmax(v) for v in [m.nominal_rf, *m.rf_quantiles.values()]] + [1e-9]))
        for ax, (label, values) in zip(np.atleast_1d(axes), [("nominal", m.nominal_rf)] +
                                       [(f"{q * 100:g} % quantile", m.rf_quantiles[q]) for q in qs]):
            X, Y, R, note = _plane(res, values)
            mesh = ax.pcolormesh(X, Y, R, vmin=0, vmax=vmax, cmap="cividis", shading="nearest")
            fig.colorbar(mesh, ax=ax, label="r_f (N)")
            _outline(ax, res)
            ax.set_title(f"r_f, {label}{note}", fontsize=8)
        suptitle(fig, f"{name}: force capability r_f over {n} sampled robots")
        paths.append(out / "rf_quantiles.png")
        fig.savefig(paths[-1], dpi=110)
    if res.trajectories:
        runs = res.plan.spec.runs
        models = res.plan.models()
        fig, axes = new_figure(len(runs), 1, size=(4.2, 3.6))
        for r, ax in enumerate(np.atleast_1d(axes)):
            for model in models:
                rows = [t for t in res.trajectories if t["run"] == r and t["model"] == model and t["sample"] >= 0
                        and not t["error"]]
                if rows:
                    rms = np.array([t["tracking_rms"] for t in rows]) * 1e3
                    p = np.mean([t["slack"] for t in rows])
                    ax.hist(rms, bins=min(30, max(5, len(rows) // 3)), alpha=0.6,
                            label=f"{model} model (P(slack) {p:.0%})")
            nominal = [t for t in res.trajectories if t["run"] == r and t["sample"] < 0 and not t["error"]
                       and t["model"] == "nominal"]
            if nominal:
                ax.axvline(nominal[0]["tracking_rms"] * 1e3, color="k", ls="--", lw=0.8, label="nominal robot")
            ax.set_xlabel("tracking error, rms (mm)")
            ax.set_ylabel("runs")
            ax.set_title(runs[r].label, fontsize=9)
            ax.legend(fontsize=7)
        suptitle(fig, f"{name}: trajectories of sampled robots as built (MuJoCo)")
        paths.append(out / "trajectories.png")
        fig.savefig(paths[-1], dpi=110)
    return paths


def page(res: Results, out: Path, figures: list[Path], files: list[Path], engine: str) -> Path:
    """``index.html``: what was run, the headline numbers, the figures and the files."""
    spec = res.plan.spec
    esc = html.escape
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>cableloop campaign: {esc(res.plan.nominal.name)}"
             "</title><style>body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em}"
             "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
             "th{background:#eee}img{max-width:100%}pre{background:#f6f6f6;padding:.5em;overflow:auto}</style></head><body>",
             f"<h1>Campaign: {esc(res.plan.nominal.name)}, {spec.samples} sampled robots as built</h1>",
             f"<p>{esc(spec.description)}</p>" if spec.description else "",
             f"<p>Seed {spec.seed}; run {esc(engine)}; software {esc(json.dumps(versions()))}.</p>"]
    s = res.summary
    if "maps" in s:
        m = s["maps"]
        unit = "m^2" if res.plan.nominal.dof == 2 else "m^3"
        parts.append("<h2>Workspace and force capability</h2><table>")
        for k, v in m.items():
            parts.append(f"<tr><th>{esc(str(k))}</th><td>{esc(_fmt(v))}</td></tr>")
        parts.append("</table>")
        parts.append(f"<p>Workspace feasible with probability &ge; {m['probability']:g}: "
                     f"{m['workspace_at_p_fraction']:.1%} of the footprint ({m[f'workspace_at_p_{unit}']:.4g} {unit}), "
                     f"nominal robot {m['nominal_workspace_fraction']:.1%}.</p>")
    if "trajectories" in s:
        rows = s["trajectories"]
        parts.append("<h2>Trajectories</h2><table><tr>" + "".join(f"<th>{esc(k)}</th>" for k in rows[0]) + "</tr>")
        for row in rows:
            parts.append("<tr>" + "".join(f"<td>{esc(_fmt(v))}</td>" for v in row.values()) + "</tr>")
        parts.append("</table>")
    for f in figures:
        parts.append(f"<p><img src='{esc(f.name)}' alt='{esc(f.stem)}'></p>")
    parts.append("<h2>Files</h2><ul>" + "".join(f"<li><a href='{esc(f.name)}'>{esc(f.name)}</a></li>" for f in files)
                 + "</ul><h2>Spec</h2><pre>" + esc(spec.text or json.dumps(spec.to_dict(), indent=2)) + "</pre></body></html>")
    path = out / "index.html"
    path.write_text("\n".join(p for p in parts if p))
    return path


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, dict):
        return ", ".join(f"{k}: {_fmt(x)}" for k, x in v.items()) or "-"
    return "-" if v is None else str(v)
