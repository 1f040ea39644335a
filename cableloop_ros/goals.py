"""Goal sources for ``cableloop run``: a circle, a square, a CSV file of timed goals, or none
(pure teleop). A source is a schedule of (time s, goal) pairs fed to ``/cableloop/goal``."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from cableloop_sim import InputError, Mechanism

SOURCES = ("circle", "square", "none")


def inscribed_size(mech: Mechanism) -> float:
    """Radius of the largest origin-centred disk/ball inside the footprint."""
    return float(np.min(-mech.footprint.offsets / np.linalg.norm(mech.footprint.normals, axis=1)))


def circle(mech: Mechanism, speed: float, fraction: float = 0.5, laps: int = 2, rate: float = 25.0,
           start: float = 0.5) -> list[tuple[float, np.ndarray]]:
    """Waypoints round a circle of radius ``fraction`` x the inscribed radius, at ``speed`` m/s
    (first a move to its start point), in the xy plane."""
    r = fraction * inscribed_size(mech)
    period = 2 * np.pi * r / speed
    ts = np.arange(0.0, laps * period, 1.0 / rate)
    out = [(0.0, _xy(mech, r, 0.0))]
    lead = start + 1.5 * r / speed  # time to reach the circle from home
    out += [(lead + t, _xy(mech, r * np.cos(2 * np.pi * t / period), r * np.sin(2 * np.pi * t / period))) for t in ts]
    out.append((lead + laps * period, _xy(mech, r, 0.0)))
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


def from_csv(mech: Mechanism, path: str | Path) -> list[tuple[float, np.ndarray]]:
    """Rows ``t, x, y[, z]`` (seconds, metres); a header row and ``#`` comments are allowed."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"goal file {str(path)!r} does not exist")
    out = []
    with path.open(newline="") as fh:
        for lineno, row in enumerate(csv.reader(fh), start=1):
            if not row or row[0].strip().startswith("#"):
                continue
            try:
                values = [float(v) for v in row]
            except ValueError:
                if not out and lineno == 1:
                    continue  # header
                raise InputError(f"{path}:{lineno}: expected numbers t, x, y[, z], got {row}") from None
            if len(values) != 1 + mech.dof or not np.all(np.isfinite(values)):
                raise InputError(f"{path}:{lineno}: expected {1 + mech.dof} finite numbers (t and a {mech.dof}-D goal), got {row}")
            out.append((values[0], np.array(values[1:])))
    if not out:
        raise InputError(f"{path}: no goals in the file")
    times = [t for t, _ in out]
    if any(b < a for a, b in zip(times, times[1:])):
        raise InputError(f"{path}: goal times must not decrease")
    return out


def _xy(mech: Mechanism, x: float, y: float) -> np.ndarray:
    p = mech.home.copy()
    p[0] += x
    p[1] += y
    return p


def schedule(mech: Mechanism, source: str, speed: float) -> list[tuple[float, np.ndarray]]:
    """The goal schedule of a named source or a CSV path."""
    if source == "circle":
        return circle(mech, speed)
    if source == "square":
        return square(mech, speed)
    if source == "none":
        return []
    if source.endswith(".csv") or Path(source).is_file():
        return from_csv(mech, source)
    raise InputError(f"unknown goal source {source!r}: use circle, square, none or a CSV file")
