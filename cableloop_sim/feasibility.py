"""The one feasibility rule (issue 10): can the robot do what a pose or a motion sample asks of it?

A pose (statics, ``mech.statics``) or a sample of a motion (dynamics, ch. 6: ``mech.dynamics``)
is *feasible* when

* every cable tension lies in [min_tension, max_tension]   (limits ``min_tension``, ``max_tension``),
  anywhere along its loop: with pulley friction (:mod:`cableloop_sim.friction`) a cable's tension
  changes over each pulley, and the lowest and highest along it (``Loads.loop_tensions``) count,
  not only the span's at the end-effector,
* every actuator force in [-max_actuator_force, +max_actuator_force]          (``actuator_force``),
* every spring deformation delta within the spring's stroke                           (``stroke``),
* every slider position q within its travel                                           (``travel``),
* no spring is asked to push, f_s >= 0 (a tension spring)                       (``spring_force``),
* for the redundant mechanisms, the tension distribution found tensions inside the window at all
  (``distribution``; the fallback tensions it returns then also break a bound, which is named).

:func:`judge` decides it from what the model computes (:class:`Loads`: tensions, actuator and
spring forces, actuator positions and spring deformations), never from the geometry, so that a
model with pulley radii or friction feeds it its own tensions and forces unchanged. It is the only
place that compares a model quantity with a limit: ``Mechanism.statics(...).feasible``,
``Mechanism.in_workspace``, the planner (``trajectory``), the kinematics node's rejection and
clamping (``reference``), the monitor (``supervision.WorkspaceCheck``), the workspace maps of the
analyses and ``cableloop design`` all call it. The :class:`Verdict` says, per pose, which limit
binds, for which cable, actuator or spring, and by how much, so that every message is built from it
("cable a1 would need 446 N (max 100 N)", "slider 1 would need 426 N (max 60 N)").
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

#: Every limit the rule checks, in the order messages and maps list them.
KINDS: tuple[str, ...] = ("min_tension", "max_tension", "actuator_force", "stroke", "travel",
                          "spring_force", "distribution")

#: What each limit is called in maps and summaries.
LABELS: dict[str, str] = {
    "min_tension": "lower tension bound", "max_tension": "upper tension bound",
    "actuator_force": "actuator force limit", "stroke": "spring stroke", "travel": "slider travel",
    "spring_force": "spring would push", "distribution": "no tension distribution",
}

#: Rounding allowance: a quantity is within a bound b unless beyond it by more than RTOL (1 + |b|)
#: (a tension exactly at min_tension, a pose exactly at a default range's end, are within).
RTOL = 1e-12


def _widen(bound, side: float):
    """The bound moved out by the rounding allowance (side -1 for a lower bound, +1 for an upper)."""
    return bound + side * RTOL * (1.0 + np.abs(bound))


@dataclass(frozen=True)
class Bounds:
    """The limits a mechanism's config sets (``Mechanism.bounds()``): tension window (N), actuator
    force magnitude (N), per-actuator travel and per-spring stroke as (n, 2) [low, high] ranges (m),
    or None where the mechanism has no such limit, and the names messages use."""

    min_tension: float
    max_tension: float
    max_actuator_force: float
    travel: np.ndarray | None
    stroke: np.ndarray | None
    cable_names: tuple[str, ...]
    actuator_names: tuple[str, ...]
    spring_names: tuple[str, ...] = ()
    def with_floor(self, f_min: float | None) -> "Bounds":
        """The same limits with another tension floor (None: unchanged)."""
        if f_min is None or float(f_min) == self.min_tension:
            return self
        from dataclasses import replace
        return replace(self, min_tension=float(f_min))


@dataclass(frozen=True)
class Loads:
    """What the model asks of the robot at N poses or motion samples: the rule's input.

    ``tensions`` (N, n_cables), ``actuator_forces`` (N, n_act), ``spring_forces`` (N, n_springs) or
    None, ``actuator_positions`` q (N, n_act) and ``spring_deformations`` delta (N, n_springs) or
    None, ``distributed`` (N,) whether a redundant mechanism's distribution succeeded (None: not
    redundant), ``loop_tensions`` (N, n_cables, k) the tensions further along each cable (beyond
    its frame pulley, with friction; None: the span's tension is the cable's everywhere)."""

    tensions: np.ndarray
    actuator_forces: np.ndarray
    spring_forces: np.ndarray | None = None
    actuator_positions: np.ndarray | None = None
    spring_deformations: np.ndarray | None = None
    distributed: np.ndarray | None = None
    loop_tensions: np.ndarray | None = None

    def tension_extremes(self) -> tuple[np.ndarray, np.ndarray]:
        """(lowest, highest) tension anywhere along each cable, (N, n_cables) each."""
        t = self.tensions
        if self.loop_tensions is None:
            return t, t
        return np.minimum(t, self.loop_tensions.min(axis=2)), np.maximum(t, self.loop_tensions.max(axis=2))


@dataclass(frozen=True)
class Violation:
    """One broken limit at one pose: its ``kind``, the cable/actuator/spring (``name``, index
    ``index``), the quantity the model needs (``value``), the bound it breaks and by how much."""

    kind: str
    name: str
    index: int
    value: float
    bound: float
    excess: float
    low: float = float("nan")  # the range, for travel and stroke
    high: float = float("nan")
    others: tuple[str, ...] = ()  # further items breaking the same limit there, worst first

    @property
    def names(self) -> tuple[str, ...]:
        """Every item breaking this limit, the worst first."""
        return (self.name,) + self.others

    def message(self) -> str:
        """One clause in words, e.g. ``cable a1 would need 446 N (max 100 N)``."""
        k, n, v = self.kind, self.name, self.value
        if k == "max_tension":
            text = f"cable {n} would need {v:.3g} N (max {self.bound:g} N)"
        elif k == "min_tension":
            text = f"cable {n} would go slack ({v:.3g} N, min {self.bound:g} N)"
        elif k == "actuator_force":
            text = f"{display(n)} would need {abs(v):.3g} N (max {self.bound:g} N)"
        elif k == "travel":
            text = f"{display(n)} would need to move to {v:.4g} m (travel {self.low:.4g} to {self.high:.4g} m)"
        elif k == "stroke":
            text = f"{display(n)} would need a deformation of {v:.4g} m (stroke {self.low:.4g} to {self.high:.4g} m)"
        elif k == "spring_force":
            text = f"{display(n)} would have to push ({v:.3g} N)"
        else:
            text = f"no tension distribution within [{self.low:g}, {self.high:g}] N balances the load"
        if self.others:
            text += f" (also {', '.join(('cable ' + o) if k in _CABLE_KINDS else display(o) for o in self.others)})"
        return text


_CABLE_KINDS = ("min_tension", "max_tension")


def display(name: str) -> str:
    """``slider1`` -> ``slider 1`` (actuator and spring names in messages)."""
    return re.sub(r"^([A-Za-z]+)(\d+)$", r"\1 \2", name)


@dataclass(frozen=True)
class _Detail:
    """Per kind (those that apply): the worst item's excess beyond its bound (N,) (<= 0: within),
    its index, value and bound, the per-item excess (N, n), and the item names."""

    excess: dict[str, np.ndarray]
    index: dict[str, np.ndarray]
    value: dict[str, np.ndarray]
    bound: dict[str, np.ndarray]
    items: dict[str, np.ndarray]
    names: dict[str, Sequence[str]]


class Verdict:
    """The rule's answer for N poses (one or more checks of them, e.g. the corners of a force box).

    ``feasible`` (N,) is True where no limit is broken. The details, computed on first use (the
    planner and ``in_workspace`` need only ``feasible``): for each limit kind that applies
    (``kinds``), ``excess[kind]`` (N,) how far the worst item is beyond its bound (<= 0: within, in
    the quantity's unit; over several checks, the worst), ``index[kind]`` which item,
    ``value[kind]`` its value and ``bound[kind]`` the bound it is compared with."""

    def __init__(self, checks: Sequence[Loads], bounds: Bounds, feasible_mask: np.ndarray | None = None):
        self._checks = list(checks)
        self.bounds = bounds
        if feasible_mask is None:
            feasible_mask = np.logical_and.reduce([feasible(c, bounds) for c in self._checks])
        self.feasible = np.asarray(feasible_mask, dtype=bool)
        self._detail: _Detail | None = None

    @property
    def detail(self) -> _Detail:
        if self._detail is None:
            self._detail = _combine([_details(c, self.bounds) for c in self._checks])
        return self._detail

    excess = property(lambda self: self.detail.excess)
    index = property(lambda self: self.detail.index)
    value = property(lambda self: self.detail.value)
    bound = property(lambda self: self.detail.bound)
    items = property(lambda self: self.detail.items)

    def __len__(self) -> int:
        return int(self.feasible.shape[0])

    @property
    def kinds(self) -> tuple[str, ...]:
        """The limits that apply to this mechanism, in ``KINDS`` order."""
        return tuple(k for k in KINDS if k in self.excess)

    def violated(self, kind: str) -> np.ndarray:
        """(N,) where limit ``kind`` is broken (all False if it does not apply)."""
        if kind not in self.excess:
            return np.zeros(len(self), dtype=bool)
        return self.excess[kind] > 0

    def binding(self) -> np.ndarray:
        """(N,) the first broken limit per pose in ``KINDS`` order ('' where feasible)."""
        out = np.full(len(self), "", dtype=object)
        for kind in reversed(self.kinds):
            out[self.violated(kind)] = kind
        return out

    def violations(self, i: int = 0) -> list[Violation]:
        """Every limit broken at pose i, worst item of each, in ``KINDS`` order."""
        out = []
        b = self.bounds
        d = self.detail
        for kind in self.kinds:
            e = float(d.excess[kind][i])
            if e <= 0:
                continue
            j = int(d.index[kind][i])
            names = d.names.get(kind, ())
            name = names[j] if j < len(names) else str(j)
            lo = hi = float("nan")
            if kind == "travel" and b.travel is not None:
                lo, hi = (float(x) for x in b.travel[j])
            elif kind == "stroke" and b.stroke is not None:
                lo, hi = (float(x) for x in b.stroke[j])
            elif kind == "distribution":
                lo, hi = b.min_tension, b.max_tension
            others: tuple[str, ...] = ()
            if kind in d.items:
                row = d.items[kind][i]
                order = [int(k) for k in np.argsort(-row, kind="stable") if row[k] > 0 and k != j]
                others = tuple(names[k] for k in order)
            out.append(Violation(kind, name, j, float(d.value[kind][i]), float(d.bound[kind][i]), e, lo, hi, others))
        return out

    def reason(self, i: int = 0) -> str:
        """Every broken limit at pose i in words, '' if it is feasible."""
        return "; ".join(v.message() for v in self.violations(i))

    def take(self, mask: np.ndarray) -> "Verdict":
        """The verdict of a subset of the poses."""
        return Verdict([_subset(c, mask) for c in self._checks], self.bounds, self.feasible[mask])


def _subset(loads: Loads, mask: np.ndarray) -> Loads:
    pick = lambda x: None if x is None else x[mask]  # noqa: E731
    return Loads(pick(loads.tensions), pick(loads.actuator_forces), pick(loads.spring_forces),
                 pick(loads.actuator_positions), pick(loads.spring_deformations), pick(loads.distributed),
                 pick(loads.loop_tensions))


def _worst(x: np.ndarray, lo, hi) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(excess, index, value, bound) of the item furthest outside [lo, hi] per row of x (N, n)
    (lo or hi None: one-sided; scalars or (n,) arrays), and the per-item margin beyond the widened
    bounds (N, n) (> 0: broken, exactly where :func:`feasible` says so). ``excess`` is the plain
    distance beyond the bound where it is broken, else <= 0."""
    parts = []
    if lo is not None:
        parts.append((_widen(np.asarray(lo, dtype=float), -1.0) - x, lo, -1.0))
    if hi is not None:
        parts.append((x - _widen(np.asarray(hi, dtype=float), 1.0), hi, 1.0))
    e = parts[0][0] if len(parts) == 1 else np.maximum(parts[0][0], parts[1][0])
    j = e.argmax(axis=1)
    rows = np.arange(x.shape[0])
    ej, xj = e[rows, j], x[rows, j]

    def at(b):
        return np.full(j.shape, float(b)) if np.ndim(b) == 0 else np.asarray(b, dtype=float)[j]
    if len(parts) == 1:
        bound = at(parts[0][1])
        side = parts[0][2]
    else:
        lo_j, hi_j = at(lo), at(hi)
        low = parts[0][0][rows, j] >= parts[1][0][rows, j]
        bound = np.where(low, lo_j, hi_j)
        side = np.where(low, -1.0, 1.0)
    plain = (xj - bound) * side  # distance beyond the bound (> 0 outside)
    excess = np.where(ej > 0, np.maximum(plain, np.finfo(float).tiny), np.minimum(plain, 0.0))
    return excess, j, xj, bound, e


def _broken(x: np.ndarray | None, lo_w, hi_w):
    """(N,) any item of x below lo_w or above hi_w (the widened bounds), without float temporaries."""
    out = False
    if lo_w is not None:
        out = np.any(x < lo_w, axis=1)
    if hi_w is not None:
        out = out | np.any(x > hi_w, axis=1)
    return out


def feasible(loads: Loads, bounds: Bounds) -> np.ndarray:
    """(N,) the rule's ``Verdict.feasible`` alone, without the details (the planner's hot path):
    the same comparisons with the same widened bounds as :func:`judge`, so the two always agree."""
    b = bounds
    t = loads.tensions
    if loads.loop_tensions is None:
        bad = _broken(t, _widen(b.min_tension, -1.0), _widen(b.max_tension, 1.0))
    else:
        lowest, highest = loads.tension_extremes()
        bad = _broken(lowest, _widen(b.min_tension, -1.0), None) | _broken(highest, None, _widen(b.max_tension, 1.0))
    f = loads.actuator_forces
    if f is not None and f.shape[1]:
        fa = _widen(b.max_actuator_force, 1.0)
        bad = bad | _broken(f, -fa, fa)  # |f| > fa_w, decided as np.abs(f) > fa_w is
    if b.stroke is not None and loads.spring_deformations is not None:
        bad = bad | _broken(loads.spring_deformations, _widen(b.stroke[:, 0], -1.0), _widen(b.stroke[:, 1], 1.0))
    if b.travel is not None and loads.actuator_positions is not None:
        bad = bad | _broken(loads.actuator_positions, _widen(b.travel[:, 0], -1.0), _widen(b.travel[:, 1], 1.0))
    if loads.spring_forces is not None and loads.spring_forces.shape[1]:
        bad = bad | _broken(loads.spring_forces, _widen(0.0, -1.0), None)
    if loads.distributed is not None:
        bad = bad | ~np.asarray(loads.distributed, dtype=bool)
    return np.broadcast_to(~np.asarray(bad, dtype=bool), (t.shape[0],)).copy()


def judge(loads: Loads, bounds: Bounds) -> Verdict:
    """THE feasibility rule (module docstring): every limit of ``bounds`` against ``loads``.
    ``feasible`` is decided at once; which limit binds, on first use of the details."""
    return Verdict([loads], bounds)


def _details(loads: Loads, bounds: Bounds) -> _Detail:
    """The per-limit details of one check, compared exactly as :func:`feasible` compares."""
    excess, index, value, bound, names, items = {}, {}, {}, {}, {}, {}

    def add(kind: str, x: np.ndarray | None, lo, hi, item_names: Sequence[str]) -> None:
        if x is None or x.shape[1] == 0:
            return
        excess[kind], index[kind], value[kind], bound[kind], items[kind] = _worst(x, lo, hi)
        names[kind] = item_names

    t = loads.tensions
    lowest, highest = loads.tension_extremes()
    add("min_tension", lowest, bounds.min_tension, None, bounds.cable_names)
    add("max_tension", highest, None, bounds.max_tension, bounds.cable_names)
    fa = bounds.max_actuator_force
    f = loads.actuator_forces
    if f is not None and f.shape[1]:
        # |f_m| <= f_max, reported with its sign kept in ``value``
        e, j, _, _, items["actuator_force"] = _worst(np.abs(f), None, fa)
        rows = np.arange(f.shape[0])
        excess["actuator_force"], index["actuator_force"] = e, j
        value["actuator_force"], bound["actuator_force"] = f[rows, j], np.full(f.shape[0], fa)
        names["actuator_force"] = bounds.actuator_names
    if bounds.stroke is not None:
        add("stroke", loads.spring_deformations, bounds.stroke[:, 0], bounds.stroke[:, 1], bounds.spring_names)
    if bounds.travel is not None:
        add("travel", loads.actuator_positions, bounds.travel[:, 0], bounds.travel[:, 1], bounds.actuator_names)
    if loads.spring_forces is not None:
        add("spring_force", loads.spring_forces, 0.0, None, bounds.spring_names)
    if loads.distributed is not None:
        # a failed distribution returns fallback tensions that break a bound: name that bound, and
        # report the distribution itself only when no bound explains it
        N = t.shape[0]
        explained = np.zeros(N, dtype=bool)
        for e in excess.values():
            explained |= e > 0
        failed = ~np.asarray(loads.distributed, dtype=bool)
        excess["distribution"] = np.where(failed & ~explained, 1.0, -1.0)
        index["distribution"] = np.zeros(N, dtype=int)
        value["distribution"] = np.zeros(N)
        bound["distribution"] = np.zeros(N)
    return _Detail(excess, index, value, bound, items, names)


def _combine(details: Sequence[_Detail]) -> _Detail:
    """Several checks of the same poses: each limit at its worst check."""
    first = details[0]
    if len(details) == 1:
        return first
    excess, index, value, bound = {}, {}, {}, {}
    for kind in first.excess:
        E = np.stack([d.excess[kind] for d in details])
        k = np.argmax(E, axis=0)
        cols = np.arange(E.shape[1])
        excess[kind] = E[k, cols]
        index[kind] = np.stack([d.index[kind] for d in details])[k, cols]
        value[kind] = np.stack([d.value[kind] for d in details])[k, cols]
        bound[kind] = np.stack([d.bound[kind] for d in details])[k, cols]
    items = {kind: np.maximum.reduce([d.items[kind] for d in details]) for kind in first.items}
    return _Detail(excess, index, value, bound, items, first.names)


def all_of(verdicts: Sequence[Verdict]) -> Verdict:
    """The verdict of several checks of the same poses (e.g. the corners of a force box): a pose
    is feasible if every check is, and each limit reports its worst case over the checks."""
    if len(verdicts) == 1:
        return verdicts[0]
    checks = [c for v in verdicts for c in v._checks]
    return Verdict(checks, verdicts[0].bounds, np.logical_and.reduce([v.feasible for v in verdicts]))


__all__ = ["KINDS", "LABELS", "Bounds", "Loads", "Verdict", "Violation", "all_of", "display", "feasible", "judge"]
