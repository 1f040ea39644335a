"""The summary of a run, computed as the run goes (bounded memory, so a long soak costs nothing
more than a short run): tracking error, lowest tension and slack events by the one slack rule
of the monitor (:class:`cableloop_sim.supervision.SlackRule`), the worst level each status
reached and when, and a figure of the target and measured paths and of the cable tensions."""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cableloop_sim import Mechanism
from cableloop_sim.supervision import SlackRule, SlackTracker, TrackingStats

#: Severity of each level for "worst" and ``--fail-on`` (STALE counts as an ERROR once the
#: status has been fresh: a driver that stops mid-run is a failure; STALE at start-up is not).
SEVERITY = {"OK": 0, "WARN": 1, "ERROR": 2, "STALE": 2}
FAIL_LEVELS = {"warn": 1, "error": 2}


class Series:
    """A time series kept to at most ``capacity`` samples in one preallocated array: when full,
    every other sample is dropped and only every ``stride``-th new one is kept (enough for a
    figure), so a long run costs no more memory than a short one."""

    def __init__(self, capacity: int = 20_000):
        self.capacity = int(capacity) // 2 * 2
        self._t = np.empty(self.capacity)
        self._v: np.ndarray | None = None  # (capacity, width), allocated at the first sample
        self.n = 0
        self.stride = 1
        self._seen = 0

    def add(self, t: float, value: Any) -> None:
        self._seen += 1
        if (self._seen - 1) % self.stride:
            return
        value = np.asarray(value, dtype=float).ravel()
        if self._v is None:
            self._v = np.empty((self.capacity, value.size))
        self._t[self.n], self._v[self.n] = t, value
        self.n += 1
        if self.n == self.capacity:
            half = self.capacity // 2
            self._t[:half], self._v[:half] = self._t[0::2], self._v[0::2]
            self.n, self.stride = half, self.stride * 2

    def arrays(self, width: int) -> tuple[np.ndarray, np.ndarray]:
        if self._v is None:
            return np.empty(0), np.empty((0, width))
        return self._t[: self.n].copy(), self._v[: self.n].copy()


@dataclass
class StatusHistory:
    """What one status did during the run."""

    name: str
    worst: str = "OK"
    worst_at: float | None = None  # s, stamp of the first time it reached ``worst``
    worst_message: str = ""
    times_at_worst: int = 0  # entries into the worst level
    final: str = ""
    final_message: str = ""
    fresh: bool = False  # has been anything but STALE

    def add(self, t: float, level: str, message: str) -> None:
        entering = level != self.final
        self.final, self.final_message = level, message
        self.fresh = self.fresh or level != "STALE"
        if not self.fresh:
            return  # STALE before the first data: start-up, not a failure
        if self.worst_at is None or SEVERITY[level] > SEVERITY[self.worst]:
            self.worst, self.worst_at, self.worst_message, self.times_at_worst = level, t, message, 1
        elif level == self.worst and entering:
            self.times_at_worst += 1

    @property
    def severity(self) -> int:
        """For ``--fail-on``: the worst level reached once fresh (0 if never)."""
        return SEVERITY[self.worst] if self.fresh else 0

    def text(self) -> str:
        if not self.fresh:
            return f"{self.name}: STALE all along ({self.final_message})"
        final = "" if self.final == self.worst else f", final {self.final}"
        if self.worst == "OK":
            return f"{self.name}: OK{final}"
        times = f" ({self.times_at_worst} times)" if self.times_at_worst > 1 else ""
        return f"{self.name}: worst {self.worst} at t={self.worst_at:.3f} s{times}: {self.worst_message}{final}"


class RunStats:
    """Fed with the run's target, measured position, measured tensions and statuses (stamps in
    seconds of simulation time); :meth:`summary` at the end."""

    def __init__(self, mech: Mechanism, rule: SlackRule, figure_points: int = 20_000):
        self.mech, self.rule = mech, rule
        self.slack = SlackTracker(mech.cable_names, rule)
        self.target, self.measured = Series(figure_points), Series(figure_points)
        self.tensions = Series(figure_points)
        self.statuses: dict[str, StatusHistory] = {}
        self.tracking = TrackingStats()  # the monitor's pairing of target and measurement
        self.t_min, self.t_max = math.inf, -math.inf

    def _time(self, t: float) -> None:
        self.t_min, self.t_max = min(self.t_min, t), max(self.t_max, t)

    def on_target(self, t: float, p: np.ndarray) -> None:
        self._time(t)
        self.target.add(t, p)
        self.tracking.target(t, p)

    def on_measured(self, t: float, p: np.ndarray) -> None:
        self._time(t)
        self.measured.add(t, p)
        self.tracking.measured(t, p)

    def on_tensions(self, t: float, tensions: np.ndarray) -> None:
        self._time(t)
        self.tensions.add(t, tensions)
        self.slack.update(t, dict(zip(self.mech.cable_names, tensions)))

    def on_status(self, t: float, name: str, level: str, message: str) -> None:
        self.statuses.setdefault(name, StatusHistory(name)).add(t, level, message)

    def flush(self) -> None:
        """Judge the measurements that came after the last target against it."""
        self.tracking.flush()

    def summary(self) -> "Summary":
        self.flush()
        low = self.slack.lowest
        duration = self.t_max - self.t_min if self.t_max > self.t_min else 0.0
        return Summary(duration, self.tracking.rms, self.tracking.max, self.tracking.final, float("nan") if low is None else low[1],
                       "-" if low is None else low[0], list(self.slack.events), self.rule,
                       self.slack.longest_short_dip, {n: copy.copy(h) for n, h in sorted(self.statuses.items())})

    def run_data(self) -> "RunData":
        dof, n = self.mech.dof, len(self.mech.cable_names)
        return RunData(*self.target.arrays(dof), *self.measured.arrays(dof), *self.tensions.arrays(n))


@dataclass
class RunData:
    """Time series of a run for the figure (seconds; positions (n, dof); tensions (n, n_cables))."""

    target_t: np.ndarray
    target: np.ndarray
    measured_t: np.ndarray
    measured: np.ndarray
    tension_t: np.ndarray
    tensions: np.ndarray


@dataclass
class Summary:
    duration: float
    tracking_rms: float
    tracking_max: float
    final_error: float
    min_tension: float
    min_tension_cable: str
    slack_events: list
    rule: SlackRule
    longest_short_dip: float = 0.0
    statuses: dict[str, StatusHistory] = field(default_factory=dict)
    bag: str | None = None
    figure: str | None = None

    @property
    def threshold(self) -> float:
        return self.rule.threshold

    def worst(self) -> int:
        """The highest severity any status reached (see :data:`SEVERITY`)."""
        return max((h.severity for h in self.statuses.values()), default=0)

    def fails(self, fail_on: str | None) -> list[StatusHistory]:
        """The statuses that reached the ``--fail-on`` level (``warn`` or ``error``)."""
        if not fail_on:
            return []
        level = FAIL_LEVELS[fail_on]
        return [h for h in self.statuses.values() if h.severity >= level]

    def text(self) -> str:
        r = self.rule
        events = self.slack_events
        slack = f"{len(events)}" + (": " + "; ".join(e.text() for e in events[:5]) if events else "")
        if len(events) > 5:
            slack += f"; ... ({len(events) - 5} more)"
        if not events and self.min_tension < r.threshold:
            slack += (f" (the lowest tension stayed below {r.threshold:g} N for at most "
                      f"{self.longest_short_dip * 1e3:.0f} ms, shorter than the {r.debounce * 1e3:.0f} ms debounce)")
        lines = [
            f"duration (sim)      {self.duration:.2f} s",
            f"tracking error      rms {self.tracking_rms * 1e3:.2f} mm, max {self.tracking_max * 1e3:.2f} mm, "
            f"final {self.final_error * 1e3:.2f} mm",
            f"lowest tension      {self.min_tension:.2f} N (cable {self.min_tension_cable}; slack below {r.threshold:g} N "
            f"for {r.debounce * 1e3:.0f} ms, taut again at {r.release_level:g} N)",
            f"slack events        {slack}",
        ]
        for history in self.statuses.values():
            lines.append(f"status              {history.text()}")
        if self.figure:
            lines.append(f"figure              {self.figure}")
        if self.bag:
            lines.append(f"bag                 {self.bag}")
        return "\n".join(lines)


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
