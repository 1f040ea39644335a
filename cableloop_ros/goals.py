"""Goal sources for ``cableloop run``: a circle, a square, the calibration excitation path
(:func:`cableloop_sim.calibration.excitation_schedule`: poses over the workspace with dwells, for
``cableloop calibrate``), a CSV file of timed goals, or none (pure teleop). A source is a schedule of (time s, goal) pairs fed to ``/cableloop/goal``."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from cableloop_sim.goal_sources import (CSV_COLUMNS, SOURCES, CircleSource, ScheduleSource, from_csv,  # noqa: F401
                                        inscribed_size, square)
from cableloop_sim import InputError, Mechanism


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
              "/cableloop/disturbance_wrench", "/cableloop/cmd_vel", "/cableloop/path")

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
                msg = m.message
                if records[m.topic] == T.CMD_VEL.name:
                    msg = msg.twist  # recorded stamped (with its cycle); cmd_vel itself is a bare Twist
                applied.append((time_ns(m.message.header.stamp), m.publish_time_ns, records[m.topic], msg))
            else:
                header = getattr(m.message, "header", None)  # cmd_vel has none: when it was received
                raw.append((0 if header is None else time_ns(header.stamp), m.log_time_ns, m.topic, m.message))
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
