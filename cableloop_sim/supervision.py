"""The monitor's judgements, without ROS: slack cables (one rule with hysteresis, also used by
the run summary), over-tension, workspace, tracking, the driver's liveness and whether every node
runs the same mechanism. Each check turns measurements into a :class:`Status` (level, message, values);
the monitor node only converts them to ``diagnostic_msgs`` and publishes."""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from .errors import InputError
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


@dataclass(frozen=True)
class Latch:
    """A judgement with hysteresis on one signal: it *sets* once the value has been past ``level``
    (below it, or above it with ``above=True``) for ``onset`` seconds, and *resets* once the value
    has been back on the good side of ``release`` for ``hold`` seconds. Between ``level`` and
    ``release`` it keeps its state, so a signal hovering at a limit does not flap."""

    level: float
    release: float
    onset: float = 0.0
    hold: float = 0.0
    above: bool = False

    def __post_init__(self) -> None:
        for name in ("level", "release", "onset", "hold"):
            if not np.isfinite(getattr(self, name)):
                raise InputError(f"{name} must be finite, got {getattr(self, name)!r}")
        if self.onset < 0 or self.hold < 0:
            raise InputError(f"onset and hold must be >= 0 s, got {self.onset!r}, {self.hold!r}")
        if (self.release > self.level) if self.above else (self.release < self.level):
            side = "at most" if self.above else "at least"
            raise InputError(f"release level must be {side} the level {self.level:g}, got {self.release:g}")

    def past(self, value: float) -> bool:
        return value > self.level if self.above else value < self.level

    def back(self, value: float) -> bool:
        return value <= self.release if self.above else value >= self.release


class LatchState:
    """One channel of a :class:`Latch` over time: ``step(t, value)`` returns True when the state
    changed. ``set_at`` is when the value first went past the level in the episode that set it
    (the onset of the event), ``pending`` how long a not-yet-debounced crossing has lasted."""

    __slots__ = ("rule", "active", "since", "set_at", "extreme")

    def __init__(self, rule: Latch):
        self.rule = rule
        self.active = False
        self.since: float | None = None  # start of the present crossing (towards a change of state)
        self.set_at: float | None = None
        self.extreme: float | None = None  # worst value of the present (or pending) episode

    def step(self, t: float, value: float) -> bool:
        r = self.rule
        worse = (lambda a, b: max(a, b)) if r.above else (lambda a, b: min(a, b))
        if not self.active:
            if r.past(value):
                if self.since is None:
                    self.since, self.extreme = t, value
                else:
                    self.extreme = worse(self.extreme, value)
                if t - self.since >= r.onset - 1e-12:
                    self.active, self.set_at, self.since = True, self.since, None
                    return True
            else:
                self.since = None
            return False
        self.extreme = worse(self.extreme, value) if self.extreme is not None else value
        if r.back(value):
            if self.since is None:
                self.since = t
            if t - self.since >= r.hold - 1e-12:
                self.active, self.since = False, None
                return True
        else:
            self.since = None
        return False

    def pending(self, t: float) -> float:
        """Seconds a crossing towards a change of state has lasted (0 if none)."""
        return 0.0 if self.since is None else t - self.since


@dataclass(frozen=True)
class SlackRule:
    """The one slack judgement (monitor, run summary, tests): a cable is *slack* once its tension
    has stayed below ``threshold`` for ``debounce`` seconds, and *taut* again once it has stayed at
    or above ``release`` for ``debounce`` seconds (hysteresis: a tension hovering at the threshold
    neither flaps nor counts twice). Defaults from the mechanism: the threshold is half its
    ``min_tension`` (the floor the controller keeps every cable at, so servo and stretch errors do
    not read as slack), the release ``min_tension`` itself."""

    threshold: float
    debounce: float = 0.01
    release: float | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.threshold) and self.threshold >= 0):
            raise InputError(f"slack threshold must be a finite tension >= 0 N, got {self.threshold!r}")
        if not (np.isfinite(self.debounce) and self.debounce >= 0):
            raise InputError(f"slack debounce must be a finite time >= 0 s, got {self.debounce!r}")
        if self.release is not None and not (np.isfinite(self.release) and self.release >= self.threshold):
            raise InputError(f"slack release must be at least the threshold {self.threshold:g} N, got {self.release!r}")

    @classmethod
    def for_mechanism(cls, mech: Mechanism, threshold: float | None = None, debounce: float = 0.01,
                      release: float | None = None) -> "SlackRule":
        f_min = float(mech.config["min_tension"])
        thr = 0.5 * f_min if threshold is None or threshold < 0 else float(threshold)
        rel = max(f_min, thr) if release is None or release < 0 else float(release)
        return cls(thr, float(debounce), rel)

    @property
    def release_level(self) -> float:
        return 2.0 * self.threshold if self.release is None else float(self.release)

    def latch(self) -> Latch:
        return Latch(self.threshold, self.release_level, onset=self.debounce, hold=self.debounce)


@dataclass
class SlackEvent:
    """One slack episode of one cable: from the onset (first sample below the threshold) to the
    moment it counted as taut again (None while still slack); its lowest tension."""

    cable: str
    start: float
    end: float | None
    lowest: float

    def text(self) -> str:
        until = "still slack at the end" if self.end is None else f"{(self.end - self.start) * 1e3:.0f} ms"
        return f"t={self.start:.3f} s {self.cable} slack (lowest {self.lowest:.3g} N, {until})"


class SlackTracker:
    """Applies a :class:`SlackRule` to a stream of tensions (by cable name): the slack cables now,
    every slack episode so far, and the dips below the threshold too short to count."""

    def __init__(self, names: Sequence[str], rule: SlackRule):
        self.names = list(names)
        self.rule = rule
        latch = rule.latch()
        self._state = {n: LatchState(latch) for n in self.names}
        self.events: list[SlackEvent] = []
        self._open: dict[str, SlackEvent] = {}
        self.last: dict[str, float] = {}
        self.lowest: tuple[str, float] | None = None  # over the whole stream
        self.longest_short_dip = 0.0  # s below the threshold without becoming slack
        self._dip_start: dict[str, float | None] = {n: None for n in self.names}
        self.t: float | None = None

    def update(self, t: float, tensions: Mapping[str, float]) -> bool:
        """Feed one sample; True if some cable changed state."""
        changed = False
        self.t = t
        for name in self.names:
            value = float(tensions[name])
            self.last[name] = value
            if self.lowest is None or value < self.lowest[1]:
                self.lowest = (name, value)
            st = self._state[name]
            was = st.active
            if st.step(t, value):
                changed = True
                if st.active:
                    ev = SlackEvent(name, float(st.set_at), None, float(st.extreme))
                    self.events.append(ev)
                    self._open[name] = ev
                    self._dip_start[name] = None
                else:
                    ev = self._open.pop(name)
                    ev.end = float(t)
                    st.extreme = None
            elif st.active:
                self._open[name].lowest = min(self._open[name].lowest, value)
            if not was and not st.active:  # a dip that may end short of the debounce
                if value < self.rule.threshold:
                    if self._dip_start[name] is None:
                        self._dip_start[name] = t
                elif self._dip_start[name] is not None:
                    self.longest_short_dip = max(self.longest_short_dip, t - self._dip_start[name])
                    self._dip_start[name] = None
        return changed

    def slack(self) -> list[str]:
        return [n for n in self.names if self._state[n].active]

    def below(self) -> list[str]:
        """Cables below the threshold now that are not (yet) slack."""
        return [n for n in self.names if not self._state[n].active and self.last.get(n, np.inf) < self.rule.threshold]

    def pending(self, name: str) -> float:
        return self._state[name].pending(self.t or 0.0)


def slack_events(t: Sequence[float], tensions: np.ndarray, names: Sequence[str], rule: SlackRule) -> SlackTracker:
    """The rule applied to a recorded series (times (n,), tensions (n, n_cables) in ``names``
    order): the tracker after the last sample, with its ``events``."""
    tracker = SlackTracker(names, rule)
    tensions = np.asarray(tensions, dtype=float)
    for k in range(len(t)):
        tracker.update(float(t[k]), dict(zip(names, tensions[k])))
    return tracker


class SlackCheck:
    """The monitor's ``cable slack`` status: :class:`SlackTracker` on the measured tensions."""

    def __init__(self, names: Sequence[str], rule: SlackRule):
        self.rule = rule
        self.tracker = SlackTracker(names, rule)

    @property
    def threshold(self) -> float:
        return self.rule.threshold

    def update(self, t: float, tensions: Mapping[str, float]) -> Status:
        self.tracker.update(t, tensions)
        return self.status()

    def status(self, t: float | None = None) -> Status:
        tr, rule = self.tracker, self.rule
        if not tr.last:
            return Status("STALE", "no cable tensions received yet")
        values: dict[str, object] = {f"{n}_tension": round(tr.last[n], 6) for n in tr.names}
        values.update(threshold=rule.threshold, release=rule.release_level, debounce_s=rule.debounce)
        slack = tr.slack()
        if slack:
            detail = ", ".join(f"{n} ({tr.last[n]:.3g} N)" for n in slack)
            return Status("ERROR", f"cable {detail} slack: below {rule.threshold:g} N for {rule.debounce * 1e3:.0f} ms "
                          f"(taut again above {rule.release_level:g} N)", {"slack_cables": " ".join(slack), **values})
        below = tr.below()
        if below:
            n = min(below, key=lambda c: tr.last[c])
            return Status("OK", f"no cable slack; {n} at {tr.last[n]:.3g} N is below the {rule.threshold:g} N threshold "
                          f"for {tr.pending(n) * 1e3:.0f} ms (slack after {rule.debounce * 1e3:.0f} ms)", values)
        low = min(tr.names, key=lambda c: tr.last[c])
        return Status("OK", f"all cables taut (lowest {low}: {tr.last[low]:.3g} N, threshold {rule.threshold:g} N)", values)


class TensionCheck:
    """``cable tension``: WARN while a measured tension is above the cable rating ``max_tension``
    (immediately), clear once every cable has stayed at or below ``release`` (95 % of the rating)
    for ``hold`` seconds."""

    def __init__(self, names: Sequence[str], max_tension: float, hold: float = 0.1, release: float = 0.95):
        self.names = list(names)
        self.max_tension = float(max_tension)
        latch = Latch(self.max_tension, release * self.max_tension, onset=0.0, hold=hold, above=True)
        self._state = {n: LatchState(latch) for n in self.names}
        self.last: dict[str, float] = {}
        self.peak: dict[str, float] = {}

    def update(self, t: float, tensions: Mapping[str, float]) -> Status:
        for name in self.names:
            value = float(tensions[name])
            self.last[name] = value
            st = self._state[name]
            if st.step(t, value) and st.active:
                self.peak[name] = value
            if st.active:
                self.peak[name] = max(self.peak.get(name, value), value)
        return self.status()

    def status(self) -> Status:
        if not self.last:
            return Status("STALE", "no cable tensions received yet")
        over = [n for n in self.names if self._state[n].active]
        high = max(self.names, key=lambda n: self.last[n])
        values = {"max_tension": self.max_tension, "highest_cable": high, "highest_tension": round(self.last[high], 6)}
        if over:
            detail = ", ".join(f"{n} at {self.last[n]:.4g} N (peak {self.peak[n]:.4g} N)" for n in over)
            return Status("WARN", f"cable {detail} above max_tension {self.max_tension:g} N",
                          {**values, "over_cables": " ".join(over)})
        return Status("OK", f"every cable within max_tension {self.max_tension:g} N (highest {high}: "
                      f"{self.last[high]:.4g} N)", values)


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


class TimeAlignedError:
    """Tracking error of each measured position against the target *of its own time*: the one
    pairing of target and measurement, used by the monitor's tracking status and the run summary.

    Both streams carry simulation-time stamps. Between the two latest targets the target is
    interpolated linearly; a measurement newer than the latest target waits (at most ``pending``
    of them) until a target at or after its time arrives. Pairing the latest of each instead
    makes a controller whose targets come late (a loaded host) show speed x lag as error: the
    monitor said 5 mm where the summary, aligned, measured 0.8 mm."""

    def __init__(self, pending: int = 10_000):
        self._targets: deque[tuple[float, np.ndarray]] = deque(maxlen=2)
        self._waiting: deque[tuple[float, np.ndarray]] = deque(maxlen=pending)

    def target(self, t: float, p) -> list[tuple[float, float, np.ndarray, np.ndarray]]:
        """Add the target at time ``t``; returns the measurements it lets be judged, each as
        (t, error, target, measured)."""
        self._targets.append((float(t), np.asarray(p, dtype=float)))
        judged = []
        while self._waiting and self._waiting[0][0] <= t:
            judged.append(self._judge(*self._waiting.popleft()))
        return judged

    def measured(self, t: float, p) -> list[tuple[float, float, np.ndarray, np.ndarray]]:
        """Add the measurement at time ``t``: judged at once if a target of its time is in,
        else kept until one is (nothing before the first target)."""
        p = np.asarray(p, dtype=float)
        if not self._targets:
            return []
        if t > self._targets[-1][0]:
            self._waiting.append((float(t), p))
            return []
        return [self._judge(float(t), p)]

    def flush(self) -> list[tuple[float, float, np.ndarray, np.ndarray]]:
        """Judge the waiting measurements against the latest target (the end of a run)."""
        judged = [self._judge(*m) for m in self._waiting]
        self._waiting.clear()
        return judged

    def _judge(self, t: float, p: np.ndarray) -> tuple[float, float, np.ndarray, np.ndarray]:
        (t0, p0), (t1, p1) = self._targets[0], self._targets[-1]
        if t1 <= t0 or t >= t1:
            target = p1
        elif t <= t0:
            target = p0
        else:
            target = p0 + (p1 - p0) * (t - t0) / (t1 - t0)
        return t, float(np.linalg.norm(target - p)), target, p


class TrackingStats:
    """The tracking error of a whole run (rms, max, final), each measurement judged by
    :class:`TimeAlignedError`: the run summary and the ROS-free closed loop accumulate the
    same pairs the monitor judges."""

    def __init__(self) -> None:
        self.aligned = TimeAlignedError()
        self.sq, self.n, self.max, self.final = 0.0, 0, 0.0, 0.0

    def _add(self, judged: list[tuple[float, float, np.ndarray, np.ndarray]]) -> None:
        for _, e, _, _ in judged:
            self.sq, self.n, self.max, self.final = self.sq + e * e, self.n + 1, max(self.max, e), e

    def target(self, t: float, p) -> None:
        self._add(self.aligned.target(t, p))

    def measured(self, t: float, p) -> None:
        self._add(self.aligned.measured(t, p))

    def flush(self) -> None:
        """Judge the measurements after the last target against it (the end of a run)."""
        self._add(self.aligned.flush())

    @property
    def rms(self) -> float:
        return math.sqrt(self.sq / self.n) if self.n else 0.0


class TrackingCheck:
    """Distance between the target and the measured end-effector: WARN above ``warn``, ERROR above
    ``error`` (metres), each level with hysteresis: it clears once the error has stayed below
    ``release`` x its limit for ``hold`` seconds (of the measurements' time), so an error
    hovering at a limit does not flap. Targets given with their time (``target_t``) are paired
    with the measurements of the same time (:class:`TimeAlignedError`); a target without one
    holds until the next."""

    def __init__(self, warn: float, error: float, hold: float = 0.1, release: float = 0.8):
        self.target: np.ndarray | None = None  # the last pair judged
        self.measured: np.ndarray | None = None
        self.error_m: float | None = None
        #: what ``measured`` is: ``ee_position`` (ground truth) or ``ee_estimate`` (from the
        #: encoders and load cells, on a robot without an external measurement)
        self.source = "ee_position"
        self.hold, self.release = float(hold), float(release)
        self._aligned = TimeAlignedError()
        self._timeless: np.ndarray | None = None
        self.set_limits(warn, error)

    def set_limits(self, warn: float, error: float) -> None:
        self.warn, self.error = float(warn), float(error)
        self._warn = LatchState(Latch(self.warn, self.release * self.warn, hold=self.hold, above=True))
        self._error = LatchState(Latch(self.error, self.release * self.error, hold=self.hold, above=True))
        self._t = 0.0

    def update(self, target=None, measured=None, t: float | None = None, target_t: float | None = None,
               source: str | None = None) -> Status:
        """A target (at ``target_t``, else timeless) and/or a measurement (at ``t``; ``source``:
        what measured it, ``ee_position`` or ``ee_estimate``)."""
        if measured is not None and source is not None:
            self.source = source
        if t is not None:
            self._t = float(t)
        judged: list[tuple[float, float, np.ndarray, np.ndarray]] = []
        if target is not None:
            if target_t is None:
                self._timeless = np.asarray(target, dtype=float)
            else:
                self._timeless = None
                judged += self._aligned.target(target_t, target)
        if measured is not None:
            if self._timeless is not None:
                p = np.asarray(measured, dtype=float)
                judged.append((self._t, float(np.linalg.norm(self._timeless - p)), self._timeless, p))
            else:
                judged += self._aligned.measured(self._t, measured)
        elif target is not None and self._timeless is not None and self.measured is not None:
            judged.append((self._t, float(np.linalg.norm(self._timeless - self.measured)), self._timeless, self.measured))
        for tj, err, tgt, meas in judged:
            self.target, self.measured, self.error_m = tgt, meas, err
            self._warn.step(tj, err)
            self._error.step(tj, err)
        return self.status()

    def status(self) -> Status:
        if self.error_m is None:
            return Status("STALE", "waiting for target and measured position")
        err = self.error_m
        values = {"error_m": round(err, 9), "target": self.target.round(6).tolist(),
                  "measured": self.measured.round(6).tolist(), "source": self.source}
        of = f"tracking error {err * 1e3:.2f} mm ({self.source})"
        if self._error.active:
            return Status("ERROR", f"{of}, above {self.error * 1e3:.2f} mm since t={self._error.set_at:.3f} s", values)
        if self._warn.active:
            return Status("WARN", f"{of}, above {self.warn * 1e3:.2f} mm since t={self._warn.set_at:.3f} s", values)
        return Status("OK", of, values)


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


class PaceCheck:
    """Whether a real-time driver keeps to its real-time factor: the achieved factor is the
    simulation time its states advanced over the last ``window`` seconds of wall clock
    (their stamps against their arrival). WARN once it falls below ``warn`` of the target
    (the host cannot keep up: set-points come late, tracking suffers), OK again at ``release``
    of it. Nothing is judged without a target (lock-step, fast mode)."""

    def __init__(self, window: float = 1.0, warn: float = 0.9, release: float = 0.95):
        self.window, self.warn, self.release = float(window), float(warn), float(release)
        self.target: float | None = None
        self.samples: deque[tuple[float, float]] = deque()
        self.slow = False
        self.achieved: float | None = None

    def set_target(self, target: float | None) -> None:
        if target != self.target:
            self.target, self.slow, self.achieved = target, False, None
            self.samples.clear()

    def beat(self, wall: float, sim: float) -> None:
        if self.target is None:
            return
        if self.samples and sim < self.samples[-1][1]:
            self.samples.clear()  # the clock went back (a restarted driver)
        self.samples.append((wall, sim))
        while self.samples and wall - self.samples[0][0] > self.window:
            self.samples.popleft()

    def judge(self, wall: float) -> bool | None:
        """Update the verdict (True: too slow); None while there is nothing to judge."""
        if self.target is None or len(self.samples) < 2:
            return None
        (w0, s0), (w1, s1) = self.samples[0], self.samples[-1]
        span = max(wall, w1) - w0  # no state since w1 counts as time without progress
        if span < 0.5 * self.window:
            return None
        self.achieved = (s1 - s0) / span
        ratio = self.achieved / self.target
        if not self.slow and ratio < self.warn:
            self.slow = True
        elif self.slow and ratio >= self.release:
            self.slow = False
        return self.slow

    def status(self, wall: float) -> Status | None:
        """WARN with the achieved factor while too slow; None when OK or not judged."""
        if self.judge(wall):
            return Status("WARN", f"driver runs at {self.achieved:.2f}x real time (target {self.target:g}x): "
                          "this host cannot keep up, set-points arrive late",
                          {"achieved_rtf": round(self.achieved, 3), "target_rtf": self.target})
        return None


class MechanismCheck:
    """``mechanism``: ERROR when the nodes heard from (their ``mechanism`` statuses carry the
    identity of :func:`cableloop_sim.identity.mechanism_identity`) do not all run the monitor's
    own mechanism. A node not heard from for ``timeout`` seconds (wall clock) is forgotten, so a
    node restarted with the right robot clears the error."""

    def __init__(self, node: str, mechanism: str, identity: str, timeout: float = 5.0):
        self.node, self.mechanism, self.identity = node, mechanism, identity
        self.timeout = float(timeout)
        self.heard_from: dict[str, tuple[str, str, float]] = {}

    def heard(self, node: str, mechanism: str, identity: str, wall: float) -> None:
        self.heard_from[node] = (mechanism, identity, wall)

    def status(self, wall: float) -> Status:
        self.heard_from = {n: v for n, v in self.heard_from.items() if wall - v[2] <= self.timeout}
        others = sorted((n, v) for n, v in self.heard_from.items() if n != self.node)
        values = {"mechanism": self.mechanism, "mechanism_id": self.identity,
                  **{f"{n}_mechanism_id": v[1] for n, v in others}}
        wrong = [(n, v) for n, v in others if v[1] != self.identity]
        if wrong:
            detail = "; ".join(f"{n} runs {v[0]} (id {v[1]})" for n, v in wrong)
            return Status("ERROR", f"nodes disagree about the robot: {detail}, but {self.node} runs "
                          f"{self.mechanism} (id {self.identity})", values)
        names = ", ".join([self.node] + [n for n, _ in others])
        return Status("OK", f"{names} run {self.mechanism} (id {self.identity})", values)
