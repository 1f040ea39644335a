"""The summary of a run: tracking error, lowest tension, slack events, and a figure of the target
and measured paths and of the cable tensions against the slack threshold."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cableloop_sim import Mechanism
from msgs_py import topics
from msgs_py.convert import time_ns

SLACK_STATUS = topics.monitor_status_name(topics.CABLE_SLACK)


@dataclass
class RunData:
    """Time series of a run (seconds; positions (n, dof); tensions (n, n_cables))."""

    target_t: np.ndarray
    target: np.ndarray
    measured_t: np.ndarray
    measured: np.ndarray
    tension_t: np.ndarray
    tensions: np.ndarray
    status_log: list[tuple[int, str, str, str]] = field(default_factory=list)

    @classmethod
    def from_probe(cls, probe: Any, mech: Mechanism) -> "RunData":
        def series(topic: str, get):
            msgs = probe.messages(topic)
            t = np.array([time_ns(m.header.stamp) * 1e-9 for m in msgs])
            if not msgs:  # e.g. a run stopped by a signal while starting
                return t, np.zeros((0, 0))
            return t, np.array([get(m) for m in msgs]).reshape(len(msgs), -1)
        dof = mech.dof
        pt = lambda m: [m.point.x, m.point.y, m.point.z][:dof]  # noqa: E731
        tt, target = series(topics.TARGET.name, pt)
        mt, measured = series(topics.EE_POSITION.name, pt)
        order = None
        def tens(m):
            nonlocal order
            if order is None:
                order = [list(m.name).index(n) for n in mech.cable_names]
            return np.asarray(m.effort)[order]
        ct, tensions = series(topics.CABLE_TENSIONS.name, tens)
        return cls(tt, target, mt, measured, ct, tensions, list(probe.status_log))


@dataclass
class Summary:
    duration: float
    tracking_rms: float
    tracking_max: float
    final_error: float
    min_tension: float
    min_tension_cable: str
    slack_events: list[str]
    threshold: float
    bag: str | None = None
    figure: str | None = None
    final_statuses: dict[str, str] = field(default_factory=dict)

    def text(self) -> str:
        lines = [
            f"duration (sim)      {self.duration:.2f} s",
            f"tracking error      rms {self.tracking_rms * 1e3:.2f} mm, max {self.tracking_max * 1e3:.2f} mm, "
            f"final {self.final_error * 1e3:.2f} mm",
            f"lowest tension      {self.min_tension:.2f} N (cable {self.min_tension_cable}; slack threshold {self.threshold:g} N)",
            f"slack events        {len(self.slack_events)}" + (": " + "; ".join(self.slack_events[:5]) if self.slack_events else ""),
        ]
        for name, level in self.final_statuses.items():
            lines.append(f"status              {name}: {level}")
        if self.figure:
            lines.append(f"figure              {self.figure}")
        if self.bag:
            lines.append(f"bag                 {self.bag}")
        return "\n".join(lines)


def summarise(data: RunData, mech: Mechanism, threshold: float, statuses: dict[str, str] | None = None) -> Summary:
    if len(data.measured) == 0 or len(data.target) == 0:
        err = np.zeros(1)
    else:
        # the target at each measured stamp (both come from the same clock)
        tgt = np.stack([np.interp(data.measured_t, data.target_t, data.target[:, j]) for j in range(mech.dof)], axis=1)
        valid = data.measured_t >= data.target_t[0]
        err = np.linalg.norm(tgt[valid] - data.measured[valid], axis=1) if valid.any() else np.zeros(1)
    if len(data.tensions):
        k = np.unravel_index(np.argmin(data.tensions), data.tensions.shape)
        tmin, cable = float(data.tensions[k]), mech.cable_names[k[1]]
    else:
        tmin, cable = float("nan"), "-"
    events = [f"t={s * 1e-9:.3f} s {msg}" for s, name, level, msg in data.status_log
              if name == SLACK_STATUS and level == "ERROR"]
    t_all = np.concatenate([data.measured_t, data.target_t]) if len(data.measured_t) else np.zeros(1)
    return Summary(float(t_all.max() - t_all.min()) if t_all.size > 1 else 0.0, float(np.sqrt(np.mean(err**2))),
                   float(err.max()), float(err[-1]), tmin, cable, events, float(threshold),
                   final_statuses=dict(statuses or {}))


def cable_colours(n: int) -> list:
    """``n`` distinct line colours: matplotlib's 10-colour cycle repeats from the 11th cable
    (planar_decoupled has 14), so take tab20 up to 20 and a sampled hue wheel beyond."""
    import matplotlib
    if n <= 10:
        return [matplotlib.colormaps["tab10"](j) for j in range(n)]
    if n <= 20:
        # tab20 pairs a dark and a light shade of each hue: dark ones first, then the light ones
        order = [2 * j for j in range(10)] + [2 * j + 1 for j in range(10)]
        return [matplotlib.colormaps["tab20"](order[j]) for j in range(n)]
    return [matplotlib.colormaps["hsv"](j / n) for j in range(n)]


#: Path views: the xy plane for every robot, and xz, yz for the spatial ones.
_VIEWS = {2: [(0, 1)], 3: [(0, 1), (0, 2), (1, 2)]}


def draw_figure(data: RunData, mech: Mechanism, threshold: float, title: str = "") -> Any:
    """The summary figure (a matplotlib Figure): the footprint, pulleys, target and measured paths
    in the xy plane (and xz, yz for spatial robots), and the tensions against time. Legends sit
    outside the axes so that they never hide a pulley or the path."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.spatial import ConvexHull

    views = _VIEWS[mech.dof]
    names = "xyz"
    if len(views) == 1:
        fig = plt.figure(figsize=(13, 5.2))
        grid = fig.add_gridspec(1, 2, width_ratios=[1, 1.4])
        path_axes = [fig.add_subplot(grid[0, 0])]
        bx = fig.add_subplot(grid[0, 1])
    else:
        fig = plt.figure(figsize=(14, 9.5))
        grid = fig.add_gridspec(2, 3, height_ratios=[1, 1])
        path_axes = [fig.add_subplot(grid[0, k]) for k in range(3)]
        bx = fig.add_subplot(grid[1, :])
    for ax, (i, j) in zip(path_axes, views):
        verts = mech.footprint.vertices[:, [i, j]]
        if len(verts) >= 3 and np.ptp(verts, axis=0).min() > 0:
            hull = verts[ConvexHull(verts).vertices]
            ax.fill(hull[:, 0], hull[:, 1], color="0.93", label="footprint")
        ax.plot(*mech.footprint.pulleys[:, [i, j]].T, "ks", ms=5, label="pulleys")
        if len(data.target):
            ax.plot(data.target[:, i], data.target[:, j], "C0-", lw=1.5, label="target")
        if len(data.measured):
            ax.plot(data.measured[:, i], data.measured[:, j], "C1--", lw=1.2, label="measured")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{names[i]} [m]")
        ax.set_ylabel(f"{names[j]} [m]")
        ax.set_title(f"end-effector path ({names[i]}{names[j]})" if mech.dof == 3 else "end-effector path")
    handles, labels = path_axes[0].get_legend_handles_labels()
    path_axes[0].legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.14),
                        ncol=len(labels), fontsize=8, frameon=False)
    if len(data.tensions):
        colours = cable_colours(len(mech.cable_names))
        t = data.tension_t - data.tension_t[0]
        for k, name in enumerate(mech.cable_names):
            bx.plot(t, data.tensions[:, k], lw=1, color=colours[k], label=name)
        bx.axhline(threshold, color="r", ls=":", lw=1.5, label=f"slack threshold {threshold:g} N")
    bx.set_xlabel("time [s]")
    bx.set_ylabel("measured cable tension [N]")
    if bx.lines:
        bx.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
                  ncol=1 if len(bx.lines) <= 16 else 2, borderaxespad=0)
    bx.set_title("cable tensions")
    fig.suptitle(title or mech.name)
    fig.tight_layout()
    return fig


def write_figure(data: RunData, mech: Mechanism, threshold: float, path: str | Path, title: str = "") -> str:
    """Save :func:`draw_figure` as a PNG at ``path``; returns the path."""
    import matplotlib.pyplot as plt
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = draw_figure(data, mech, threshold, title)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return str(path)
