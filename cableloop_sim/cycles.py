"""The kinematics node's cycle grid, as pure arithmetic on integer nanoseconds.

Cycles run on a grid of ``period_ns`` in simulation time. In state-driven operation, each
measured-state stamp that reaches or crosses the next grid boundary triggers one cycle, stamped at
the latest boundary reached (a late or bursty stream never runs a cycle per missed period, and the
stamps stay on the grid). Extra cycles (a goal answered at once) never go back in time: their stamp
is at least the last one issued. A rate change re-anchors the grid at the next boundary.
"""
from __future__ import annotations

from .errors import InputError


class CycleClock:
    """``due(now_ns)`` -> the grid stamp of the cycle to run now, or None; ``stamp(ns)`` -> a
    monotone stamp for the cycle about to run."""

    def __init__(self, period_ns: int):
        self.period_ns = self._check(period_ns)
        self.next_ns: int | None = None
        self.last_ns: int | None = None

    @staticmethod
    def _check(period_ns: int) -> int:
        period = int(period_ns)
        if period <= 0:
            raise InputError(f"cycle period must be a positive number of nanoseconds, got {period_ns!r}")
        return period

    def set_period(self, period_ns: int) -> None:
        """New period from the next boundary on (grid anchored at the next state stamp)."""
        self.period_ns = self._check(period_ns)
        self.next_ns = None

    def due(self, now_ns: int) -> int | None:
        """The stamp of the cycle a state stamped ``now_ns`` triggers (the latest grid boundary
        reached), or None if no boundary was reached since the last cycle."""
        now = int(now_ns)
        if self.next_ns is None:
            self.next_ns = now - now % self.period_ns
        if now < self.next_ns:
            return None
        due = now - (now - self.next_ns) % self.period_ns
        self.next_ns = due + self.period_ns
        return due

    def stamp(self, requested_ns: int) -> int:
        """The stamp a cycle asked for at ``requested_ns`` gets: never before the last one."""
        stamp = int(requested_ns)
        if self.last_ns is not None and stamp < self.last_ns:
            stamp = self.last_ns
        self.last_ns = stamp
        return stamp
