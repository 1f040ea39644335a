"""Goal sources without ROS: a circle, a square, a CSV file of timed goals. A source is a schedule
of (time s, goal) pairs and velocity commands, polled with ``source.poll(t, target)`` each cycle;
``cableloop run --goals`` feeds one to ``/cableloop/goal`` (:mod:`cableloop_ros.goals`), and the
ROS-free closed loop (:mod:`cableloop_sim.closed_loop`, campaigns) applies it to the reference
generator directly."""
from __future__ import annotations

import csv
import io
import re
from pathlib import Path

import numpy as np

from .errors import InputError
from .mechanism import Mechanism

SOURCES = ("circle", "square", "calibration", "none")


def inscribed_size(mech: Mechanism) -> float:
    """Radius of the largest origin-centred disk/ball inside the footprint."""
    return float(np.min(-mech.footprint.offsets / np.linalg.norm(mech.footprint.normals, axis=1)))


class CircleSource:
    """A circle of radius ``fraction`` x the inscribed radius, traced at ``speed``: first a goal at
    its start point, then velocity commands (``/cableloop/goal_twist``) along the tangent with a
    proportional correction towards the circle, so the reference moves smoothly instead of
    stopping at waypoints; at the end, a last goal back at the start point."""

    def __init__(self, mech: Mechanism, speed: float, fraction: float = 0.5, laps: float = 2.0,
                 gain: float = 5.0, rate: float = 250.0):
        self.mech, self.speed, self.gain, self.period = mech, float(speed), float(gain), 1.0 / rate
        self.radius = fraction * inscribed_size(mech)
        self.omega = self.speed / self.radius
        self.start_point = _xy(mech, self.radius, 0.0)
        self.t_start = 0.5 + 1.5 * self.radius / self.speed  # time to reach the start point
        self.t_stop = self.t_start + laps * 2 * np.pi / self.omega
        self.end = self.t_stop + 0.2
        self._sent_start = self._sent_end = False
        self._last = -np.inf

    def poll(self, t: float, target: np.ndarray | None) -> list[tuple[str, np.ndarray]]:
        out: list[tuple[str, np.ndarray]] = []
        if not self._sent_start:
            self._sent_start = True
            out.append(("goal", self.start_point.copy()))
        if self.t_start <= t < self.t_stop and target is not None and t - self._last >= self.period - 1e-9:
            self._last = t
            th = self.omega * (t - self.t_start)
            on_circle = _xy(self.mech, self.radius * np.cos(th), self.radius * np.sin(th))
            tangent = np.zeros(self.mech.dof)
            tangent[:2] = self.speed * np.array([-np.sin(th), np.cos(th)])
            out.append(("twist", tangent + self.gain * (on_circle - target)))
        if t >= self.t_stop and not self._sent_end:
            self._sent_end = True
            out.append(("goal", self.start_point.copy()))
        return out


class ScheduleSource:
    """Goals at given times: (t, goal) pairs, each published once when due."""

    def __init__(self, schedule: list[tuple[float, np.ndarray]]):
        self.schedule = schedule
        self.next = 0
        self.end = schedule[-1][0] if schedule else 0.0

    def poll(self, t: float, target: np.ndarray | None) -> list[tuple[str, np.ndarray]]:
        out = []
        while self.next < len(self.schedule) and self.schedule[self.next][0] <= t + 1e-12:
            out.append(("goal", np.asarray(self.schedule[self.next][1], float)))
            self.next += 1
        return out


def square(mech: Mechanism, speed: float, fraction: float = 0.6, dwell: float = 0.5) -> list[tuple[float, np.ndarray]]:
    """The corners of a square of half size ``fraction`` x the inscribed radius/sqrt2, with a
    pause at each, then back home."""
    h = fraction * inscribed_size(mech) / np.sqrt(2)
    corners = [(h, h), (-h, h), (-h, -h), (h, -h), (h, h)]
    leg = 2 * h / speed
    out, t = [], 0.0
    for i, (x, y) in enumerate(corners):
        out.append((t, _xy(mech, x, y)))
        t += (leg * (1.5 if i == 0 else 1.0)) + dwell
    out.append((t, mech.home.copy()))
    return out


#: Column names of a goal file, in the order the rows give them when there is no header.
CSV_COLUMNS = ("t", "x", "y", "z")


def from_csv(mech: Mechanism, path: str | Path) -> list[tuple[float, np.ndarray]]:
    """Rows ``t, x, y[, z]`` (seconds, metres), UTF-8; ``#`` comments are allowed. A first row
    that names the columns (``t, x, y[, z]`` in any order, optionally with a unit: ``t [s]``)
    sets their order; a first row that is not numbers and does not name them is refused."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"goal file {str(path)!r} does not exist")
    expected = CSV_COLUMNS[: 1 + mech.dof]
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset {exc.start}); "
                         "save the goal file as UTF-8 CSV") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror})") from None
    out: list[tuple[float, np.ndarray]] = []
    order: list[int] | None = None  # column index of t, x, y[, z] (None: that order)
    header_seen = False
    for lineno, row in enumerate(csv.reader(io.StringIO(text)), start=1):
        if not row or not "".join(row).strip() or row[0].strip().startswith("#"):
            continue
        try:
            values = [float(v) for v in row]
        except ValueError:
            if not out and not header_seen:
                header_seen = True
                order = _header_order(row, expected, f"{path}:{lineno}")
                continue
            raise InputError(f"{path}:{lineno}: expected numbers {', '.join(expected)}, got {row}") from None
        if len(values) != len(expected) or not np.all(np.isfinite(values)):
            raise InputError(f"{path}:{lineno}: expected {len(expected)} finite numbers (t and a {mech.dof}-D goal), got {row}")
        if order is not None:
            values = [values[i] for i in order]
        out.append((values[0], np.array(values[1:])))
    if not out:
        raise InputError(f"{path}: no goals in the file")
    times = [t for t, _ in out]
    if any(b < a for a, b in zip(times, times[1:])):
        raise InputError(f"{path}: goal times must not decrease")
    return out


def _header_order(row: list[str], expected: tuple[str, ...], where: str) -> list[int]:
    """Index of each expected column in a header row; an InputError if it does not name them."""
    names = [re.split(r"[\s\[(]", cell.strip(), maxsplit=1)[0].lower() for cell in row]
    if sorted(names) != sorted(expected):
        raise InputError(f"{where}: header {row} does not name the columns {', '.join(expected)} "
                         "(any order; or give no header and rows in that order)")
    return [names.index(name) for name in expected]


def _xy(mech: Mechanism, x: float, y: float) -> np.ndarray:
    p = mech.home.copy()
    p[0] += x
    p[1] += y
    return p
