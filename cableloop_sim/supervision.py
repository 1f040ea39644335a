"""The monitor's judgements, without ROS: slack cables (debounced), workspace, tracking and the
driver's liveness. Each check turns measurements into a :class:`Status` (level, message, values);
the monitor node only converts them to ``diagnostic_msgs`` and publishes."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from .mechanism import Mechanism

LEVELS = ("OK", "WARN", "ERROR", "STALE")


@dataclass(frozen=True)
class Status:
    level: str
    message: str
    values: dict[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.level not in LEVELS:
            raise ValueError(f"unknown level {self.level!r}")


def _fmt(p) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in np.asarray(p, dtype=float)) + ")"


class SlackCheck:
    """A cable is slack when its tension has stayed below ``threshold`` for ``debounce`` seconds."""

    def __init__(self, names: Sequence[str], threshold: float, debounce: float):
        self.names = list(names)
        self.threshold = float(threshold)
        self.debounce = float(debounce)
        self._below_since: dict[str, float | None] = {n: None for n in self.names}
        self._last: dict[str, float] = {}

    def update(self, t: float, tensions: Mapping[str, float]) -> Status:
        for name in self.names:
            value = float(tensions[name])
            self._last[name] = value
            if value < self.threshold:
                if self._below_since[name] is None:
                    self._below_since[name] = t
            else:
                self._below_since[name] = None
        return self.status(t)

    def slack(self, t: float) -> list[str]:
        return [n for n, since in self._below_since.items() if since is not None and t - since >= self.debounce - 1e-12]

    def status(self, t: float) -> Status:
        if not self._last:
            return Status("STALE", "no cable tensions received yet")
        slack = self.slack(t)
        values = {f"{n}_tension": round(self._last[n], 6) for n in self.names}
        values["threshold"] = self.threshold
        if slack:
            detail = ", ".join(f"{n} ({self._last[n]:.3g} N)" for n in slack)
            return Status("ERROR", f"cable {detail} slack: below {self.threshold:g} N for {self.debounce * 1e3:.0f} ms",
                          {"slack_cables": " ".join(slack), **values})
        low = min(self.names, key=lambda n: self._last[n])
        return Status("OK", f"all cables taut (lowest {low}: {self._last[low]:.3g} N)", values)


class WorkspaceCheck:
    """ERROR while the measured end-effector is outside the footprint, or where the model cannot
    hold it for the payload by the feasibility rule (:mod:`cableloop_sim.feasibility`: every
    limit, named in the message and in ``values['limit']``); WARN while the latest goal stands
    rejected or clamped by the kinematics node (its message names the limit)."""

    def __init__(self, mech: Mechanism, f_min: float, margin: float = 0.0):
        self.mech = mech
        self.f_min = float(f_min)
        self.payload = np.zeros(mech.dof)
        self.goal_problem: str | None = None
        self.position: np.ndarray | None = None

    def goal_status(self, level: str, message: str) -> None:
        self.goal_problem = None if level == "OK" else message

    def update(self, position) -> Status:
        self.position = np.asarray(position, dtype=float)
        return self.status()

    def status(self) -> Status:
        if self.position is None:
            return Status("STALE", "no end-effector position received yet")
        p = self.position
        values: dict[str, object] = {"position": p.round(6).tolist()}
        fp = self.mech.footprint
        if not (np.all(np.isfinite(p)) and fp.contains(p[None])[0]):
            return Status("ERROR", f"end-effector outside the footprint at {_fmt(p)} (bounds {_fmt(fp.lower)} to "
                          f"{_fmt(fp.upper)})", {**values, "limit": "footprint"})
        from .errors import CableloopError
        try:
            verdict = self.mech.feasibility(p, np.stack([self.payload, self.payload]), self.f_min)
        except CableloopError as exc:  # e.g. out of reach of a loop (ch. 2)
            return Status("ERROR", f"end-effector at {_fmt(p)} outside the static workspace: {exc}",
                          {**values, "limit": "reach"})
        if not verdict.feasible[0]:
            found = verdict.violations(0)
            slack = [n for v in found if v.kind == "min_tension" for n in v.names]
            return Status("ERROR", f"end-effector at {_fmt(p)} outside the static workspace: {verdict.reason(0)}",
                          {**values, "limit": found[0].kind, "limit_items": " ".join(found[0].names),
                           "slack_cables": " ".join(slack)})
        if self.goal_problem:
            return Status("WARN", self.goal_problem, values)
        return Status("OK", f"end-effector {_fmt(p)} inside the static workspace", values)


class TrackingCheck:
    """Distance between the target and the measured end-effector: WARN above ``warn``, ERROR above
    ``error`` (metres), judged on the latest target and the latest measurement."""

    def __init__(self, warn: float, error: float):
        self.warn, self.error = float(warn), float(error)
        self.target: np.ndarray | None = None
        self.measured: np.ndarray | None = None

    def update(self, target=None, measured=None) -> Status:
        if target is not None:
            self.target = np.asarray(target, dtype=float)
        if measured is not None:
            self.measured = np.asarray(measured, dtype=float)
        return self.status()

    def status(self) -> Status:
        if self.target is None or self.measured is None:
            return Status("STALE", "waiting for target and measured position")
        err = float(np.linalg.norm(self.target - self.measured))
        values = {"error_m": round(err, 9), "target": self.target.round(6).tolist(),
                  "measured": self.measured.round(6).tolist()}
        if err > self.error:
            return Status("ERROR", f"tracking error {err * 1e3:.2f} mm > {self.error * 1e3:.2f} mm", values)
        if err > self.warn:
            return Status("WARN", f"tracking error {err * 1e3:.2f} mm > {self.warn * 1e3:.2f} mm", values)
        return Status("OK", f"tracking error {err * 1e3:.2f} mm", values)


class LivenessCheck:
    """STALE when no driver state has arrived for ``timeout`` seconds of wall-clock time (the
    simulation clock stops with the driver, so staleness must be judged on the wall clock)."""

    def __init__(self, timeout: float):
        self.timeout = float(timeout)
        self.last: float | None = None

    def beat(self, wall: float) -> None:
        self.last = wall

    def status(self, wall: float) -> Status:
        if self.last is None:
            return Status("STALE", "no state from the driver yet")
        age = wall - self.last
        if age > self.timeout:
            return Status("STALE", f"no state from the driver for {age:.2f} s (timeout {self.timeout:g} s)",
                          {"age_s": round(age, 3)})
        return Status("OK", "driver publishing", {"age_s": round(age, 3)})
