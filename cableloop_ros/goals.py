"""Goal sources for ``cableloop run``: a circle, a square, the calibration excitation path
(:func:`cableloop_sim.calibration.excitation_schedule`: poses over the workspace with dwells, for
``cableloop calibrate``), a CSV file of timed goals, or none (pure teleop). A source is a schedule of (time s, goal) pairs fed to ``/cableloop/goal``."""
from __future__ import annotations

import csv
import io
import re
from pathlib import Path

import numpy as np

from cableloop_sim import InputError, Mechanism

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


class BagInputSource:
    """The inputs of a recorded run, replayed at the simulation times they took effect, so that a
    run driven from its bag reproduces the recorded one.

    A bag with the record of applied inputs (``/cableloop/applied/...``, written by the nodes)
    is replayed from it: every input the suite acted on is there, stamped with the cycle (or
    simulation time) it was applied at, whoever sent it and however it was stamped. An older bag
    without the record is replayed from the input topics themselves, at their header stamps; a
    stamp that is not a simulation time of the run (0, or a sender's wall clock) is replaced by
    the recorded ``/clock`` at the moment the input was received."""

    TOPICS = ("/cableloop/goal", "/cableloop/goal_twist", "/cableloop/payload_wrench",
              "/cableloop/disturbance_wrench")

    def __init__(self, bag: str | Path, topics: tuple[str, ...] | None = None):
        from msgs_py import topics as T
        from msgs_py.convert import time_ns

        from .bag.reader import iter_decoded
        wanted = tuple(topics or self.TOPICS)
        records = {T.APPLIED[name].name: name for name in wanted if name in T.APPLIED}
        clock_log, clock_sim, raw, applied = [], [], [], []
        for m in iter_decoded(bag, topics=[*wanted, *records, "/clock"]):
            if m.topic == "/clock":
                clock_log.append(m.log_time_ns)
                clock_sim.append(time_ns(m.message.clock))
            elif m.topic in records:
                # ordered by send time: the order the node applied them in, across the topics
                applied.append((time_ns(m.message.header.stamp), m.publish_time_ns, records[m.topic], m.message))
            else:
                raw.append((time_ns(m.message.header.stamp), m.log_time_ns, m.topic, m.message))
        self.from_record = bool(applied)
        if self.from_record:
            out = applied
        else:
            out = []
            lo, hi = (min(clock_sim), max(clock_sim)) if clock_sim else (None, None)
            for stamp, log, topic, msg in raw:
                if clock_log and (stamp == 0 or not lo - 1_000_000_000 <= stamp <= hi + 1_000_000_000):
                    k = int(np.searchsorted(np.asarray(clock_log), log, side="right")) - 1
                    stamp = clock_sim[max(k, 0)]  # unstamped or wall-clock stamped: when it was received
                out.append((stamp, log, topic, msg))
        out.sort(key=lambda r: (r[0], r[1]))
        self.items = [(s * 1e-9, topic, msg) for s, _, topic, msg in out]
        self.next = 0
        self.end = self.items[-1][0] if self.items else 0.0

    def poll(self, t: float, target: np.ndarray | None) -> list[tuple]:
        out = []
        while self.next < len(self.items) and self.items[self.next][0] <= t + 1e-12:
            _, topic, msg = self.items[self.next]
            out.append(("raw", topic, msg))
            self.next += 1
        return out


def make_source(mech: Mechanism, source: str, speed: float):
    """The goal source of ``cableloop run --goals``: ``circle``, ``square``, ``none``, a CSV file
    of timed goals, or a recorded bag (its input topics are replayed)."""
    path = Path(source)
    if path.is_dir() or source.endswith(".mcap"):
        return BagInputSource(source)
    if source == "circle":
        return CircleSource(mech, speed)
    if source == "square":
        return ScheduleSource(square(mech, speed))
    if source == "calibration":
        from cableloop_sim.calibration import excitation_schedule
        return ScheduleSource(excitation_schedule(mech, speed))
    if source == "none":
        return ScheduleSource([])
    if source.endswith(".csv") or Path(source).is_file():
        return ScheduleSource(from_csv(mech, source))
    raise InputError(f"unknown goal source {source!r}: use circle, square, calibration, none or a CSV file")
